"""Simulator failures over random bang-bang episodes with the default StationConfig.

Each episode draws its object uniformly from the 8 library objects (env seed = episode
index) and applies bang-bang actions: every component +1 or -1 at random each step
(numpy seed = episode index), the hardest steady input the action space allows. A
simulator failure is a RuntimeError inside ``AdvanceTo`` (the env counts it and ends
the episode); the check passes with 0 failures.

Usage: python benchmarks/failure_check.py [--episodes 100] [--steps 120] [--config FILE] [--jobs 2]
The last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np


def run(args) -> dict:
    episode, steps, config = args
    import torch

    from drake_tactile.config import StationConfig, load_config
    from drake_tactile.objects import LIBRARY_OBJECTS
    from drake_tactile.rl.env import TactileExploreEnv

    torch.set_num_threads(1)
    cfg = load_config(config) if config else StationConfig()
    env = TactileExploreEnv(
        objects=list(LIBRARY_OBJECTS), observation="robot", with_belief=False, episode_steps=steps, station_config=cfg
    )
    env.reset(seed=episode)
    rng = np.random.default_rng(episode)
    done = 0
    for _ in range(steps):
        *_, terminated, truncated, info = env.step(rng.choice([-1.0, 1.0], 7))
        done += 1
        if terminated or truncated:
            break
    out = {
        "episode": episode,
        "object": env.current_object,
        "steps": done,
        "failures": env.simulator_failures,
        "contact_points": int(info["contact_points"]),
    }
    env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--steps", type=int, default=120, help="steps per episode")
    parser.add_argument("--config", default=None, help="StationConfig YAML (default: StationConfig())")
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    if args.episodes < 1 or args.steps < 1:
        parser.error(f"--episodes {args.episodes} and --steps {args.steps} must be >= 1")
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(run, [(e, args.steps, args.config) for e in range(args.episodes)]))
    failures = sum(r["failures"] for r in rows)
    print(
        json.dumps(
            {
                "episodes": len(rows),
                "steps_per_episode": args.steps,
                "total_steps": sum(r["steps"] for r in rows),
                "simulator_failures": failures,
                "failed_episodes": [r["episode"] for r in rows if r["failures"]],
                "config": args.config or "StationConfig()",
                "wall_s": round(time.perf_counter() - start, 1),
                "mean_contact_points": round(float(np.mean([r["contact_points"] for r in rows])), 1),
            }
        )
    )


if __name__ == "__main__":
    main()
