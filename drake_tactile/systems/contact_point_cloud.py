"""ContactPointCloud: the explored area of an episode as a Drake PointCloud.

At each sample (a periodic discrete update every ``sample_period``, from t = 0),
every pad whose touch flag is set contributes its contact point p_WC (world frame):

* a point closer than ``merge_spacing`` to a point already in the cloud is merged
  into it (the cloud keeps the earlier point; the new one only counts as a merge), so
  the cloud holds non-overlapping contact points at least ``merge_spacing`` apart;
* otherwise it is appended while the cloud holds fewer than ``capacity`` points;
* when the cloud is full, new distinct points are dropped and counted (the policy
  keeps the first ``capacity`` distinct contacts of the episode: the cloud never
  changes under the encoder except by growing).

Storage: the points live in the Context, in a preallocated (capacity, 3) array held as
an abstract *parameter* (a ``CloudStorage``) that the sample appends to in place, and
the counts (samples, points, merged, dropped) are discrete state; the ``point_cloud``
output is the first ``num_points`` rows. As for the VoxelEntropyMap, this avoids an
abstract-state update, which Drake applies by deep-copying the state and which
invalidates every state-dependent cache of the diagram (the plant's contact results
among them) at each sample. ``SetDefaultContext`` (DrakeGymEnv's reset) restores the
empty cloud; a state-only reset is detected and clears the points at the next sample.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_tactile import checks

_SAMPLES, _POINTS, _MERGED, _DROPPED = range(4)


class CloudStorage:
    """The cloud's point buffer: ``points`` (capacity, 3) of which the first ``count``
    rows are the cloud (m, world frame), and the number of ``samples`` absorbed."""

    def __init__(self, capacity: int):
        self.points = np.zeros((capacity, 3))
        self.count = 0
        self.samples = 0

    def __deepcopy__(self, memo):
        other = CloudStorage.__new__(CloudStorage)
        other.points = self.points.copy()
        other.count = self.count
        other.samples = self.samples
        return other


class CloudState:
    """A snapshot of the cloud: ``points`` (N, 3) (m, world frame) and the numbers of
    ``merged`` and ``dropped`` touch points."""

    def __init__(self, points, merged: int, dropped: int):
        self.points = points
        self.merged = merged
        self.dropped = dropped


class ContactPointCloud(LeafSystem):
    """Accumulates the pads' touch points into a world-frame point cloud.

    .. pydrake_system::

        name: ContactPointCloud
        input_ports:
        - touch
        - p_WC
        output_ports:
        - point_cloud
        - num_points

    Input ports:
      touch (n): per pad, 1 for a touch.
      p_WC (3 n): per pad, the contact point in the world (m).
    Output ports:
      point_cloud (abstract pydrake.perception.PointCloud, XYZ fields): the cloud.
      num_points (1): the number of points in the cloud.
    """

    def __init__(self, sample_period: float, capacity: int = 4096, merge_spacing: float = 0.002, num_pads: int = 2):
        super().__init__()
        sample_period = checks.period("sample_period", sample_period)
        if isinstance(capacity, bool) or int(capacity) != capacity or capacity < 1:
            raise ValueError(f"point cloud capacity {capacity!r} must be an integer >= 1")
        merge_spacing = checks.nonnegative("merge_spacing", merge_spacing, "m")
        self.sample_period = sample_period
        self.capacity = int(capacity)
        self.merge_spacing = merge_spacing
        self.num_pads = int(num_pads)
        self._touch = self.DeclareVectorInputPort("touch", self.num_pads)
        self._p_WC = self.DeclareVectorInputPort("p_WC", 3 * self.num_pads)
        self._counts = self.DeclareDiscreteState(4)
        self._storage = self.DeclareAbstractParameter(AbstractValue.Make(CloudStorage(self.capacity)))
        self.DeclarePeriodicDiscreteUpdateEvent(sample_period, 0.0, self._sample)
        counts = {self.discrete_state_ticket(self._counts)}
        self.DeclareAbstractOutputPort(
            "point_cloud",
            lambda: AbstractValue.Make(PointCloud(0, Fields(BaseField.kXYZs))),
            self._calc_cloud,
            counts | {self.all_parameters_ticket()},
        )
        self.DeclareVectorOutputPort("num_points", 1, self._calc_num_points, counts)

    def _sample(self, context, discrete_state) -> EventStatus:
        x = context.get_discrete_state(self._counts).get_value()
        storage: CloudStorage = context.get_abstract_parameter(self._storage).get_value()
        samples = int(x[_SAMPLES])
        if storage.samples != samples:
            if samples == 0:
                storage.count = storage.samples = 0  # the state was reset without the parameters
            else:
                raise RuntimeError(
                    f"ContactPointCloud: the context's point buffer has absorbed {storage.samples} samples but "
                    f"its state says {samples}; reset state and parameters together (SetDefaultContext)"
                )
        storage.count = int(x[_POINTS])
        merged, dropped = int(x[_MERGED]), int(x[_DROPPED])
        touch = self._touch.Eval(context).tolist()
        if not all(math.isfinite(v) for v in touch):
            raise ValueError(f"ContactPointCloud input touch = {touch} is not finite; valid are 0 and 1")
        if any(v > 0.5 for v in touch):
            p_WC = self._p_WC.Eval(context)
            touching = [i for i, v in enumerate(touch) if v > 0.5]
            for i in touching:  # checked before anything is added: a bad sample changes nothing
                if not math.isfinite(float(p_WC[3 * i : 3 * i + 3].sum())):
                    raise ValueError(
                        f"ContactPointCloud input p_WC of pad {i} = {p_WC[3 * i : 3 * i + 3].tolist()} "
                        "is not finite while it touches"
                    )
            for i in touching:
                outcome = self._add(storage, p_WC[3 * i : 3 * i + 3])
                merged += outcome == "merged"
                dropped += outcome == "dropped"
        storage.samples = samples + 1
        discrete_state.set_value(self._counts, [samples + 1, storage.count, merged, dropped])
        return EventStatus.Succeeded()

    def _add(self, storage: CloudStorage, p_W: np.ndarray) -> str:
        pts = storage.points[: storage.count]
        if storage.count:
            d = pts - p_W
            if np.einsum("ij,ij->i", d, d).min() < self.merge_spacing**2:
                return "merged"
        if storage.count >= self.capacity:
            return "dropped"
        storage.points[storage.count] = p_W
        storage.count += 1
        return "added"

    def cloud_state(self, context) -> CloudState:
        """A copy of the cloud's points and its merge and drop counts (``context``: the
        root context)."""
        mine = self.GetMyContextFromRoot(context)
        x = mine.get_discrete_state(self._counts).get_value()
        points = mine.get_abstract_parameter(self._storage).get_value().points[: int(x[_POINTS])].copy()
        return CloudState(points, int(x[_MERGED]), int(x[_DROPPED]))

    def _calc_cloud(self, context, output) -> None:
        n = int(context.get_discrete_state(self._counts).get_value()[_POINTS])
        pts = context.get_abstract_parameter(self._storage).get_value().points[:n]
        cloud = PointCloud(n, Fields(BaseField.kXYZs))
        if n:
            cloud.mutable_xyzs()[:] = pts.T
        output.set_value(cloud)

    def _calc_num_points(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, context.get_discrete_state(self._counts).get_value()[_POINTS])
