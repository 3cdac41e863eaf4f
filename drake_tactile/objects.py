"""The object library (names -> meshes) and user meshes.

Every object is a closed triangle mesh in its own frame O, whose origin is the centre of
the object's footprint on the table (the mesh sits on z = 0 and rises along +z). The
library meshes are generated here with trimesh and committed in ``models/objects/``
together with SDF files that give them rigid-hydroelastic proximity properties::

    python -m drake_tactile.objects --write models/objects

Sizes (about 0.1-0.16 m) fit between the gripper's fingertips and the arm's reach, as in
the paper's Fig. 9.
"""

from __future__ import annotations

import argparse
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import trimesh

from drake_tactile.errors import InputError, MeshError, OpenMeshWarning
from drake_tactile.resources import models_dir

TRAINING_OBJECTS: tuple[str, ...] = ("box", "ball", "cylinder", "bell", "cone")
NOVEL_OBJECTS: tuple[str, ...] = ("screw", "tetrahedron", "diamond")
LIBRARY_OBJECTS: tuple[str, ...] = TRAINING_OBJECTS + NOVEL_OBJECTS

MESH_SUFFIXES: tuple[str, ...] = (".obj", ".stl", ".ply", ".off")

# Density used for the inertia written into the SDF files. The object is held fixed
# (its joint is locked), so mass only matters for numerics, not for motion.
OBJECT_DENSITY = 500.0  # kg/m^3


MAX_OBJECT_SIZE = 0.2
"""Largest extent (m) of an object: the edge of the shape encoder's workspace cube, and
about the clearance between the table and the fingertips at the start pose."""

DEFAULT_MESH_SIZE = 0.12
"""Largest extent (m) a mesh file is fitted to unless a size or scale is given: it fits
between the fingertips and inside the default voxel grid."""


def check_mesh_size(size: float) -> float:
    """``size`` (m) if it is a valid largest extent for a mesh, else a ValueError naming it."""
    try:
        size = float(size)
    except (TypeError, ValueError):
        raise ValueError(f"mesh size {size!r} is not a number (m)") from None
    if not 0 < size <= MAX_OBJECT_SIZE:
        raise ValueError(
            f"mesh size {size!r} m is out of range: valid sizes are > 0 and <= {MAX_OBJECT_SIZE} m "
            "(a larger object does not fit the workspace)"
        )
    return size


class UnknownObjectError(InputError):
    """An object name that is neither a library object nor a mesh path."""


def check_object_name(name: str) -> str:
    """Returns ``name`` if it names a library object; raises a clear error otherwise."""
    if name not in LIBRARY_OBJECTS:
        raise UnknownObjectError(
            f"unknown object {name!r}; valid library objects are "
            f"{', '.join(LIBRARY_OBJECTS)} (or give a mesh path ending in "
            f"{', '.join(MESH_SUFFIXES)})"
        )
    return name


def _revolve(profile_rz: np.ndarray, sections: int = 48) -> trimesh.Trimesh:
    """A closed solid of revolution about +z from an (r, z) profile that starts and ends
    on the axis (r = 0)."""
    mesh = trimesh.creation.revolve(profile_rz, sections=sections)
    mesh.merge_vertices()
    mesh.fix_normals()
    return mesh


def _box() -> trimesh.Trimesh:
    mesh = trimesh.creation.box(extents=(0.12, 0.08, 0.10))
    mesh.apply_translation((0, 0, 0.05))
    return mesh


def _ball() -> trimesh.Trimesh:
    mesh = trimesh.creation.icosphere(subdivisions=3, radius=0.06)
    mesh.apply_translation((0, 0, 0.06))
    return mesh


def _cylinder() -> trimesh.Trimesh:
    mesh = trimesh.creation.cylinder(radius=0.045, height=0.14, sections=48)
    mesh.apply_translation((0, 0, 0.07))
    return mesh


def _bell() -> trimesh.Trimesh:
    # A church bell: flared lip at the bottom, a waist, a rounded crown.
    z = np.linspace(0.0, 0.12, 25)
    r = 0.032 + 0.030 * np.exp(-z / 0.025) + 0.004 * np.sin(np.pi * z / 0.12)
    crown_t = np.linspace(0, np.pi / 2, 8)[1:]
    crown = np.column_stack([r[-1] * np.cos(crown_t), 0.12 + 0.025 * np.sin(crown_t)])
    profile = np.vstack([[0.0, 0.0], np.column_stack([r, z]), crown, [0.0, 0.145]])
    return _revolve(profile)


