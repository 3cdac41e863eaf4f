"""ShapeFrontier: where the predicted shape has not been touched yet, as a few numbers.

The shape codes z, z' mean something only to the encoder that made them; on a shape
unlike its training shapes a policy reading them reads noise. The frontier is what
the codes predict, in the world: the surface decoded from z' (the completed shape) that
no contact point has explored yet, seen from the hand. Its four numbers mean the same
on any object and any encoder:

* ``p_MT_W`` (3): from the midpoint M of the two pad faces to T, the predicted surface
  point nearest to M that is farther than ``explored_radius`` from every contact point
  (zero when the whole predicted surface is explored);
* ``unexplored`` (1): the fraction of the predicted surface samples that are unexplored.

The predicted surface is ``n_samples`` points of the GMM decoded from z' (a fixed seed,
so the same z' gives the same points), in the object frame O shifted into the world by
p_WO, as ShapeBelief's cloud is, less the samples no touch can reach: those below
``min_height`` (the table and its contact band) and those outside the encoder's workspace
cube. The decoded surface lies some millimetres from the true one, so a predicted point
counts as explored within ``explored_radius`` (1.5 cm) of a contact point.

Built without a model, it is the *true* frontier: the same four numbers on the object's
own surface (``n_samples`` points sampled by area, set at each reset by
``set_true_surface``) instead of the decoded one. It knows what no robot knows, the shape
itself, so it is a diagnostic: the most a policy can gain from the frontier with a
perfect encoder (``observation="true_frontier"``).

.. pydrake_system::

    name: ShapeFrontier
    input_ports:
    - z_completed (with a model)
    - point_cloud
    - body_poses
    output_ports:
    - frontier
"""

from __future__ import annotations

import numpy as np
import trimesh
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.perception import PointCloud
from pydrake.systems.framework import BasicVector, LeafSystem
from scipy.spatial import cKDTree

from drake_tactile import checks

FRONTIER_SIZE = 4
"""Values of the ``frontier`` output: p_MT_W (3) and the unexplored fraction (1)."""


class ShapeFrontier(LeafSystem):
    """The unexplored part of the surface that z' predicts (or of the true surface, without
    a model), relative to the hand.

    Args:
        model: the ShapeBeliefModel whose decoder turns z' into a surface; None: the
            object's true surface, given by ``set_true_surface`` after each reset.
        p_WO: the object frame's origin in the world (m), as ShapeBelief's.
        pad_bodies: the two pad bodies' indices in ``body_poses``.
        p_BPadFace: (3,) the pad face's centre in its pad body's frame (m), as the
            ObservationAssembler's.
        explored_radius: a predicted point within this distance (m) of a contact point
            counts as explored.
        n_samples: surface points decoded from z' (or sampled from the true surface).
        min_height: predicted points below this world height (m) are left out (the
            table's contact band; -inf without a table).

    Input ports:
      z_completed: z' (the model's latent size; only with a model).
      point_cloud: the contact points (world frame).
      body_poses: the plant's body poses (vector of RigidTransform).
    Output ports:
      frontier: [p_MT_W (3), unexplored fraction (1)].
    """

    def __init__(
        self,
        model,
        p_WO,
        pad_bodies,
        p_BPadFace,
        explored_radius: float = 0.015,
        n_samples: int = 256,
        min_height: float = -np.inf,
    ):
        super().__init__()
        checks.positive("explored_radius", explored_radius, "m")
        if np.isnan(min_height) or min_height == np.inf:
            raise ValueError(f"min_height = {min_height!r} must be a number or -inf (m)")
        if int(n_samples) != n_samples or n_samples < 1:
            raise ValueError(f"n_samples = {n_samples!r} must be an integer >= 1")
        self._model = model
        self._p_WO = np.array(checks.vector("p_WO", p_WO, 3))
        self._pad_idx = [int(i) for i in pad_bodies]
        self._p_BPadFace = np.array(checks.vector("p_BPadFace", p_BPadFace, 3))
        self.explored_radius = float(explored_radius)
        self.n_samples = int(n_samples)
        self.min_height = float(min_height)
        if model is None:
            # The true surface p_OS, (N, 3); a parameter, so each context has its own object.
            self._true_surface = self.DeclareAbstractParameter(AbstractValue.Make(np.zeros((0, 3))))
        else:
            self._workspace_center = np.asarray(model.cfg.workspace_center, dtype=float)
            self._workspace_half_extent = float(model.cfg.workspace_half_extent)
            self._z = self.DeclareVectorInputPort("z_completed", model.latent_dim)
        self._cloud = self.DeclareAbstractInputPort("point_cloud", AbstractValue.Make(PointCloud(0)))
        self._poses = self.DeclareAbstractInputPort("body_poses", AbstractValue.Make([RigidTransform()]))
        self.DeclareVectorOutputPort("frontier", FRONTIER_SIZE, self._calc)

    @property
    def is_true(self) -> bool:
        """Whether this is the true frontier (built without a model)."""
        return self._model is None

    def predicted_surface(self, z_completed: np.ndarray) -> np.ndarray:
        """(N, 3) points of the surface decoded from ``z_completed`` that a touch can reach,
        world frame (m): of ``n_samples``, those inside the workspace cube and above
        ``min_height``."""
        p_OS = self._model.sample_from_codes(np.asarray(z_completed)[None], self.n_samples, seed=0)[0]
        inside = (np.abs(p_OS - self._workspace_center) <= self._workspace_half_extent).all(axis=1)
        p_WS = p_OS[inside] + self._p_WO
        return p_WS[p_WS[:, 2] >= self.min_height]

    def set_true_surface(self, context, mesh_O: trimesh.Trimesh) -> None:
        """The true frontier's object: ``n_samples`` points of ``mesh_O`` (frame O, as the
        station places it) sampled by area with a fixed seed, in this system's
        ``context``. Call it after each reset (a reset restores the default, no surface)."""
        if not self.is_true:
            raise ValueError("set_true_surface is for the true frontier; this ShapeFrontier decodes z'")
        p_OS, _ = trimesh.sample.sample_surface(mesh_O, self.n_samples, seed=0)
        context.get_mutable_abstract_parameter(self._true_surface).set_value(np.asarray(p_OS))

    def _surface(self, context) -> np.ndarray:
        if not self.is_true:
            return self.predicted_surface(self._z.Eval(context))
        p_OS = context.get_abstract_parameter(self._true_surface).get_value()
        if not len(p_OS):
            raise RuntimeError(
                "the true ShapeFrontier has no surface: call set_true_surface(context, mesh_O) after each "
                "reset (TactileExploreEnv does)"
            )
        p_WS = p_OS + self._p_WO
        return p_WS[p_WS[:, 2] >= self.min_height]

    def _calc(self, context, output: BasicVector) -> None:
        p_WS = self._surface(context)
        cloud: PointCloud = self._cloud.Eval(context)
        if cloud.size():
            distance, _ = cKDTree(cloud.xyzs().T).query(p_WS, distance_upper_bound=self.explored_radius)
            unexplored = p_WS[np.isinf(distance)]
        else:
            unexplored = p_WS
        X_WB = self._poses.Eval(context)
        p_WM = np.mean([X_WB[i] @ self._p_BPadFace for i in self._pad_idx], axis=0)
        p_MT_W = np.zeros(3)
        if len(unexplored):
            p_MT_W = unexplored[np.argmin(((unexplored - p_WM) ** 2).sum(axis=1))] - p_WM
        fraction = len(unexplored) / len(p_WS) if len(p_WS) else 0.0
        output.SetFromVector(np.concatenate([p_MT_W, [fraction]]))
