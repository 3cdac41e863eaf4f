"""Table I/II analogue: per shape category, Chamfer distance and F-score of our
Shape-Belief Encoder (GMM decoder) against FoldingNet, PCN and TopNet, at equal training
wall time on this CPU (one thread).

    .venv/bin/python scripts/encoder_table.py --budget 60 --train-per-family 10 --test-per-family 3

Data: procedural shape families (``drake_tactile.shape.data.FAMILIES``); training and test
instances are drawn with different seeds (the test instances are unseen). Every model
gets the same training inputs (random subsets, 1/8..1, of 256-point surface samples) and
the same wall-clock budget; each model's cosine learning-rate decay follows the elapsed
fraction of that budget (``schedule_by_time``), so every run ends at its final learning
rate however loaded the machine is.
Protocol: input = 2,048 surface points of the test shape; every model outputs 1,024
points; ground truth = 16,384 other surface points; unit-sphere normalisation by the
ground truth; CD = squared L2 x1000; F-score at 0.01. ``oracle`` = 1,024 true surface
samples (the floor at this point count).
Writes results/encoder/table_<tag>.csv (per category), table_<tag>_summary.csv and
table_<tag>.png (reconstructions).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from encoder_common import RESULTS, scatter_grid, write_csv

from drake_tactile.shape.baselines import DECODER_BASELINES, fit_pointset, n_parameters, predict_pointset
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import FAMILIES, CloudSampler, procedural_shapes, sample_surface
from drake_tactile.shape.encoder import ShapeVAE
from drake_tactile.shape.metrics import chamfer_and_fscore
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.projection import denormalize_points, normalize_points
from drake_tactile.shape.train import fit_vae, shape_pools

PRED_POINTS = 1024


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--budget", type=float, default=60.0, help="training wall time per model (s)")
    ap.add_argument("--train-per-family", type=int, default=10)
    ap.add_argument("--test-per-family", type=int, default=3)
    ap.add_argument("--models", nargs="+", default=["Ours", *DECODER_BASELINES])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tag", default=None, help="output name suffix (default: budget)")
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    tag = args.tag or f"{int(args.budget)}s"

    cfg = EncoderConfig(train_objects=(), memory_objects=(), seed=args.seed)
    train = procedural_shapes(args.train_per_family * len(FAMILIES), seed=1000 + args.seed)
    test = procedural_shapes(args.test_per_family * len(FAMILIES), seed=2000 + args.seed)
    pools = shape_pools(train, cfg.pool_points, cfg, seed=args.seed)
    test_in = [sample_surface(s.mesh, 2048, seed=3000 + i) for i, s in enumerate(test)]
    test_gt = [sample_surface(s.mesh, 16384, seed=4000 + i) for i, s in enumerate(test)]
    test_or = [sample_surface(s.mesh, PRED_POINTS, seed=5000 + i) for i, s in enumerate(test)]
    norm_in = [normalize_points(p, cfg).astype(np.float32) for p in test_in]

    preds: dict[str, list[np.ndarray]] = {"oracle": test_or}
    info: dict[str, dict] = {"oracle": {"train_seconds": 0.0, "steps": 0, "params": 0}}
    for name in args.models:
        torch.manual_seed(args.seed)
        sampler = CloudSampler(pools, cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=args.seed)
        if name == "Ours":
            vae = ShapeVAE.from_config(cfg)
            hist, secs = fit_vae(vae, cfg, sampler, progress=True, time_budget_s=args.budget, schedule_by_time=True)
            model = ShapeBeliefModel(cfg, vae)
            z = model.encode_codes(test_in)
            out = list(model.sample_from_codes(z, PRED_POINTS, seed=1, truncate=0.0))
            params = n_parameters(vae)
            # The same trained model, its Gaussians sampled truncated at 1.5 sigma.
            preds["Ours (1.5 sigma trunc.)"] = list(model.sample_from_codes(z, PRED_POINTS, seed=1, truncate=1.5))
            info["Ours (1.5 sigma trunc.)"] = {"train_seconds": round(secs, 1), "steps": hist[-1]["step"] + 1,
                                               "params": params}
        else:
            net = DECODER_BASELINES[name]()
            hist, secs = fit_pointset(net, sampler, pools, 0, batch_size=cfg.batch_size, time_budget_s=args.budget,
                                      seed=args.seed, schedule_by_time=True)
            out = [denormalize_points(p, cfg) for p in predict_pointset(net, norm_in)]
            params = n_parameters(net)
        preds[name] = out
        info[name] = {"train_seconds": round(secs, 1), "steps": hist[-1]["step"] + 1, "params": params}
        print(name, info[name])

    rows, summary = [], []
    for name, out in preds.items():
        per = [chamfer_and_fscore(p, g) for p, g in zip(out, test_gt)]
        for fam in FAMILIES:
            idx = [i for i, s in enumerate(test) if s.category == fam]
            rows.append({"model": name, "category": fam, "n_test": len(idx),
                         "chamfer_x1000": float(np.mean([per[i][0] for i in idx])),
                         "fscore": float(np.mean([per[i][1] for i in idx])), **info[name]})
        summary.append({"model": name, "chamfer_x1000": float(np.mean([c for c, _ in per])),
                        "fscore": float(np.mean([f for _, f in per])), **info[name]})
    write_csv(args.out / f"table_{tag}.csv", rows)
    write_csv(args.out / f"table_{tag}_summary.csv", summary)
    for r in summary:
        print(r)
    # Reconstructions of the first test instance of every family.
    first = [next(i for i, s in enumerate(test) if s.category == fam) for fam in FAMILIES]
    names = ["oracle", *[n for n in preds if n != "oracle"]]
    grid = [[test_in[i]] + [preds[n][i] for n in names[1:]] for i in first]
    scatter_grid(args.out / f"table_{tag}.png", grid, list(FAMILIES), ["input", *names[1:]],
                 title=f"Unseen procedural shapes, {args.budget:.0f} s of training each (Fig. 6 analogue)")


if __name__ == "__main__":
    main()
