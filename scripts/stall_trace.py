#!/usr/bin/env python
"""Where does a policy stop finding new contact points? For each policy, object and seed,
runs a whole episode with sampled actions, seeded exactly as ``evaluate --stochastic``
(trial k: reset seed k, action seed k), and records after every step the contact points
(the Table III measure) and the belief (the Shape-Belief Encoder's, computed for every
policy, whether or not it sees z). Per episode it reports the first-contact step, the
longest stall after it (consecutive steps without a new contact point) and the belief's
argmax during that stall.

    .venv/bin/python scripts/stall_trace.py sdp dr --objects tetrahedron cone box \
        --seeds 10 --out results/table3/stalls

writes OUT.json (every per-step trace) and OUT.png (contact points over the episode, one
panel per object, one line per policy and seed; ``--mean``: the mean over the seeds),
and prints each policy's opening (first contact, points at steps 10, 20, 40 and at the
end). A policy is a name under models/policies/ or a policy directory, or
LABEL=DIRECTORY to name its traces LABEL (checkpoints of one run share their
policy.json name). ``--seed-ids 4 5`` traces only those trials; ``--completion-steps 1``
computes z' with that many steps of Eq. 1 instead of iterating to convergence
(``sdp_shape_ablation.py --ablation one-step``'s change); ``--replot`` redraws OUT.png
from OUT.json without simulating.
"""

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np
from tqdm import tqdm

from drake_tactile.objects import LIBRARY_OBJECTS
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.rl.evaluate import resolve_policy


def first_contact_step(points: list[int]) -> int | None:
    """The first step (counting from 1) with a contact point; None if nothing was touched."""
    return next((t + 1 for t, n in enumerate(points) if n > 0), None)


def longest_stall(points: list[int]) -> tuple[int, int]:
    """(length, start step) of the longest run of steps after the first contact in which
    the contact-point count does not grow; (0, -1) if nothing was touched. Steps count
    from 1, as in ``first_touch_trace.py``."""
    first = first_contact_step(points)
    if first is None:
        return 0, -1
    best, best_start, run, run_start = 0, -1, 0, -1
    for t in range(first, len(points)):  # index first is the step after the first contact
        if points[t] > points[t - 1]:
            run = 0
            continue
        if run == 0:
            run_start = t + 1
        run += 1
        if run > best:
            best, best_start = run, run_start
    return best, best_start


def labelled_policy(arg: str):
    """The stochastic PolicySpec of ``arg``: a policy name or directory, or LABEL=DIRECTORY."""
    label, sep, name = arg.partition("=")
    if not sep:
        return resolve_policy(arg, stochastic=True)
    return dataclasses.replace(resolve_policy(name, stochastic=True), name=label)


def trace(env: TactileExploreEnv, act, obj: str, seed: int) -> dict:
    observation, info = env.reset(seed=seed, options={"object": obj})
    points, belief = [], []
    while True:
        observation, _, terminated, truncated, info = env.step(act(observation))
        points.append(int(info["contact_points"]))
        belief.append(np.asarray(info["belief"]).round(4).tolist())
        if terminated or truncated:
            break
    stall, stall_start = longest_stall(points)
    first = first_contact_step(points)
    names = env.exploration.reference_names
    during = belief[stall_start - 1] if stall_start > 0 else None
    # A uniform belief (nothing touched yet) names no object.
    stall_belief = names[int(np.argmax(during))] if during is not None and max(during) > min(during) else None
    return {"object": obj, "seed": seed, "contact_points": points[-1], "first_contact_step": first,
            "longest_stall": stall, "stall_start_step": stall_start, "belief_during_stall": stall_belief,
            "points_per_step": points, "belief_per_step": belief}  # fmt: skip


def opening(episodes: list[dict]) -> dict:
    """Means over the episodes: the first-contact step (an episode that touched nothing
    counts as its length + 1) and the contact points after steps 10, 20, 40 and at the end
    (an episode shorter than a step counts its last value)."""
    points = [e["points_per_step"] for e in episodes]
    first = [e["first_contact_step"] or len(e["points_per_step"]) + 1 for e in episodes]
    at = {k: float(np.mean([p[min(k, len(p)) - 1] for p in points])) for k in (10, 20, 40)}
    return {"first_contact_step": float(np.mean(first)), **{f"points_at_{k}": v for k, v in at.items()},
            "points_at_end": float(np.mean([p[-1] for p in points]))}  # fmt: skip


