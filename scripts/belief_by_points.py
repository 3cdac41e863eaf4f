#!/usr/bin/env python
"""What the belief says at each number of contact points, from a ``stall_trace.py`` JSON:
per policy and object, the steps whose contact-point count falls in each bin, counted by
the belief's argmax at that step (steps before the first touch, whose belief is uniform,
are left out).

    .venv/bin/python scripts/belief_by_points.py results/table3/stalls.json

prints one Markdown table per object: rows the policies and count bins, columns the
training objects the belief can name. ``--per-episode`` prints instead one row per
episode (policy, seed, final contact points, steps by the belief's argmax), which shows
whether an episode's outcome goes with what the belief read the object as.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from drake_tactile.objects import TRAINING_OBJECTS

DEFAULT_BINS = "1-5,6-10,11-20,21-50,51-100,101-"


def parse_bins(text: str) -> list[tuple[int, float]]:
    """"1-5,6-10,101-" -> [(1, 5), (6, 10), (101, inf)]."""
    bins = []
    for part in text.split(","):
        low, sep, high = part.partition("-")
        try:
            bins.append((int(low), float(high) if high else float("inf")))
        except ValueError:
            raise ValueError(f"bin {part!r} is not LOW-HIGH or LOW- (e.g. {DEFAULT_BINS})") from None
        if not sep or bins[-1][0] < 1 or bins[-1][1] < bins[-1][0]:
            raise ValueError(f"bin {part!r} must be LOW-HIGH with 1 <= LOW <= HIGH, or LOW-")
    return bins


def touched_steps(episode: dict):
    """(contact points, the belief's argmax) of each step after the first touch (before
    it the belief is uniform)."""
    for n, belief in zip(episode["points_per_step"], episode["belief_per_step"]):
        if n > 0 and max(belief) != min(belief):
            yield n, int(np.argmax(belief))


def belief_counts(episodes: list[dict], obj: str, bins, n_names: int) -> np.ndarray:
    """(len(bins), n_names) step counts by the belief's argmax, for ``obj``'s episodes."""
    counts = np.zeros((len(bins), n_names), dtype=int)
    for episode in (e for e in episodes if e["object"] == obj):
        for n, named in touched_steps(episode):
            for i, (low, high) in enumerate(bins):
                if low <= n <= high:
                    counts[i, named] += 1
    return counts


def episode_belief_steps(episode: dict, n_names: int) -> np.ndarray:
    """(n_names,) counts of one episode's touched steps by the belief's argmax."""
    counts = np.zeros(n_names, dtype=int)
    for _, named in touched_steps(episode):
        counts[named] += 1
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("traces", help="a stall_trace.py OUT.json")
    parser.add_argument("--bins", default=DEFAULT_BINS, help=f"contact-point bins (default {DEFAULT_BINS})")
    parser.add_argument("--names", nargs="+", default=list(TRAINING_OBJECTS),
                        help="the belief's objects, in order, for traces that do not name them "
                             "(default the five training objects)")  # fmt: skip
    parser.add_argument("--per-episode", action="store_true",
                        help="one row per episode instead of per contact-point bin")  # fmt: skip
    args = parser.parse_args()
    try:
        bins = parse_bins(args.bins)
    except ValueError as e:
        parser.error(str(e))
    path = Path(args.traces)
    if not path.is_file():
        parser.error(f"{path} does not exist (give the .json that stall_trace.py --out wrote)")
    record = json.loads(path.read_text())
    names = record.get("belief_names") or args.names
    if args.per_episode:
        for obj in record["objects"]:
            print(f"\n{obj}: each episode's touched steps by the belief's argmax\n")
            print("| policy | seed | contact points | " + " | ".join(names) + " |")
            print("|---" * (len(names) + 3) + "|")
            for policy, episodes in record["traces"].items():
                for episode in (e for e in episodes if e["object"] == obj):
                    row = episode_belief_steps(episode, len(names))
                    print(f"| {policy} | {episode['seed']} | {episode['contact_points']} | "
                          + " | ".join(str(c) for c in row) + " |")  # fmt: skip
        return
    for obj in record["objects"]:
        print(f"\n{obj}: steps by the belief's argmax\n")
        print("| policy | contact points | " + " | ".join(names) + " |")
        print("|---" * (len(names) + 2) + "|")
        for policy, episodes in record["traces"].items():
            counts = belief_counts(episodes, obj, bins, len(names))
            for (low, high), row in zip(bins, counts):
                span = f"{low}-{int(high)}" if np.isfinite(high) else f"{low}+"
                print(f"| {policy} | {span} | " + " | ".join(str(c) for c in row) + " |")


if __name__ == "__main__":
    main()
