"""Shape corpora: procedural train / val / test splits, or any folder of meshes.

Shape ``i`` of a procedural split is generated on demand from ``(seed, split, i)`` alone
(its own ``numpy`` generator), so asking for test shape 37 generates nothing else, and the
splits are disjoint because their generators are. Families cycle through the split
(``family = families[i % len(families)]``). Every procedural shape is a single watertight
solid with consistent winding, positive volume, at most ``MAX_FACES`` triangles (it becomes
Drake rigid-hydroelastic collision geometry) and a largest extent in ``size_range``; a
member that fails these checks is drawn again from the next sub-seed (deterministically).

All meshes are in the object frame O of ``drake_tactile.objects`` (footprint centred on the
origin, base on z = 0, metres).
"""

from __future__ import annotations

import functools
import math
import re
from collections import OrderedDict
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from drake_tactile.objects import MESH_SUFFIXES, fit_user_mesh, load_mesh_file
from drake_tactile.shapes.families import (
    ALL_FAMILIES,
    CLASSIC_FAMILIES,
    check_family,
    family_mesh,
    make_family_shape,
)

SPLITS: tuple[str, ...] = ("train", "val", "test")
FOLDER_SPLIT = "all"  # the one split of a mesh folder without train/val/test sub-folders
DEFAULT_SIZES: dict[str, int] = {"train": 4000, "val": 200, "test": 500}
DEFAULT_SIZE_RANGE: tuple[float, float] = (0.05, 0.15)  # largest extent (m)
MAX_FACES = 6000
MIN_THICKNESS = 0.012  # m: the smallest extent a procedural shape may have
MAX_ATTEMPTS = 32
_SALT = 0x5A4E  # keeps the corpus generators apart from other seeded uses of the same seed
_CACHE_SIZE = 32


