"""Gymnasium's own checker on every id × variant × action mode (and the
tabular observation), with rendering, and no checker warning."""

import warnings

import gymnasium as gym
import pytest
from gymnasium.utils.env_checker import check_env

from cadent.env import ENVIRONMENTS

PHYSICS_IDS = {"cadent/MountainCarCollection-v0", "cadent/WarehouseRobotics-v0"}

CASES = [
    (env_id, variant, action)
    for env_id in ENVIRONMENTS
    for variant in ("target", "source")
    for action in (("discrete", "continuous") if env_id in PHYSICS_IDS else ("discrete",))
]


def _check(env):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    messages = [str(w.message) for w in caught]
    assert messages == [], messages


@pytest.mark.parametrize("env_id,variant,action", CASES)
def test_check_env(env_id, variant, action):
    _check(gym.make(env_id, variant=variant, action=action, render_mode="rgb_array").unwrapped)


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_check_env_tabular(env_id):
    _check(gym.make(env_id, observation="tabular").unwrapped)