def plot(traces: dict, objects: list[str], out: Path, mean: bool = False) -> None:
    """Contact points over the episode, one panel per object: a line per policy and seed,
    or with ``mean`` the mean over the seeds per policy, shaded by one standard deviation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    palette = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
    if len(traces) > len(palette):  # more policies than distinct named colours: a sequential map
        palette = [plt.get_cmap("viridis")(x) for x in np.linspace(0, 0.9, len(traces))]
    colours = dict(zip(traces, palette))
    fig, axes = plt.subplots(1, len(objects), figsize=(max(4.2 * len(objects), 7.5), 3.8), squeeze=False, sharey=True)
    for ax, obj in zip(axes[0], objects):
        for name, episodes in traces.items():
            points = [e["points_per_step"] for e in episodes if e["object"] == obj]
            if mean:
                points = np.array(points, dtype=float)
                steps = np.arange(1, points.shape[1] + 1)
                mu, sd = points.mean(axis=0), points.std(axis=0)
                ax.plot(steps, mu, color=colours[name], lw=1.5, label=name)
                ax.fill_between(steps, mu - sd, mu + sd, color=colours[name], alpha=0.12, lw=0)
                continue
            for i, per_step in enumerate(points):
                steps = np.arange(1, len(per_step) + 1)
                ax.plot(steps, per_step, color=colours[name], alpha=0.6, lw=1, label=name if i == 0 else None)
        ax.set_title(obj)
        ax.set_xlabel("step")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("contact points")
    axes[0][0].legend()
    fig.suptitle("Contact points over the episode (sampled actions, "
                 + ("mean ± std over the seeds)" if mean else "one line per seed)"))
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policies", nargs="*")
    parser.add_argument("--replot", action="store_true",
                        help="simulate nothing: redraw OUT.png from OUT.json (with --mean or without)")
    parser.add_argument("--objects", nargs="+", choices=LIBRARY_OBJECTS, default=["tetrahedron", "cone", "box"])
    parser.add_argument("--seeds", type=int, default=10, help="trace trials 0 .. SEEDS-1")
    parser.add_argument("--seed-ids", type=int, nargs="+", default=None, help="trace these trials instead")
    parser.add_argument("--completion-steps", type=int, default=None,
                        help="steps of Eq. 1 for z' (default: the model's, to convergence)")
    parser.add_argument("--mean", action="store_true",
                        help="plot each policy's mean over the seeds instead of one line per seed")
    parser.add_argument("--episode-steps", type=int, default=120, help="steps per episode (default 120)")
    parser.add_argument("--out", default="results/table3/stalls")
    args = parser.parse_args()
    if args.seeds < 1:
        parser.error(f"--seeds {args.seeds} must be >= 1")
    if args.episode_steps < 1:
        parser.error(f"--episode-steps {args.episode_steps} must be >= 1")
    if args.completion_steps is not None and args.completion_steps < 1:
        parser.error(f"--completion-steps {args.completion_steps} must be >= 1")
    out = Path(args.out)
    if args.replot:
        if not out.with_suffix(".json").is_file():
            parser.error(f"--replot: {out.with_suffix('.json')} does not exist (run without --replot first)")
        record = json.loads(out.with_suffix(".json").read_text())
        plot(record["traces"], record["objects"], out.with_suffix(".png"), args.mean)
        print(f"wrote {out.with_suffix('.png')}")
        return
    if not args.policies:
        parser.error("give at least one policy (or --replot)")
    seeds = list(range(args.seeds)) if args.seed_ids is None else args.seed_ids
    if any(seed < 0 for seed in seeds):
        parser.error(f"--seed-ids {seeds} must be >= 0")
    if any(arg.startswith("=") for arg in args.policies):
        parser.error(f"policies {args.policies}: a LABEL=DIRECTORY needs a label before '='")
    specs = [labelled_policy(arg) for arg in args.policies]  # fail before simulating
    labels = [spec.name for spec in specs]
    if len(set(labels)) < len(labels):
        parser.error(f"policies {args.policies} have the names {labels}; give each its own as LABEL=DIRECTORY")
    out.parent.mkdir(parents=True, exist_ok=True)
    traces, belief_names = {}, None
    bar = tqdm(total=len(specs) * len(args.objects) * len(seeds), desc="episodes", unit="episode")
    for spec in specs:
        env = TactileExploreEnv(args.objects, spec.observation, args.episode_steps, encoder=spec.encoder,
                                with_belief=True)
        if args.completion_steps is not None:
            env.exploration.shape_belief.model.memory.max_iter = args.completion_steps
        belief_names = env.exploration.reference_names
        traces[spec.name] = []
        for obj in args.objects:
            for seed in seeds:
                traces[spec.name].append(trace(env, spec.make_act(seed), obj, seed))
                bar.update()
        env.close()
    bar.close()
    for name, episodes in traces.items():
        for obj in args.objects:
            eps = [e for e in episodes if e["object"] == obj]
            print(f"{name} {obj}: points {[e['contact_points'] for e in eps]}; longest stall "
                  f"{[e['longest_stall'] for e in eps]}; belief then {[e['belief_during_stall'] for e in eps]}")  # fmt: skip
    for name, episodes in traces.items():
        for obj in args.objects:
            o = opening([e for e in episodes if e["object"] == obj])
            print(f"{name} {obj} opening: first contact at step {o['first_contact_step']:.1f}, points at steps "
                  f"10/20/40/end {o['points_at_10']:.0f}/{o['points_at_20']:.0f}/{o['points_at_40']:.0f}/"
                  f"{o['points_at_end']:.0f}")  # fmt: skip
    record = {"policies": args.policies, "objects": args.objects, "seeds": seeds if args.seed_ids else args.seeds,
              "belief_names": belief_names, "traces": traces}  # fmt: skip
    if args.completion_steps is not None:
        record["completion_steps"] = args.completion_steps
    out.with_suffix(".json").write_text(json.dumps(record))
    plot(traces, args.objects, out.with_suffix(".png"), args.mean)
    print(f"wrote {out.with_suffix('.json')} and {out.with_suffix('.png')}")


if __name__ == "__main__":
    main()
