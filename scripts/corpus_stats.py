"""Per-family statistics of the procedural shape corpus: generation time, triangle counts,
sizes, thickness and the rate at which draws fail the solid checks (and are drawn again).

    .venv/bin/python scripts/corpus_stats.py --n 950 --out results/corpus/stats.json

Generates the first ``--n`` shapes of every split of the default corpus (seed 0) and checks
each is a corpus solid (``solid_problem``); the rejection rate is measured on ``--draws``
separate draws per family. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import collections
import hashlib
import json
import time
from pathlib import Path

import numpy as np

from drake_tactile.shapes import (
    ALL_FAMILIES,
    SPLITS,
    ShapeCorpus,
    corpus_shape_mesh,
    solid_problem,
)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n", type=int, default=950, help="shapes per split (capped at the split's size)")
    ap.add_argument("--draws", type=int, default=100, help="draws per family for the rejection rate")
    ap.add_argument("--out", type=Path, default=None, help="JSON output file")
    args = ap.parse_args(argv)

    corpus = ShapeCorpus.procedural(seed=args.seed)
    per = collections.defaultdict(list)
    times = {}
    bad = []
    digests = collections.defaultdict(set)
    for split in SPLITS:
        s = corpus.split(split)
        n = min(args.n, len(s))
        t0, c0 = time.perf_counter(), time.process_time()
        for i in range(n):
            shape = s[i]
            m = shape.mesh
            if solid_problem(m) is not None:
                bad.append(shape.name)
            digests[split].add(hashlib.sha256(m.vertices.tobytes() + m.faces.tobytes()).hexdigest())
            per[shape.family].append((len(m.faces), m.extents.max(), m.extents.min()))
        # CPU time as well as wall time: on a shared machine the wall time measures the other load.
        times[split] = {
            "shapes": n,
            "ms_per_shape": 1000 * (time.perf_counter() - t0) / max(n, 1),
            "cpu_ms_per_shape": 1000 * (time.process_time() - c0) / max(n, 1),
        }
    rejected = {}
    for f in ALL_FAMILIES:
        problems = collections.Counter()
        for k in range(args.draws):
            try:
                p = solid_problem(corpus_shape_mesh(f, np.random.default_rng([args.seed, 99, k])))
            except (ValueError, IndexError) as e:
                p = f"error: {e}"
            if p is not None:
                problems[p.split(" (")[0]] += 1
        rejected[f] = {"rate": sum(problems.values()) / args.draws, "reasons": dict(problems)}
    fam_rows = {}
    for f in ALL_FAMILIES:
        v = np.array(per[f])
        fam_rows[f] = {"shapes": len(v), "faces_mean": float(v[:, 0].mean()), "faces_max": int(v[:, 0].max()),
                       "largest_extent_cm": [float(100 * v[:, 1].min()), float(100 * v[:, 1].max())],
                       "smallest_extent_cm_min": float(100 * v[:, 2].min()),
                       "rejection_rate": rejected[f]["rate"], "rejection_reasons": rejected[f]["reasons"]}  # fmt: skip
    shared = {
        f"{a}&{b}": len(digests[a] & digests[b]) for a, b in (("train", "val"), ("train", "test"), ("val", "test"))
    }
    distinct = {split: len(d) for split, d in digests.items()}
    out = {
        "seed": args.seed,
        "timing": times,
        "failed_checks": bad,
        "distinct_meshes": distinct,
        "shared_between_splits": shared,
        "families": fam_rows,
    }
    print("| family | shapes | faces mean / max | largest extent (cm) | min thickness (cm) | draws rejected |")
    print("|---|---|---|---|---|---|")
    for f, r in fam_rows.items():
        lo, hi = r["largest_extent_cm"]
        print(f"| {f} | {r['shapes']} | {r['faces_mean']:.0f} / {r['faces_max']} | {lo:.1f}-{hi:.1f} | "
              f"{r['smallest_extent_cm_min']:.1f} | {100 * r['rejection_rate']:.0f}% |")  # fmt: skip
    for split, t in times.items():
        print(
            f"{split}: {t['shapes']} shapes, {t['ms_per_shape']:.1f} ms wall, {t['cpu_ms_per_shape']:.1f} ms CPU per shape"
        )
    print(
        f"shapes failing the solid checks: {len(bad)}; distinct meshes per split {distinct}; "
        f"shared between splits {shared}"
    )
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
