"""Evaluation of a Shape-Belief Encoder: reconstruction (Chamfer, F-score) from full and
partial clouds, with and without Hopfield completion, and recognition by the belief."""

from __future__ import annotations

import numpy as np
import torch
from tqdm.auto import tqdm

from drake_tactile.shape.data import Shape, make_partial, sample_surface
from drake_tactile.shape.metrics import chamfer_and_fscore
from drake_tactile.shape.model import ShapeBeliefModel

# The evaluation protocol of every encoder table.
FRACTIONS = {"full": 1.0, "half": 0.5, "eighth": 0.125}
"""Partial-cloud fractions (the Fig. 7 analogue and ``evaluate_encoder``)."""
INPUT_POINTS = 2048
"""Points of a full input cloud (and of the reconstructions ``evaluate_encoder`` scores)."""
PRED_POINTS = 1024
"""Points every model outputs in the decoder tables (Table I/II analogue, corpus table)."""
GT_POINTS = 16384
"""Points of the ground truth that reconstructions are compared with."""


@torch.inference_mode()
def complete_codes(model: ShapeBeliefModel, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Hopfield completion of a batch of codes -> (belief on z, z', belief on z')."""
    if model.memory is None:
        raise RuntimeError("model has no Hopfield memory")
    zt = torch.as_tensor(z, dtype=torch.float32)
    b = model.memory.belief(zt)
    zc, _ = model.memory.retrieve(zt)
    return b.numpy(), zc.numpy(), model.memory.belief(zc).numpy()


def evaluate_model(
    model: ShapeBeliefModel,
    shapes: list[Shape],
    n_points: int = INPUT_POINTS,
    trials: int = 10,
    seed: int = 0,
    kind: str = "subset",
    progress: bool = True,
    gt_points: int = GT_POINTS,
    truncate: float | None = None,
    in_plane: bool | None = None,
) -> dict:
    """Per-shape and mean metrics.

    For every shape: the input cloud is ``n_points`` surface samples; partial inputs keep
    1, 1/2 and 1/8 of them (``kind`` 'subset' or 'patch'; ``trials`` draws each); every
    input is reconstructed with ``n_points`` GMM samples from z (no completion) and from
    the Hopfield-completed z', and compared with a ground truth of ``gt_points`` other
    surface samples. ``cd_oracle`` / ``f_oracle`` compare an independent true surface
    sample of ``n_points`` with the same ground truth: the floor that sampling sets.
    ``truncate``: GMM sampling truncation in standard deviations, ``in_plane``: each point
    in its component's principal plane (None: the config's ``sample_truncation`` and
    ``sample_in_plane``).
    Recognition counts top-1 of the belief (Eq. 9 on z, and on z') for shapes whose
    name (or, failing that, category) is in the memory.

    Returns a dict with ``rows`` (one per shape) and ``summary``.
    """
    rng = np.random.default_rng(seed)
    names = model.memory_names
    rows = []
    for i, s in enumerate(tqdm(shapes, desc="eval-encoder", disable=not progress)):
        inp = sample_surface(s.mesh, n_points, seed=10_000 + seed * 100 + i)
        gt = sample_surface(s.mesh, gt_points, seed=20_000 + seed * 100 + i)
        oracle = sample_surface(s.mesh, n_points, seed=30_000 + seed * 100 + i)
        label_name = s.name if s.name in names else s.category  # by name, else by category
        row: dict = {"name": s.name, "category": s.category, "in_memory": label_name in names}
        row["cd_oracle"], row["f_oracle"] = chamfer_and_fscore(oracle, gt)
        for label, frac in FRACTIONS.items():
            n_trials = 1 if frac == 1.0 else trials
            clouds = [make_partial(inp, "full" if frac == 1.0 else kind, frac, rng) for _ in range(n_trials)]
            z = model.encode_codes(clouds)
            refined = model.refine_codes(clouds, z, seed=seed)  # the weights' refine_steps (0: z itself)
            recs = {"": model.sample_from_codes(refined, n_points, seed=seed, truncate=truncate, in_plane=in_plane)}
            if model.memory is not None:
                b, zc, bc = complete_codes(model, z)
                recs["_hopfield"] = model.sample_from_codes(
                    zc, n_points, seed=seed, truncate=truncate, in_plane=in_plane
                )
                top = [names[k] for k in b.argmax(1)]
                top_c = [names[k] for k in bc.argmax(1)]
                row[f"top1_{label}"] = top_c[0] if n_trials == 1 else max(set(top_c), key=top_c.count)
                if row["in_memory"]:
                    row[f"recog_{label}"] = float(np.mean([t == label_name for t in top]))
                    row[f"recog_{label}_hopfield"] = float(np.mean([t == label_name for t in top_c]))
            for suffix, rec in recs.items():
                m = [chamfer_and_fscore(r, gt) for r in rec]
                row[f"cd_{label}{suffix}"] = float(np.mean([a for a, _ in m]))
                row[f"f_{label}{suffix}"] = float(np.mean([b for _, b in m]))
        rows.append(row)
    summary: dict = {
        "truncate": model.cfg.sample_truncation if truncate is None else truncate,
        "in_plane": model.cfg.sample_in_plane if in_plane is None else in_plane,
        "refine_steps": model.cfg.refine_steps,
        "n_shapes": len(rows),
        "n_points": n_points,
        "gt_points": gt_points,
        "trials": trials,
        "partial_kind": kind,
    }
    keys = sorted({k for r in rows for k in r if k.startswith(("cd_", "f_", "recog_"))})
    for k in keys:
        vals = [r[k] for r in rows if k in r]
        summary[k] = float(np.mean(vals)) if vals else None
    return {"rows": rows, "summary": summary}


def format_table(result: dict) -> str:
    """A plain-text table of an ``evaluate_model`` result."""
    cols = [
        "cd_oracle",
        "cd_full",
        "f_full",
        "cd_eighth",
        "cd_eighth_hopfield",
        "recog_eighth",
        "recog_eighth_hopfield",
        "top1_eighth",
    ]
    lines = [f"{'shape':24s} " + " ".join(f"{c:>22s}" for c in cols)]
    for r in result["rows"]:
        cells = []
        for c in cols:
            v = r.get(c, "")
            cells.append(f"{v:22.4f}" if isinstance(v, float) else f"{str(v):>22s}")
        lines.append(f"{r['name'][:24]:24s} " + " ".join(cells))
    s = result["summary"]
    lines.append("mean: " + ", ".join(f"{k}={v:.4f}" for k, v in s.items() if isinstance(v, float)))
    lines.append(
        f"(Chamfer: squared-L2 x1000, F-score@0.01, unit-sphere normalised by the ground truth, "
        f"{s['n_points']} reconstructed vs {s['gt_points']} ground-truth points)"
    )
    return "\n".join(lines)
