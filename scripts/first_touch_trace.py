#!/usr/bin/env python
"""When does a policy first touch the pointed objects? For each policy and seed, runs an
episode on the cone and on the tetrahedron with sampled actions (seeded as in
``evaluate --stochastic``) until the first contact point (at most 40 steps), and prints
that step and the lowest pad height (z of either pad face, m) up to it.

    .venv/bin/python scripts/first_touch_trace.py sdp dr [--seeds 5]

A policy is a name under models/policies/ or a policy directory.
"""

import argparse

from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.rl.evaluate import resolve_policy


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="+")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--max-steps", type=int, default=40)
    args = parser.parse_args()
    env = TactileExploreEnv(["cone", "tetrahedron"], "shape", episode_steps=args.max_steps)
    # The "robot" observation ends with the two pad faces' xyz (ObservationAssembler).
    robot_size = env.exploration.observation_assembler.robot_size
    pad_z = (robot_size - 4, robot_size - 1)
    for name in args.policies:
        spec = resolve_policy(name, stochastic=True)
        for obj in ("cone", "tetrahedron"):
            firsts, lows = [], []
            for seed in range(args.seeds):
                act = spec.make_act(seed)
                observation, info = env.reset(seed=seed, options={"object": obj})
                z_min, first = float("inf"), None
                for t in range(args.max_steps):
                    policy_input = observation if spec.observation == "shape" else observation[:robot_size]
                    observation, _, _, _, info = env.step(act(policy_input))
                    z_min = min(z_min, *(observation[i] for i in pad_z))
                    if info["contact_points"] > 0:
                        first = t + 1
                        break
                firsts.append(first if first else f">{args.max_steps}")
                lows.append(round(float(z_min), 3))
            print(f"{name} {obj}: first contact at step {firsts}; lowest pad z up to it {lows} m", flush=True)
    env.close()


if __name__ == "__main__":
    main()
