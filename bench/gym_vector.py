"""How levelsim.gym.LevelingVectorEnv scales: world-steps per second of one world, then of N
worlds (N = the cores this process may use), each stepped with random forces for `--steps`
steps after a reset (tilt-5-0, a team standing on a 5 deg slope). Prints JSON with
`worlds_per_core` = (N-world rate) / (N x one-world rate): 1 is perfect scaling, the goal is
>= 0.8. Run by bench/bench.py (`gym_vector_worlds_per_core` in bench.json).

    .venv/bin/python bench/gym_vector.py [--steps 2000]
"""
import argparse
import json
import os
import time

import numpy as np

from levelsim.gym import LevelingVectorEnv


def rate(n, steps):
    """World-steps per second of `n` worlds over `steps` steps (the best of three)."""
    env = LevelingVectorEnv(n, "tilt-5-0", {"duration": 1000.0})
    rng = np.random.default_rng(0)
    acts = rng.uniform(-0.2, 0.2, (steps, n, env.single_action_space.shape[0])).astype(np.float32)
    best = 0.0
    for _ in range(3):
        env.reset(seed=1)
        t0 = time.perf_counter()
        for a in acts:
            env.step(a)
        best = max(best, n * steps / (time.perf_counter() - t0))
    env.close()
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=2000)
    a = ap.parse_args()
    n = len(os.sched_getaffinity(0))
    one = rate(1, a.steps)
    many = rate(n, a.steps)
    print(json.dumps({"cores": n, "steps": a.steps, "one_world_steps_per_s": one,
                      "n_worlds_steps_per_s": many, "worlds_per_core": many / (n * one)}))


if __name__ == "__main__":
    main()
