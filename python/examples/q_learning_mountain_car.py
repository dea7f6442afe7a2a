"""Tabular Q-learning on cadent/MountainCar-v0 with numpy only.

The environment is Gymnasium's MountainCar-v0 dynamics stepped in Rust;
``observation="tabular"`` hands the agent cadent's discretized state index
(20 x 20 bins of position and velocity), so the agent is a Q-table. The
hyperparameters are the ones of ``envs/mountain_car.toml`` ([learning]).

    python examples/q_learning_mountain_car.py               # 4000 episodes
    python examples/q_learning_mountain_car.py --episodes 300
"""

import argparse

import gymnasium as gym
import numpy as np

import cadent  # noqa: F401  (registers the cadent/ ids)


def greedy(q, s, rng):
    """argmax_a Q(s, a), ties broken at random (unvisited states are all ties)."""
    best = np.flatnonzero(q[s] == q[s].max())
    return int(best[0]) if len(best) == 1 else int(rng.choice(best))


def train(episodes: int, seed: int, alpha=0.1, gamma=0.99, eps_start=1.0, eps_end=0.01, decay=2000):
    env = gym.make("cadent/MountainCar-v0", observation="tabular")
    q = np.zeros((env.observation_space.n, env.action_space.n))
    rng = np.random.default_rng(seed)
    successes = []
    for ep in range(episodes):
        eps = eps_start + (eps_end - eps_start) * min(ep / decay, 1.0)
        # The first reset seeds the episode sequence; the later ones follow it.
        s, _ = env.reset(seed=seed if ep == 0 else None)
        while True:
            a = int(rng.integers(env.action_space.n)) if rng.random() < eps else greedy(q, s, rng)
            s2, r, terminated, truncated, info = env.step(a)
            target = r if terminated else r + gamma * q[s2].max()
            q[s, a] += alpha * (target - q[s, a])
            s = s2
            if terminated or truncated:
                successes.append(info["success"])
                break
        if (ep + 1) % max(episodes // 10, 1) == 0:
            recent = successes[-max(episodes // 10, 1):]
            print(f"episode {ep + 1:5d}  epsilon {eps:.2f}  success (last {len(recent)}) {np.mean(recent):.0%}")
    return q, env


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=int, default=4000)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    q, env = train(a.episodes, a.seed)
    print(f"states visited: {np.count_nonzero(q.any(axis=1))} of {q.shape[0]}")
