"""Recognition from sparse contact-like clouds, as the station's touches give them
(a Fig. 11 analogue: the belief in the true object against the number of touches).

    .venv/bin/python scripts/encoder_contacts.py --weights models/encoder/station models/encoder/station_contacts

Each touch contributes up to 8 surface points within 1 cm of a random surface point
(``data.contact_like``); 20 random clouds per object and touch count. Writes
docs/results/encoder-contacts/contacts.csv and contacts.png.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

from drake_tactile.shape.data import contact_like, sample_surface, station_shapes
from drake_tactile.shape.experiments import write_csv
from drake_tactile.shape.model import ShapeBeliefModel

TOUCHES = (0, 1, 2, 4, 8, 16, 32)

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "encoder-contacts"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", type=Path, nargs="+", required=True)
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--out", type=Path, default=RESULTS)
    args = ap.parse_args()
    torch.set_num_threads(1)
    rows = []
    for w in args.weights:
        m = ShapeBeliefModel.from_pretrained(w)
        shapes = station_shapes(m.memory_names)
        fulls = [sample_surface(s.mesh, 4096, seed=1200 + i) for i, s in enumerate(shapes)]
        rng = np.random.default_rng(0)
        for n in TOUCHES:
            hits, hits_c, bel, npts = [], [], [], []
            for i in range(len(shapes)):
                for _ in range(args.trials):
                    c = contact_like(fulls[i], n, rng) if n else np.zeros((0, 3))
                    o = m.encode(c)
                    hits.append(int(np.argmax(o.belief)) == i)
                    hits_c.append(int(np.argmax(o.belief_completed)) == i)
                    bel.append(o.belief[i])
                    npts.append(len(c))
            rows.append(
                {
                    "weights": w.name,
                    "touches": n,
                    "mean_points": float(np.mean(npts)),
                    "recog_belief_z": float(np.mean(hits)),
                    "recog_hopfield": float(np.mean(hits_c)),
                    "true_belief_z": float(np.mean(bel)),
                }
            )
            print(rows[-1])
    write_csv(args.out / "contacts.csv", rows)

    from drake_tactile.figures import save_figure, subplots

    fig, ax = subplots(figsize=(5, 3.2))
    for w in args.weights:
        sel = [r for r in rows if r["weights"] == w.name]
        x = [max(r["touches"], 0.5) for r in sel]
        ax.plot(x, [r["true_belief_z"] for r in sel], "-o", ms=3, label=f"{w.name}: belief of the true object")
        ax.plot(x, [r["recog_hopfield"] for r in sel], "--s", ms=3, label=f"{w.name}: top-1 after Hopfield")
    ax.set_xscale("log")
    ax.set_xlabel("touches (0 plotted at 0.5)")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=6)
    ax.set_title("Recognition of the five training objects from touches", fontsize=9)
    save_figure(fig, args.out / "contacts.png", dpi=110)


if __name__ == "__main__":
    main()
