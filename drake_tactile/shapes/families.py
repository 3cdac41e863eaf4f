"""Procedural shape families: one random member of a family as a closed triangle mesh.

``family_mesh(family, rng)`` gives the raw member, centred near the origin at a unit-ish
scale; the callers place it in frame O (``drake_tactile.objects``) at a size in metres:
``make_family_shape`` as the encoder's training data always has (yaw only, 8-16 cm) and
``drake_tactile.shapes.corpus`` with random non-uniform scales and orientations (5-15 cm).

The first eleven families (``CLASSIC_FAMILIES``) are the encoder table's; the others
(``NEW_FAMILIES``) are superquadrics, random convex hulls, revolved vessels (vases,
bottles, mugs with handles), extrusions of random 2-D outlines and CSG unions and
differences (``trimesh.boolean`` with the ``manifold3d`` engine, which returns manifolds).
"""

from __future__ import annotations

import math

import numpy as np
import shapely.affinity
import shapely.geometry
import shapely.ops
import trimesh

from drake_tactile.objects import fit_user_mesh

CLASSIC_FAMILIES: tuple[str, ...] = (
    "box",
    "sphere",
    "cylinder",
    "cone",
    "bell",
    "screw",
    "tetrahedron",
    "diamond",
    "torus",
    "capsule",
    "composition",
)
NEW_FAMILIES: tuple[str, ...] = (
    "superquadric",
    "convex_hull",
    "vase",
    "bottle",
    "mug",
    "extrusion",
    "csg_union",
    "csg_difference",
)
ALL_FAMILIES: tuple[str, ...] = CLASSIC_FAMILIES + NEW_FAMILIES

_BOOLEAN_ENGINE = "manifold"


def check_family(family: str) -> str:
    """Returns ``family`` if it names a family; raises a ValueError naming the valid ones otherwise."""
    if family not in ALL_FAMILIES:
        raise ValueError(f"shape family {family!r} must be one of {', '.join(ALL_FAMILIES)}")
    return family


def _revolve(profile: np.ndarray, sections: int = 40) -> trimesh.Trimesh:
    """A closed solid of revolution about +z of an (r, z) profile that starts and ends on the axis."""
    m = trimesh.creation.revolve(profile, sections=sections)
    m.merge_vertices()
    m.fix_normals()
    return m


