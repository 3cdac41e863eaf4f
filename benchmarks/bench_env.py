"""Speed of the gym env and of SAC training on this machine.

  env_steps_per_second_1:        one TactileExploreEnv ("shape" observation, random actions).
  env_steps_per_second_subproc2: two envs in a SubprocVecEnv (total steps per second).
  sac_steps_per_second:          SAC.learn on one env after learning_starts (env step +
                                 one gradient step, batch 256, [256, 256]).

Usage: python benchmarks/bench_env.py [--json] [--steps N]
With --json the last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import time

import numpy as np


def bench_single(steps: int) -> float:
    from drake_tactile.rl.env import TactileExploreEnv

    env = TactileExploreEnv(observation="shape")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps):
        *_, terminated, truncated, _ = env.step(rng.uniform(-1, 1, 7))
        if terminated or truncated:
            env.reset()
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def bench_subproc(steps: int) -> float:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from drake_tactile.rl.env import make_env

    venv = SubprocVecEnv([functools.partial(make_env, torch_threads=1, observation="shape")] * 2,
                         start_method="spawn")  # fmt: skip
    venv.reset()
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // 2):
        venv.step(rng.uniform(-1, 1, (2, 7)))
    rate = 2 * (steps // 2) / (time.perf_counter() - start)
    venv.close()
    return rate


def bench_sac(steps: int) -> float:
    import torch
    from stable_baselines3 import SAC

    from drake_tactile.rl.env import TactileExploreEnv

    torch.set_num_threads(1)
    env = TactileExploreEnv(observation="shape")
    model = SAC("MlpPolicy", env, learning_starts=256, batch_size=256, policy_kwargs=dict(net_arch=[256, 256]),
                seed=0, device="cpu")  # fmt: skip
    model.learn(300)  # fill past learning_starts
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--steps", type=int, default=240, help="steps per measurement")
    args = parser.parse_args()
    result = {
        "env_steps_per_second_1": round(bench_single(args.steps), 2),
        "env_steps_per_second_subproc2": round(bench_subproc(args.steps), 2),
        "sac_steps_per_second": round(bench_sac(args.steps), 2),
        "steps": args.steps,
        "machine": f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}",
    }
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:>32}: {v}")


if __name__ == "__main__":
    main()
