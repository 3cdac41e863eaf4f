"""Training and evaluation data: station objects, procedural shape families, mesh folders,
surface sampling and partial clouds as touch gives them.

Every shape is a trimesh in the object frame O of ``drake_tactile.objects`` (footprint
centred on the origin, base on z = 0, sizes about 0.08-0.16 m). Nothing is downloaded.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import trimesh
from scipy.spatial import cKDTree

from drake_tactile.objects import LIBRARY_OBJECTS, load_object_mesh
from drake_tactile.shapes import load_fitted_mesh, mesh_category, mesh_files

__all__ = [
    "CloudSampler",
    "Shape",
    "contact_like",
    "make_partial",
    "mesh_folder_shapes",
    "pad_clouds",
    "random_subset",
    "sample_surface",
    "station_shapes",
    "surface_patch",
]


@dataclass
class Shape:
    """A named mesh with its category (family, library name or sub-folder)."""

    name: str
    category: str
    mesh: trimesh.Trimesh


# ----------------------------------------------------------------------------------------
# Sampling
# ----------------------------------------------------------------------------------------
def sample_surface(mesh: trimesh.Trimesh, n: int, seed: int = 0) -> np.ndarray:
    """``n`` points uniformly (by area) on the mesh surface, (n, 3) float64."""
    if n < 1:
        raise ValueError(f"number of surface samples {n!r} must be >= 1")
    pts, _ = trimesh.sample.sample_surface(mesh, n, seed=seed)
    return np.asarray(pts, dtype=np.float64)


def random_subset(points: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A random subset keeping ``fraction`` of the points (at least one)."""
    if not 0 < fraction <= 1:
        raise ValueError(f"subset fraction {fraction!r} must be in (0, 1]")
    k = max(1, int(round(fraction * len(points))))
    return points[rng.choice(len(points), k, replace=False)]


