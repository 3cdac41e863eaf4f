"""Fig. 7 analogue: reconstruction from full, 1/2 and 1/8 clouds, without and with Hopfield
completion, and recognition of the five training objects from partial clouds.

    .venv/bin/python scripts/encoder_fig7.py --weights models/encoder/station models/encoder/full_only

For every weights folder, object, partial kind (random subset / connected patch) and
fraction (1, 1/2, 1/8), ``--trials`` partial clouds of a 2,048-point surface sample:
- recog_recon_nn: recognition *without* the memory: the reconstruction from z is
  compared (Chamfer) with every reference object's full cloud; nearest wins;
- recog_belief_z: top-1 of Eq. 9 on z;
- recog_hopfield: top-1 of the belief on the Hopfield-completed z';
- cd / cd_hopfield: Chamfer x1000 of the reconstruction from z / z' against the full
  ground truth (1,024 reconstructed vs 16,384 ground-truth points).
Writes results/encoder/fig7_recognition.csv and fig7_<weights>_<kind>.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from encoder_common import RESULTS, scatter_grid, write_csv

from drake_tactile.objects import TRAINING_OBJECTS
from drake_tactile.shape.data import make_partial, sample_surface, station_shapes
from drake_tactile.shape.evaluate import complete_codes
from drake_tactile.shape.metrics import chamfer_x1000
from drake_tactile.shape.model import ShapeBeliefModel

FRACTIONS = (("full", 1.0), ("half", 0.5), ("eighth", 0.125))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", type=Path, nargs="+", required=True)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    shapes = station_shapes(TRAINING_OBJECTS)
    inputs = [sample_surface(s.mesh, 2048, seed=500 + i) for i, s in enumerate(shapes)]
    gts = [sample_surface(s.mesh, 16384, seed=600 + i) for i, s in enumerate(shapes)]
    refs = [sample_surface(s.mesh, 2048, seed=700 + i) for i, s in enumerate(shapes)]
    rows = []
    for wdir in args.weights:
        model = ShapeBeliefModel.from_pretrained(wdir)
        names = model.memory_names
        tag = wdir.name
        for kind in ("subset", "patch"):
            rng = np.random.default_rng(args.seed)
            grid = []
            for si, s in enumerate(tqdm(shapes, desc=f"{tag}/{kind}")):
                grow = []
                for label, frac in FRACTIONS:
                    n = 1 if frac == 1.0 else args.trials
                    clouds = [make_partial(inputs[si], "full" if frac == 1.0 else kind, frac, rng) for _ in range(n)]
                    z = model.encode_codes(clouds)
                    b, zc, bc = complete_codes(model, z)
                    rec = model.sample_from_codes(z, 1024, seed=1)
                    rec_c = model.sample_from_codes(zc, 1024, seed=1)
                    nn_hits = [int(np.argmin([chamfer_x1000(r, ref) for ref in refs])) == si for r in rec]
                    rows.append({
                        "weights": tag, "object": s.name, "kind": kind, "fraction": label, "trials": n,
                        "points_in": len(clouds[0]),
                        "recog_recon_nn": float(np.mean(nn_hits)),
                        "recog_belief_z": float(np.mean([names[k] == s.name for k in b.argmax(1)])),
                        "recog_hopfield": float(np.mean([names[k] == s.name for k in bc.argmax(1)])),
                        "cd": float(np.mean([chamfer_x1000(r, gts[si]) for r in rec])),
                        "cd_hopfield": float(np.mean([chamfer_x1000(r, gts[si]) for r in rec_c])),
                    })
                    grow += [clouds[0], rec[0]]
                    if label == "eighth":
                        grow.append(rec_c[0])
                grid.append(grow)
            cols = ["full in", "recon", "1/2 in", "recon", "1/8 in", "recon", "recon + Hopfield"]
            scatter_grid(args.out / f"fig7_{tag}_{kind}.png", grid, [s.name for s in shapes], cols,
                         title=f"{tag}: reconstructions from {kind} clouds (Fig. 7 analogue)")
    write_csv(args.out / "fig7_recognition.csv", rows)
    # Summary per weights / kind / fraction.
    summary = []
    for key in sorted({(r["weights"], r["kind"], r["fraction"]) for r in rows}):
        sel = [r for r in rows if (r["weights"], r["kind"], r["fraction"]) == key]
        summary.append({"weights": key[0], "kind": key[1], "fraction": key[2],
                        **{k: float(np.mean([r[k] for r in sel])) for k in
                           ("recog_recon_nn", "recog_belief_z", "recog_hopfield", "cd", "cd_hopfield")}})
    write_csv(args.out / "fig7_summary.csv", summary)
    for r in summary:
        print(r)


if __name__ == "__main__":
    main()
