"""Per-family statistics of the procedural shape corpus: generation time, triangle counts,
sizes, thickness and the rate at which draws fail the solid checks (and are drawn again).

    drake-tactile corpus-stats --n 950 --out docs/results/corpus-stats/stats.json

The first ``n`` shapes of every split of the corpus are generated and each is checked to be
a corpus solid (``solid_problem``); the rejection rate is measured on ``draws`` separate
draws per family.
"""

from __future__ import annotations

import collections
import hashlib
import time

import numpy as np

from drake_tactile.shapes.corpus import SPLITS, ShapeCorpus, corpus_shape_mesh, solid_problem
from drake_tactile.shapes.families import ALL_FAMILIES


def corpus_stats(seed: int = 0, n: int = 950, draws: int = 100) -> dict:
    """The statistics of the corpus of ``seed`` (see the module docstring) as a dict."""
    if n < 1 or draws < 1:
        raise ValueError(f"n {n!r} and draws {draws!r} must be >= 1")
    corpus = ShapeCorpus.procedural(seed=seed)
    per = collections.defaultdict(list)
    times = {}
    bad = []
    digests = collections.defaultdict(set)
    for split in SPLITS:
        s = corpus.split(split)
        count = min(n, len(s))
        t0, c0 = time.perf_counter(), time.process_time()
        for i in range(count):
            shape = s[i]
            m = shape.mesh
            if solid_problem(m) is not None:
                bad.append(shape.name)
            digests[split].add(hashlib.sha256(m.vertices.tobytes() + m.faces.tobytes()).hexdigest())
            per[shape.family].append((len(m.faces), m.extents.max(), m.extents.min()))
        # CPU time as well as wall time: on a shared machine the wall time measures the other load.
        times[split] = {
            "shapes": count,
            "ms_per_shape": 1000 * (time.perf_counter() - t0) / count,
            "cpu_ms_per_shape": 1000 * (time.process_time() - c0) / count,
        }
    rejected = {}
    for f in ALL_FAMILIES:
        problems = collections.Counter()
        for k in range(draws):
            try:
                p = solid_problem(corpus_shape_mesh(f, np.random.default_rng([seed, 99, k])))
            except (ValueError, IndexError) as e:
                p = f"error: {e}"
            if p is not None:
                problems[p.split(" (")[0]] += 1
        rejected[f] = {"rate": sum(problems.values()) / draws, "reasons": dict(problems)}
    fam_rows = {}
    for f in ALL_FAMILIES:
        v = np.array(per[f])
        if not len(v):  # n too small to reach this family in any split
            continue
        fam_rows[f] = {
            "shapes": len(v),
            "faces_mean": float(v[:, 0].mean()),
            "faces_max": int(v[:, 0].max()),
            "largest_extent_cm": [float(100 * v[:, 1].min()), float(100 * v[:, 1].max())],
            "smallest_extent_cm_min": float(100 * v[:, 2].min()),
            "rejection_rate": rejected[f]["rate"],
            "rejection_reasons": rejected[f]["reasons"],
        }
    shared = {
        f"{a}&{b}": len(digests[a] & digests[b]) for a, b in (("train", "val"), ("train", "test"), ("val", "test"))
    }
    distinct = {split: len(d) for split, d in digests.items()}
    return {
        "seed": seed,
        "timing": times,
        "failed_checks": bad,
        "distinct_meshes": distinct,
        "shared_between_splits": shared,
        "families": fam_rows,
    }


def stats_markdown(stats: dict) -> str:
    """``corpus_stats``' per-family table and split summary as Markdown."""
    lines = [
        "| family | shapes | faces mean / max | largest extent (cm) | min thickness (cm) | draws rejected |",
        "|---|---|---|---|---|---|",
    ]
    for f, r in stats["families"].items():
        lo, hi = r["largest_extent_cm"]
        lines.append(
            f"| {f} | {r['shapes']} | {r['faces_mean']:.0f} / {r['faces_max']} | {lo:.1f}-{hi:.1f} | "
            f"{r['smallest_extent_cm_min']:.1f} | {100 * r['rejection_rate']:.0f}% |"
        )
    for split, t in stats["timing"].items():
        lines.append(
            f"{split}: {t['shapes']} shapes, {t['ms_per_shape']:.1f} ms wall, {t['cpu_ms_per_shape']:.1f} ms CPU per shape"
        )
    lines.append(
        f"shapes failing the solid checks: {len(stats['failed_checks'])}; distinct meshes per split "
        f"{stats['distinct_meshes']}; shared between splits {stats['shared_between_splits']}"
    )
    return "\n".join(lines)
