"""Generated instances from Python: `instance` / `split` select the world
`cadent rollout --instance N` plays, `info["instance"]` reports it, the
physics worlds put their context features beside the observation
(`context_in_obs`), and the vector env cycles through a split's instances."""

import csv
import io
import subprocess
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import cadent

GENERATED = ("blind_craftsman", "dungeon_quest", "mountain_car_collection", "warehouse_robotics")
PHYSICS = ("mountain_car_collection", "warehouse_robotics")
# A short test split, so the vector envs generate few instances.
SHORT_TEST = {"instances.test": "600..605"}
_ID = {kind: env_id for env_id, kind in cadent.ENVIRONMENTS.items()}


def cli_rollout(cli, kind, args, seed, actions):
    cmd = [cli, "rollout", kind, *args, "--seed", str(seed), "--actions", ",".join(map(str, actions))]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return list(csv.DictReader(io.StringIO(out)))


def py_rollout(env, seed, actions):
    obs, info = env.reset(seed=seed)
    rows = [(obs, info)]
    for a in actions:
        obs, reward, terminated, truncated, info = env.step(a)
        rows.append((obs, info, reward, terminated, truncated))
        if terminated or truncated:
            break
    return rows


def assert_same(cli_rows, py_rows, env):
    assert len(cli_rows) == len(py_rows) - 1
    for c, (obs, info, reward, terminated, truncated) in zip(cli_rows, py_rows[1:]):
        for i, n in enumerate(env.obs_names):
            assert float(c[n]) == obs[i], (c["t"], n, c[n], obs[i])
        assert int(c["state_index"]) == info["tabular_index"]
        assert float(c["reward"]) == reward
        assert c["labels"] == "|".join(info["labels"])
        assert bool(int(c["terminated"])) == terminated and bool(int(c["truncated"])) == truncated


@pytest.mark.parametrize("kind", GENERATED)
@pytest.mark.parametrize("variant", ["target", "source"])
def test_an_instance_is_the_cli_world_of_that_instance(cli, kind, variant):
    env = cadent.CadentEnv(kind, variant=variant, instance=601)
    assert env.instance == 601
    acts = np.random.default_rng(3).integers(0, env.action_space.n, 60).tolist()
    rows = py_rollout(env, 7, acts)
    assert_same(cli_rollout(cli, kind, ["--variant", variant, "--instance", "601"], 7, acts), rows, env)
    # The same world as the --set key, from the first observation on.
    via_set = cadent.CadentEnv(kind, variant=variant, overrides={f"{variant}.instance": 601})
    first, info = via_set.reset(seed=7)
    np.testing.assert_array_equal(first, rows[0][0])
    assert info["tabular_index"] == rows[0][1]["tabular_index"]
    assert info["instance"] == 601 and via_set.cadent_spec["config_hash"] == env.cadent_spec["config_hash"]
    # ... and not the hand-made world.
    hand = cadent.CadentEnv(kind, variant=variant)
    assert hand.cadent_spec["config_hash"] != env.cadent_spec["config_hash"]


def test_gym_make_takes_the_keywords_and_split_alone_is_its_first_id(cli):
    env = gym.make("cadent/DungeonQuest-v0", split="test")
    assert env.unwrapped.instance == 600 == env.unwrapped.splits["test"].start
    acts = [0, 1, 2, 3] * 10
    rows = py_rollout(env, 2, acts)
    assert_same(cli_rollout(cli, "dungeon_quest", ["--set", "target.instance=600"], 2, acts), rows, env.unwrapped)
    rover = gym.make("cadent/MountainCarCollection-v0", split="test_extrapolation", variant="source")
    assert rover.unwrapped.instance == 900
    ok = gym.make("cadent/WarehouseRobotics-v0", instance=650, split="test")
    assert ok.unwrapped.instance == 650
    # An id in no split is an instance too.
    assert cadent.CadentEnv("dungeon_quest", instance=5000).instance == 5000


def test_neither_instance_nor_split_is_the_hand_made_world_as_before(cli):
    env = cadent.CadentEnv("warehouse_robotics")
    assert env.instance is None
    acts = np.random.default_rng(0).integers(0, 5, 50).tolist()
    rows = py_rollout(env, 4, acts)
    assert_same(cli_rollout(cli, "warehouse_robotics", [], 4, acts), rows, env)
    assert all(r[1]["instance"] is None for r in rows)


