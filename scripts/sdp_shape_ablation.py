#!/usr/bin/env python
"""Does the SDP use its shape input, and which part of it? Runs the committed SDP on
every library object with its shape input (z, then z') changed, with the same seeds and
sampled actions as ``evaluate --stochastic``, so each trial differs from the table's SDP
trial only in that. ``--ablation``:

* ``frozen``: z and z' held at their reset value (the empty cloud's codes) for the whole
  episode; writes ``results/table3/sdp_shape_ablation.json``;
* ``no-completion``: z' replaced by z (the Hopfield-completed code is never seen);
  writes ``sdp_ablation_no_completion.json``;
* ``completion-only``: z replaced by z'; writes ``sdp_ablation_completion_only.json``;
* ``one-step``: z' from a single update of Eq. 1 from z instead of iterating it to
  convergence (a softer completion, which stays nearer z while the evidence is weak);
  writes ``sdp_ablation_one_step.json``;
* ``read-as`` (with ``--read-as OBJECT``, a training object): from the first touch on,
  z and z' replaced by that object's own codes (its stored pattern and the pattern's
  completion), so the policy always reads the object it touches as OBJECT; writes
  ``sdp_ablation_read_as_OBJECT.json``. Does what SDP reads an unseen object as change
  what it finds there?

It prints a Markdown table beside the table's SDP and DR columns
(``results/table3/results.json``).

    .venv/bin/python scripts/sdp_shape_ablation.py [--ablation frozen] [--trials 10] [--objects ...]
    .venv/bin/python scripts/sdp_shape_ablation.py --ablation read-as --read-as ball --objects diamond
"""

import argparse
import json
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from drake_tactile.objects import LIBRARY_OBJECTS, TRAINING_OBJECTS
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


def swapped_codes(act, robot_size: int, latent_size: int, keep: str):
    """``act`` with one of z, z' (after ``robot_size``, ``latent_size`` each) overwritten by
    the other: ``keep="z"`` feeds z twice, ``keep="z_completed"`` feeds z' twice."""
    z = slice(robot_size, robot_size + latent_size)
    z_completed = slice(robot_size + latent_size, robot_size + 2 * latent_size)

    def swapped(observation):
        observation = np.array(observation, dtype=float)
        if keep == "z":
            observation[z_completed] = observation[z]
        else:
            observation[z] = observation[z_completed]
        return act(observation)

    return swapped


def read_as(act, robot_size: int, latent_size: int, z: np.ndarray, z_completed: np.ndarray):
    """``act`` with z and z' replaced by the given codes once the shape part of the
    observation leaves its reset value (the first touch)."""
    held = {}

    def reading(observation):
        observation = np.array(observation, dtype=float)
        shape = observation[robot_size:]
        if "reset" not in held:
            held["reset"] = shape.copy()
        if not np.array_equal(shape, held["reset"]):
            observation[robot_size:robot_size + latent_size] = z
            observation[robot_size + latent_size:robot_size + 2 * latent_size] = z_completed
        return act(observation)

    return reading


ABLATIONS = {"frozen": "sdp_shape_ablation.json", "no-completion": "sdp_ablation_no_completion.json",
             "completion-only": "sdp_ablation_completion_only.json", "one-step": "sdp_ablation_one_step.json",
             "read-as": "sdp_ablation_read_as_{}.json"}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--ablation", choices=sorted(ABLATIONS), default="frozen")
    parser.add_argument("--objects", nargs="+", choices=LIBRARY_OBJECTS, default=list(LIBRARY_OBJECTS))
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--read-as", choices=TRAINING_OBJECTS, help="with --ablation read-as: the object SDP is made to read")
    parser.add_argument("--out", default=str(ROOT / "results" / "table3"))
    args = parser.parse_args()
    if args.trials < 1:
        parser.error(f"--trials {args.trials} must be >= 1")
    if (args.ablation == "read-as") != (args.read_as is not None):
        parser.error("--read-as OBJECT goes with --ablation read-as, and only with it")
    torch.set_num_threads(1)
    spec = resolve_policy("sdp", MODELS_POLICIES, stochastic=True)
    env = TactileExploreEnv(args.objects, spec.observation, 120, encoder=spec.encoder, with_belief=False)
    robot_size = env.exploration.observation_assembler.robot_size
    latent_size = env.exploration.shape_belief.latent_size
    memory = env.exploration.shape_belief.model.memory
    if args.ablation == "one-step":
        memory.max_iter = 1  # z' from one step of Eq. 1
    if args.ablation == "read-as":
        k = memory.names.index(args.read_as)
        codes = memory.patterns[k].numpy().astype(float), memory.completed_patterns()[args.read_as].numpy().astype(float)

    def changed(act):
        if args.ablation == "frozen":
            return frozen_shape(act, robot_size)
        if args.ablation == "one-step":
            return act
        if args.ablation == "read-as":
            return read_as(act, robot_size, latent_size, *codes)
        return swapped_codes(act, robot_size, latent_size, "z" if args.ablation == "no-completion" else "z_completed")

    results = {}
    with tqdm(total=len(args.objects) * args.trials, desc=f"SDP, {args.ablation}", unit="episode") as bar:
        for obj in args.objects:
            results[obj] = []
            for trial in range(args.trials):
                act = changed(spec.make_act(trial))  # the table's seeding: seed + trial, seed 0
                results[obj].append(run_episode(env, act, obj, trial)["contact_points"])
                bar.update()
    env.close()
    out = Path(args.out) / ABLATIONS[args.ablation].format(args.read_as)
    record = {"trials": args.trials, "contact_points": results}
    if args.ablation != "frozen":  # the frozen file predates this key; its meaning is the default
        record["ablation"] = args.ablation
    if args.read_as:
        record["read_as"] = args.read_as
    out.write_text(json.dumps(record, indent=1))
    table = json.loads((Path(args.out) / "results.json").read_text())["contact_points"]
    label = f"read as {args.read_as}" if args.read_as else args.ablation
    print(f"| object | sdp | sdp, {label} | dr |\n|---|---|---|---|")
    for obj in args.objects:
        print(f"| {obj} | {np.mean(table[obj]['sdp']):.1f} | {np.mean(results[obj]):.1f} ± {np.std(results[obj]):.1f} "
              f"| {np.mean(table[obj]['dr']):.1f} |")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
