"""Learning steps per second: a numpy Q-learner on ``cadent.TabularVectorEnv``
against cadent's Rust learner, on one core each.

    python examples/bench_tabular.py                 # dungeon_quest, 16 envs
    python examples/bench_tabular.py --env blind_craftsman --num-envs 64

The numpy learner is ``no_transfer`` (ε-greedy with random tie-breaking,
one Q-learning update per sub-environment per step, ε decaying per episode
as the file says), all sub-environments in one table each, stepped in one
call. The Rust learner is ``cadent run ENV --method no_transfer --seeds 1
--threads 1`` with greedy evaluations off, run in this process through the
extension module; its speed is the run's total steps over its manifest's
wall time. Each figure is the best of ``--repeats``.
"""

import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

import cadent
from cadent.cli import run as cadent_cli


def numpy_learner(env, n, steps, seed=0):
    hp = cadent.hyperparameters(env, "no_transfer")["learning"]
    alpha, gamma = hp["alpha"], hp["gamma"]
    venv = cadent.TabularVectorEnv(env, n)
    S, Qn, A = venv.n_states, venv.n_dfa_states, venv.n_actions
    Q = np.zeros((n, S, Qn, A))
    rows = np.arange(n)
    rng = np.random.default_rng(seed)
    ep = np.zeros(n)
    d = max(hp["epsilon_decay_episodes"], 1)
    e0, e1 = hp["epsilon_start"], hp["epsilon_end"]
    s, q = venv.reset(seed=seed)
    t0 = time.perf_counter()
    for _ in range(steps):
        eps = e0 + (e1 - e0) * np.minimum(ep / d, 1.0)
        vals = Q[rows, s, q]
        ties = vals == vals.max(axis=1, keepdims=True)
        greedy = np.argmax(np.where(ties, rng.random((n, A)), -1.0), axis=1)
        a = np.where(rng.random(n) < eps, rng.integers(0, A, n), greedy)
        st = venv.step(a)
        boot = np.where(st.terminated, 0.0, gamma * Q[rows, st.s_next, st.q_next].max(axis=1))
        Q[rows, s, q, a] += alpha * (st.reward + boot - Q[rows, s, q, a])
        ep += st.terminated | st.truncated
        s, q = st.s, st.q
    return n * steps / (time.perf_counter() - t0)


def rust_learner(env, episodes):
    with tempfile.TemporaryDirectory() as d:
        code = cadent_cli(["run", env, "--method", "no_transfer", "--seeds", "1", "--threads", "1",
                           "--episodes", str(episodes), "--set", "learning.eval_every=0", "--out", d])
        if code != 0:
            raise SystemExit(f"cadent run failed with exit code {code}")
        m = json.loads((pathlib.Path(d) / env / "no_transfer" / "seed-0.json").read_text())
        last = (pathlib.Path(d) / env / "no_transfer" / "seed-0.csv").read_text().strip().splitlines()[-1]
        total = int(last.split(",")[3])
        return total / m["wall_time_s"]


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env", default="dungeon_quest")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--steps", type=int, default=20000, help="vector steps of the numpy learner")
    p.add_argument("--rust-episodes", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=3)
    a = p.parse_args()
    py = max(numpy_learner(a.env, a.num_envs, a.steps) for _ in range(a.repeats))
    rs = max(rust_learner(a.env, a.rust_episodes) for _ in range(a.repeats))
    print(f"| learner | {a.env} steps/s |\n|---|---|")
    print(f"| numpy Q-learning, TabularVectorEnv({a.num_envs}) | {py:,.0f} |")
    print(f"| Rust learner (cadent run, 1 thread) | {rs:,.0f} |")
    print(f"numpy / Rust = {py / rs:.3f}")


if __name__ == "__main__":
    main()