def test_info_instance_on_reset_and_every_step():
    env = cadent.CadentEnv("blind_craftsman", instance=602, overrides={"target.max_steps": 120})
    obs, info = env.reset(seed=0)
    assert info["instance"] == 602
    for _ in range(120):
        obs, r, term, trunc, info = env.step(0)
        assert info["instance"] == 602
    assert trunc and "success" in info
    src = cadent.CadentEnv("dungeon_quest", variant="source", overrides=["source.instance=33"])
    assert src.reset(seed=1)[1]["instance"] == 33 and src.step(0)[4]["instance"] == 33


@pytest.mark.parametrize(
    "kwargs,message",
    [
        (dict(instance=5, split="test"), r'instance: 5 is not in split "test": its ids are 600\.\.800 \(600 to 799\)'),
        (dict(split="bogus"), r'split: dungeon_quest has no split "bogus": its splits are "train" \(0\.\.500\), '
                              r'"validation" \(500\.\.600\), "test" \(600\.\.800\)$'),
        (dict(split="test_interpolation"), r'has no split "test_interpolation": its splits are "train"'),
        (dict(split=3), "split must be a split name such as 'test'"),
        (dict(instance=-1), "instance must be a non-negative integer"),
        (dict(instance="3"), "instance must be a non-negative integer"),
        (dict(instance=True), "instance must be a non-negative integer"),
        (dict(instance=2**63), "below 2\\*\\*63"),
        (dict(instance=1, overrides={"target.instance": 2}), r"instance: the overrides already set `target\.instance = 2`"),
        (dict(context_in_obs=True), "context_in_obs: dungeon_quest has no context features; context_in_obs=True is for "
                                    "mountain_car_collection and warehouse_robotics"),
    ],
)
def test_bad_arguments_are_value_errors_naming_them(kwargs, message):
    with pytest.raises(ValueError, match=message):
        cadent.CadentEnv("dungeon_quest", **kwargs)


def test_an_instance_the_generator_cannot_make_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match=r"^instance 601: .*target\.instance = 601: no solvable instance in 1000 tries"):
        cadent.CadentEnv("dungeon_quest", instance=601, overrides={"target.max_steps": 3})
    with pytest.raises(ValueError, match=r"^split: instance 600: .*no solvable instance"):
        cadent.VectorEnv("dungeon_quest", 2, split="test", overrides={**SHORT_TEST, "target.max_steps": 3})


@pytest.mark.parametrize("kwargs", [dict(instance=3), dict(split="test"), dict(split="bogus"), dict(instance=3, split="test")])
def test_the_classic_mountain_car_refuses_instances(kwargs):
    with pytest.raises(ValueError, match=r"^(instance|split): mountain_car has no generated instances .*leave `instance` and `split` out"):
        cadent.CadentEnv("mountain_car", **kwargs)
    with pytest.raises(ValueError, match="mountain_car has no generated instances"):
        gym.make("cadent/MountainCar-v0", **kwargs)
    with pytest.raises(ValueError, match="context_in_obs: mountain_car has no context features"):
        cadent.CadentEnv("mountain_car", context_in_obs=True)


def _check(env):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    assert messages == [], messages


@pytest.mark.parametrize("kind", PHYSICS)
@pytest.mark.parametrize("kwargs", [dict(), dict(instance=603), dict(observation="tabular", action="continuous", split="test")])
def test_check_env_passes_with_context_in_obs(kind, kwargs):
    env = gym.make(_ID[kind], context_in_obs=True,
                   render_mode="rgb_array", **kwargs).unwrapped
    space = env.observation_space
    assert isinstance(space, gym.spaces.Dict) and set(space.spaces) == {"obs", "context"}
    ctx = space["context"]
    assert ctx.dtype == np.float64 and ctx.shape == (len(env.context_names),)
    assert env.context_names == list(cadent.env.CONTEXT_FEATURES[kind])
    _check(env)
    obs, info = env.reset(seed=0)
    assert space.contains(obs)
    np.testing.assert_array_equal(obs["context"], env.context)
    plain = cadent.CadentEnv(kind, **{k: v for k, v in kwargs.items()})
    np.testing.assert_array_equal(obs["obs"], plain.reset(seed=0)[0])


