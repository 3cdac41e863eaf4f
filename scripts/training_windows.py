#!/usr/bin/env python
"""Per-object contact points of training episodes in windows of env steps, from the runs'
``episodes.csv`` (training episodes sample their actions, as ``evaluate --stochastic``
does), as a Markdown table: one row per run and window, one column per object.

    .venv/bin/python scripts/training_windows.py \
        "SDP seed 0=models/policies/sdp" "SDP seed 1=results/seeds/seed1/sdp" \
        --windows 40000:50000 90000:100000

A run is LABEL=DIR (DIR holds episodes.csv) or just DIR (labelled by its name).
"""

import argparse
import csv
from pathlib import Path

import numpy as np

from drake_tactile.objects import TRAINING_OBJECTS


def window(text: str) -> tuple[int, int]:
    try:
        low, high = (int(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"window {text!r} is not START:END (env steps, e.g. 40000:50000)")
    if not 0 <= low < high:
        raise argparse.ArgumentTypeError(f"window {text!r} needs 0 <= START < END")
    return low, high


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="LABEL=DIR or DIR")
    parser.add_argument("--windows", nargs="+", type=window, default=[(40000, 50000)])
    args = parser.parse_args()
    runs = []
    for spec in args.runs:
        label, _, path = spec.rpartition("=")
        path = Path(path) / "episodes.csv"
        if not path.is_file():
            parser.error(f"{path} does not exist (give LABEL=DIR with DIR/episodes.csv)")
        runs.append((label or path.parent.name, list(csv.DictReader(path.open()))))
    print("| run | env steps | " + " | ".join(TRAINING_OBJECTS) + " | all | episodes |")
    print("|---" * (len(TRAINING_OBJECTS) + 4) + "|")
    for label, rows in runs:
        for low, high in args.windows:
            inside = [r for r in rows if low < float(r["timesteps"]) <= high]
            if not inside:
                print(f"| {label} | {low}-{high} | " + " | ".join("-" for _ in TRAINING_OBJECTS) + " | - | 0 |")
                continue
            cells = []
            for obj in TRAINING_OBJECTS:
                values = [float(r["contact_points"]) for r in inside if r["object"] == obj]
                cells.append(f"{np.mean(values):.0f} ({len(values)})" if values else "-")
            total = np.mean([float(r["contact_points"]) for r in inside])
            print(f"| {label} | {low}-{high} | " + " | ".join(cells) + f" | {total:.0f} | {len(inside)} |")


if __name__ == "__main__":
    main()
