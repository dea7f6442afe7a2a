"""Per-step cost from Python, measured in one run: the rover and the
warehouse (single environment through ``gym.make``, the same unwrapped, and
``cadent.VectorEnv`` per sub-step), cadent's classic mountain car, and
Gymnasium's own ``MountainCar-v0`` for scale.

    python examples/bench_step.py            # prints a Markdown table
    python examples/bench_step.py --num-envs 32 --repeats 7

Random actions are drawn beforehand; an episode that ends is reset inside
the timed loop (the vector env autoresets), as in training. Each number is
the median of ``--repeats`` timed runs, in microseconds per environment step.
"""

import argparse
import platform
import statistics
import time

import gymnasium as gym
import numpy as np

import cadent


def time_single(env, actions):
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return (time.perf_counter() - t0) / len(actions)


def time_vector(env, actions):
    env.reset(seed=0)
    t0 = time.perf_counter()
    for a in actions:
        env.step(a)
    return (time.perf_counter() - t0) / (actions.shape[0] * actions.shape[1])


def actions_for(space, n, rng):
    if isinstance(space, gym.spaces.Discrete):
        return [int(a) for a in rng.integers(0, space.n, n)]
    return list(rng.uniform(-1, 1, (n, *space.shape)).astype(np.float32))


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=4000, help="single-env steps per timed run")
    p.add_argument("--num-envs", type=int, default=16)
    p.add_argument("--vector-steps", type=int, default=400, help="vector steps per timed run")
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    rng = np.random.default_rng(0)
    rows = []

    def run(label, make, vector=False, steps=None):
        env = make()
        if vector:
            acts = np.array([np.asarray(env.action_space.sample()) for _ in range(a.vector_steps)])
            f = lambda: time_vector(env, acts)  # noqa: E731
        else:
            acts = actions_for(env.action_space, steps or a.steps, rng)
            f = lambda: time_single(env, acts)  # noqa: E731
        f()  # warm-up
        us = statistics.median(f() for _ in range(a.repeats)) * 1e6
        rows.append((label, us))
        print(f"  {label}: {us:.2f} µs", flush=True)

    n = a.num_envs
    print(f"Python {platform.python_version()}, gymnasium {gym.__version__}, numpy {np.__version__}, "
          f"cadent {cadent.__version__}; {n} sub-environments; median of {a.repeats}")
    run("Gymnasium MountainCar-v0, gym.make", lambda: gym.make("MountainCar-v0"), steps=5 * a.steps)
    run("cadent/MountainCar-v0, gym.make", lambda: gym.make("cadent/MountainCar-v0"), steps=5 * a.steps)
    run(f"cadent/MountainCar-v0, VectorEnv({n}) per sub-step",
        lambda: cadent.VectorEnv("mountain_car", n), vector=True)
    for env_id, kind in [("cadent/MountainCarCollection-v0", "mountain_car_collection"),
                         ("cadent/WarehouseRobotics-v0", "warehouse_robotics")]:
        for action in ("discrete", "continuous"):
            run(f"{env_id} {action}, gym.make", lambda: gym.make(env_id, action=action))
            run(f"{env_id} {action}, unwrapped", lambda: gym.make(env_id, action=action).unwrapped)
            run(f"{env_id} {action}, VectorEnv({n}) per sub-step",
                lambda: cadent.VectorEnv(kind, n, action=action), vector=True)
    print()
    print("| environment and mode | µs per step |")
    print("|---|---|")
    for label, us in rows:
        print(f"| {label} | {us:.2f} |")


if __name__ == "__main__":
    main()
