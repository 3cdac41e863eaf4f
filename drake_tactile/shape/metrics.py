"""Reconstruction metrics: Chamfer distance (as PCN/PoinTr report the L2 variant) and F-score.

Both clouds are normalised to the unit sphere with the *ground truth's* centroid and
radius (the same similarity transform for both, so scale errors of the prediction count).

- Chamfer distance: squared Euclidean nearest-neighbour distances, the mean over each
  direction, the two means added; reported x1000 (``chamfer_x1000``).
- F-score at threshold tau = 0.01 (Tatarchenko et al. 2019): precision = fraction of
  predicted points within tau (unsquared distance) of the ground truth, recall = fraction
  of ground-truth points within tau of the prediction, F = 2PR / (P + R).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def unit_sphere_transform(gt: np.ndarray) -> tuple[np.ndarray, float]:
    """Centroid and radius (max distance from the centroid) of the ground truth."""
    gt = np.asarray(gt, dtype=np.float64)
    if len(gt) == 0:
        raise ValueError("ground-truth cloud is empty")
    c = gt.mean(axis=0)
    r = float(np.linalg.norm(gt - c, axis=1).max())
    return c, (r if r > 0 else 1.0)


def _nn_dists(pred: np.ndarray, gt: np.ndarray, normalize: bool) -> tuple[np.ndarray, np.ndarray]:
    pred = np.asarray(pred, dtype=np.float64)
    gt = np.asarray(gt, dtype=np.float64)
    if len(pred) == 0 or len(gt) == 0:
        raise ValueError(f"Chamfer/F-score need non-empty clouds (pred {len(pred)}, gt {len(gt)} points)")
    if normalize:
        c, r = unit_sphere_transform(gt)
        pred, gt = (pred - c) / r, (gt - c) / r
    d_pg, _ = cKDTree(gt).query(pred)
    d_gp, _ = cKDTree(pred).query(gt)
    return d_pg, d_gp


def chamfer_x1000(pred: np.ndarray, gt: np.ndarray, normalize: bool = True) -> float:
    """L2 Chamfer distance x1000 (squared NN distances, mean each way, summed)."""
    d_pg, d_gp = _nn_dists(pred, gt, normalize)
    return 1000.0 * float(np.mean(d_pg**2) + np.mean(d_gp**2))


def fscore(pred: np.ndarray, gt: np.ndarray, threshold: float = 0.01, normalize: bool = True) -> float:
    """F-score at ``threshold`` (unsquared distance, unit-sphere units by default)."""
    d_pg, d_gp = _nn_dists(pred, gt, normalize)
    p = float(np.mean(d_pg < threshold))
    r = float(np.mean(d_gp < threshold))
    return 0.0 if p + r == 0 else 2 * p * r / (p + r)


def chamfer_and_fscore(pred: np.ndarray, gt: np.ndarray, threshold: float = 0.01) -> tuple[float, float]:
    """(chamfer_x1000, fscore) with one pair of KD-tree queries."""
    d_pg, d_gp = _nn_dists(pred, gt, True)
    cd = 1000.0 * float(np.mean(d_pg**2) + np.mean(d_gp**2))
    p, r = float(np.mean(d_pg < threshold)), float(np.mean(d_gp < threshold))
    return cd, (0.0 if p + r == 0 else 2 * p * r / (p + r))
