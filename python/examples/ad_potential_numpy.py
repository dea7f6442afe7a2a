"""``ad_potential`` written in numpy, from the teacher of the command line,
recorded with :class:`cadent.Recorder` so that ``cadent plot`` compares it
with the built-in methods.

The method (docs/METHODS.md, SPEC §2 "Going beyond the paper"):
potential-based shaping on the automaton, ``r + λ_AD(γΦ(q') − Φ(q))``, with
``Φ(q)`` the teacher's mean greedy value in automaton state ``q``
(``Teacher.phi``) and ``Φ(q') = 0`` after a terminating step; Q-learning on
the product state ``(s, q)`` with the shaped reward, ε-greedy with ties
broken uniformly at random, no bootstrap on ``terminated``, bootstrap on
``truncated``. Every hyperparameter is the built-in method's
(``cadent.hyperparameters(env, "ad_potential")``).

Reading order: configuration, the teacher, the update, the loop. All seeds
run at once, one sub-environment of a :class:`cadent.TabularVectorEnv` and
one Q-table each.

Run it (the built-in methods first, so the plot has them to compare with)::

    cadent run dungeon_quest --method no_transfer,ad_potential --seeds 10 --out results
    python python/examples/ad_potential_numpy.py --env dungeon_quest --seeds 10 --out results
    cadent plot results      # results/summary.md lists ad_potential_numpy (external)
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import cadent


def run(env="dungeon_quest", seeds=range(10), out="results", episodes=None, method="ad_potential_numpy", overrides=None, record=True):
    """Runs the method for every seed in ``seeds``; returns ``{seed: returns}``
    (float64 arrays, one extrinsic return per episode). With ``record``,
    each seed becomes ``out/<env>/<method>/seed-<n>.csv``."""
    # ---- configuration: the built-in ad_potential's hyperparameters
    overrides = dict(overrides or {})
    if episodes is not None:
        overrides["learning.episodes"] = int(episodes)
    hp = cadent.hyperparameters(env, "ad_potential", overrides=overrides)
    lr, tr = hp["learning"], hp["transfer"]
    alpha, gamma, lam = lr["alpha"], lr["gamma"], tr["lambda_ad"]
    n_episodes = lr["episodes"]
    seeds = [int(s) for s in seeds]
    n = len(seeds)

    def epsilon(ep):
        """Linear from epsilon_start to epsilon_end over epsilon_decay_episodes."""
        d = lr["epsilon_decay_episodes"]
        if d == 0:
            return np.full(ep.shape, lr["epsilon_end"])
        f = np.minimum(ep / d, 1.0)
        return lr["epsilon_start"] + (lr["epsilon_end"] - lr["epsilon_start"]) * f

    # ---- the teacher: the one `cadent run` uses (trained and saved if missing)
    try:
        teacher = cadent.Teacher.load(out, env, overrides=overrides)
    except ValueError:
        teacher = cadent.Teacher.train(env, overrides=overrides, out=out)
    phi = teacher.phi  # (|Q|,) float64, 0 outside the teacher's domain

    venv = cadent.TabularVectorEnv(env, num_envs=n, overrides=overrides)
    S, Qn, A = venv.n_states, venv.n_dfa_states, venv.n_actions
    Q = np.zeros((n, S, Qn, A))
    rng = np.random.default_rng(seeds)
    rows = np.arange(n)

    # ---- the update (one transition per sub-environment)
    def update(s, q, a, step):
        terminated = step.terminated
        boot = np.where(terminated, 0.0, gamma * Q[rows, step.s_next, step.q_next].max(axis=1))
        phi_next = np.where(terminated, 0.0, phi[step.q_next])
        shaping = lam * (gamma * phi_next - phi[q])
        delta = step.reward + shaping + boot - Q[rows, s, q, a]
        Q[rows, s, q, a] += alpha * delta
        return shaping

    # ---- the loop
    recorders = [
        cadent.Recorder(out, env, method, sd, config={"alpha": alpha, "gamma": gamma, "lambda_ad": lam, "episodes": n_episodes, "implementation": "numpy"}, overrides=overrides, teacher=teacher, overwrite=True)
        if record else None
        for sd in seeds
    ]
    returns = {sd: [] for sd in seeds}
    ep = np.zeros(n, dtype=np.int64)
    ret = np.zeros(n)
    intr = np.zeros(n)
    steps = np.zeros(n, dtype=np.int64)
    s, q = venv.reset(seed=0)
    while (ep < n_episodes).any():
        eps = epsilon(ep)
        vals = Q[rows, s, q]
        ties = vals == vals.max(axis=1, keepdims=True)
        greedy = np.argmax(np.where(ties, rng.random((n, A)), -1.0), axis=1)
        a = np.where(rng.random(n) < eps, rng.integers(0, A, n), greedy)
        step = venv.step(a)
        shaping = update(s, q, a, step)
        ret += step.reward
        intr += shaping
        steps += 1
        ended = step.terminated | step.truncated
        if ended.any():
            for i in np.flatnonzero(ended & (ep < n_episodes)):
                sd = seeds[i]
                returns[sd].append(ret[i])
                if record:
                    qf = int(step.q_next[i])
                    recorders[i].episode(ret[i], int(steps[i]), bool(venv.accepting[qf]), qf, intr[i])
            ep += ended
            ret[ended] = 0.0
            intr[ended] = 0.0
            steps[ended] = 0
        s, q = step.s, step.q
    for r in recorders:
        if r is not None:
            r.close()
    return {sd: np.array(v) for sd, v in returns.items()}


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="dungeon_quest")
    p.add_argument("--seeds", type=int, default=10)
    p.add_argument("--episodes", type=int, default=None)
    p.add_argument("--out", default="results")
    p.add_argument("--method", default="ad_potential_numpy")
    a = p.parse_args()
    t0 = time.perf_counter()
    res = run(a.env, range(a.seeds), a.out, a.episodes, a.method)
    means = np.array([r.mean() for r in res.values()])
    print(f"{a.method} on {a.env}: mean return over all episodes {means.mean():.3f} ± {means.std(ddof=1) / np.sqrt(len(means)):.3f} (SE over {len(means)} seeds), {time.perf_counter() - t0:.1f}s")
    print(f"recorded in {a.out}/{a.env}/{a.method}/; now run `cadent plot {a.out}`")


if __name__ == "__main__":
    main()
