"""Ids, kwargs, spaces and registration."""

import gymnasium as gym
import numpy as np
import pytest

import cadent
from cadent.env import ENVIRONMENTS


def test_every_id_is_registered_with_both_entry_points():
    assert set(ENVIRONMENTS.values()) == set(cadent.KINDS)
    for env_id, kind in ENVIRONMENTS.items():
        spec = gym.spec(env_id)
        assert spec.entry_point == "cadent.env:CadentEnv"
        assert spec.vector_entry_point == "cadent.vector:VectorEnv"
        assert spec.kwargs == {"name": kind}
        env = gym.make(env_id)
        assert isinstance(env.unwrapped, cadent.CadentEnv)
        assert env.unwrapped.kind == kind
        env.close()


def test_module_prefix_imports_the_package():
    env = gym.make("cadent:cadent/MountainCar-v0")
    assert env.unwrapped.kind == "mountain_car"


def test_make_vec_uses_the_rust_vector_env():
    envs = gym.make_vec("cadent/WarehouseRobotics-v0", num_envs=3, vectorization_mode="vector_entry_point",
                        action="continuous")
    assert isinstance(envs, cadent.VectorEnv)
    assert envs.num_envs == 3
    assert envs.single_action_space.shape == (2,)
    obs, info = envs.reset(seed=0)
    assert obs.shape == (3, 12)


@pytest.mark.parametrize("env_id", list(ENVIRONMENTS))
def test_spaces_follow_the_observation_tables(env_id):
    env = gym.make(env_id).unwrapped
    spec = env.cadent_spec
    assert env.observation_space.dtype == np.float64
    assert env.observation_space.shape == (len(spec["obs"]),)
    np.testing.assert_array_equal(env.observation_space.low, [o[1] for o in spec["obs"]])
    np.testing.assert_array_equal(env.observation_space.high, [o[2] for o in spec["obs"]])
    assert env.action_space == gym.spaces.Discrete(len(spec["actions"]))
    tab = gym.make(env_id, observation="tabular").unwrapped
    assert tab.observation_space == gym.spaces.Discrete(spec["n_states"])


def test_the_rover_table_bounds():
    # README, `mountain_car_collection`, observation (target variant).
    env = gym.make("cadent/MountainCarCollection-v0").unwrapped
    assert env.obs_names == ["x", "y", "vx", "vy", "omega", "battery", "has_power_cell",
                             "has_sensor_array", "has_data_crystal"]
    assert env.observation_space.low[0] == -8 and env.observation_space.high[0] == 10.5
    assert env.observation_space.high[5] == 4


def test_continuous_spaces():
    rover = gym.make("cadent/MountainCarCollection-v0", action="continuous").unwrapped
    assert rover.action_space == gym.spaces.Box(-1.0, 1.0, (1,), np.float32)
    wh = gym.make("cadent/WarehouseRobotics-v0", action="continuous").unwrapped
    assert wh.action_space == gym.spaces.Box(-1.0, 1.0, (2,), np.float32)
    np.testing.assert_array_equal([wh.action_point(a) for a in range(5)],
                                  [[0, 1], [1, 0], [0, -1], [-1, 0], [0, 0]])
    np.testing.assert_array_equal([rover.action_point(a) for a in range(3)], [[-1], [0], [1]])


@pytest.mark.parametrize("env_id", ["cadent/BlindCraftsman-v0", "cadent/DungeonQuest-v0", "cadent/MountainCar-v0"])
def test_continuous_is_only_for_the_physics_worlds(env_id):
    with pytest.raises(ValueError, match="discrete actions only"):
        gym.make(env_id, action="continuous")


@pytest.mark.parametrize("kw", [{"variant": "middle"}, {"action": "analog"}, {"observation": "pixels"},
                                {"render_mode": "human"}])
def test_bad_keyword_values_raise(kw):
    with pytest.raises(ValueError):
        cadent.CadentEnv("mountain_car_collection", **kw)
