"""The examples run (briefly)."""

import pathlib
import subprocess
import sys

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


def run(script, *args):
    r = subprocess.run([sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_q_learning_example():
    out = run("q_learning_mountain_car.py", "--episodes", "20")
    assert "episode    20" in out and "states visited" in out


def test_bench_example():
    out = run("bench_step.py", "--steps", "40", "--vector-steps", "4", "--num-envs", "3", "--repeats", "1")
    assert "| cadent/WarehouseRobotics-v0 continuous, VectorEnv(3) per sub-step |" in out
