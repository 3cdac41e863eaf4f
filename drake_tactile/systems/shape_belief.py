"""ShapeBelief: the Shape-Belief Encoder and its Hopfield memory as a Drake LeafSystem."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import PointCloud
from pydrake.systems.framework import LeafSystem, ValueProducer


class ShapeBelief(LeafSystem):
    """Encodes the explored point cloud: z (the encoder's mu_z), z_completed (after the
    Hopfield iteration, Eq. 1) and the belief over the reference objects (Eq. 9).

    The cloud arrives in the world frame; the encoder works in the object frame O
    (footprint centre on the table, the frame its workspace cube is defined in), so the
    points are shifted by p_WO. The encoding is one cache entry that depends only on the
    cloud: it is computed when an output is evaluated after the cloud changed, so under
    the gym env (one observation per action step) it runs once per action step, not
    once per physics step.

    .. pydrake_system::

        name: ShapeBelief
        input_ports:
        - point_cloud
        output_ports:
        - z
        - z_completed
        - belief

    Input ports:
      point_cloud: a pydrake.perception.PointCloud (world frame).
    Output ports:
      z (latent_size), z_completed (latent_size), belief (number of reference objects).
    """

    def __init__(self, model, p_WO):
        super().__init__()
        if model.memory is None:
            raise ValueError("the ShapeBeliefModel has no Hopfield memory (call build_memory first)")
        self._model = model
        self._p_WO = np.asarray(p_WO, dtype=float).reshape(3)
        self.reference_names = list(model.memory_names)
        empty = model.encode(np.zeros((0, 3)))
        self.latent_size = int(empty.z.shape[0])
        self._cloud = self.DeclareAbstractInputPort("point_cloud", AbstractValue.Make(PointCloud(0)))
        self._encoding = self.DeclareCacheEntry(
            "encoding",
            ValueProducer(allocate=AbstractValue.Make(empty).Clone, calc=self._encode),
            {self._cloud.ticket()},
        )
        n_ref = len(self.reference_names)
        prereq = {self._encoding.ticket()}
        self.DeclareVectorOutputPort("z", self.latent_size, lambda c, o: o.SetFromVector(self._get(c).z), prereq)
        self.DeclareVectorOutputPort(
            "z_completed", self.latent_size, lambda c, o: o.SetFromVector(self._get(c).z_completed), prereq
        )
        self.DeclareVectorOutputPort("belief", n_ref, lambda c, o: o.SetFromVector(self._get(c).belief), prereq)

    def _encode(self, context, value: AbstractValue) -> None:
        cloud: PointCloud = self._cloud.Eval(context)
        p_OC = cloud.xyzs().T.astype(float) - self._p_WO if cloud.size() else np.zeros((0, 3))
        value.set_value(self._model.encode(p_OC))

    def _get(self, context):
        return self._encoding.Eval(context)

    @property
    def model(self):
        """The ShapeBeliefModel (encoder and Hopfield memory) this system evaluates."""
        return self._model

    @property
    def p_WO(self) -> np.ndarray:
        """The object frame O's origin in the world (m): where the cloud is shifted from."""
        return self._p_WO.copy()

    def encoding(self, context):
        """The full BeliefOutput (including belief_completed and point counts)."""
        return self._get(context)
