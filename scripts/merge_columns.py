#!/usr/bin/env python
"""One Table III from policy columns of several ``evaluate`` results.json files, each
column renamed if asked, written by ``write_table3`` (results.json, CSV, Markdown,
heatmap) into OUT. For comparing a run's policy with committed columns without
evaluating those again; the files must hold the same objects and trial counts (the
same seeded trials, if their ``--seed`` and ``--stochastic`` were the same).

    .venv/bin/python scripts/merge_columns.py results/seeds/seed1_same_230k \
        "sdp=runs/seed1/eval/sdp/results.json:sdp_seed1" "dr=runs/seed1/eval/dr/results.json:dr_seed1"

A column is [NEW NAME=]results.json:POLICY.
"""

import argparse
import json
from pathlib import Path

from drake_tactile.rl.evaluate import write_table3


def column(text: str) -> tuple[str, Path, str]:
    label, _, rest = text.partition("=") if "=" in text else ("", "", text)
    path, sep, policy = rest.rpartition(":")
    if not sep or not path or not policy:
        raise argparse.ArgumentTypeError(f"column {text!r} is not [NEW NAME=]results.json:POLICY")
    return label or policy, Path(path), policy


def merge(columns: list[tuple[str, Path, str]]) -> dict:
    """``{metric: {obj: {new name: values}}}`` from the columns, in their order."""
    merged: dict = {}
    objects = None
    for label, path, policy in columns:
        try:
            results = json.loads(path.read_text())
            rows = results["contact_points"]
        except (OSError, ValueError, KeyError) as e:
            raise ValueError(f"{path} is not an evaluate results.json ({e})") from None
        if policy not in next(iter(rows.values())):
            raise ValueError(f"{path} has no policy {policy!r}; it has {', '.join(next(iter(rows.values())))}")
        if objects is None:
            objects = list(rows)
        elif sorted(rows) != sorted(objects):
            raise ValueError(f"{path} holds objects {sorted(rows)}, not {sorted(objects)} as the first column's file")
        for metric, table in results.items():
            for obj in objects:
                if policy in table.get(obj, {}):
                    merged.setdefault(metric, {}).setdefault(obj, {})[label] = table[obj][policy]
                else:
                    merged.setdefault(metric, {}).setdefault(obj, {})
    counts = {len(v) for row in merged["contact_points"].values() for v in row.values()}
    if len(counts) != 1:
        raise ValueError(f"the columns hold different trial counts ({sorted(counts)}); they are not comparable")
    return merged


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("out", type=Path, help="folder to write the merged table into")
    parser.add_argument("columns", nargs="+", type=column, help="[NEW NAME=]results.json:POLICY")
    args = parser.parse_args()
    labels = [c[0] for c in args.columns]
    if len(set(labels)) != len(labels):
        parser.error(f"column names repeat: {labels}; rename them with NEW NAME=")
    try:
        merged = merge(args.columns)
    except ValueError as e:
        parser.error(str(e))
    paths = write_table3(merged, args.out)
    print("wrote " + ", ".join(str(p) for p in paths.values()))


if __name__ == "__main__":
    main()