def _cone() -> trimesh.Trimesh:
    return _revolve(np.array([[0.0, 0.0], [0.06, 0.0], [0.0, 0.13]]))


def _screw() -> trimesh.Trimesh:
    """A threaded shaft with a round head; the thread is a radial triangle wave that
    advances one pitch per turn, so it is a true helix and plainly visible."""
    pitch, depth = 0.016, 0.006
    r_core, r_head = 0.022, 0.038
    h_shaft, h_head = 0.10, 0.025
    n_theta, n_z = 64, 140
    theta = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    zs = np.linspace(0.0, h_shaft + h_head, n_z)
    T, Z = np.meshgrid(theta, zs)  # rows: z, cols: theta
    phase = (Z - pitch * T / (2 * np.pi)) / pitch
    tri = 1.0 - 2.0 * np.abs(phase - np.floor(phase) - 0.5)  # 0..1 triangle wave
    R = r_core + depth * tri
    R[Z > h_shaft] = r_head
    verts = np.column_stack([(R * np.cos(T)).ravel(), (R * np.sin(T)).ravel(), Z.ravel()])
    faces = []
    idx = lambda i, j: i * n_theta + (j % n_theta)  # noqa: E731
    for i in range(n_z - 1):
        for j in range(n_theta):
            a, b, c, d = idx(i, j), idx(i, j + 1), idx(i + 1, j + 1), idx(i + 1, j)
            faces += [(a, b, c), (a, c, d)]
    bottom = len(verts)
    top = bottom + 1
    verts = np.vstack([verts, [0, 0, 0], [0, 0, h_shaft + h_head]])
    for j in range(n_theta):
        faces.append((bottom, idx(0, j + 1), idx(0, j)))
        faces.append((top, idx(n_z - 1, j), idx(n_z - 1, j + 1)))
    mesh = trimesh.Trimesh(verts, np.array(faces), process=True)
    mesh.fix_normals()
    return mesh


def _tetrahedron() -> trimesh.Trimesh:
    a = 0.16  # edge length
    h = a * math.sqrt(2.0 / 3.0)
    rc = a / math.sqrt(3.0)  # circumradius of the base triangle
    base = [(rc * math.cos(t), rc * math.sin(t), 0.0) for t in (0, 2 * math.pi / 3, 4 * math.pi / 3)]
    verts = np.array(base + [(0.0, 0.0, h)])
    mesh = trimesh.Trimesh(verts, [(0, 2, 1), (0, 1, 3), (1, 2, 3), (2, 0, 3)])
    mesh.fix_normals()
    return mesh


def _diamond() -> trimesh.Trimesh:
    # A faceted gem standing on its culet: pavilion, girdle, crown and table.
    profile = np.array([[0.0, 0.0], [0.065, 0.075], [0.065, 0.085], [0.038, 0.12], [0.0, 0.12]])
    return _revolve(profile, sections=8)


_GENERATORS = {
    "box": _box,
    "ball": _ball,
    "cylinder": _cylinder,
    "bell": _bell,
    "cone": _cone,
    "screw": _screw,
    "tetrahedron": _tetrahedron,
    "diamond": _diamond,
}


def make_object_mesh(name: str) -> trimesh.Trimesh:
    """Generates the library mesh ``name`` (in frame O, base on z = 0)."""
    return _GENERATORS[check_object_name(name)]()


def library_mesh_path(name: str) -> Path:
    """The committed OBJ file of library object ``name``."""
    return models_dir("objects", f"{check_object_name(name)}.obj")


def load_object_mesh(name_or_path: str | Path) -> trimesh.Trimesh:
    """Loads a library object by name (from ``models/objects``) or any mesh file."""
    if isinstance(name_or_path, str) and Path(name_or_path).suffix.lower() not in MESH_SUFFIXES:
        return load_mesh_file(library_mesh_path(name_or_path))  # raises for unknown names
    return load_mesh_file(name_or_path)


