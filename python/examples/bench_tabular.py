"""Learning steps per second: a numpy Q-learner on ``cadent.TabularVectorEnv``
against cadent's Rust learner, on one core each.

    python examples/bench_tabular.py                 # dungeon_quest, 16 envs
    python examples/bench_tabular.py --env blind_craftsman --num-envs 64

The numpy learner is ``no_transfer`` (ε-greedy with random tie-breaking,
one Q-learning update per sub-environment per step, ε decaying per episode
as the file says), every sub-environment with its own table (rows of one
flat array), all stepped in one call, its random numbers drawn a block of
steps at a time. The Rust learner is ``cadent run ENV --method no_transfer --seeds 1
--threads 1`` with greedy evaluations off, run in this process through the
extension module; its speed is the run's total steps over its manifest's
wall time. "Stepping only" calls ``TabularVectorEnv.step`` with random
actions and learns nothing: no learner whose loop runs in Python can be
faster. Each figure is the best of ``--repeats``.
"""

import argparse
import json
import pathlib
import tempfile
import time

import numpy as np

import cadent
from cadent.cli import run as cadent_cli


def numpy_learner(env, n, steps, seed=0, block=1024):
    hp = cadent.hyperparameters(env, "no_transfer")["learning"]
    alpha, gamma = hp["alpha"], hp["gamma"]
    venv = cadent.TabularVectorEnv(env, n)
    S, Qn, A = venv.n_states, venv.n_dfa_states, venv.n_actions
    # One flat table: row (i·S + s)·|Q| + q holds sub-environment i's values at (s, q).
    Q = np.zeros((n * S * Qn, A))
    base = np.arange(n) * (S * Qn)
    rng = np.random.default_rng(seed)
    ep = np.zeros(n)
    d = max(hp["epsilon_decay_episodes"], 1)
    e0, e1 = hp["epsilon_start"], hp["epsilon_end"]
    s, q = venv.reset(seed=seed)
    row = base + s * Qn + q
    t0 = time.perf_counter()
    for t in range(steps):
        k = t % block
        if k == 0:  # the randomness is drawn a block of steps at a time
            noise = rng.random((block, n, A))
            explore = rng.random((block, n))
            random_a = rng.integers(0, A, (block, n))
        eps = e0 + (e1 - e0) * np.minimum(ep / d, 1.0)
        vals = Q[row]
        # greedy with random tie-breaking: the largest noise among the maxima
        ties = vals == vals.max(axis=1, keepdims=True)
        greedy = np.argmax(np.where(ties, noise[k], -1.0), axis=1)
        a = np.where(explore[k] < eps, random_a[k], greedy)
        st = venv.step(a)
        nxt = base + st.s_next * Qn + st.q_next
        target = st.reward + np.where(st.terminated, 0.0, gamma * Q[nxt].max(axis=1))
        Q[row, a] += alpha * (target - Q[row, a])
        ep += st.terminated | st.truncated
        row = base + st.s * Qn + st.q
    return n * steps / (time.perf_counter() - t0)


def step_only(env, n, steps, seed=0):
    """The ceiling of any learner stepping through Python: random actions
    drawn in advance, no learning, only ``TabularVectorEnv.step``."""
    venv = cadent.TabularVectorEnv(env, n)
    venv.reset(seed=seed)
    actions = np.random.default_rng(seed).integers(0, venv.n_actions, (steps, n))
    t0 = time.perf_counter()
    for a in actions:
        venv.step(a)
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
    floor = max(step_only(a.env, a.num_envs, a.steps) for _ in range(a.repeats))
    rs = max(rust_learner(a.env, a.rust_episodes) for _ in range(a.repeats))
    print(f"| learner | {a.env} steps/s |\n|---|---|")
    print(f"| numpy Q-learning, TabularVectorEnv({a.num_envs}) | {py:,.0f} |")
    print(f"| stepping only, no learning, TabularVectorEnv({a.num_envs}) | {floor:,.0f} |")
    print(f"| Rust learner (cadent run, 1 thread) | {rs:,.0f} |")
    print(f"numpy / Rust = {py / rs:.3f}; stepping only / Rust = {floor / rs:.3f}")


if __name__ == "__main__":
    main()