def _union(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    return trimesh.boolean.union(meshes, engine=_BOOLEAN_ENGINE)


def _difference(meshes: list[trimesh.Trimesh]) -> trimesh.Trimesh:
    return trimesh.boolean.difference(meshes, engine=_BOOLEAN_ENGINE)


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    """A uniformly random 4x4 rotation (from a random unit quaternion)."""
    q = rng.normal(size=4)
    return trimesh.transformations.quaternion_matrix(q / np.linalg.norm(q))


# ----------------------------------------------------------------------------------------
# The encoder table's families
# ----------------------------------------------------------------------------------------
def _classic(family: str, rng: np.random.Generator) -> trimesh.Trimesh:
    # The random draws here fix the shapes of every committed encoder result: keep their order.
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
        # A box base with a cylinder or sphere on top (surfaces concatenated: two touching bodies).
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
    else:  # pragma: no cover - family_mesh checks the name first
        raise AssertionError(family)
    return m


# ----------------------------------------------------------------------------------------
# The other families (NEW_FAMILIES)
# ----------------------------------------------------------------------------------------
def _superquadric_mesh(axes: np.ndarray, e1: float, e2: float, subdivisions: int = 3) -> trimesh.Trimesh:
    """The superellipsoid |x/a|^(2/e2) + |y/b|^(2/e2))^(e2/e1) + |z/c|^(2/e1) = 1, as an
    icosphere pushed radially onto it (star-shaped, so the triangles never fold over)."""
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    d = m.vertices / np.linalg.norm(m.vertices, axis=1, keepdims=True)
    x, y, z = (np.abs(d) / axes).T
    F = (x ** (2 / e2) + y ** (2 / e2)) ** (e2 / e1) + z ** (2 / e1)  # homogeneous of degree 2/e1
    return trimesh.Trimesh(d * (F ** (-e1 / 2))[:, None], m.faces, process=True)


def _superquadric(rng: np.random.Generator) -> trimesh.Trimesh:
    # e < 1: boxy; e = 1: ellipsoid; e > 1: pinched towards an octahedron.
    e1, e2 = rng.uniform(0.2, 1.6, size=2)
    return _superquadric_mesh(rng.uniform(0.5, 1.0, size=3), float(e1), float(e2))


def _convex_hull(rng: np.random.Generator) -> trimesh.Trimesh:
    n = int(rng.integers(6, 40))
    pts = rng.normal(size=(n, 3))
    if rng.random() < 0.5:  # points on a sphere: rounder hulls with many facets
        pts /= np.linalg.norm(pts, axis=1, keepdims=True)
    return trimesh.convex.convex_hull(pts * rng.uniform(0.4, 1.0, size=3))


def _smooth_radius(rng: np.random.Generator, z: np.ndarray, h: float, r0: float, harmonics: int = 3) -> np.ndarray:
    r = np.ones_like(z)
    for k in range(1, harmonics + 1):
        r += rng.uniform(-0.35, 0.35) / k * np.sin(k * np.pi * z / h + rng.uniform(0, 2 * np.pi))
    return r0 * np.clip(r, 0.35, None)


def _vase(rng: np.random.Generator) -> trimesh.Trimesh:
    """A revolved smooth random profile; hollow (an open vessel with a wall) or solid."""
    h, r0 = rng.uniform(0.8, 1.8), rng.uniform(0.3, 0.55)
    z = np.linspace(0, h, 24)
    r = _smooth_radius(rng, z, h, r0)
    wall = rng.uniform(0.05, 0.1)
    floor = rng.uniform(0.08, 0.25) * h
    above = z > floor
    if rng.random() < 0.65 and r[above].min() > wall + 0.08:
        inner = np.column_stack([r[above][::-1] - wall, z[above][::-1]])
        prof = np.vstack([[0, 0], np.column_stack([r, z]), inner, [0, inner[-1, 1]]])
    else:
        prof = np.vstack([[0, 0], np.column_stack([r, z]), [0, h]])
    return _revolve(prof, sections=36)


def _bottle(rng: np.random.Generator) -> trimesh.Trimesh:
    """A solid bottle: body, shoulder, neck and a lip."""
    rb, hb = rng.uniform(0.25, 0.45), rng.uniform(0.6, 1.1)
    rn, hs, hn = rb * rng.uniform(0.25, 0.5), rng.uniform(0.1, 0.35), rng.uniform(0.15, 0.35)
    bevel = rng.uniform(0.0, 0.04)
    t = np.linspace(0, np.pi, 9)
    shoulder = np.column_stack([rn + (rb - rn) * (1 + np.cos(t)) / 2, hb + hs * t / np.pi])
    lip = rn * rng.uniform(1.05, 1.25)
    top = hb + hs + hn
    prof = np.vstack(
        [
            [0, 0],
            [rb - bevel, 0],
            [rb, bevel],
            [rb, hb],
            shoulder[1:],
            [rn, top - 0.06],
            [lip, top - 0.06],
            [lip, top],
            [0, top],
        ]
    )
    return _revolve(prof, sections=36)


def _mug(rng: np.random.Generator) -> trimesh.Trimesh:
    """A cup (revolved wall and floor) with a torus-segment handle on its side."""
    R, H = rng.uniform(0.3, 0.5), rng.uniform(0.6, 1.1)
    wall, floor = rng.uniform(0.05, 0.09), rng.uniform(0.05, 0.1)
    outer = _revolve(np.array([[0, 0], [R, 0], [R, H], [0, H]]), sections=40)
    rh = rng.uniform(0.22, 0.34) * H
    rm = rng.uniform(0.035, 0.06)
    handle = trimesh.creation.torus(major_radius=rh, minor_radius=rm, major_sections=32, minor_sections=12)
    handle.apply_transform(trimesh.transformations.rotation_matrix(math.pi / 2, (1, 0, 0)))  # ring in the xz plane
    handle.apply_translation((R + 0.3 * rh, 0, H * rng.uniform(0.45, 0.55)))
    cavity = trimesh.creation.cylinder(radius=R - wall, height=H, sections=40)
    cavity.apply_translation((0, 0, floor + H / 2))
    return _difference([_union([outer, handle]), cavity])


def _outline(rng: np.random.Generator) -> shapely.geometry.Polygon:
    """A random simple 2-D outline of unit-ish size: a star, a blob or a union of bars."""
    kind = rng.random()
    if kind < 0.35:  # star
        n = int(rng.integers(4, 10))
        theta = np.linspace(0, 2 * np.pi, 2 * n, endpoint=False) + rng.uniform(-0.15, 0.15, 2 * n) / n
        r = np.where(np.arange(2 * n) % 2 == 0, 1.0, rng.uniform(0.4, 0.8)) * rng.uniform(0.9, 1.1, 2 * n)
        poly = shapely.geometry.Polygon(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
    elif kind < 0.7:  # blob: a radius of random low harmonics
        theta = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        r = np.ones_like(theta)
        for k in range(2, 6):
            r += rng.uniform(0, 0.5) / k * np.cos(k * theta + rng.uniform(0, 2 * np.pi))
        r = np.clip(r, 0.35, None)
        poly = shapely.geometry.Polygon(np.column_stack([r * np.cos(theta), r * np.sin(theta)]))
    else:  # letters L, T, +: overlapping bars
        bars = []
        for _ in range(int(rng.integers(2, 4))):
            w, length = rng.uniform(0.25, 0.5), rng.uniform(0.8, 1.6)
            bar = shapely.geometry.box(-length / 2, -w / 2, length / 2, w / 2)
            bar = shapely.affinity.rotate(bar, float(rng.choice([0.0, 90.0]) + rng.uniform(-20, 20)))
            bars.append(shapely.affinity.translate(bar, *rng.uniform(-0.3, 0.3, size=2)))
        poly = shapely.ops.unary_union(bars)
    if rng.random() < 0.25 and poly.area > 0.5:  # a through hole
        hole = shapely.geometry.Point(poly.centroid).buffer(rng.uniform(0.1, 0.2), quad_segs=6)
        if poly.buffer(-0.08).contains(hole):
            poly = poly.difference(hole)
    return poly


def _extrusion(rng: np.random.Generator) -> trimesh.Trimesh:
    for _ in range(8):  # a bars union can come out in two pieces: draw again
        poly = _outline(rng)
        if isinstance(poly, shapely.geometry.Polygon) and poly.is_valid:
            break
    else:
        poly = shapely.geometry.Point(0, 0).buffer(1.0, quad_segs=8)
    poly = shapely.geometry.polygon.orient(poly)
    return trimesh.creation.extrude_polygon(poly, height=float(rng.uniform(0.2, 1.2)))


def _primitive(rng: np.random.Generator, scale: float) -> trimesh.Trimesh:
    kind = int(rng.integers(5))
    s = scale * rng.uniform(0.6, 1.0, size=3)
    if kind == 0:
        m = trimesh.creation.box(extents=s)
    elif kind == 1:
        m = trimesh.creation.icosphere(subdivisions=2, radius=s[0] / 2)
    elif kind == 2:
        m = trimesh.creation.cylinder(radius=s[0] / 2, height=s[2], sections=28)
    elif kind == 3:
        m = trimesh.creation.capsule(height=s[2], radius=s[0] / 3, count=[12, 12])
    else:
        m = _superquadric_mesh(s / 2, float(rng.uniform(0.2, 1.2)), float(rng.uniform(0.2, 1.2)), subdivisions=2)
    m.apply_transform(_random_rotation(rng))
    return m


def _csg_union(rng: np.random.Generator) -> trimesh.Trimesh:
    """2-4 primitives, each centred on a random surface point of those before, so they overlap."""
    parts = [_primitive(rng, 1.0)]
    for _ in range(int(rng.integers(1, 4))):
        p = _primitive(rng, rng.uniform(0.4, 0.9))
        anchor = parts[int(rng.integers(len(parts)))]
        p.apply_translation(trimesh.sample.sample_surface(anchor, 1, seed=int(rng.integers(2**31)))[0][0])
        parts.append(p)
    return _union(parts)


def _csg_difference(rng: np.random.Generator) -> trimesh.Trimesh:
    """A box, cylinder or superquadric with holes drilled through it and bites taken out."""
    kind = int(rng.integers(3))
    if kind == 0:
        base = trimesh.creation.box(extents=rng.uniform(0.5, 1.0, size=3))
    elif kind == 1:
        base = trimesh.creation.cylinder(radius=rng.uniform(0.3, 0.5), height=rng.uniform(0.5, 1.0), sections=40)
    else:
        base = _superquadric_mesh(
            rng.uniform(0.35, 0.5, size=3), float(rng.uniform(0.3, 1.0)), float(rng.uniform(0.3, 1.0))
        )
    cutters = []
    for _ in range(int(rng.integers(1, 4))):
        c = rng.random()
        if c < 0.4:  # a drilled hole through the middle
            r = rng.uniform(0.06, 0.2) * base.extents.min()
            cut = trimesh.creation.cylinder(radius=r, height=3.0, sections=24)
            cut.apply_transform(_random_rotation(rng))
            cut.apply_translation(rng.uniform(-0.15, 0.15, size=3) * base.extents)
        elif c < 0.7:  # a spherical bite from the surface
            cut = trimesh.creation.icosphere(subdivisions=2, radius=rng.uniform(0.15, 0.35) * base.extents.max())
            cut.apply_translation(trimesh.sample.sample_surface(base, 1, seed=int(rng.integers(2**31)))[0][0])
        else:  # a box notch at a surface point
            cut = trimesh.creation.box(extents=rng.uniform(0.15, 0.4, size=3) * base.extents.max())
            cut.apply_transform(_random_rotation(rng))
            cut.apply_translation(trimesh.sample.sample_surface(base, 1, seed=int(rng.integers(2**31)))[0][0])
        cutters.append(cut)
    return _difference([base, *cutters])


_NEW = {
    "superquadric": _superquadric,
    "convex_hull": _convex_hull,
    "vase": _vase,
    "bottle": _bottle,
    "mug": _mug,
    "extrusion": _extrusion,
    "csg_union": _csg_union,
    "csg_difference": _csg_difference,
}


def family_mesh(family: str, rng: np.random.Generator) -> trimesh.Trimesh:
    """One random member of ``family`` (any of ``ALL_FAMILIES``) at a unit-ish scale, not yet in frame O."""
    check_family(family)
    return _classic(family, rng) if family in CLASSIC_FAMILIES else _NEW[family](rng)


def make_family_shape(family: str, rng: np.random.Generator, size_range=(0.08, 0.16)) -> trimesh.Trimesh:
    """One random member of a procedural shape family in frame O: random yaw, largest
    extent uniform in ``size_range`` (m). This is the encoder table's placement; the corpus
    (``ShapeCorpus``) adds non-uniform scales and tilts."""
    m = family_mesh(family, rng)
    m.apply_transform(trimesh.transformations.rotation_matrix(rng.uniform(0, 2 * math.pi), (0, 0, 1)))
    return fit_user_mesh(m, target_size=float(rng.uniform(*size_range)))