def load_mesh_file(path: str | Path) -> trimesh.Trimesh:
    """Loads a user mesh (OBJ, STL, PLY or OFF) as one triangle mesh.

    Raises MeshError (an InputError) naming the file for an unreadable file, one without
    triangles, non-finite vertices or faces that index no vertex; FileNotFoundError for a
    missing file. Warns (OpenMeshWarning) for a mesh that is not closed, which is legal
    but gets a bounding-box inertia and may be touched from inside.
    """
    path = Path(path)
    if path.suffix.lower() not in MESH_SUFFIXES:
        raise MeshError(
            f"mesh file {str(path)!r} has suffix {path.suffix!r}; valid suffixes are {', '.join(MESH_SUFFIXES)}"
        )
    if not path.is_file():
        raise FileNotFoundError(f"mesh file {str(path)!r} does not exist")
    try:
        # Unprocessed: trimesh's vertex merge would drop a NaN vertex (and the faces that
        # use it) before it could be seen, leaving a different shape without a word.
        loaded = trimesh.load(path, force="mesh", process=False)
    except Exception as e:  # trimesh raises many types for unreadable files
        raise MeshError(f"mesh file {str(path)!r} could not be read as {path.suffix.lower()}: {e}") from e
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.faces) == 0:
        raise MeshError(f"mesh file {str(path)!r} holds no triangles; a mesh needs at least one face")
    vertices, faces = np.asarray(loaded.vertices), np.asarray(loaded.faces)
    bad = ~np.isfinite(vertices).all(axis=1) if vertices.ndim == 2 else np.ones(1, bool)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or bad.any():
        i = int(np.argmax(bad))
        raise MeshError(
            f"mesh file {str(path)!r} has {int(bad.sum())} of {len(bad)} vertices with NaN or infinite "
            f"coordinates (first: vertex {i + 1} = {vertices[i].tolist() if vertices.ndim == 2 else vertices!r}); "
            "every vertex must be finite"
        )
    if faces.ndim != 2 or faces.shape[1] != 3 or faces.min() < 0 or faces.max() >= len(vertices):
        raise MeshError(
            f"mesh file {str(path)!r} has faces that index no vertex (indices {int(faces.min())}..{int(faces.max())} "
            f"for {len(vertices)} vertices); every face needs three vertices of the file"
        )
    try:
        loaded.process()  # the vertex merge a default load does, now on finite vertices
        closed = bool(loaded.is_watertight)
    except Exception as e:
        raise MeshError(f"mesh file {str(path)!r} could not be processed as a triangle mesh: {e}") from e
    if not closed:
        warnings.warn(
            OpenMeshWarning(
                f"mesh file {str(path)!r} is not a closed surface ({len(loaded.faces)} triangles, some edges "
                "belong to one face only): it is explored like any object, but its inertia is a bounding-box "
                "estimate and a touch may reach its inside"
            ),
            stacklevel=2,
        )
    return loaded


def fit_user_mesh(
    mesh: trimesh.Trimesh,
    scale: float | None = None,
    target_size: float | None = None,
    max_size: float | None = None,
) -> trimesh.Trimesh:
    """Puts a user mesh in frame O: footprint centred on the origin, base on z = 0, and
    scaled by ``scale`` or so that its largest extent equals ``target_size`` (m).
    ``max_size``: the largest extent (m) allowed after scaling (MeshError beyond it)."""
    if scale is not None and target_size is not None:
        raise MeshError("give either a scale or a target size for a user mesh, not both")
    mesh = mesh.copy()
    lo, hi = mesh.bounds
    mesh.apply_translation((-(lo[0] + hi[0]) / 2, -(lo[1] + hi[1]) / 2, -lo[2]))
    extent = float(np.max(hi - lo))
    if not extent > 0:
        raise MeshError("user mesh is degenerate (zero extent): all its vertices coincide")
    if target_size is not None:
        if not target_size > 0:
            raise MeshError(f"target size {target_size!r} must be > 0 (m)")
        mesh.apply_scale(target_size / extent)
    elif scale is not None:
        if not scale > 0:
            raise MeshError(f"mesh scale {scale!r} must be > 0")
        mesh.apply_scale(scale)
    size = float(np.max(mesh.extents))
    if max_size is not None and not size <= max_size:
        how = f"scale {scale!r}" if scale is not None else f"size {target_size!r}" if target_size else "its own size"
        raise MeshError(
            f"user mesh is {size:.3g} m across at {how}; objects must be at most {max_size} m across "
            "(the shape encoder's workspace cube, and the clearance under the start pose)"
        )
    return mesh


@dataclass(frozen=True)
class MassProperties:
    """Mass (kg), centre of mass p_OScm (m) and rotational inertia I_SScm_O (kg m^2) of a mesh in frame O."""

    mass: float
    p_OScm: np.ndarray
    I_SScm_O: np.ndarray  # rotational inertia about the centre of mass, in O


