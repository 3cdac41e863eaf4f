"""Surface coverage: how much of an object's surface the contact points reached.

The contact-point count (the paper's Table III measure) grows with the object's size and
with the cloud's merge spacing; coverage does not. It is the fraction of the object's
surface that lies within ``COVERAGE_RADIUS`` (5 mm) of some contact point, estimated on
``COVERAGE_SAMPLES`` points sampled uniformly by area with a fixed seed, so two policies
on one object are judged on the same samples (AcTExplore reports surface coverage too).
"""

from __future__ import annotations

import numpy as np
import trimesh
from scipy.spatial import cKDTree

COVERAGE_RADIUS = 0.005
"""A surface sample is covered when a contact point lies within this distance (m)."""
COVERAGE_SAMPLES = 20_000
"""Surface samples per object (uniform by area)."""
COVERAGE_SEED = 0
"""Seed of the surface samples: the same samples for every policy and trial."""


class SurfaceCoverage:
    """The coverage of one object placed at ``p_WO``: its surface samples are drawn once,
    then any number of contact clouds are scored against them (a replay scores one per
    step). See ``surface_coverage`` for the arguments."""

    def __init__(
        self,
        mesh_O: trimesh.Trimesh,
        p_WO: np.ndarray | None = None,
        radius: float = COVERAGE_RADIUS,
        n_samples: int = COVERAGE_SAMPLES,
        seed: int = COVERAGE_SEED,
    ):
        if not radius > 0:
            raise ValueError(f"coverage radius {radius!r} must be > 0 (m)")
        if int(n_samples) != n_samples or n_samples < 1:
            raise ValueError(f"n_samples = {n_samples!r} must be an integer >= 1")
        self.radius = float(radius)
        self._p_WO = None if p_WO is None else np.asarray(p_WO, dtype=float).reshape(1, 3)
        self._samples_O, _ = trimesh.sample.sample_surface(mesh_O, int(n_samples), seed=seed)

    def __call__(self, points_W: np.ndarray) -> float:
        """The share of the surface samples with a point of ``points_W`` ((N, 3) or Drake's
        (3, N)) within ``radius``; 0 for no points."""
        points = np.asarray(points_W, dtype=float)
        if points.ndim == 2 and points.shape[0] == 3 and points.shape[1] != 3:
            points = points.T  # Drake's 3 x N layout
        points = points.reshape(-1, 3)
        points = points[np.all(np.isfinite(points), axis=1)]
        if len(points) == 0:
            return 0.0
        if self._p_WO is not None:
            points = points - self._p_WO
        distances, _ = cKDTree(points).query(self._samples_O, k=1, distance_upper_bound=self.radius)
        return float(np.mean(np.isfinite(distances)))


def surface_coverage(
    mesh_O: trimesh.Trimesh,
    points_W: np.ndarray,
    p_WO: np.ndarray | None = None,
    radius: float = COVERAGE_RADIUS,
    n_samples: int = COVERAGE_SAMPLES,
    seed: int = COVERAGE_SEED,
) -> float:
    """The fraction of ``mesh_O``'s surface within ``radius`` (m) of a contact point.

    Args:
      mesh_O: the object's surface in its frame O (as placed by the station).
      points_W: contact points in the world frame, shape (N, 3) or (3, N) (a Drake
        ``PointCloud.xyzs()``); none gives 0.
      p_WO: where frame O sits in the world (the station's ``object_position``; objects are
        not rotated); None: the points are already in frame O.
      radius, n_samples, seed: the covering distance and the surface samples.

    Returns a value in [0, 1]: the share of ``n_samples`` area-uniform surface samples
    (fixed ``seed``) that have a contact point within ``radius``.
    """
    return SurfaceCoverage(mesh_O, p_WO, radius, n_samples, seed)(points_W)
