"""Meshcat layers over the station: what the hand has felt and what it believes.

Four LeafSystems that draw into a Meshcat beside Drake's MeshcatVisualizer (which draws
the robot and the object):

* ``ContactPointsLayer``: the accumulated contact point cloud, each point coloured by
  the finger whose pad touched it.
* ``VoxelLayer``: the voxel map's observed cells, coloured by the occupancy estimate
  p_c (Eq. 5: blue free, red occupied) or by the cell entropy H(c) (Eq. 6).
* ``ShapeLayer``: the encoder's predicted shape, points sampled from the GMM decoded
  from the code that ``shape_code`` picks for the encoder (z_completed or z).
* ``BeliefLayer``: the belief over the reference objects, as bars beside the table,
  each behind a small copy of its object.

``add_meshcat_layers(builder, source, meshcat)`` adds the layers that ``source`` (a
``make_exploration`` or ``make_perception_station`` Diagram in the builder, or the ``Exploration``
systems of ``exploration.add_exploration``) has ports for; ``exploration.make_exploration``
calls it.

Replays. Meshcat recordings (``StartRecording`` / ``StaticHtml``) keep transforms and
properties but not ``SetObject`` calls. So a layer built with ``record=True`` draws each
new content into a new Meshcat path and records its visibility: hidden at t = 0, shown
from the time it was drawn (and, for the layers whose content is replaced, hidden again
when the next one is drawn). The contact points are drawn in chunks (the points new
since the last publish), so the replayed cloud grows as it did. The belief bars only
change their ``scale`` property, which the recording keeps. The drawn objects all live
in the page, so a replay holds every snapshot: keep ``period`` coarse (0.25 s or so)
for long episodes. Without ``record`` each layer redraws one path in place.

Like MeshcatVisualizer, a layer is a view: it keeps what it has drawn in Python (not
in the Context) and starts over when time goes back (a new episode).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry import Box, Meshcat, Rgba
from pydrake.math import RigidTransform
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_tactile import checks

FINGER_COLOURS: dict[str, tuple[float, float, float]] = {
    "left": (0.05, 0.05, 0.05),
    "right": (1.0, 1.0, 1.0),
}
"""RGB of each finger's contact points (the pads are keyed "left" and "right"): black
and white, which stand out on every library object's colour (orange, blue, green,
yellow, purple, grey, red, light blue)."""

SHAPE_COLOUR = (0.55, 0.20, 0.85)
"""RGB of the predicted-shape points."""

VOXEL_COLOUR_MODES = ("p", "entropy")


def _cloud(points: np.ndarray, rgb: np.ndarray | None = None) -> PointCloud:
    """A Drake PointCloud of (N, 3) points, with (N, 3) colours in [0, 1] if given."""
    points = np.asarray(points, float).reshape(-1, 3)
    fields = BaseField.kXYZs | (BaseField.kRGBs if rgb is not None else 0)
    cloud = PointCloud(len(points), Fields(fields))
    if len(points):
        cloud.mutable_xyzs()[:] = points.T
        if rgb is not None:
            cloud.mutable_rgbs()[:] = np.clip(np.asarray(rgb) * 255.0, 0, 255).astype(np.uint8).T
    return cloud


_OCTAHEDRON_V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
_OCTAHEDRON_F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4], [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])


def blobs(points: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """A triangle mesh of one octahedron of ``radius`` per point: (vertices 3 x 6N,
    faces 3 x 8N) for ``Meshcat.SetTriangleMesh``. Unlike the square sprites of a point
    cloud, a blob centred on a surface pokes out of it, so it is not hidden by the face."""
    points = np.asarray(points, float).reshape(-1, 3)
    v = (points[:, None, :] + radius * _OCTAHEDRON_V[None]).reshape(-1, 3)
    f = (_OCTAHEDRON_F[None] + 6 * np.arange(len(points))[:, None, None]).reshape(-1, 3)
    return np.asfortranarray(v.T), np.asfortranarray(f.T.astype(np.int32))


def p_colours(p: np.ndarray) -> np.ndarray:
    """(M, 3) RGB for occupancy estimates p in [0, 1]: blue (free) to red (occupied)."""
    p = np.clip(np.asarray(p, float), 0.0, 1.0)[:, None]
    free, unsure, occupied = np.array([0.2, 0.45, 1.0]), np.array([0.92, 0.92, 0.92]), np.array([0.9, 0.1, 0.1])
    return np.where(p < 0.5, free + (unsure - free) * (2 * p), unsure + (occupied - unsure) * (2 * p - 1))


def entropy_colours(h: np.ndarray) -> np.ndarray:
    """(M, 3) RGB for cell entropies h in [0, ln 2] nats: dark (certain) to yellow."""
    s = np.clip(np.asarray(h, float) / math.log(2.0), 0.0, 1.0)[:, None]
    return np.array([0.15, 0.1, 0.35]) + (np.array([1.0, 0.85, 0.1]) - np.array([0.15, 0.1, 0.35])) * s


class _Layer(LeafSystem):
    """Publishes periodically (from t = 0) and on ForcedPublish; ``_draw(context)`` does
    the work. ``_snapshot(path_of, draw, replace)`` puts new content either in place
    (live) or in a new recorded path (``record``)."""

    def __init__(self, meshcat: Meshcat, prefix: str, period: float, record: bool):
        super().__init__()
        period = checks.period("layer period", period)
        self._meshcat = meshcat
        self.prefix = "/" + prefix.strip("/")
        self.period = period
        self.record = bool(record)
        self._count = 0
        self._shown: str | None = None
        self._last_time = -math.inf
        self.DeclarePeriodicPublishEvent(period, 0.0, self._on_publish)
        self.DeclareForcedPublishEvent(self._on_publish)

    def _on_publish(self, context) -> EventStatus:
        t = context.get_time()
        if t < self._last_time:
            self.clear()
        self._last_time = t
        self._draw(context)
        return EventStatus.Succeeded()

    def clear(self) -> None:
        """Forgets what was drawn and deletes this layer's objects."""
        self._meshcat.Delete(self.prefix)
        self._count = 0
        self._shown = None
        self._reset()

    def _reset(self) -> None:
        pass

    def _draw(self, context) -> None:
        raise NotImplementedError

    def _new_path(self, name: str, t: float, replace: bool) -> str:
        """Where to draw new content at time t: ``prefix/name`` live; with ``record`` a
        fresh ``prefix/name/k``, whose visibility is recorded (hidden before t; shown
        from t; the previous one hidden from t when ``replace``)."""
        if not self.record:
            return f"{self.prefix}/{name}"
        path = f"{self.prefix}/{name}/{self._count}"
        self._count += 1
        return path

    def _recorded_show(self, path: str, t: float, replace: bool) -> None:
        if not self.record:
            return
        m = self._meshcat
        m.SetProperty(path, "visible", False, 0.0)
        m.SetProperty(path, "visible", True, t)
        if replace and self._shown is not None:
            m.SetProperty(self._shown, "visible", False, t)
        if replace:
            self._shown = path