def mass_properties(mesh: trimesh.Trimesh, density: float = OBJECT_DENSITY) -> MassProperties:
    """Mass, centre of mass and inertia of a closed mesh (bounding-box fallback when the
    mesh is not a closed volume, as user meshes may be)."""
    if mesh.is_volume:
        m = mesh.copy()
        m.density = density
        return MassProperties(float(m.mass), np.array(m.center_mass), np.array(m.moment_inertia))
    ext = mesh.extents
    mass = density * float(np.prod(np.maximum(ext, 1e-3)))
    I_SScm = mass / 12.0 * np.diag([ext[1] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[2] ** 2, ext[0] ** 2 + ext[1] ** 2])
    return MassProperties(mass, np.array(mesh.bounds.mean(axis=0)), I_SScm)


SDF_TEMPLATE = """<?xml version="1.0"?>
<!-- Generated by `python -m drake_tactile.objects --write`; do not edit by hand. -->
<sdf version="1.9" xmlns:drake="http://drake.mit.edu">
  <model name="{name}">
    <link name="{name}">
      <inertial>
        <pose>{cx:.6f} {cy:.6f} {cz:.6f} 0 0 0</pose>
        <mass>{mass:.6f}</mass>
        <inertia>
          <ixx>{ixx:.9f}</ixx><ixy>{ixy:.9f}</ixy><ixz>{ixz:.9f}</ixz>
          <iyy>{iyy:.9f}</iyy><iyz>{iyz:.9f}</iyz><izz>{izz:.9f}</izz>
        </inertia>
      </inertial>
      <visual name="visual">
        <geometry><mesh><uri>{mesh_file}</uri></mesh></geometry>
        <material><diffuse>{rgba}</diffuse></material>
      </visual>
      <collision name="collision">
        <geometry><mesh><uri>{mesh_file}</uri></mesh></geometry>
        <drake:proximity_properties>
          <!-- Rigid: the fingertip pads are the compliant side of every contact. -->
          <drake:rigid_hydroelastic/>
          <drake:mu_dynamic>{mu_dynamic}</drake:mu_dynamic>
          <drake:mu_static>{mu_static}</drake:mu_static>
        </drake:proximity_properties>
      </collision>
    </link>
  </model>
</sdf>
"""

OBJECT_COLORS = {
    "box": "0.85 0.45 0.20 1",
    "ball": "0.20 0.55 0.85 1",
    "cylinder": "0.30 0.70 0.35 1",
    "bell": "0.85 0.70 0.20 1",
    "cone": "0.70 0.30 0.70 1",
    "screw": "0.60 0.60 0.65 1",
    "tetrahedron": "0.85 0.30 0.35 1",
    "diamond": "0.55 0.85 0.90 1",
}
USER_OBJECT_COLOR = "0.75 0.75 0.75 1"

OBJECT_FRICTION: tuple[float, float] = (0.6, 0.5)
"""(static, dynamic) Coulomb friction of every object: the library SDFs' and the mesh slot's."""


def object_sdf(name: str, mesh: trimesh.Trimesh, mesh_file: str, rgba: str) -> str:
    """The SDF text of one object model whose link ``name`` carries ``mesh_file``."""
    mp = mass_properties(mesh)
    I_SScm_O = mp.I_SScm_O
    return SDF_TEMPLATE.format(
        name=name,
        mesh_file=mesh_file,
        rgba=rgba,
        mass=mp.mass,
        mu_static=OBJECT_FRICTION[0],
        mu_dynamic=OBJECT_FRICTION[1],
        cx=mp.p_OScm[0],
        cy=mp.p_OScm[1],
        cz=mp.p_OScm[2],
        ixx=I_SScm_O[0, 0],
        ixy=I_SScm_O[0, 1],
        ixz=I_SScm_O[0, 2],
        iyy=I_SScm_O[1, 1],
        iyz=I_SScm_O[1, 2],
        izz=I_SScm_O[2, 2],
    )


def write_library(out_dir: Path) -> list[Path]:
    """Writes ``NAME.obj`` and ``NAME.sdf`` for every library object into ``out_dir``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in LIBRARY_OBJECTS:
        mesh = make_object_mesh(name)
        obj = out_dir / f"{name}.obj"
        mesh.export(obj, include_normals=False)
        sdf = out_dir / f"{name}.sdf"
        sdf.write_text(object_sdf(name, mesh, obj.name, OBJECT_COLORS[name]))
        written += [obj, sdf]
    return written


def main(argv: list[str] | None = None) -> None:
    """The ``python -m drake_tactile.objects`` command (``--write DIR`` writes the library's meshes and SDFs)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--write", type=Path, required=True, help="output folder (models/objects)")
    args = parser.parse_args(argv)
    for path in write_library(args.write):
        print(path)


if __name__ == "__main__":
    main()
