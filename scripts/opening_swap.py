#!/usr/bin/env python
"""Is SDP's gap on an object its opening? Runs episodes in which one policy (the
opening, e.g. DR) acts until the cloud has N contact points and another (e.g. SDP) acts
from then on, seeded as ``evaluate --stochastic`` (trial k: reset seed k, each policy's
action seed k), and prints the mean contact points per object and switch point as a
Markdown table. ``--switch-points 0`` is the second policy alone (its evaluate column).

    .venv/bin/python scripts/opening_swap.py dr models/policies/sdp \
        --objects cone box --switch-points 0 30 100 --trials 10 --json results/fc_scratch/opening_swap.json

A diagnostic, not a policy of the paper: the hybrid sees SDP's shape input only after
the switch, and the opening policy only the robot-state part of the observation.
``--hold-shape`` instead gives a shape-dependent opening policy the shape part of the
observation as it was at reset (the empty cloud's z and z') until the switch: with the
same SDP as both policies, that is SDP without the codes of its first few points.
"""

import argparse
import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drake_tactile.objects import LIBRARY_OBJECTS
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.rl.evaluate import resolve_policy


def hybrid_episode(env: TactileExploreEnv, opening, then, robot_size: int, opening_observation: str,
                   switch_points: int, obj: str, seed: int, hold_shape: bool = False) -> dict:  # fmt: skip
    """One episode: ``opening`` acts while the cloud has fewer than ``switch_points``
    points, ``then`` from the first step at which it has that many. ``hold_shape``: the
    opening sees the shape part of the observation as it was at reset."""
    observation, info = env.reset(seed=seed, options={"object": obj})
    shape_at_reset = np.array(observation[robot_size:], copy=True)
    switched_at = 0 if switch_points == 0 else None
    step = 0
    while True:
        if switched_at is None and info["contact_points"] >= switch_points:
            switched_at = step
        if switched_at is None:
            if opening_observation == "robot":
                seen = observation[:robot_size]
            elif hold_shape:
                seen = np.concatenate([observation[:robot_size], shape_at_reset])
            else:
                seen = observation
            action = opening(seen)
        else:
            action = then(observation)
        observation, _, terminated, truncated, info = env.step(action)
        step += 1
        if terminated or truncated:
            break
    return {"object": obj, "seed": seed, "switch_points": switch_points, "switched_at_step": switched_at,
            "contact_points": int(info["contact_points"])}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("opening", help="the policy that acts first (a name under models/policies/ or a directory)")
    parser.add_argument("then", help="the policy that acts from the switch on; its observation is the env's")
    parser.add_argument("--objects", nargs="+", choices=LIBRARY_OBJECTS, default=["cone"])
    parser.add_argument("--switch-points", nargs="+", type=int, default=[0, 30, 100])
    parser.add_argument("--trials", type=int, default=10)
    parser.add_argument("--episode-steps", type=int, default=120)
    parser.add_argument("--hold-shape", action="store_true",
                        help="the opening policy (a shape-dependent one) sees z and z' as at reset until the switch")
    parser.add_argument("--json", help="also write every episode to this JSON file")
    args = parser.parse_args()
    if args.trials < 1:
        parser.error(f"--trials {args.trials} must be >= 1")
    if args.episode_steps < 1:
        parser.error(f"--episode-steps {args.episode_steps} must be >= 1")
    if any(n < 0 for n in args.switch_points):
        parser.error(f"--switch-points {args.switch_points} must be >= 0 (0: the second policy alone)")
    opening, then = (resolve_policy(name, stochastic=True) for name in (args.opening, args.then))
    if opening.observation not in ("robot", then.observation):
        parser.error(f"the opening policy takes the {opening.observation!r} observation; it must take 'robot' "
                     f"or the second policy's ({then.observation!r})")  # fmt: skip
    if args.hold_shape and opening.observation == "robot":
        parser.error(f"--hold-shape is for a shape-dependent opening policy; {opening.name!r} takes the robot state only")
    env = TactileExploreEnv(args.objects, then.observation, args.episode_steps, encoder=then.encoder)
    robot_size = env.exploration.observation_assembler.robot_size
    episodes = []
    bar = tqdm(total=len(args.objects) * len(args.switch_points) * args.trials, desc="episodes", unit="episode")
    for obj in args.objects:
        for n in args.switch_points:
            for seed in range(args.trials):
                opening_act = opening.make_act(seed)
                # One policy in both roles keeps one stream of sampled actions through the switch.
                then_act = opening_act if opening.fingerprint == then.fingerprint else then.make_act(seed)
                episodes.append(hybrid_episode(env, opening_act, then_act, robot_size, opening.observation, n, obj,
                                               seed, args.hold_shape))  # fmt: skip
                bar.update()
    bar.close()
    env.close()
    held = " (z, z' held at reset)" if args.hold_shape else ""
    print(f"\nContact points, {opening.name}{held} until N points, then {then.name} (mean ± std over {args.trials} trials; "
          f"in brackets the mean step of the switch)\n")  # fmt: skip
    print("| object | " + " | ".join(f"N = {n}" for n in args.switch_points) + " |")
    print("|---" * (len(args.switch_points) + 1) + "|")
    for obj in args.objects:
        cells = []
        for n in args.switch_points:
            eps = [e for e in episodes if e["object"] == obj and e["switch_points"] == n]
            points = [e["contact_points"] for e in eps]
            steps = [e["switched_at_step"] for e in eps if e["switched_at_step"] is not None]
            cells.append(f"{np.mean(points):.0f} ± {np.std(points):.0f}" + (f" ({np.mean(steps):.1f})" if n else ""))
        print(f"| {obj} | " + " | ".join(cells) + " |")
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps({"opening": opening.name, "then": then.name,
                                               "hold_shape": args.hold_shape, "episodes": episodes}))  # fmt: skip
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
