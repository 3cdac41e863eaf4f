"""How well an encoder's belief recognises the objects of its memory: over the Hopfield
inverse temperature beta (``beta_sweep``) and from a few touches (``touch_recognition``).

Both are studies of the station encoder for the report (``drake-tactile reproduce
encoder-recognition``); every cloud is seeded, so the same weights give the same numbers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from drake_tactile.shape.data import contact_like, make_partial, sample_surface, station_shapes
from drake_tactile.shape.evaluate import INPUT_POINTS
from drake_tactile.shape.experiments import write_csv
from drake_tactile.shape.hopfield import HopfieldMemory, auto_beta
from drake_tactile.shape.model import ShapeBeliefModel

TOUCHES: tuple[int, ...] = (0, 1, 2, 4, 8, 16, 32)
"""The touch counts of ``touch_recognition``."""


def beta_sweep(weights: str | Path, out: str | Path, trials: int = 40) -> Path:
    """Recognition and belief sharpness over beta, for cosine and raw dot-product similarity.

    For each beta (13 on a log grid over 1/30..30 times the automatic beta, plus the
    automatic one, ``hopfield.auto_beta``): whether each stored pattern retrieves itself,
    top-1 recognition of the memory's objects from ``trials`` random 1/8 subsets and 1/8
    connected patches each (belief on z and on the Hopfield-completed z'), the mean belief
    of the true object and the Hopfield steps. Writes ``out/beta_sweep.csv`` and
    ``beta_sweep.png``; returns the CSV's path."""
    if trials < 1:
        raise ValueError(f"trials {trials!r} must be >= 1")
    out = Path(out)
    model = ShapeBeliefModel.from_pretrained(weights)
    shapes = station_shapes(model.memory_names)
    rng = np.random.default_rng(0)
    queries = {}
    for kind in ("subset", "patch"):
        clouds, labels = [], []
        for i, s in enumerate(shapes):
            full = sample_surface(s.mesh, INPUT_POINTS, seed=1100 + i)
            clouds += [make_partial(full, kind, 1 / 8, rng) for _ in range(trials)]
            labels += [i] * trials
        queries[kind] = (torch.as_tensor(model.encode_codes(clouds)), np.array(labels))
    Z = model.memory.patterns
    rows = []
    for sim in ("cosine", "dot"):
        try:
            auto = auto_beta(Z, sim, model.cfg.hopfield_retrieval_error)
            centre = auto
        except ValueError:
            # Raw dot products: a pattern with a small norm is out-scored by a larger one
            # even as its own query, so no beta makes every pattern a fixed point.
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
    csv = write_csv(out / "beta_sweep.csv", rows)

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
    save_figure(fig, out / "beta_sweep.png", dpi=110)
    return csv


def touch_recognition(weights: Sequence[str | Path], out: str | Path, trials: int = 20) -> Path:
    """Recognition from sparse contact-like clouds, as the station's touches give them (a
    Fig. 11 analogue on the encoder alone): for each of ``TOUCHES``, ``trials`` clouds per
    memory object, each touch up to 8 surface points within 1 cm of a random surface point
    (``data.contact_like``); top-1 of the belief on z and on z', and the mean belief of the
    true object. Each weights folder is a row group named by the folder. Writes
    ``out/contacts.csv`` and ``contacts.png``; returns the CSV's path."""
    if trials < 1:
        raise ValueError(f"trials {trials!r} must be >= 1")
    out = Path(out)
    weights = [Path(w) for w in weights]
    rows = []
    for w in weights:
        m = ShapeBeliefModel.from_pretrained(w)
        shapes = station_shapes(m.memory_names)
        fulls = [sample_surface(s.mesh, 4096, seed=1200 + i) for i, s in enumerate(shapes)]
        rng = np.random.default_rng(0)
        for n in TOUCHES:
            hits, hits_c, bel, npts = [], [], [], []
            for i in range(len(shapes)):
                for _ in range(trials):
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
    csv = write_csv(out / "contacts.csv", rows)

    from drake_tactile.figures import save_figure, subplots

    fig, ax = subplots(figsize=(5, 3.2))
    for w in weights:
        sel = [r for r in rows if r["weights"] == w.name]
        x = [max(r["touches"], 0.5) for r in sel]
        ax.plot(x, [r["true_belief_z"] for r in sel], "-o", ms=3, label=f"{w.name}: belief of the true object")
        ax.plot(x, [r["recog_hopfield"] for r in sel], "--s", ms=3, label=f"{w.name}: top-1 after Hopfield")
    ax.set_xscale("log")
    ax.set_xlabel("touches (0 plotted at 0.5)")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=6)
    ax.set_title("Recognition of the five training objects from touches", fontsize=9)
    save_figure(fig, out / "contacts.png", dpi=110)
    return csv