def test_context_values_are_the_generators():
    names = list(cadent.env.CONTEXT_FEATURES["mountain_car_collection"])
    assert names == ["gravity", "mass", "friction", "engine_force"]
    cfg = cadent.resolved_config("mountain_car_collection")
    declared = {n: cfg.get("generator", {}).get(n, d) for n, d in
                [("gravity", [8.5, 12.0]), ("mass", [0.8, 1.4]), ("friction", [0.5, 1.0]), ("engine_force", [4.5, 7.0])]}
    a = cadent.CadentEnv("mountain_car_collection", instance=600, context_in_obs=True)
    b = cadent.CadentEnv("mountain_car_collection", instance=601, context_in_obs=True)
    g = names.index("gravity")
    assert a.context[g] != b.context[g]
    for env in (a, b):
        box = env.observation_space["context"]
        for i, n in enumerate(names):
            lo, hi = declared[n]
            assert (box.low[i], box.high[i]) == (lo, hi)
            # A test instance draws every feature inside its training part
            # (context_train = [0, 0.5]: the lower half).
            assert lo <= env.context[i] <= lo + 0.5 * (hi - lo), (n, env.context[i])
    # test_extrapolation_all: every feature outside the training part.
    far = cadent.CadentEnv("mountain_car_collection", split="test_extrapolation_all")
    for i, n in enumerate(names):
        lo, hi = declared[n]
        assert lo + 0.5 * (hi - lo) <= far.context[i] <= hi, (n, far.context[i])
    # The hand-made world's context is its file's physics; bounds widen to it.
    hand = cadent.CadentEnv("mountain_car_collection", overrides={"target.physics.gravity": 14.0}, context_in_obs=True)
    assert hand.context[g] == 14.0 and hand.observation_space["context"].high[g] == 14.0
    phys = cfg["target"]["physics"]
    plain = cadent.CadentEnv("mountain_car_collection", variant="target")
    assert [plain.context[names.index(n)] for n in ("gravity", "mass", "friction")] == [
        phys["gravity"], phys["mass"], phys["friction"]]
    # The warehouse: five features, different between instances.
    w = [cadent.CadentEnv("warehouse_robotics", instance=i) for i in (600, 601)]
    assert w[0].context_names == ["mass", "damping", "push_force", "friction", "drain_per_metre"]
    assert not np.array_equal(w[0].context, w[1].context)
    assert cadent.CadentEnv("dungeon_quest").context_names == []


def _first_obs_of_episode(kind, instance, seed, j, **kw):
    """A single env's first observation of its j-th episode after reset(seed)."""
    env = cadent.CadentEnv(kind, instance=instance, **kw)
    obs, info = env.reset(seed=seed)
    for _ in range(j):
        obs, info = env.reset()
    return obs, info


@pytest.mark.parametrize("kind", ["dungeon_quest", "mountain_car_collection"])
def test_the_vector_env_cycles_through_the_split(kind):
    n = 3
    v = cadent.VectorEnv(kind, n, split="test", overrides=SHORT_TEST)
    ids = list(range(600, 605))
    assert v.instances == ids
    obs, info = v.reset(seed=10)
    assert list(info["instance"]) == ids[:n] and info["_instance"].all()
    for k in range(n):
        np.testing.assert_array_equal(obs[k], _first_obs_of_episode(kind, ids[k], 10 + k, 0)[0])
    # Sub-environment k's episode j plays ids[(k + j n) mod 5], from the
    # first observation a single env of that instance gives its j-th episode.
    rng = np.random.default_rng(0)
    episode = [0] * n
    ended = np.zeros(n, dtype=bool)
    while min(episode) < 2:
        obs, r, term, trunc, info = v.step(rng.integers(0, v.single_action_space.n, n))
        for k in map(int, np.flatnonzero(ended)):  # this step reset k (next-step autoreset)
            episode[k] += 1
            want = ids[(k + episode[k] * n) % len(ids)]
            assert r[k] == 0 and info["instance"][k] == want
            o, si = _first_obs_of_episode(kind, want, 10 + k, episode[k])
            np.testing.assert_array_equal(obs[k], o)
            assert info["tabular_index"][k] == si["tabular_index"]
        for k in np.flatnonzero(~ended):
            assert info["instance"][k] == ids[(k + episode[k] * n) % len(ids)]
        ended = term | trunc
    # An unseeded reset moves every sub-environment on; a seeded one
    # restarts the cycle.
    _, info = v.reset()
    assert list(info["instance"]) == [ids[(k + (episode[k] + 1) * n) % 5] for k in range(n)]
    _, info = v.reset(seed=10)
    assert list(info["instance"]) == ids[:n]


