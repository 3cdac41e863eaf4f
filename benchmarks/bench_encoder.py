"""Benchmark of the Shape-Belief Encoder on this CPU (one thread).

    .venv/bin/python benchmarks/bench_encoder.py --json

Trains the default config on the five station training objects (unless --weights is
given), then measures single-call inference time for a 1,000-point cloud (projection +
encoder + Hopfield), top-1 recognition of the belief (after Hopfield completion) from
random 1/8 subsets, and the Chamfer distance / F-score of full-cloud reconstructions.
The last line printed with --json is one JSON object; the committed run's is
benchmarks/results/bench_encoder/bench.json.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from drake_tactile.objects import TRAINING_OBJECTS  # noqa: E402
from drake_tactile.shape.config import EncoderConfig  # noqa: E402
from drake_tactile.shape.data import random_subset, sample_surface, station_shapes  # noqa: E402
from drake_tactile.shape.evaluate import evaluate_model  # noqa: E402
from drake_tactile.shape.model import ShapeBeliefModel  # noqa: E402
from drake_tactile.shape.train import train_encoder  # noqa: E402


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", type=Path, help="use these weights instead of training (train_seconds = null)")
    ap.add_argument("--steps", type=int, help="override the config's training steps")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--trials", type=int, default=40, help="1/8 subsets per object for recognition")
    ap.add_argument("--repeats", type=int, default=300, help="timed inference calls")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)

    out: dict = {
        "cpu": platform.processor() or platform.machine(),
        "torch": torch.__version__,
        "threads": 1,
        "load_avg_1min_at_start": round(os.getloadavg()[0], 2),
        "cpu_count": os.cpu_count(),
    }
    if args.weights:
        model = ShapeBeliefModel.from_pretrained(args.weights)
        out["train_seconds"] = None
        out["weights"] = str(args.weights)
    else:
        cfg = EncoderConfig(seed=args.seed, **({"steps": args.steps} if args.steps else {}))
        cpu0 = time.process_time()
        res = train_encoder(cfg, progress=not args.json)
        out["train_cpu_seconds"] = round(time.process_time() - cpu0, 2)
        model = res.model
        h = res.history
        tail = [r["nll"] for r in h[-len(h) // 10 :]]
        prev = [r["nll"] for r in h[-2 * len(h) // 10 : -len(h) // 10]]
        out.update(
            train_seconds=round(res.train_seconds, 2),
            train_steps=cfg.steps,
            final_nll=round(h[-1]["nll"], 4),
            nll_change_last_10pct=round(statistics.mean(tail) - statistics.mean(prev), 4),
        )
    names = model.memory_names
    shapes = station_shapes(TRAINING_OBJECTS)

    # Inference: one cloud of 1,000 points, single call (median of repeats).
    pts = sample_surface(shapes[0].mesh, 1000, seed=1)
    for _ in range(20):
        model.encode(pts)
    times, cpu_times = [], []
    for _ in range(args.repeats):
        t, c = time.perf_counter(), time.process_time()
        model.encode(pts)
        times.append(1000 * (time.perf_counter() - t))
        cpu_times.append(1000 * (time.process_time() - c))
    out["inference_ms_1000pts"] = round(statistics.median(times), 3)
    out["inference_ms_1000pts_p90"] = round(float(np.percentile(times, 90)), 3)
    out["inference_cpu_ms_1000pts_mean"] = round(statistics.mean(cpu_times), 3)

    # Recognition from random 1/8 subsets of 2,048-point clouds.
    rng = np.random.default_rng(args.seed + 123)
    hits, hits_raw = [], []
    for s in shapes:
        full = sample_surface(s.mesh, 2048, seed=4242)
        for _ in range(args.trials):
            o = model.encode(random_subset(full, 1 / 8, rng))
            hits.append(names[int(np.argmax(o.belief_completed))] == s.name)
            hits_raw.append(names[int(np.argmax(o.belief))] == s.name)
    out["recognition_top1_eighth"] = round(float(np.mean(hits)), 4)
    out["recognition_top1_eighth_no_hopfield"] = round(float(np.mean(hits_raw)), 4)

    ev = evaluate_model(model, shapes, trials=3, seed=args.seed, progress=False, truncate=0.0, in_plane=False)[
        "summary"
    ]
    out.update(
        chamfer_x1000_full=round(ev["cd_full"], 3),
        fscore_full=round(ev["f_full"], 4),
        chamfer_x1000_oracle=round(ev["cd_oracle"], 3),
        fscore_oracle=round(ev["f_oracle"], 4),
        chamfer_x1000_eighth_hopfield=round(ev["cd_eighth_hopfield"], 3),
        metric_points="2048 reconstructed vs 16384 ground truth, unit sphere, CD = squared L2 x1000, F@0.01",
    )
    ev_t = evaluate_model(model, shapes, trials=3, seed=args.seed, progress=False, truncate=1.5, in_plane=False)[
        "summary"
    ]
    out.update(chamfer_x1000_full_trunc1p5=round(ev_t["cd_full"], 3), fscore_full_trunc1p5=round(ev_t["f_full"], 4))
    out["hopfield_beta"] = round(model.cfg.hopfield_beta, 3)
    out["load_avg_1min_at_end"] = round(os.getloadavg()[0], 2)
    if args.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k:36s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
