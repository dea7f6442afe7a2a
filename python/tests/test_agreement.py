"""The numpy ad_potential of examples/ad_potential_numpy.py agrees with
cadent's Rust ad_potential: with the same seeds, hyperparameters, teacher
and episode budget, its mean return over all episodes (mean over seeds of
each seed's mean) lies within the 95% confidence interval (Student t over
seeds) of the Rust runs' mean. Small on purpose: 10 seeds x 150 episodes of
dungeon_quest (the teacher trained with 600 episodes), about 10 s."""

import importlib.util
import math
import pathlib

import numpy as np

from cadent.cli import run

EXAMPLE = pathlib.Path(__file__).resolve().parents[1] / "examples" / "ad_potential_numpy.py"
ENV = "dungeon_quest"
SEEDS = 10
EPISODES = 150
OVERRIDES = {"teacher.episodes": 600, "learning.eval_every": 0}
# Student t quantile 0.975 with 9 degrees of freedom.
T975_9 = 2.2621571627409915


def load_example():
    spec = importlib.util.spec_from_file_location("ad_potential_numpy", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_numpy_ad_potential_lies_in_the_rust_confidence_interval(tmp_path):
    out = tmp_path / "results"
    sets = [f"{k}={v}" for k, v in OVERRIDES.items()]
    args = ["run", ENV, "--method", "ad_potential", "--seeds", str(SEEDS), "--episodes", str(EPISODES), "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    assert run(args) == 0
    rust = []
    for seed in range(SEEDS):
        lines = (out / ENV / "ad_potential" / f"seed-{seed}.csv").read_text().splitlines()[1:]
        rust.append(np.mean([float(l.split(",")[1]) for l in lines]))
    rust = np.array(rust)
    py_runs = load_example().run(ENV, range(SEEDS), out, EPISODES, overrides=OVERRIDES)
    assert all(len(r) == EPISODES for r in py_runs.values())
    py = np.array([r.mean() for r in py_runs.values()])
    half = T975_9 * rust.std(ddof=1) / math.sqrt(SEEDS)
    lo, hi = rust.mean() - half, rust.mean() + half
    print(f"Rust {rust.mean():.3f} [{lo:.3f}, {hi:.3f}]; numpy {py.mean():.3f}")
    assert lo <= py.mean() <= hi, f"numpy mean {py.mean():.3f} outside the Rust 95% CI [{lo:.3f}, {hi:.3f}]"
    # And the recorded runs are what `cadent plot` reads beside the built-in.
    assert run(["plot", str(out)]) == 0
    assert "ad_potential_numpy (external)" in (out / "summary.md").read_text()