def test_the_vector_env_with_a_list_is_deterministic_on_any_thread_count():
    runs = []
    for threads in (1, 2):
        v = cadent.VectorEnv("warehouse_robotics", 2, threads=threads, context_in_obs=True,
                             instances=[602, 600, 602], action="continuous")
        assert v.instances == [602, 600, 602]
        rng = np.random.default_rng(1)
        out = []
        for episode in range(4):
            obs, info = v.reset(seed=3) if episode == 0 else v.reset()
            out.append((obs["obs"].copy(), obs["context"].copy(), info["instance"].copy()))
            for _ in range(5):
                obs, r, term, trunc, info = v.step(rng.uniform(-1, 1, (2, 2)))
                assert v.observation_space.contains(obs)
                out.append((obs["obs"].copy(), obs["context"].copy(), info["instance"].copy()))
        runs.append(out)
    for a, b in zip(*runs):
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
    # Sub-environment 0 plays entries 0, 2, 1, 0 of the list; 1 plays 1, 0, 2, 1.
    assert [int(step[2][0]) for step in runs[0][::6]] == [602, 602, 600, 602]
    assert [int(step[2][1]) for step in runs[0][::6]] == [600, 602, 602, 600]
    ctx = {int(i): c for step in runs[0] for i, c in zip(step[2], step[1])}
    np.testing.assert_array_equal(ctx[600], cadent.CadentEnv("warehouse_robotics", instance=600).context)
    np.testing.assert_array_equal(ctx[602], cadent.CadentEnv("warehouse_robotics", instance=602).context)


def test_the_vector_envs_spaces_hold_every_world_and_it_refuses_what_it_must():
    v = cadent.VectorEnv("mountain_car_collection", 2, split="test", overrides=SHORT_TEST, observation="tabular")
    singles = [cadent.CadentEnv("mountain_car_collection", instance=i) for i in v.instances]
    assert v.single_observation_space.n == max(s.cadent_spec["n_states"] for s in singles)
    vec = cadent.VectorEnv("mountain_car_collection", 2, split="test", overrides=SHORT_TEST)
    box = vec.single_observation_space
    np.testing.assert_array_equal(box.low, np.min([s.observation_space.low for s in singles], axis=0))
    np.testing.assert_array_equal(box.high, np.max([s.observation_space.high for s in singles], axis=0))
    hand = cadent.VectorEnv("dungeon_quest", 2)
    _, info = hand.reset(seed=0)
    assert hand.instances is None and list(info["instance"]) == [None, None]
    one = cadent.VectorEnv("dungeon_quest", 2, instance=610)
    assert list(one.reset(seed=0)[1]["instance"]) == [610, 610]
    for kwargs, message in [
        (dict(instance=1, instances=[2]), "instances: give `instance`"),
        (dict(instances=[]), "instances: an empty list"),
        (dict(instances=[600, 5], split="test"), r'instances: 5 is not in split "test"'),
        (dict(instances=[1, -2]), "instances: every entry must be a non-negative integer"),
        (dict(instances="600"), "instances must be a list"),
        (dict(split="nope"), 'split: dungeon_quest has no split "nope"'),
    ]:
        with pytest.raises(ValueError, match=message):
            cadent.VectorEnv("dungeon_quest", 2, **kwargs)
    with pytest.raises(ValueError, match="mountain_car has no generated instances"):
        cadent.VectorEnv("mountain_car", 2, split="test")
    with pytest.raises(ValueError, match="mountain_car has no generated instances"):
        gym.make_vec("cadent/MountainCar-v0", num_envs=2, vectorization_mode="vector_entry_point", instances=[1])
