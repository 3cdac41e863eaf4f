#!/usr/bin/env python
"""Per-object contact points of training episodes in windows of env steps, from the runs'
``episodes.csv`` (training episodes sample their actions, as ``evaluate --stochastic``
does), as a Markdown table: one row per run and window, one column per object.

    .venv/bin/python scripts/training_windows.py \
        "SDP seed 0=models/policies/sdp" "SDP seed 1=results/seeds/seed1/sdp" \
        --windows 40000:50000 90000:100000

A run is LABEL=DIR (DIR holds episodes.csv) or just DIR (labelled by its name).
``--completion true`` keeps only the episodes that saw their true z' throughout, ``false``
only those in which ``--false-completion`` showed a wrong one (runs without it have none).
"""

import argparse
import csv
from pathlib import Path

import numpy as np
import yaml

from drake_tactile.objects import TRAINING_OBJECTS


def window(text: str) -> tuple[int, int]:
    try:
        low, high = (int(x) for x in text.split(":"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"window {text!r} is not START:END (env steps, e.g. 40000:50000)")
    if not 0 <= low < high:
        raise argparse.ArgumentTypeError(f"window {text!r} needs 0 <= START < END")
    return low, high


def completion_filter(rows: list[dict], directory: Path, completion: str) -> list[dict]:
    """The rows whose episode saw the true z' (``completion`` "true"), a false one
    ("false"), or all of them ("all")."""
    if completion == "all":
        return rows
    if rows and "false_completion" not in rows[0]:
        # A run from before the column: all its episodes are true only if it had no false completion.
        config = directory / "config.yaml"
        if not config.is_file():
            why = "there is no config.yaml to say whether it trained with false completion"
        else:
            probability = yaml.safe_load(config.read_text()).get("false_completion_probability", 0)
            if probability == 0:
                return rows if completion == "true" else []
            why = f"its config.yaml has false_completion_probability {probability}"
        raise ValueError(f"{directory}/episodes.csv has no false_completion column (it predates it) and {why}, "
                         "so its episodes with a false z' cannot be told apart; use --completion all")  # fmt: skip
    return [r for r in rows if (r["false_completion"] == "") == (completion == "true")]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="LABEL=DIR or DIR")
    parser.add_argument("--windows", nargs="+", type=window, default=[(40000, 50000)])
    parser.add_argument("--completion", choices=("all", "true", "false"), default="all",
                        help="episodes with the true z' only, a false z' only, or all (default)")
    args = parser.parse_args()
    runs = []
    for spec in args.runs:
        label, _, path = spec.rpartition("=")
        path = Path(path) / "episodes.csv"
        if not path.is_file():
            parser.error(f"{path} does not exist (give LABEL=DIR with DIR/episodes.csv)")
        try:
            rows = completion_filter(list(csv.DictReader(path.open())), path.parent, args.completion)
        except ValueError as error:
            parser.error(str(error))
        runs.append((label or path.parent.name, rows))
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
