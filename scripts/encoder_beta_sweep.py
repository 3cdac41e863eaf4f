"""Recognition and belief sharpness over the Hopfield inverse temperature beta.

    .venv/bin/python scripts/encoder_beta_sweep.py --weights models/encoder/station

For each beta (and 'dot' / 'cosine' similarity), top-1 recognition of the five training
objects from random 1/8 subsets and from 1/8 connected patches (belief on z and on the
Hopfield-completed z'), the mean belief of the true object, and the Hopfield steps taken.
The automatic beta of the weights (``hopfield.auto_beta``) is marked. Writes
docs/results/encoder-beta-sweep/beta_sweep.csv and beta_sweep.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from drake_tactile.shape.data import make_partial, sample_surface, station_shapes
from drake_tactile.shape.experiments import write_csv
from drake_tactile.shape.hopfield import HopfieldMemory, auto_beta
from drake_tactile.shape.model import ShapeBeliefModel

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "encoder-beta-sweep"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", type=Path, default=Path("models/encoder/station"))
    ap.add_argument("--trials", type=int, default=40)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    model = ShapeBeliefModel.from_pretrained(args.weights)
    names = model.memory_names
    shapes = station_shapes(names)
    rng = np.random.default_rng(0)
    queries = {}
    for kind in ("subset", "patch"):
        clouds, labels = [], []
        for i, s in enumerate(shapes):
            full = sample_surface(s.mesh, 2048, seed=1100 + i)
            clouds += [make_partial(full, kind, 1 / 8, rng) for _ in range(args.trials)]
            labels += [i] * args.trials
        queries[kind] = (torch.as_tensor(model.encode_codes(clouds)), np.array(labels))
    Z = model.memory.patterns
    rows = []
    for sim in ("cosine", "dot"):
        try:
            auto = auto_beta(Z, sim, model.cfg.hopfield_retrieval_error)
            centre = auto
        except ValueError as e:
            # Raw dot products: a pattern with a small norm is out-scored by a larger one
            # even as its own query, so no beta makes every pattern a fixed point.
            print(f"{sim}: {e}")
            auto = None
            centre = auto_beta(Z, "cosine", model.cfg.hopfield_retrieval_error) / float((Z * Z).sum(1).mean())
        betas = sorted(set([float(b) for b in np.geomspace(centre / 30, centre * 30, 13)] + [centre]))
        for beta in betas:
            mem = HopfieldMemory(
                Z, beta=beta, similarity=sim, max_iter=model.cfg.hopfield_max_iter, tol=model.cfg.hopfield_tol
            )
            row = {
                "similarity": sim,
                "beta": beta,
                "is_auto": beta == auto,
                "beta_over_centre": beta / centre,
                # a stored pattern as the query: is the retrieved code nearest (L2) to itself?
                "stored_retrieved": float(
                    torch.cdist(mem.retrieve(Z)[0], Z).argmin(1).eq(torch.arange(len(Z))).float().mean()
                ),
            }
            for kind, (z, lab) in queries.items():
                b = mem.belief(z)
                zc, steps = mem.retrieve(z)
                bc = mem.belief(zc)
                row[f"{kind}_recog_z"] = float((b.argmax(1).numpy() == lab).mean())
                row[f"{kind}_recog_hopfield"] = float((bc.argmax(1).numpy() == lab).mean())
                row[f"{kind}_true_belief_z"] = float(b[np.arange(len(lab)), lab].mean())
                row[f"{kind}_steps"] = steps
            rows.append(row)
    write_csv(args.out / "beta_sweep.csv", rows)

    from drake_tactile.figures import save_figure, subplots

    fig, axes = subplots(1, 2, figsize=(9, 3.4))
    for ax, sim in zip(axes, ("cosine", "dot")):
        sel = [r for r in rows if r["similarity"] == sim]
        x = [r["beta"] for r in sel]
        for key, style in (
            ("subset_recog_hopfield", "-o"),
            ("patch_recog_hopfield", "-s"),
            ("subset_true_belief_z", "--"),
            ("patch_true_belief_z", ":"),
        ):
            ax.plot(x, [r[key] for r in sel], style, ms=3, label=key)
        if any(r["is_auto"] for r in sel):
            ax.axvline(next(r["beta"] for r in sel if r["is_auto"]), color="k", lw=0.8)
        ax.plot(x, [r["stored_retrieved"] for r in sel], "-.", label="stored patterns retrieved")
        ax.set_xscale("log")
        ax.set_xlabel(f"beta ({sim}); vertical line: automatic")
        ax.set_ylim(0, 1.02)
    axes[0].legend(fontsize=6)
    fig.suptitle("Hopfield beta: recognition from 1/8 clouds of the five training objects", fontsize=9)
    save_figure(fig, args.out / "beta_sweep.png", dpi=110)
    for r in rows:
        print({k: (round(v, 3) if isinstance(v, float) else v) for k, v in r.items()})


if __name__ == "__main__":
    main()
