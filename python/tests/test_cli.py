"""The command line from the package: `python -m cadent`, the `cadent`
script, and cadent.cli.run, all the binary's code."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from cadent.cli import run


def test_python_dash_m_cadent_lists_the_environments():
    r = subprocess.run([sys.executable, "-m", "cadent", "envs"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "dungeon_quest" in r.stdout and "warehouse_robotics" in r.stdout


def test_bad_input_exits_2_with_the_message():
    r = subprocess.run([sys.executable, "-m", "cadent", "envs", "no_such_env"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "no_such_env" in r.stderr


def test_the_script_is_on_path_and_matches_the_binary(cli):
    script = pathlib.Path(sys.executable).parent / ("cadent.exe" if os.name == "nt" else "cadent")
    if not script.exists():
        pytest.skip("the package is not installed with its scripts (maturin develop?)")
    ours = subprocess.run([str(script), "experiment", "--help"], capture_output=True, text=True, timeout=120)
    theirs = subprocess.run([cli, "experiment", "--help"], capture_output=True, text=True, timeout=120)
    assert ours.returncode == 0 and ours.stdout == theirs.stdout
    ours = subprocess.run([str(script), "dfa", "dungeon_quest"], capture_output=True, text=True, timeout=120)
    theirs = subprocess.run([cli, "dfa", "dungeon_quest"], capture_output=True, text=True, timeout=120)
    assert ours.stdout == theirs.stdout


def test_run_in_process_returns_the_exit_code(capfd):
    assert run(["envs"]) == 0
    assert run(["--no-such-flag"]) == 2
    assert "dungeon_quest" in capfd.readouterr().out
