"""A Python rollout is `cadent rollout` for the same seed and actions, row
for row (every observation component bit for bit)."""

import csv
import io
import subprocess

import gymnasium as gym
import numpy as np
import pytest

import cadent
from cadent.env import ENVIRONMENTS


def cli_rollout(cli, kind, variant, seed, actions, overrides=()):
    cmd = [cli, "rollout", kind, "--variant", variant, "--seed", str(seed),
           "--actions", ",".join(map(str, actions))]
    for o in overrides:
        cmd += ["--set", o]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    return list(csv.DictReader(io.StringIO(out)))


def py_rollout(env, seed, actions, point=None):
    """Plays `actions` (or their continuous points) the way `cadent rollout` does."""
    u = env.unwrapped
    env.reset(seed=seed)
    rows = []
    for t, a in enumerate(actions):
        obs, reward, terminated, truncated, info = env.step(a if point is None else point(a))
        rows.append((t, a, obs, info, reward, terminated, truncated))
        if terminated or truncated:
            break
    return rows, u


def assert_same(cli_rows, py_rows, env):
    assert len(cli_rows) == len(py_rows)
    names = env.obs_names
    for c, (t, a, obs, info, reward, terminated, truncated) in zip(cli_rows, py_rows):
        assert int(c["t"]) == t and int(c["action"]) == a
        for i, n in enumerate(names):
            assert float(c[n]) == obs[i], (t, n, c[n], obs[i])
        assert int(c["state_index"]) == info["tabular_index"]
        assert float(c["reward"]) == reward
        assert c["labels"] == "|".join(info["labels"])
        assert c["dfa_state"] == env.dfa_states[info["dfa_state"]]
        assert bool(int(c["terminated"])) == terminated
        assert bool(int(c["truncated"])) == truncated


def random_actions(n_actions, n, seed):
    return np.random.default_rng(seed).integers(0, n_actions, n).tolist()


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
@pytest.mark.parametrize("variant", ["target", "source"])
def test_python_rollout_equals_cadent_rollout(cli, env_id, variant):
    env = gym.make(env_id, variant=variant)
    kind = ENVIRONMENTS[env_id]
    acts = random_actions(env.action_space.n, 120, 5)
    rows, u = py_rollout(env, 11, acts)
    assert_same(cli_rollout(cli, kind, variant, 11, acts), rows, u)


@pytest.mark.parametrize("kind", ["mountain_car_collection", "warehouse_robotics"])
def test_continuous_points_replay_the_discrete_cli_rollout(cli, kind):
    env = cadent.CadentEnv(kind, action="continuous")
    acts = random_actions(len(env.action_names), 150, 9)
    rows, u = py_rollout(env, 4, acts, point=env.action_point)
    assert_same(cli_rollout(cli, kind, "target", 4, acts), rows, u)


def test_an_episode_that_ends_matches_too(cli):
    # A short step limit: the rollout ends truncated on both sides.
    o = ["target.max_steps=25", "target.physics.gravity=14.5"]
    env = cadent.CadentEnv("mountain_car_collection", overrides=o)
    acts = random_actions(3, 40, 1)
    rows, u = py_rollout(env, 2, acts)
    assert rows[-1][6] and len(rows) == 25
    assert rows[-1][3]["success"] is False
    assert_same(cli_rollout(cli, "mountain_car_collection", "target", 2, acts, o), rows, u)


def test_mountain_car_is_gymnasiums_mountain_car(cli):
    """cadent/MountainCar-v0 from Gymnasium's start state is Gymnasium's MountainCar-v0."""
    ours = gym.make("cadent/MountainCar-v0")
    theirs = gym.make("MountainCar-v0").unwrapped
    obs, _ = ours.reset(seed=3)
    theirs.reset(seed=0)
    theirs.state = np.array(obs, dtype=np.float64)
    for a in random_actions(3, 200, 2):
        o1, r1, term1, trunc1, _ = ours.step(a)
        _, r2, term2, _, _ = theirs.step(a)
        np.testing.assert_array_equal(o1, theirs.state)
        assert r1 == r2 and term1 == term2
        if term1 or trunc1:
            break
