"""Workspace normalisation and the local projection of a point cloud (paper Fig. 3).

The workspace cube is split into ``C^3`` cells (C = 2 in the paper); every cell gives three
orthogonal binary projections (xy, yz, xz) of ``R x R`` pixels: a pixel is 1 if any point
of the cell projects into it. Feature map ``m = 3 * cell + plane`` with
``cell = ix * C^2 + iy * C + iz`` and ``plane`` in (xy, yz, xz).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from drake_tactile.shape.config import EncoderConfig


class BadPointCloudError(ValueError):
    """A point cloud that cannot be encoded (wrong shape, NaN or infinite values)."""


@dataclass
class PreparedCloud:
    """A cloud mapped to normalised workspace coordinates, with the dropped count."""

    points: np.ndarray  # (N, 3) float32, inside [-1, 1]^3
    n_dropped: int  # points that were outside the workspace cube


def check_points(points: np.ndarray | torch.Tensor, name: str = "points") -> np.ndarray:
    """Returns ``points`` as an (N, 3) float64 array; rejects other shapes and NaN/inf."""
    if isinstance(points, torch.Tensor):
        points = points.detach().cpu().numpy()
    arr = np.asarray(points, dtype=np.float64)
    if arr.size == 0:
        return np.zeros((0, 3))
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise BadPointCloudError(f"{name} must have shape (N, 3), got {arr.shape}")
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise BadPointCloudError(
            f"{name} holds {int(bad.sum())} non-finite point(s) (NaN or inf), first at index {i}: {arr[i].tolist()}"
        )
    return arr


def normalize_points(points: np.ndarray, cfg: EncoderConfig) -> np.ndarray:
    """Object/workspace frame (m) -> normalised cube coordinates (no clipping)."""
    c = np.asarray(cfg.workspace_center)
    return (np.asarray(points, dtype=np.float64) - c) / cfg.workspace_half_extent


def denormalize_points(points: np.ndarray, cfg: EncoderConfig) -> np.ndarray:
    """Normalised cube coordinates -> object/workspace frame (m)."""
    return np.asarray(points, dtype=np.float64) * cfg.workspace_half_extent + np.asarray(cfg.workspace_center)


def prepare_cloud(points: np.ndarray | torch.Tensor, cfg: EncoderConfig) -> PreparedCloud:
    """Validates a cloud in the workspace frame (m), normalises it, drops points outside
    the cube and counts them."""
    arr = check_points(points)
    p = normalize_points(arr, cfg)
    inside = (np.abs(p) <= 1.0).all(axis=1)
    return PreparedCloud(points=p[inside].astype(np.float32), n_dropped=int((~inside).sum()))


def local_projection(
    points: torch.Tensor, mask: torch.Tensor | None = None, cells_per_axis: int = 2, resolution: int = 16
) -> torch.Tensor:
    """Binary local projections of a batch of clouds in normalised coordinates.

    Args:
        points: (B, N, 3) float tensor in [-1, 1]^3 (N may be 0). Points outside the cube
            are ignored.
        mask: optional (B, N) bool tensor; False marks padding.
        cells_per_axis: C; the cube has C^3 cells.
        resolution: R; each projection is R x R.

    Returns:
        (B, 3 C^3, R, R) float tensor of 0/1.
    """
    if points.ndim != 3 or points.shape[-1] != 3:
        raise BadPointCloudError(f"points must have shape (B, N, 3), got {tuple(points.shape)}")
    B, N, _ = points.shape
    C, R = cells_per_axis, resolution
    n_maps = 3 * C**3
    size = n_maps * R * R
    out = torch.zeros(B, size + 1, dtype=points.dtype, device=points.device)
    if N == 0:
        return out[:, :size].view(B, n_maps, R, R)
    valid = (points.abs() <= 1.0).all(dim=-1) & torch.isfinite(points).all(dim=-1)
    if mask is not None:
        valid = valid & mask
    s = (points.clamp(-1.0, 1.0) + 1.0) * (0.5 * C)  # [0, C]
    cell = s.floor().clamp_(0, C - 1)
    pix = ((s - cell) * R).floor().clamp_(0, R - 1).long()
    cell = cell.long()
    cell_id = (cell[..., 0] * C + cell[..., 1]) * C + cell[..., 2]  # (B, N)
    px, py, pz = pix[..., 0], pix[..., 1], pix[..., 2]
    base = cell_id * 3
    rr = R * R
    idx = torch.stack(
        [
            (base + 0) * rr + px * R + py,  # xy
            (base + 1) * rr + py * R + pz,  # yz
            (base + 2) * rr + px * R + pz,  # xz
        ],
        dim=-1,
    )  # (B, N, 3)
    idx = torch.where(valid[..., None], idx, torch.full_like(idx, size))
    out.scatter_(1, idx.reshape(B, -1), 1.0)
    return out[:, :size].view(B, n_maps, R, R)