class ContactPointsLayer(_Layer):
    """The accumulated contact points, coloured by finger (drawn as small blobs of
    ``point_size`` diameter).

    .. pydrake_system::

        name: ContactPointsLayer
        input_ports:
        - point_cloud
        - p_WC
        - touch

    Input ports:
      point_cloud: the ContactPointCloud's cloud (world frame).
      p_WC (3 n): the sensor's contact point of each pad (to tell which finger each new
        point came from: the nearest pad's contact point).
      touch (n): the sensor's touch flags (pads that touch are preferred).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        pad_names=("left", "right"),
        period: float = 0.05,
        record: bool = False,
        point_size: float = 0.01,
        prefix: str = "contact_points",
    ):
        super().__init__(meshcat, prefix, period, record)
        self.pad_names = tuple(pad_names)
        n = len(self.pad_names)
        self.point_size = float(point_size)
        self.DeclareAbstractInputPort("point_cloud", _abstract(PointCloud(0)))
        self.DeclareVectorInputPort("p_WC", 3 * n)
        self.DeclareVectorInputPort("touch", n)
        self._reset()

    def _reset(self) -> None:
        self._points = np.zeros((0, 3))
        self._labels = np.zeros(0, dtype=int)

    def points_by_finger(self) -> dict[str, np.ndarray]:
        """The points drawn so far, (N, 3) per pad name."""
        return {side: self._points[self._labels == i] for i, side in enumerate(self.pad_names)}

    def _draw(self, context) -> None:
        cloud = self.GetInputPort("point_cloud").Eval(context)
        xyz = cloud.xyzs().T if cloud.size() else np.zeros((0, 3))
        if len(xyz) < len(self._points):
            self.clear()
        new = np.asarray(xyz[len(self._points) :], float)
        if len(new) == 0 and self._count + len(self._points) > 0:
            return
        labels = self._label(context, new)
        self._points = np.vstack([self._points, new])
        self._labels = np.concatenate([self._labels, labels])
        t = context.get_time()
        for i, side in enumerate(self.pad_names):
            rgba = Rgba(*FINGER_COLOURS.get(side, (0.9, 0.9, 0.2)), 1.0)
            if self.record:
                chunk = new[labels == i]
                if len(chunk):
                    path = self._new_path(side, t, replace=False)
                    self._meshcat.SetTriangleMesh(path, *blobs(chunk, 0.5 * self.point_size), rgba)
                    self._recorded_show(path, t, replace=False)
            else:
                pts = self._points[self._labels == i]
                if len(pts):
                    self._meshcat.SetTriangleMesh(f"{self.prefix}/{side}", *blobs(pts, 0.5 * self.point_size), rgba)
                else:
                    self._meshcat.Delete(f"{self.prefix}/{side}")

    def _label(self, context, new: np.ndarray) -> np.ndarray:
        if len(new) == 0:
            return np.zeros(0, dtype=int)
        n = len(self.pad_names)
        p_WC = np.asarray(self.GetInputPort("p_WC").Eval(context), float).reshape(n, 3)
        touch = np.asarray(self.GetInputPort("touch").Eval(context), float) > 0.5
        valid = np.all(np.isfinite(p_WC), axis=1)
        use = touch & valid if np.any(touch & valid) else valid
        if not np.any(use):
            return np.zeros(len(new), dtype=int)
        d = np.linalg.norm(new[:, None, :] - p_WC[None, :, :], axis=2)
        d[:, ~use] = np.inf
        return np.argmin(d, axis=1)


class VoxelLayer(_Layer):
    """The voxel map's observed cells (N_o + N_f > 0), as points one cell wide,
    coloured by p_c (``colour_by="p"``) or by the cell entropy (``"entropy"``).

    .. pydrake_system::

        name: VoxelLayer
        input_ports:
        - voxel_cells

    Input ports:
      voxel_cells: the VoxelEntropyMap's VoxelSnapshot.
    Cells with p_c below ``min_p`` are left out (``min_p=0.5`` shows only the cells that
    the pads have found occupied more often than free). Cells with p_c < 0.5 are drawn
    ``free_scale`` of a cell wide, the others ``point_scale``: the many cells the pads
    swept through stay out of the way of the few they found occupied. ``opacity``: of
    the points (1 opaque).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        period: float = 0.1,
        record: bool = False,
        colour_by: str = "p",
        min_p: float = 0.0,
        point_scale: float = 0.9,
        free_scale: float = 0.3,
        prefix: str = "voxels",
        opacity: float = 1.0,
    ):
        super().__init__(meshcat, prefix, period, record)
        if colour_by not in VOXEL_COLOUR_MODES:
            raise ValueError(f"colour_by {colour_by!r}; valid are {', '.join(VOXEL_COLOUR_MODES)}")
        self.colour_by = colour_by
        self.min_p = float(min_p)
        self.point_scale = float(point_scale)
        self.free_scale = float(free_scale)
        self.opacity = float(opacity)
        from drake_tactile.systems.voxel_entropy_map import VoxelSnapshot

        self.DeclareAbstractInputPort("voxel_cells", _abstract(VoxelSnapshot()))
        self._reset()

    def _reset(self) -> None:
        self._key = None

    def _draw(self, context) -> None:
        snap = self.GetInputPort("voxel_cells").Eval(context)
        key = (len(snap.flat), int(np.sum(snap.n_o)), int(np.sum(snap.n_f)))
        if key == self._key:
            return
        self._key = key
        keep = np.asarray(snap.p) >= self.min_p
        if self.colour_by == "p":
            rgb = p_colours(np.asarray(snap.p)[keep])
        else:
            from drake_tactile.systems.voxel_entropy_map import cell_entropy

            rgb = entropy_colours(cell_entropy(np.asarray(snap.n_o)[keep], np.asarray(snap.n_f)[keep]))
        t = context.get_time()
        path = self._new_path("cells", t, replace=True)
        p_W, p = np.asarray(snap.p_W)[keep], np.asarray(snap.p)[keep]
        resolution = snap.resolution or 0.0075
        for part, mask, scale in (("occupied", p >= 0.5, self.point_scale), ("free", p < 0.5, self.free_scale)):
            self._meshcat.SetObject(
                f"{path}/{part}", _cloud(p_W[mask], rgb[mask]), scale * resolution, Rgba(1, 1, 1, self.opacity)
            )
        self._recorded_show(path, t, replace=True)


