"""Single-environment behaviour: seeding, info, continuous actions, errors, rendering."""

import gymnasium as gym
import numpy as np
import pytest

import cadent


def test_reset_seed_is_reproducible_and_unseeded_resets_follow_it():
    env = cadent.CadentEnv("warehouse_robotics")
    a, _ = env.reset(seed=42)
    b, _ = env.reset()
    c, _ = env.reset(seed=42)
    d, _ = env.reset()
    np.testing.assert_array_equal(a, c)
    np.testing.assert_array_equal(b, d)
    assert not np.array_equal(a, b)
    # Two fresh environments without a seed start differently (random_start).
    x = [cadent.CadentEnv("warehouse_robotics").reset()[0] for _ in range(2)]
    assert not np.array_equal(*x)


def test_info_carries_labels_dfa_state_tabular_index_instance_and_success():
    env = cadent.CadentEnv("dungeon_quest", overrides={"target.max_steps": 5})
    obs, info = env.reset(seed=0)
    assert info == {"labels": [], "dfa_state": 0, "tabular_index": info["tabular_index"], "instance": None}
    assert env.dfa_states[info["dfa_state"]] == "start"
    for t in range(5):
        obs, r, term, trunc, info = env.step(4)
        assert isinstance(info["labels"], list)
        assert ("success" in info) == (term or trunc)
    assert trunc and info["success"] is False


def test_the_rover_delivers_with_a_continuous_momentum_policy():
    env = cadent.CadentEnv("mountain_car_collection", variant="source", action="continuous")
    obs, info = env.reset(seed=0)
    seen = []
    for t in range(400):
        obs, r, term, trunc, info = env.step([1.0 if obs[2] > 0 else -1.0])
        seen += info["labels"]
        if term or trunc:
            break
    assert term and info["success"] is True
    assert [l for l in seen if l != "battery_empty"] == ["power_cell", "sensor_array", "data_crystal",
                                                        "base_station"]
    assert env.dfa_states[info["dfa_state"]] == "done"


def test_discrete_actions_are_their_continuous_points():
    for kind in ("mountain_car_collection", "warehouse_robotics"):
        d = cadent.CadentEnv(kind)
        c = cadent.CadentEnv(kind, action="continuous")
        d.reset(seed=3)
        c.reset(seed=3)
        rng = np.random.default_rng(0)
        for a in rng.integers(0, d.action_space.n, 80):
            x = d.step(a)
            y = c.step(c.action_point(a))
            np.testing.assert_array_equal(x[0], y[0])
            assert x[1:4] == y[1:4] and x[4] == y[4]
            if x[2] or x[3]:
                break


def test_continuous_actions_outside_the_box():
    rover = cadent.CadentEnv("mountain_car_collection", action="continuous")
    def vx(u):
        rover.reset(seed=1)
        return rover.step(np.array(u, dtype=np.float64))[0][2]
    assert vx([5.0]) == vx([1.0]) and vx([-5.0]) == vx([-1.0])
    assert vx([-1.0]) < vx([0.3]) < vx([1.0])
    with pytest.raises(ValueError, match="invalid continuous action: component 0 is NaN"):
        vx([np.nan])
    with pytest.raises(ValueError, match="expected 1 component, got 2"):
        vx([0.1, 0.2])


def test_errors_are_python_exceptions_with_messages():
    env = cadent.CadentEnv("mountain_car_collection", overrides={"target.max_steps": 1})
    with pytest.raises(RuntimeError, match=r"step\(\) called before reset\(\)"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"invalid action 3: this environment has actions 0..3 \(push_left, none, push_right\)"):
        env.step(3)
    with pytest.raises(ValueError, match="invalid action -1"):
        env.step(-1)
    with pytest.raises(ValueError, match="invalid action 9223372036854775807"):
        env.step(2**70)
    with pytest.raises(ValueError, match="expected an integer"):
        env.step(0.5)
    env.step(np.int64(2))
    with pytest.raises(RuntimeError, match="episode ended"):
        env.step(1)
    with pytest.raises(ValueError, match="seed"):
        env.reset(seed=2**64)
    with pytest.raises(ValueError, match="discrete actions only"):
        cadent._cadent.RawEnv("dungeon_quest").step_continuous([0.0])


def test_rgb_array_render():
    env = gym.make("cadent/WarehouseRobotics-v0", render_mode="rgb_array", render_width=280)
    env.reset(seed=0)
    a = env.render()
    assert a.dtype == np.uint8 and a.shape[1] == 280 and a.shape[2] == 3
    for _ in range(3):
        env.step(1)
    b = env.render()
    assert a.shape == b.shape and not np.array_equal(a, b)  # the robot moved east
    for kind in cadent.KINDS:
        e = cadent.CadentEnv(kind, render_mode="rgb_array", render_width=120)
        assert e.render().shape[1] == 120  # before any reset: the scene alone
        e.reset(seed=0)
        assert e.render().shape[1] == 120
    with pytest.warns(UserWarning, match="render_mode"):
        assert cadent.CadentEnv("mountain_car").render() is None
