"""Fig. 8 analogue: one encoder trained on the five station training objects at once;
our local-projection encoder against DeepSets and PointNet++ (single-scale grouping),
all feeding the same GMM decoder and trained by the same ELBO, data and steps.

    .venv/bin/python scripts/encoder_fig8.py --steps 1500

Do DeepSets / PointNet++ collapse to the average shape? ``distinctness`` = mean pairwise
Chamfer between the reconstructions of different objects divided by the same for the
ground-truth clouds (1: as distinct as the objects; 0: one average shape for all).
``recog_recon_nn``: the reconstruction's nearest reference object (by Chamfer) is the right one.
Writes results/encoder/fig8.csv, fig8_summary.csv and fig8.png.
"""

from __future__ import annotations

import argparse
import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from encoder_common import RESULTS, scatter_grid, write_csv

from drake_tactile.objects import TRAINING_OBJECTS
from drake_tactile.shape.baselines import DeepSetsEncoder, PointNet2Encoder, n_parameters
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import CloudSampler, random_subset, sample_surface, station_shapes
from drake_tactile.shape.encoder import ShapeVAE
from drake_tactile.shape.gmm import GMMDecoder
from drake_tactile.shape.metrics import chamfer_and_fscore, chamfer_x1000
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.train import fit_vae, shape_pools


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=1500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--pair", action="store_true",
                    help="also train one model per object and encoder ('trained in pair', the paper's other case)")
    ap.add_argument("--pair-steps", type=int, default=600)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = replace(EncoderConfig(seed=args.seed), steps=args.steps)
    shapes = station_shapes(TRAINING_OBJECTS)
    pools = shape_pools(shapes, cfg.pool_points, cfg, seed=args.seed)
    inputs = [sample_surface(s.mesh, 2048, seed=800 + i) for i, s in enumerate(shapes)]
    gts = [sample_surface(s.mesh, 16384, seed=900 + i) for i, s in enumerate(shapes)]
    refs = [sample_surface(s.mesh, 1024, seed=1000 + i) for i, s in enumerate(shapes)]
    gt_pair = np.mean([chamfer_x1000(refs[i], refs[j]) for i, j in itertools.permutations(range(5), 2)])

    def decoder() -> GMMDecoder:
        return GMMDecoder(cfg.latent_dim, cfg.n_components, cfg.decoder_hidden, cfg.eig_floor, cfg.eig_init)

    encoders = {
        "Ours (local projection)": lambda: ShapeVAE.from_config(cfg),
        "DeepSets": lambda: ShapeVAE(DeepSetsEncoder(cfg.latent_dim), decoder()),
        "PointNet++ (SSG)": lambda: ShapeVAE(PointNet2Encoder(cfg.latent_dim), decoder()),
    }
    rows, summary, recs_all = [], [], {}
    rng = np.random.default_rng(args.seed)
    for name, make in encoders.items():
        torch.manual_seed(args.seed)
        vae = make()
        sampler = CloudSampler(pools, cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=args.seed)
        hist, secs = fit_vae(vae, cfg, sampler, progress=True)
        model = ShapeBeliefModel(replace(cfg, memory_objects=()), vae)
        z = model.encode_codes(inputs)
        recs = list(model.sample_from_codes(z, 1024, seed=1))
        recs_all[name] = recs
        z8 = model.encode_codes([random_subset(p, 1 / 8, rng) for p in inputs])
        recs8 = list(model.sample_from_codes(z8, 1024, seed=2))
        pair = np.mean([chamfer_x1000(recs[i], recs[j]) for i, j in itertools.permutations(range(5), 2)])
        for i, s in enumerate(shapes):
            cd, f = chamfer_and_fscore(recs[i], gts[i])
            rows.append({"encoder": name, "object": s.name, "chamfer_x1000": cd, "fscore": f,
                         "chamfer_x1000_eighth": chamfer_x1000(recs8[i], gts[i]),
                         "nearest_ref": shapes[int(np.argmin([chamfer_x1000(recs[i], r) for r in refs]))].name})
        sel = [r for r in rows if r["encoder"] == name]
        summary.append({"encoder": name, "chamfer_x1000": float(np.mean([r["chamfer_x1000"] for r in sel])),
                        "fscore": float(np.mean([r["fscore"] for r in sel])),
                        "chamfer_x1000_eighth": float(np.mean([r["chamfer_x1000_eighth"] for r in sel])),
                        "recog_recon_nn": float(np.mean([r["nearest_ref"] == r["object"] for r in sel])),
                        "distinctness": float(pair / gt_pair), "train_seconds": round(secs, 1),
                        "steps": hist[-1]["step"] + 1, "final_nll": hist[-1]["nll"], "params": n_parameters(vae)})
        print(summary[-1])
    if args.pair:
        pair_rows = []
        pcfg = replace(cfg, steps=args.pair_steps)
        for name, make in encoders.items():
            for i, s in enumerate(shapes):
                torch.manual_seed(args.seed)
                vae = make()
                sampler = CloudSampler(pools[i:i + 1], cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=args.seed)
                hist, secs = fit_vae(vae, pcfg, sampler, progress=False)
                model = ShapeBeliefModel(replace(cfg, memory_objects=()), vae)
                rec = model.sample_from_codes(model.encode_codes([inputs[i]]), 1024, seed=1)[0]
                cd, f = chamfer_and_fscore(rec, gts[i])
                pair_rows.append({"encoder": name, "object": s.name, "chamfer_x1000": cd, "fscore": f,
                                  "steps": args.pair_steps, "train_seconds": round(secs, 1)})
                print(pair_rows[-1])
        write_csv(args.out / "fig8_pair.csv", pair_rows)
    write_csv(args.out / "fig8.csv", rows)
    write_csv(args.out / "fig8_summary.csv", summary)
    grid = [[inputs[i]] + [recs_all[n][i] for n in encoders] for i in range(5)]
    scatter_grid(args.out / "fig8.png", grid, [s.name for s in shapes], ["original", *encoders],
                 title=f"One encoder for five objects, {args.steps} steps each (Fig. 8 analogue)")


if __name__ == "__main__":
    main()