def surface_patch(points: np.ndarray, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A connected patch: the ``fraction`` of points nearest to a random seed point."""
    if not 0 < fraction <= 1:
        raise ValueError(f"patch fraction {fraction!r} must be in (0, 1]")
    k = max(1, int(round(fraction * len(points))))
    seed = points[rng.integers(len(points))]
    d = np.linalg.norm(points - seed, axis=1)
    return points[np.argpartition(d, k - 1)[:k]]


def contact_like(
    points: np.ndarray, n_contacts: int, rng: np.random.Generator, radius: float = 0.01, per_contact: int = 8
) -> np.ndarray:
    """Sparse contact-like samples: ``n_contacts`` touches, each giving up to
    ``per_contact`` surface points within ``radius`` (m) of a random surface point."""
    if n_contacts < 1:
        raise ValueError(f"n_contacts {n_contacts!r} must be >= 1")
    tree = cKDTree(points)
    out = []
    for c in rng.integers(len(points), size=n_contacts):
        idx = tree.query_ball_point(points[c], radius)
        idx = rng.permutation(idx)[:per_contact]
        out.append(points[idx])
    return np.concatenate(out, axis=0)


def make_partial(points: np.ndarray, kind: str, fraction: float, rng: np.random.Generator) -> np.ndarray:
    """A partial cloud of ``kind`` 'full', 'subset', 'patch' or 'contacts' (fraction ->
    number of contacts = fraction * len / 8)."""
    if kind == "full":
        return points
    if kind == "subset":
        return random_subset(points, fraction, rng)
    if kind == "patch":
        return surface_patch(points, fraction, rng)
    if kind == "contacts":
        return contact_like(points, max(1, int(fraction * len(points) / 8)), rng)
    raise ValueError(f"partial cloud kind {kind!r} must be one of full, subset, patch, contacts")


# ----------------------------------------------------------------------------------------
# Shapes
# ----------------------------------------------------------------------------------------
def station_shapes(names: tuple[str, ...] | list[str] = LIBRARY_OBJECTS) -> list[Shape]:
    """The station objects (the meshes in ``models/objects``) or mesh paths."""
    out = []
    for n in names:
        mesh = load_object_mesh(n)
        label = n if n in LIBRARY_OBJECTS else Path(n).stem
        out.append(Shape(label, label, mesh))
    return out


def mesh_folder_shapes(folder: str | Path, target_size: float | None = 0.14, limit: int | None = None) -> list[Shape]:
    """All meshes (OBJ, STL, PLY, OFF) under ``folder`` (recursively), each fitted into
    frame O (footprint centred, base on z = 0) with its largest extent = ``target_size``
    (m; None keeps each mesh's own size, for meshes already in metres). The category is the name of
    the mesh's parent folder relative to ``folder`` (the file stem for files directly in
    it), so ShapeNet/ModelNet-style ``category/instance.off`` trees work unchanged."""
    folder = Path(folder)
    files = mesh_files(folder)[:limit]
    return [
        Shape(str(p.relative_to(folder).with_suffix("")), mesh_category(p, folder), load_fitted_mesh(p, target_size))
        for p in files
    ]


# ----------------------------------------------------------------------------------------
# Batching
# ----------------------------------------------------------------------------------------
def pad_clouds(clouds: list[np.ndarray]) -> tuple[torch.Tensor, torch.Tensor]:
    """Pads a list of (N_i, 3) arrays -> points (B, N_max, 3) float32, mask (B, N_max) bool."""
    n_max = max([len(c) for c in clouds] + [0])
    pts = torch.zeros(len(clouds), n_max, 3)
    mask = torch.zeros(len(clouds), n_max, dtype=torch.bool)
    for i, c in enumerate(clouds):
        if len(c):
            pts[i, : len(c)] = torch.as_tensor(np.asarray(c, dtype=np.float32))
            mask[i, : len(c)] = True
    return pts, mask


class CloudSampler:
    """Draws training batches of partial clouds from per-shape point pools.

    Args:
        pools: (S, P, 3) normalised surface samples per shape.
        points_per_cloud: points drawn from the pool for one cloud.
        min_fraction: each input keeps a uniform fraction in [min_fraction, 1] of them.
        patch_probability: chance that the input is a connected patch instead of a subset
            (the reconstruction target is always the input itself).
        contact_probability: chance that the input is 1..max_contacts contact-like
            touches (up to 8 pool points within contact_radius, in normalised units).
    """

    def __init__(
        self,
        pools: np.ndarray,
        points_per_cloud: int,
        min_fraction: float,
        patch_probability: float,
        seed: int = 0,
        contact_probability: float = 0.0,
        max_contacts: int = 32,
        contact_radius: float = 0.1,
    ):
        self.pools = pools.astype(np.float32)
        self.contact_probability = contact_probability
        self.max_contacts = max_contacts
        self.contact_radius = contact_radius
        self._trees: dict[int, cKDTree] = {}
        self.n = min(points_per_cloud, pools.shape[1])
        self.min_fraction = min_fraction
        self.patch_probability = patch_probability
        self.rng = np.random.default_rng(seed)

    def batch(self, batch_size: int) -> tuple[torch.Tensor, torch.Tensor, np.ndarray]:
        """-> points (B, n, 3), mask (B, n), shape indices (B,)."""
        rng = self.rng
        S, P, _ = self.pools.shape
        ids = rng.integers(S, size=batch_size)
        clouds = []
        for s in ids:
            pts = self.pools[s, rng.choice(P, self.n, replace=False)]
            frac = rng.uniform(self.min_fraction, 1.0)
            u = rng.random()
            if u >= 1.0 - self.contact_probability:
                tree = self._trees.get(int(s))
                if tree is None:
                    tree = self._trees[int(s)] = cKDTree(self.pools[s])
                centres = self.pools[s, rng.integers(P, size=int(rng.integers(1, self.max_contacts + 1)))]
                idx = [rng.permutation(i)[:8] for i in tree.query_ball_point(centres, self.contact_radius)]
                clouds.append(self.pools[s, np.concatenate(idx).astype(int)])
                continue
            if u < self.patch_probability:
                pts = surface_patch(pts, max(frac, 0.1), rng)
            elif frac < 1.0:
                pts = random_subset(pts, frac, rng)
            clouds.append(pts)
        pts, mask = pad_clouds(clouds)
        return pts, mask, ids
