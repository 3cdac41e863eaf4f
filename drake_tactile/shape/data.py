"""Training and evaluation data: station objects, procedural shape families, mesh folders,
surface sampling and partial clouds as touch gives them.

Every shape is a trimesh in the object frame O of ``drake_tactile.objects`` (footprint
centred on the origin, base on z = 0, sizes about 0.08-0.16 m). Nothing is downloaded.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
import trimesh
from scipy.spatial import cKDTree

from drake_tactile.objects import MESH_SUFFIXES, LIBRARY_OBJECTS, fit_user_mesh, load_mesh_file, load_object_mesh

FAMILIES: tuple[str, ...] = (
    "box", "sphere", "cylinder", "cone", "bell", "screw", "tetrahedron", "diamond", "torus", "capsule",
    "composition",
)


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


def contact_like(points: np.ndarray, n_contacts: int, rng: np.random.Generator, radius: float = 0.01,
                 per_contact: int = 8) -> np.ndarray:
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
    if not folder.is_dir():
        raise FileNotFoundError(f"mesh folder {str(folder)!r} does not exist")
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise ValueError(f"mesh folder {str(folder)!r} holds no {', '.join(MESH_SUFFIXES)} files")
    if limit is not None:
        files = files[:limit]
    out = []
    for p in files:
        rel = p.relative_to(folder)
        category = rel.parts[0] if len(rel.parts) > 1 else p.stem
        mesh = fit_user_mesh(load_mesh_file(p), target_size=target_size)  # scale None: size kept
        out.append(Shape(str(rel.with_suffix("")), category, mesh))
    return out


def _place(mesh: trimesh.Trimesh, rng: np.random.Generator, size_range=(0.08, 0.16), yaw: bool = True) -> trimesh.Trimesh:
    if yaw:
        mesh.apply_transform(trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * math.pi), (0, 0, 1)))
    return fit_user_mesh(mesh, target_size=float(rng.uniform(*size_range)))


def _revolve(profile: np.ndarray, sections: int = 40) -> trimesh.Trimesh:
    m = trimesh.creation.revolve(profile, sections=sections)
    m.merge_vertices()
    m.fix_normals()
    return m


def make_family_shape(family: str, rng: np.random.Generator) -> trimesh.Trimesh:
    """One random member of a procedural shape family (random size and proportions)."""
    u = rng.uniform
    if family == "box":
        m = trimesh.creation.box(extents=u(0.4, 1.0, size=3))
    elif family == "sphere":
        m = trimesh.creation.icosphere(subdivisions=3, radius=1.0)
        m.apply_scale(np.array([1.0, u(0.7, 1.0), u(0.7, 1.0)]))
    elif family == "cylinder":
        m = trimesh.creation.cylinder(radius=u(0.2, 0.6), height=u(0.5, 1.4), sections=40)
    elif family == "cone":
        m = _revolve(np.array([[0, 0], [u(0.3, 0.7), 0], [0, u(0.6, 1.4)]]))
    elif family == "bell":
        h = u(0.8, 1.2)
        z = np.linspace(0, h, 20)
        r0, r1 = u(0.25, 0.4), u(0.15, 0.35)
        r = r0 + r1 * np.exp(-z / (u(0.1, 0.3) * h))
        t = np.linspace(0, np.pi / 2, 7)[1:]
        crown = np.column_stack([r[-1] * np.cos(t), h + u(0.1, 0.3) * np.sin(t)])
        prof = np.vstack([[0, 0], np.column_stack([r, z]), crown, [0, crown[-1, 1]]])
        m = _revolve(prof)
    elif family == "screw":
        # Ridged shaft (rings) with a round head.
        r_core, depth, head_r = u(0.15, 0.25), u(0.03, 0.06), u(0.3, 0.4)
        shaft, pitch = u(0.7, 1.0), u(0.08, 0.14)
        z = np.linspace(0, shaft, 80)
        phase = (z / pitch) % 1.0
        r = r_core + depth * (1 - 2 * np.abs(phase - 0.5))
        hh = u(0.15, 0.25)
        prof = np.vstack([[0, 0], np.column_stack([r, z]), [head_r, shaft], [head_r, shaft + hh], [0, shaft + hh]])
        m = _revolve(prof, sections=32)
    elif family == "tetrahedron":
        base = [(math.cos(t), math.sin(t), 0.0) for t in (0, 2 * math.pi / 3, 4 * math.pi / 3)]
        v = np.array(base + [(u(-0.2, 0.2), u(-0.2, 0.2), u(0.8, 1.6))]) * np.array([1, u(0.7, 1.0), 1])
        m = trimesh.Trimesh(v, [(0, 2, 1), (0, 1, 3), (1, 2, 3), (2, 0, 3)])
        m.fix_normals()
    elif family == "diamond":
        rg, hp, hc = u(0.4, 0.6), u(0.4, 0.8), u(0.1, 0.3)
        prof = np.array([[0, 0], [rg, hp], [rg, hp + 0.05], [rg * u(0.5, 0.7), hp + 0.05 + hc], [0, hp + 0.05 + hc]])
        m = _revolve(prof, sections=int(rng.integers(6, 12)))
    elif family == "torus":
        R = u(0.4, 0.6)
        m = trimesh.creation.torus(major_radius=R, minor_radius=R * u(0.25, 0.5))
        if rng.random() < 0.5:  # standing up
            m.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (1, 0, 0)))
    elif family == "capsule":
        m = trimesh.creation.capsule(height=u(0.3, 1.0), radius=u(0.2, 0.4), count=[24, 24])
        if rng.random() < 0.5:  # lying down
            m.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (1, 0, 0)))
    elif family == "composition":
        # A box base with a cylinder or sphere on top (surfaces concatenated).
        a = trimesh.creation.box(extents=(u(0.5, 1.0), u(0.5, 1.0), u(0.2, 0.5)))
        a.apply_translation((0, 0, a.extents[2] / 2))
        if rng.random() < 0.5:
            b = trimesh.creation.cylinder(radius=u(0.15, 0.3), height=u(0.3, 0.8), sections=32)
            b.apply_translation((0, 0, a.extents[2] + b.extents[2] / 2))
        else:
            r = u(0.2, 0.35)
            b = trimesh.creation.icosphere(subdivisions=2, radius=r)
            b.apply_translation((0, 0, a.extents[2] + r))
        m = trimesh.util.concatenate([a, b])
    else:
        raise ValueError(f"shape family {family!r} must be one of {', '.join(FAMILIES)}")
    return _place(m, rng)


def procedural_shapes(n: int, seed: int = 0, families: tuple[str, ...] = FAMILIES) -> list[Shape]:
    """``n`` random shapes cycling through ``families`` (deterministic given ``seed``)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        fam = families[i % len(families)]
        out.append(Shape(f"{fam}_{i:04d}", fam, make_family_shape(fam, rng)))
    return out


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

    def __init__(self, pools: np.ndarray, points_per_cloud: int, min_fraction: float,
                 patch_probability: float, seed: int = 0, contact_probability: float = 0.0,
                 max_contacts: int = 32, contact_radius: float = 0.1):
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