class ShapeLayer(_Layer):
    """The encoder's predicted shape: ``n_points`` points sampled from the GMM decoded
    from the input code (``add_meshcat_layers`` connects ``shape_code``'s), shifted to
    the world by ``p_WO`` (the object frame the encoder works in), ``opacity`` (1 opaque).

    .. pydrake_system::

        name: ShapeLayer
        input_ports:
        - z

    Input ports:
      z (latent size): a latent code (connect the ShapeBelief's z_completed, or z).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        model,
        p_WO,
        period: float = 0.25,
        record: bool = False,
        n_points: int = 512,
        point_size: float = 0.0025,
        seed: int = 0,
        prefix: str = "predicted_shape",
        opacity: float = 0.9,
    ):
        super().__init__(meshcat, prefix, period, record)
        self._model = model
        self._p_WO = np.asarray(p_WO, float).reshape(3)
        self.n_points = int(n_points)
        self.point_size = float(point_size)
        self.seed = int(seed)
        self.opacity = float(opacity)
        self.DeclareVectorInputPort("z", int(model.latent_dim))
        self._reset()

    def _reset(self) -> None:
        self._z = None

    def _draw(self, context) -> None:
        z = np.asarray(self.GetInputPort("z").Eval(context), float).copy()
        if self._z is not None and np.array_equal(z, self._z):
            return
        self._z = z
        p_O = self._model.sample_from_codes(z[None], self.n_points, self.seed)[0]
        t = context.get_time()
        path = self._new_path("points", t, replace=True)
        self._meshcat.SetObject(path, _cloud(p_O + self._p_WO), self.point_size, Rgba(*SHAPE_COLOUR, self.opacity))
        self._recorded_show(path, t, replace=True)


class BeliefLayer(_Layer):
    """The belief over the reference objects: one bar per object, ``max_height`` m tall
    at belief 1, in a row along world y at ``p_W_base`` (beside the table's object),
    each behind a small copy of its object (for library objects).

    .. pydrake_system::

        name: BeliefLayer
        input_ports:
        - belief

    Input ports:
      belief (number of references).
    """

    def __init__(
        self,
        meshcat: Meshcat,
        reference_names,
        p_W_base=(0.45, 0.42, 0.0),
        period: float = 0.25,
        record: bool = False,
        max_height: float = 0.2,
        spacing: float = 0.07,
        prefix: str = "belief",
    ):
        super().__init__(meshcat, prefix, period, record)
        self.reference_names = list(reference_names)
        self.max_height = float(max_height)
        self._base = np.asarray(p_W_base, float).reshape(3)
        self.spacing = float(spacing)
        self.DeclareVectorInputPort("belief", len(self.reference_names))
        self._setup()

    def _bar(self, i: int) -> str:
        return f"{self.prefix}/{self.reference_names[i]}/bar"

    def _setup(self) -> None:
        from drake_tactile.objects import LIBRARY_OBJECTS, load_object_mesh

        m = self._meshcat
        n = len(self.reference_names)
        for i, name in enumerate(self.reference_names):
            x = self._base + [0.0, (i - (n - 1) / 2) * self.spacing, 0.0]
            colour = _palette(i)
            m.SetTransform(f"{self.prefix}/{name}", RigidTransform(x))
            m.SetObject(f"{self._bar(i)}/unit", Box(0.03, 0.03, 1.0), Rgba(*colour, 0.9))
            m.SetTransform(f"{self._bar(i)}/unit", RigidTransform([0.0, 0.0, 0.5]))
            m.SetProperty(self._bar(i), "scale", [1.0, 1.0, 1e-3])
            if name in LIBRARY_OBJECTS:
                mesh = load_object_mesh(name)
                v = np.asarray(mesh.vertices) * (0.035 / max(float(np.ptp(mesh.vertices, axis=0).max()), 1e-9))
                m.SetTriangleMesh(
                    f"{self.prefix}/{name}/icon", v.T, np.asarray(mesh.faces, np.int32).T, Rgba(*colour, 1.0)
                )
                m.SetTransform(f"{self.prefix}/{name}/icon", RigidTransform([-0.05, 0.0, 0.0]))

    def clear(self) -> None:
        """Deletes the layer from Meshcat and draws its bars anew at zero height (the next belief redraws them)."""
        self._meshcat.Delete(self.prefix)
        self._last = None
        self._setup()

    def _reset(self) -> None:
        self._last = None

    def _draw(self, context) -> None:
        belief = np.asarray(self.GetInputPort("belief").Eval(context), float)
        if getattr(self, "_last", None) is not None and np.array_equal(belief, self._last):
            return
        self._last = belief.copy()
        t = context.get_time()
        for i, b in enumerate(belief):
            scale = [1.0, 1.0, max(1e-3, float(b) * self.max_height)]
            self._meshcat.SetProperty(self._bar(i), "scale", scale, t if self.record else None)


def _palette(i: int) -> tuple[float, float, float]:
    colours = [
        (0.89, 0.47, 0.1),
        (0.17, 0.63, 0.17),
        (0.58, 0.4, 0.74),
        (0.84, 0.15, 0.16),
        (0.12, 0.47, 0.71),
        (0.55, 0.34, 0.29),
        (0.89, 0.47, 0.76),
        (0.5, 0.5, 0.5),
        (0.74, 0.74, 0.13),
        (0.09, 0.75, 0.81),
    ]
    return colours[i % len(colours)]


def _abstract(value):
    from pydrake.common.value import AbstractValue

    return AbstractValue.Make(value)


def shape_code(shape_model) -> str:
    """The code whose decoding the predicted-shape layer draws: "z_completed" (z') for an
    encoder whose Hopfield memory holds whole objects, which z' completes a touched one
    to; "z" for an encoder with a completion memory (the general encoders, trained on the
    shape corpus), whose z from touches is the closer shape on unseen objects (the corpus
    table's "CD 20 touches" against "CD 20 touches, z'", ``docs/general_encoder.md``)."""
    return "z" if getattr(shape_model, "completion_memory", None) is not None else "z_completed"


def add_meshcat_layers(
    builder,
    source,
    meshcat: Meshcat,
    record: bool = False,
    period: float = 0.1,
    shape_model=None,
    voxel_colour_by: str = "p",
    layers=None,
) -> dict:
    """Adds the layers that ``source`` (a system in ``builder`` with the exploration's
    output ports: point_cloud, p_WC, touch; voxel_cells; z, z_completed, belief) can feed,
    connected to it. ``shape_model`` (a ShapeBeliefModel) enables the predicted-shape
    layer, drawn from the code ``shape_code`` picks. ``layers`` restricts to some of
    "contact_points", "voxels", "shape", "belief". Returns the added layers by name.

    The belief and shape layers publish every ``max(period, 0.25)`` s (they change
    once per action step at most).
    """
    from drake_tactile.exploration import Exploration, shape_belief
    from drake_tactile.station import PAD_NAMES

    def has(name):
        return source.HasOutputPort(name)

    # The ShapeBelief behind z_completed and belief: the handles' or the Diagram's subsystem.
    if isinstance(source, Exploration):
        belief_system = source.shape_belief
    else:
        belief_system = shape_belief(source) if hasattr(source, "HasSubsystemNamed") else None

    wanted = set(layers) if layers is not None else {"contact_points", "voxels", "shape", "belief"}
    added = {}
    if "contact_points" in wanted and has("point_cloud") and has("p_WC") and has("touch"):
        layer = builder.AddNamedSystem("contact_points_layer", ContactPointsLayer(meshcat, PAD_NAMES, period, record))
        for name in ("point_cloud", "p_WC", "touch"):
            builder.Connect(source.GetOutputPort(name), layer.GetInputPort(name))
        added["contact_points"] = layer
    if "voxels" in wanted and has("voxel_cells"):
        layer = builder.AddNamedSystem("voxel_layer", VoxelLayer(meshcat, period, record, voxel_colour_by))
        builder.Connect(source.GetOutputPort("voxel_cells"), layer.GetInputPort("voxel_cells"))
        added["voxels"] = layer
    slow = max(period, 0.25)
    code = shape_code(shape_model) if shape_model is not None else None
    if "shape" in wanted and code is not None and has(code) and belief_system is not None:
        p_WO = belief_system.p_WO
        layer = builder.AddNamedSystem("shape_layer", ShapeLayer(meshcat, shape_model, p_WO, slow, record))
        builder.Connect(source.GetOutputPort(code), layer.GetInputPort("z"))
        added["shape"] = layer
    if "belief" in wanted and has("belief"):
        names = [] if belief_system is None else list(belief_system.reference_names)
        if not names:
            names = [f"object {i}" for i in range(source.GetOutputPort("belief").size())]
        layer = builder.AddNamedSystem("belief_layer", BeliefLayer(meshcat, names, period=slow, record=record))
        builder.Connect(source.GetOutputPort("belief"), layer.GetInputPort("belief"))
        added["belief"] = layer
    return added