@dataclass(frozen=True, eq=False)
class CorpusShape:
    """One shape of a corpus.

    Attributes:
        name: unique within its corpus and file-system safe, e.g. ``test_0003_superquadric``.
        family: the procedural family, or for a mesh folder the file's sub-folder (its stem
            for files directly in the folder).
        mesh: watertight (for procedural shapes) triangle mesh in frame O, metres.
        source: the mesh file of a folder shape, else None.

    A split caches its recent shapes: copy ``mesh`` before changing it in place.
    """

    name: str
    family: str
    mesh: trimesh.Trimesh
    source: Path | None = None

    @property
    def category(self) -> str:
        """The family, under the name the encoder's data uses (``drake_tactile.shape.data.Shape``)."""
        return self.family

    def write(self, directory: str | Path) -> Path:
        """Writes ``<directory>/<name>.obj`` (created if needed) and returns its path."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        path = directory / f"{self.name}.obj"
        self.mesh.export(path, include_normals=False)
        return path


# ----------------------------------------------------------------------------------------
# Procedural shapes
# ----------------------------------------------------------------------------------------
def solid_problem(mesh: trimesh.Trimesh, size_range: tuple[float, float] = DEFAULT_SIZE_RANGE) -> str | None:
    """Why ``mesh`` is not an acceptable corpus solid (None if it is)."""
    if not mesh.is_watertight:
        return "not watertight"
    if not mesh.is_winding_consistent:
        return "inconsistent winding"
    if not mesh.volume > 0:
        return f"volume {mesh.volume:.3g} is not positive"
    if mesh.body_count != 1:
        return f"{mesh.body_count} separate bodies"
    if len(mesh.faces) > MAX_FACES:
        return f"{len(mesh.faces)} faces > {MAX_FACES}"
    lo, hi = size_range
    if not lo - 1e-9 <= mesh.extents.max() <= hi + 1e-9:
        return f"largest extent {mesh.extents.max():.3f} m outside [{lo}, {hi}]"
    if mesh.extents.min() < max(MIN_THICKNESS, 0.12 * mesh.extents.max()):
        return f"too thin ({mesh.extents.min() * 1000:.1f} mm)"
    lo_b = mesh.bounds[0]
    if abs(lo_b[2]) > 1e-9 or abs(mesh.bounds[:, :2].mean(axis=0)).max() > 1e-9:
        return "not in frame O"
    return None


def _orient(mesh: trimesh.Trimesh, rng: np.random.Generator) -> None:
    """Random pose on the table: upright, on its side, upside down or on a random convex-hull
    facet (area-weighted, so mostly on a broad face), then a random yaw."""
    u = rng.random()
    if u < 0.45:
        R = np.eye(4)
    elif u < 0.7:
        R = trimesh.transformations.rotation_matrix(math.pi / 2, (1, 0, 0))
    elif u < 0.8:
        R = trimesh.transformations.rotation_matrix(math.pi, (1, 0, 0))
    else:
        # The hull's flat faces: its facets (coplanar groups) and the triangles in none.
        hull = mesh.convex_hull
        alone = np.ones(len(hull.faces), dtype=bool)
        for f in hull.facets:
            alone[f] = False
        normals = np.vstack([np.reshape(hull.facets_normal, (-1, 3)), hull.face_normals[alone]])
        areas = np.concatenate([np.reshape(hull.facets_area, -1), hull.area_faces[alone]])
        k = int(rng.choice(len(areas), p=areas / areas.sum()))
        R = trimesh.geometry.align_vectors(normals[k], (0.0, 0.0, -1.0))
    mesh.apply_transform(R)
    mesh.apply_transform(trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * math.pi), (0, 0, 1)))


def _fuse_stack(mesh: trimesh.Trimesh) -> trimesh.Trimesh:
    """One solid of parts stacked along +z that only touch (a sphere on a box touches it at a
    point): each part above the lowest sinks by 15% of its height, then they are united."""
    parts = sorted(mesh.split(only_watertight=False), key=lambda p: p.bounds[0, 2])
    for p in parts[1:]:
        p.apply_translation((0, 0, -0.15 * p.extents[2]))
    return trimesh.boolean.union(parts, engine="manifold")


def corpus_shape_mesh(
    family: str, rng: np.random.Generator, size_range: tuple[float, float] = DEFAULT_SIZE_RANGE
) -> trimesh.Trimesh:
    """One random member of ``family`` placed as the corpus places it: a random non-uniform
    scale (0.7-1.3 per axis of the member), a random pose and a random largest extent in
    ``size_range`` (m), in frame O. It may fail ``solid_problem``; ``ShapeCorpus`` draws again."""
    m = family_mesh(family, rng)
    if m.body_count > 1:  # stacked parts touching (the composition family): one solid
        m = _fuse_stack(m)
    m.apply_transform(np.diag([*rng.uniform(0.7, 1.3, size=3), 1.0]))
    _orient(m, rng)
    return fit_user_mesh(m, target_size=float(rng.uniform(*size_range)))


def _procedural_shape(
    seed: int, split: str, i: int, *, families: tuple[str, ...], size_range: tuple[float, float], width: int
) -> CorpusShape:
    family = families[i % len(families)]
    problems = []
    for attempt in range(MAX_ATTEMPTS):
        rng = np.random.default_rng([_SALT, seed, SPLITS.index(split), i, attempt])
        try:
            mesh = corpus_shape_mesh(family, rng, size_range)
        except (ValueError, IndexError) as e:  # a degenerate draw (e.g. an empty boolean result)
            problems.append(str(e))
            continue
        problem = solid_problem(mesh, size_range)
        if problem is None:
            return CorpusShape(f"{split}_{i:0{width}d}_{family}", family, mesh)
        problems.append(problem)
    raise RuntimeError(
        f"{family} shape {split}[{i}] of seed {seed}: no acceptable solid in {MAX_ATTEMPTS} "
        f"attempts ({'; '.join(sorted(set(problems)))})"
    )


def procedural_shapes(n: int, seed: int = 0, families: tuple[str, ...] = CLASSIC_FAMILIES) -> list[CorpusShape]:
    """``n`` random shapes cycling through ``families`` from one generator seeded by ``seed``,
    placed by ``make_family_shape`` (yaw only, 8-16 cm): the encoder table's data. Names are
    ``<family>_<i:04d>``."""
    for f in families:
        check_family(f)
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        fam = families[i % len(families)]
        out.append(CorpusShape(f"{fam}_{i:04d}", fam, make_family_shape(fam, rng)))
    return out


# ----------------------------------------------------------------------------------------
# Mesh folders
# ----------------------------------------------------------------------------------------
def mesh_files(folder: str | Path) -> list[Path]:
    """The mesh files (``MESH_SUFFIXES``) under ``folder``, recursively, sorted."""
    folder = Path(folder)
    if folder.is_file():
        raise ValueError(f"mesh folder {str(folder)!r} is a file, not a folder of meshes")
    if not folder.is_dir():
        raise FileNotFoundError(f"mesh folder {str(folder)!r} does not exist")
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.suffix.lower() in MESH_SUFFIXES)
    if not files:
        raise ValueError(f"mesh folder {str(folder)!r} holds no {', '.join(MESH_SUFFIXES)} files")
    return files


def mesh_category(path: Path, folder: Path) -> str:
    """The category of a mesh file: its first sub-folder under ``folder``, or its stem for
    files directly in it (so ShapeNet/ModelNet-style ``category/instance.off`` trees work)."""
    rel = path.relative_to(folder)
    return rel.parts[0] if len(rel.parts) > 1 else path.stem


def load_fitted_mesh(path: str | Path, size: float | None) -> trimesh.Trimesh:
    """A mesh file in frame O with its largest extent ``size`` (m; None keeps its size)."""
    return fit_user_mesh(load_mesh_file(path), target_size=size)


def safe_name(text: str) -> str:
    """``text`` made file-system safe: path separators become ``__``, other odd characters ``_``."""
    return re.sub(r"[^A-Za-z0-9_.-]", "_", text.replace("/", "__").replace("\\", "__")).strip(".") or "mesh"


def _folder_names(files: list[Path], root: Path) -> list[str]:
    names = [safe_name(str(p.relative_to(root).with_suffix("").as_posix())) for p in files]
    counts: dict[str, int] = {}
    for n in names:
        counts[n] = counts.get(n, 0) + 1
    # Same stem, different formats (a.obj, a.stl): keep the suffix in the name.
    names = [safe_name(p.relative_to(root).as_posix()) if counts[n] > 1 else n for n, p in zip(names, files)]
    seen: dict[str, int] = {}
    out = []
    for n in names:  # names that still collide after sanitising
        seen[n] = seen.get(n, 0) + 1
        out.append(n if seen[n] == 1 else f"{n}_{seen[n]}")
    return out


def _folder_shape(
    files: tuple[Path, ...], names: tuple[str, ...], root: Path, size: float | None, i: int
) -> CorpusShape:
    return CorpusShape(names[i], mesh_category(files[i], root), load_fitted_mesh(files[i], size), source=files[i])


# ----------------------------------------------------------------------------------------
# Corpus and splits
# ----------------------------------------------------------------------------------------
class CorpusSplit(Sequence):
    """One split of a corpus: a lazy ``Sequence[CorpusShape]``. ``split[i]`` generates (or
    loads) shape ``i`` on demand and keeps the last few in a small LRU cache."""

    def __init__(self, name: str, length: int, make: Callable[[int], CorpusShape]):
        self.name = name
        self._length = length
        self._make = make
        self._cache: OrderedDict[int, CorpusShape] = OrderedDict()

    def __len__(self) -> int:
        return self._length

    def __getitem__(self, i):
        if isinstance(i, slice):
            return [self[k] for k in range(*i.indices(self._length))]
        if not isinstance(i, (int, np.integer)) or isinstance(i, bool):
            raise TypeError(f"split index {i!r} must be an int or a slice")
        k = int(i) + self._length if i < 0 else int(i)
        if not 0 <= k < self._length:
            raise IndexError(f"shape index {i} out of range for split {self.name!r} of {self._length} shapes")
        shape = self._cache.get(k)
        if shape is None:
            shape = self._make(k)
            self._cache[k] = shape
            if len(self._cache) > _CACHE_SIZE:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(k)
        return shape

    def __repr__(self) -> str:
        return f"CorpusSplit({self.name!r}, {self._length} shapes)"


class ShapeCorpus:
    """A procedural shape corpus with deterministic train / val / test splits.

    Args:
        seed: the corpus seed; shape ``i`` of a split depends on ``(seed, split, i)`` only.
        n_train, n_val, n_test: split sizes.
        families: the families cycled through in every split (default all of ``ALL_FAMILIES``).
        size_range: the largest extent of each shape is uniform in it (m).

    ``ShapeCorpus.from_folder`` makes a corpus of a mesh folder instead.
    """

    def __init__(
        self,
        seed: int = 0,
        n_train: int = DEFAULT_SIZES["train"],
        n_val: int = DEFAULT_SIZES["val"],
        n_test: int = DEFAULT_SIZES["test"],
        families: Sequence[str] = ALL_FAMILIES,
        size_range: tuple[float, float] = DEFAULT_SIZE_RANGE,
    ):
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"corpus seed {seed!r} must be an integer >= 0")
        sizes = {"train": n_train, "val": n_val, "test": n_test}
        for split, n in sizes.items():
            if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
                raise ValueError(f"n_{split} {n!r} must be an integer >= 0")
        families = tuple(families)
        if not families:
            raise ValueError(f"a corpus needs at least one family; valid families are {', '.join(ALL_FAMILIES)}")
        for f in families:
            check_family(f)
        lo, hi = (float(v) for v in size_range)
        if not 0 < lo <= hi:
            raise ValueError(f"size range {tuple(size_range)!r} must satisfy 0 < low <= high (m)")
        self.seed = int(seed)
        self.families = families
        self.size_range = (lo, hi)
        self.folder: Path | None = None
        self._splits = {}
        for split, n in sizes.items():
            width = max(4, len(str(max(int(n) - 1, 0))))
            make = functools.partial(
                _procedural_shape, self.seed, split, families=self.families, size_range=self.size_range, width=width
            )
            self._splits[split] = CorpusSplit(split, int(n), make)

    @classmethod
    def procedural(cls, seed: int = 0, **kwargs) -> ShapeCorpus:
        """The procedural corpus of ``seed`` (keyword arguments as the constructor's)."""
        return cls(seed, **kwargs)

    @classmethod
    def from_folder(cls, folder: str | Path, size: float | None = None) -> ShapeCorpus:
        """A corpus of every mesh file (OBJ, STL, PLY, OFF) under ``folder``, recursively.

        If ``folder`` has sub-folders named ``train``, ``val`` or ``test``, those are the
        splits (files elsewhere are ignored); otherwise there is one split ``"all"``. Each
        mesh is fitted into frame O with its largest extent ``size`` (m; None keeps its own
        size, for meshes already in metres). Meshes are loaded on demand and are used as
        they are (a user mesh need not be watertight). Names are the path under the split
        folder, made file-system safe (``mugs/a.obj`` -> ``mugs__a``).
        """
        folder = Path(folder)
        if size is not None and not size > 0:
            raise ValueError(f"mesh size {size!r} must be > 0 (m), or None to keep each mesh's size")
        files = mesh_files(folder)
        split_dirs = [s for s in SPLITS if (folder / s).is_dir()]
        roots = {s: folder / s for s in split_dirs} if split_dirs else {FOLDER_SPLIT: folder}
        self = cls.__new__(cls)
        self.seed = None
        self.families = ()
        self.size_range = None
        self.folder = folder
        self._splits = {}
        for split, root in roots.items():
            in_split = [p for p in files if root in p.parents]
            make = functools.partial(_folder_shape, tuple(in_split), tuple(_folder_names(in_split, root)), root, size)
            self._splits[split] = CorpusSplit(split, len(in_split), make)
        if all(len(s) == 0 for s in self._splits.values()):
            raise ValueError(
                f"mesh folder {str(folder)!r}: its {', '.join(split_dirs)} sub-folders hold no "
                f"{', '.join(MESH_SUFFIXES)} files"
            )
        return self

    @property
    def splits(self) -> tuple[str, ...]:
        """The names of this corpus's splits."""
        return tuple(self._splits)

    def split(self, name: str) -> CorpusSplit:
        """The split ``name`` (one of ``self.splits``)."""
        if name not in self._splits:
            raise ValueError(f"unknown corpus split {name!r}; valid splits are {', '.join(self._splits)}")
        return self._splits[name]

    def __repr__(self) -> str:
        sizes = ", ".join(f"{k}={len(v)}" for k, v in self._splits.items())
        src = f"folder={str(self.folder)!r}" if self.folder is not None else f"seed={self.seed}"
        return f"ShapeCorpus({src}, {sizes})"


def load_mesh_objects(path: str | Path, size: float | None) -> CorpusSplit:
    """The shapes of a mesh file, or of a folder of them, to train on: lazily loaded and
    fitted to largest extent ``size`` (m; None keeps each mesh's size). A folder with
    ``train`` / ``val`` / ``test`` sub-folders gives its ``train`` split, any other folder
    all its meshes (``ShapeCorpus.from_folder``)."""
    if not str(path).strip():
        raise ValueError(f"objects path {str(path)!r} is empty; give a folder of mesh files or a mesh file")
    path = Path(path)
    if path.is_dir():
        corpus = ShapeCorpus.from_folder(path, size)
        if FOLDER_SPLIT not in corpus.splits and "train" not in corpus.splits:
            raise ValueError(
                f"mesh folder {str(path)!r} has {'/'.join(corpus.splits)} sub-folders but no train/ "
                "(training draws from train/)"
            )
        split = corpus.split("train" if "train" in corpus.splits else FOLDER_SPLIT)
        if not len(split):
            raise ValueError(
                f"mesh folder {str(path)!r}: its train sub-folder holds no {', '.join(MESH_SUFFIXES)} files"
            )
        return split
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise ValueError(
            f"{str(path)!r} is neither a folder nor a mesh file ({', '.join(MESH_SUFFIXES)})"
            + ("" if path.exists() else " and does not exist")
        )
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {str(path)!r} does not exist")
    make = functools.partial(_folder_shape, (path,), (safe_name(path.stem),), path.parent, size)
    return CorpusSplit(safe_name(path.stem), 1, make)


_SPEC = re.compile(r"^corpus:(?P<split>[^:@]+)(?::(?P<n>[^:@]*))?(?:@seed=(?P<seed>[^:@]*))?$")
SPEC_FORMAT = "corpus:SPLIT[:N][@seed=S] (SPLIT one of train, val, test; N >= 1 shapes from the first; S >= 0)"


def is_objects_spec(text: str) -> bool:
    """Whether ``text`` is meant as a corpus spec (starts with ``corpus:``) rather than an object or path."""
    return isinstance(text, str) and text.startswith("corpus:")


def parse_objects_spec(spec: str) -> tuple[str, int | None, int]:
    """(split, shape count or None for the whole split, corpus seed) of a corpus spec;
    raises ValueError naming what is wrong, with the form (``SPEC_FORMAT``)."""
    m = _SPEC.match(spec) if isinstance(spec, str) else None
    if m is None:
        raise ValueError(f"objects spec {spec!r} is not of the form {SPEC_FORMAT}")
    if m["split"] not in SPLITS:
        raise ValueError(f"unknown corpus split {m['split']!r}; valid splits are {', '.join(SPLITS)}")
    seed = 0
    if m["seed"] is not None:
        if not m["seed"].isdigit():
            raise ValueError(
                f"seed {m['seed']!r} in objects spec {spec!r} must be an integer >= 0; form: {SPEC_FORMAT}"
            )
        seed = int(m["seed"])
    if m["n"] is None:
        return m["split"], None, seed
    if not m["n"].isdigit() or int(m["n"]) < 1:
        raise ValueError(
            f"shape count {m['n']!r} in objects spec {spec!r} must be an integer >= 1; form: {SPEC_FORMAT}"
        )
    return m["split"], int(m["n"]), seed


def objects_spec(split: str, n: int | None = None, seed: int = 0) -> str:
    """The corpus spec of the first ``n`` shapes (None: all) of ``split`` of the corpus of ``seed``."""
    return f"corpus:{split}" + (f":{n}" if n is not None else "") + (f"@seed={seed}" if seed else "")


def load_objects_spec(spec: str, lazy: bool = False) -> list[CorpusShape] | CorpusSplit:
    """The shapes a spec names: ``corpus:test:50`` is the first 50 test shapes of the
    default procedural corpus (seed 0), ``corpus:train`` the whole split and
    ``corpus:val:10@seed=3`` the first 10 validation shapes of the corpus of seed 3.
    ``lazy``: a CorpusSplit that makes each shape when it is first indexed (an env that
    draws from thousands of shapes), instead of a list of them all."""
    name, n, seed = parse_objects_spec(spec)
    split = ShapeCorpus.procedural(seed=seed).split(name)
    if n is None:
        return split if lazy else list(split)
    if n > len(split):
        raise ValueError(f"objects spec {spec!r} asks for {n} shapes; split {name!r} has {len(split)}")
    return CorpusSplit(f"{split.name}[:{n}]", n, split.__getitem__) if lazy else split[:n]
