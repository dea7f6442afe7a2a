"""Overrides and environment files change the physics exactly as `--set`
does; bad ones raise ValueError with the CLI's message."""

import subprocess

import numpy as np
import pytest

import cadent
from conftest import REPO


def trajectory(kind, actions, seed=0, **kw):
    env = cadent.CadentEnv(kind, **kw)
    obs, _ = env.reset(seed=seed)
    out = [obs]
    for a in actions:
        obs, _, term, trunc, _ = env.step(a)
        out.append(obs)
        if term or trunc:
            break
    return np.array(out)


def test_heavier_gravity_changes_the_rover_trajectory():
    acts = [2] * 30 + [0] * 30
    base = trajectory("mountain_car_collection", acts)
    same = trajectory("mountain_car_collection", acts, overrides={"target.physics.gravity": 11.0})
    heavy = trajectory("mountain_car_collection", acts, overrides={"target.physics.gravity": 15.0})
    np.testing.assert_array_equal(base, same)  # 11.0 is the target's own gravity
    assert base.shape == heavy.shape
    assert not np.array_equal(base, heavy)
    # Pushing right up the slope: heavier gravity gets the rover less far.
    assert heavy[30, 0] < base[30, 0]
    # The source variant is untouched by a target override.
    src = trajectory("mountain_car_collection", acts, variant="source")
    src2 = trajectory("mountain_car_collection", acts, variant="source",
                      overrides={"target.physics.gravity": 15.0})
    np.testing.assert_array_equal(src, src2)


def test_warehouse_push_force_changes_the_trajectory():
    acts = [1, 1, 0, 0, 3, 2]
    base = trajectory("warehouse_robotics", acts)
    weak = trajectory("warehouse_robotics", acts, overrides={"target.physics.push_force": 30})
    assert not np.array_equal(base, weak)
    assert weak[2, 0] - weak[0, 0] < base[2, 0] - base[0, 0]


def test_dict_and_list_forms_agree():
    acts = [0, 2, 2, 1]
    a = trajectory("mountain_car_collection", acts, overrides={"target.physics.mass": 1.7, "target.max_steps": 3})
    b = trajectory("mountain_car_collection", acts, overrides=["target.physics.mass=1.7", "target.max_steps=3"])
    np.testing.assert_array_equal(a, b)
    assert len(a) == 4  # reset + 3 steps, then truncated


def test_value_types_are_written_as_toml():
    assert cadent.format_overrides({"a.b": 1.5, "a.c": 3, "a.d": True, "a.e": "x.txt",
                                    "a.f": [[0.0, 1], [2.5, 3]], "a.g": float("inf")}) == [
        "a.b=1.5", "a.c=3", "a.d=true", 'a.e="x.txt"', "a.f=[[0.0, 1], [2.5, 3]]", "a.g=inf"]
    env = cadent.CadentEnv("dungeon_quest", overrides={"target.slip": 0.25})
    assert env.cadent_spec["name"] == "dungeon_quest"


def cli_error(cli, kind, override):
    r = subprocess.run([cli, "rollout", kind, "--steps", "1", "--set", override], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.startswith("error: ") and r.stderr.endswith("\n")
    return r.stderr[len("error: "):-1]  # eprintln!("error: {e:#}")


@pytest.mark.parametrize("kind,key,value", [
    ("mountain_car_collection", "target.physics.gravty", 12.0),       # unknown key
    ("mountain_car_collection", "target.physics.gravity", -3.0),      # out of range
    ("warehouse_robotics", "target.physics.push_steps", 0),           # out of range
    ("warehouse_robotics", "target.map", "no_such_map.txt"),          # unknown map
    ("blind_craftsman", "learning.alpha", 2.0),                       # a common table
    ("dungeon_quest", "target", 3),                                   # a table, not a value
])
def test_bad_overrides_raise_the_cli_message(cli, kind, key, value):
    with pytest.raises(ValueError) as e:
        cadent.CadentEnv(kind, overrides={key: value})
    assert str(e.value) == cli_error(cli, kind, cadent.format_overrides({key: value})[0])


def test_bad_overrides_raise_without_the_cli():
    with pytest.raises(ValueError, match="out of range"):
        cadent.CadentEnv("mountain_car_collection", overrides={"target.physics.gravity": 0})
    with pytest.raises(ValueError, match="KEY=VALUE"):
        cadent.CadentEnv("mountain_car_collection", overrides=["target.physics.gravity"])
    with pytest.raises(ValueError, match="TOML"):
        cadent.CadentEnv("mountain_car_collection", overrides={"target.physics.gravity": object()})
    with pytest.raises(ValueError):
        cadent.VectorEnv("mountain_car_collection", 2, overrides={"target.nope": 1})


def test_an_edited_environment_file_is_the_override(tmp_path):
    text = (REPO / "envs" / "mountain_car_collection.toml").read_text()
    assert "gravity = 11.0" in text
    edited = tmp_path / "heavy.toml"
    edited.write_text(text.replace("gravity = 11.0", "gravity = 15.0", 1))
    acts = [2] * 20
    by_file = trajectory("mountain_car_collection", acts, env_file=edited)
    by_set = trajectory("mountain_car_collection", acts, overrides={"target.physics.gravity": 15.0})
    np.testing.assert_array_equal(by_file, by_set)
    assert cadent.CadentEnv("mountain_car_collection", env_file=edited).cadent_spec["origin"] == str(edited)


def test_environment_file_errors(tmp_path):
    with pytest.raises(ValueError, match="cannot read environment file"):
        cadent.CadentEnv("warehouse_robotics", env_file=tmp_path / "missing.toml")
    other = tmp_path / "grid.toml"
    other.write_text((REPO / "envs" / "dungeon_quest.toml").read_text())
    with pytest.raises(ValueError, match="`env.kind` is `dungeon_quest`"):
        cadent.CadentEnv("warehouse_robotics", env_file=other)
    broken = tmp_path / "broken.toml"
    broken.write_text("[env\n")
    with pytest.raises(ValueError, match="invalid TOML"):
        cadent.CadentEnv("warehouse_robotics", env_file=broken)
