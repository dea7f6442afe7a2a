"""VectorEnv equals N single environments stepped alike (through
next-step autoresets), in both action modes, on any number of threads."""

import gymnasium as gym
import numpy as np
import pytest

import cadent

N = 4


def single_rollout(kind, n, seed, actions, **kw):
    """N single envs stepped alike, with next-step autoreset done by hand."""
    envs = [cadent.CadentEnv(kind, **kw) for _ in range(n)]
    obs, infos = zip(*[e.reset(seed=seed + i) for i, e in enumerate(envs)])
    out = [(np.array(obs), None, None, None, list(infos))]
    ended = [False] * n
    for act in actions:
        rows = []
        for i, e in enumerate(envs):
            if ended[i]:
                o, info = e.reset()
                rows.append((o, 0.0, False, False, info))
                ended[i] = False
            else:
                o, r, term, trunc, info = e.step(act[i])
                rows.append((o, r, term, trunc, info))
                ended[i] = term or trunc
        o, r, term, trunc, info = zip(*rows)
        out.append((np.array(o), np.array(r), np.array(term), np.array(trunc), list(info)))
    return out


def vector_rollout(kind, n, seed, actions, **kw):
    v = cadent.VectorEnv(kind, n, **kw)
    obs, info = v.reset(seed=seed)
    out = [(obs, None, None, None, info)]
    for act in actions:
        out.append(v.step(act))
    return out


def assert_equal(single, vector):
    assert len(single) == len(vector)
    for t, (s, v) in enumerate(zip(single, vector)):
        np.testing.assert_array_equal(s[0], v[0], err_msg=f"obs at step {t}")
        if t > 0:
            np.testing.assert_array_equal(s[1], v[1])
            np.testing.assert_array_equal(s[2], v[2])
            np.testing.assert_array_equal(s[3], v[3])
        infos = v[4]
        for i, si in enumerate(s[4]):
            assert list(infos["labels"][i]) == si["labels"]
            assert infos["dfa_state"][i] == si["dfa_state"]
            assert infos["tabular_index"][i] == si["tabular_index"]
            if "success" in si:
                assert infos["_success"][i] and infos["success"][i] == si["success"]
            elif "_success" in infos:
                assert not infos["_success"][i]


CASES = [
    ("mountain_car_collection", "discrete", {"target.max_steps": 17}),
    ("mountain_car_collection", "continuous", {"target.max_steps": 17}),
    ("warehouse_robotics", "discrete", {"target.max_steps": 13, "target.battery.initial": 0.05}),
    ("warehouse_robotics", "continuous", {"target.max_steps": 13}),
    ("dungeon_quest", "discrete", {"target.max_steps": 9}),
    ("blind_craftsman", "discrete", {"target.max_steps": 11}),
    ("mountain_car", "discrete", {"target.max_steps": 15}),
]


def actions_for(kind, action, steps, seed=0):
    rng = np.random.default_rng(seed)
    e = cadent.CadentEnv(kind, action=action)
    if action == "continuous":
        return rng.uniform(-1.2, 1.2, (steps, N, e.action_space.shape[0])).astype(np.float32)
    return rng.integers(0, e.action_space.n, (steps, N))


@pytest.mark.parametrize("kind,action,overrides", CASES)
def test_vector_env_equals_single_envs(kind, action, overrides):
    acts = actions_for(kind, action, 60)
    kw = dict(action=action, overrides=overrides)
    single = single_rollout(kind, N, 100, acts, **kw)
    vector = vector_rollout(kind, N, 100, acts, **kw)
    assert_equal(single, vector)
    # Episodes ended and were reset on the way.
    assert any(np.any(step[2] | step[3]) for step in vector[1:])


def test_tabular_observations_and_threads():
    acts = actions_for("warehouse_robotics", "discrete", 40)
    kw = dict(observation="tabular", overrides={"target.max_steps": 10})
    single = single_rollout("warehouse_robotics", N, 7, acts, **kw)
    one = vector_rollout("warehouse_robotics", N, 7, acts, **kw)
    two = vector_rollout("warehouse_robotics", N, 7, acts, threads=2, **kw)
    assert_equal(single, one)
    assert_equal(single, two)
    assert one[1][0].dtype == np.int64 and one[1][0].shape == (N,)


def test_spaces_metadata_and_unseeded_resets():
    v = cadent.VectorEnv("cadent/MountainCarCollection-v0", 3, action="continuous")
    assert v.single_action_space.shape == (1,)
    assert v.action_space.shape == (3, 1)
    assert v.observation_space.shape == (3, 9)
    assert v.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    obs, _ = v.reset(seed=[5, 6, 7])
    obs2, _ = v.reset(seed=5)
    np.testing.assert_array_equal(obs, obs2)
    obs3, _ = v.reset()  # each sub-environment's own unseeded sequence
    assert obs3.shape == (3, 9)
    o, r, term, trunc, info = v.step(v.action_space.sample())
    assert o.dtype == np.float64 and r.dtype == np.float64 and term.dtype == np.bool_
    o[:] = 0  # the arrays are the caller's
    v.close()


def test_bad_actions_raise_and_change_nothing():
    v = cadent.VectorEnv("warehouse_robotics", 2)
    ref = cadent.VectorEnv("warehouse_robotics", 2)
    v.reset(seed=0)
    ref.reset(seed=0)
    for bad in ([0, 5], [0, -1], [0], [[0, 1]], [0.5, 1]):
        with pytest.raises(ValueError):
            v.step(np.array(bad))
    with pytest.raises(ValueError, match="sub-environment 1: invalid action 5"):
        v.step(np.array([0, 5]))
    a = np.array([1, 2])
    np.testing.assert_array_equal(v.step(a)[0], ref.step(a)[0])
    c = cadent.VectorEnv("warehouse_robotics", 2, action="continuous")
    c.reset(seed=0)
    with pytest.raises(ValueError, match="sub-environment 0: invalid continuous action"):
        c.step(np.array([[np.nan, 0], [0, 0]]))
    with pytest.raises(ValueError, match="shape"):
        c.step(np.zeros((2, 3)))


def test_render_frames():
    v = cadent.VectorEnv("mountain_car_collection", 2, render_mode="rgb_array")
    v.reset(seed=1)
    frames = v.render()
    assert len(frames) == 2 and frames[0].dtype == np.uint8 and frames[0].ndim == 3
