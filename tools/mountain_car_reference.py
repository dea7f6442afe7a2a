#!/usr/bin/env python3
"""Generates assets/reference/mountain_car_v0.csv from Gymnasium's MountainCar-v0.

Each episode starts from Gymnasium's own reset (seeded) and follows a fixed
policy; every row holds Gymnasium's float64 internal state (env.unwrapped.state)
after the step, written with repr() so it parses back bit for bit. Row 0 of an
episode is the reset state (action -1). tests/mountain_car.rs replays the same
actions from the same start and compares bits. Requires `pip install gymnasium`;
the Rust test does not need Python.
"""
import csv
import sys

import gymnasium as gym
import numpy as np


def policies():
    rng = np.random.default_rng(1)
    random_actions = [int(a) for a in rng.integers(0, 3, size=200)]
    yield "random", 0, lambda t, s: random_actions[t]
    yield "momentum", 1, lambda t, s: 2 if s[1] >= 0 else 0
    yield "always_left", 2, lambda t, s: 0
    yield "left_then_right", 3, lambda t, s: 0 if t < 40 else 2
    yield "always_right", 4, lambda t, s: 2
    # Pumps energy but never lets the car out on the right: it swings into
    # the left wall (position == -1.2 with velocity < 0 => velocity = 0).
    yield "pump_to_wall", 5, lambda t, s: 0 if s[1] < 0 or s[0] > -0.3 else 2


def main(out):
    env = gym.make("MountainCar-v0")
    with open(out, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["episode", "policy", "seed", "step", "action", "position",
                    "velocity", "reward", "terminated", "truncated"])
        for ep, (name, seed, pol) in enumerate(policies()):
            env.reset(seed=seed)
            p, v = (float(x) for x in env.unwrapped.state)
            w.writerow([ep, name, seed, 0, -1, repr(p), repr(v), 0.0, 0, 0])
            t = 0
            while True:
                a = pol(t, (p, v))
                _, r, term, trunc, _ = env.step(a)
                p, v = (float(x) for x in env.unwrapped.state)
                t += 1
                w.writerow([ep, name, seed, t, a, repr(p), repr(v), r, int(term), int(trunc)])
                if term or trunc:
                    break
    print(f"gymnasium {gym.__version__}, numpy {np.__version__}: wrote {out}")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "assets/reference/mountain_car_v0.csv")
