#!/usr/bin/env python
"""Does the SDP use its shape input? Runs the committed SDP on every library object with
its z and z' held at their reset value (the empty cloud's codes) for the whole episode,
with the same seeds and sampled actions as ``evaluate --stochastic``, so each trial
differs from the table's SDP trial only in the shape input. Writes
``results/table3/sdp_shape_ablation.json`` and prints a Markdown table beside the
table's SDP column (``results/table3/results.json``).

    .venv/bin/python scripts/sdp_shape_ablation.py [--trials 10]
"""

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from drake_tactile.objects import LIBRARY_OBJECTS
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.rl.evaluate import MODELS_POLICIES, resolve_policy, run_episode

ROOT = Path(__file__).resolve().parent.parent


def frozen_shape(act, robot_size: int):
    """``act`` with the observation's shape part (after ``robot_size``) held at its first value."""
    held = {}

    def frozen(observation):
        observation = np.array(observation, dtype=float)
        if "shape" not in held:
            held["shape"] = observation[robot_size:].copy()
        observation[robot_size:] = held["shape"]
        return act(observation)

    return frozen


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--out", default=str(ROOT / "results" / "table3"))
    args = parser.parse_args()
    torch.set_num_threads(1)
    spec = resolve_policy("sdp", MODELS_POLICIES, stochastic=True)
    env = TactileExploreEnv(list(LIBRARY_OBJECTS), spec.observation, 120, encoder=spec.encoder, with_belief=False)
    robot_size = env.exploration.observation_assembler.robot_size
    results = {}
    with tqdm(total=len(LIBRARY_OBJECTS) * args.trials, desc="SDP, shape input frozen", unit="episode") as bar:
        for obj in LIBRARY_OBJECTS:
            results[obj] = []
            for trial in range(args.trials):
                act = frozen_shape(spec.make_act(trial), robot_size)  # the table's seeding: seed + trial, seed 0
                results[obj].append(run_episode(env, act, obj, trial)["contact_points"])
                bar.update()
    env.close()
    out = Path(args.out) / "sdp_shape_ablation.json"
    out.write_text(json.dumps({"trials": args.trials, "contact_points": results}, indent=1))
    table = json.loads((Path(args.out) / "results.json").read_text())["contact_points"]
    print("| object | sdp | sdp, shape input frozen | dr |\n|---|---|---|---|")
    for obj in LIBRARY_OBJECTS:
        print(f"| {obj} | {np.mean(table[obj]['sdp']):.1f} | {np.mean(results[obj]):.1f} ± {np.std(results[obj]):.1f} "
              f"| {np.mean(table[obj]['dr']):.1f} |")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
