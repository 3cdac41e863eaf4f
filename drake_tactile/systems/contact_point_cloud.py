"""ContactPointCloud: the explored area of an episode as a Drake PointCloud.

At each sample (a periodic unrestricted update every ``sample_period``, from t = 0),
every pad whose touch flag is set contributes its contact point p_WC (world frame):

* a point closer than ``merge_spacing`` to a point already in the cloud is merged
  into it (the cloud keeps the earlier point; the new one only counts as a merge), so
  the cloud holds non-overlapping contact points at least ``merge_spacing`` apart;
* otherwise it is appended while the cloud holds fewer than ``capacity`` points;
* when the cloud is full, new distinct points are dropped and counted (the policy
  keeps the first ``capacity`` distinct contacts of the episode: the cloud never
  changes under the encoder except by growing).

The points live in the Context as abstract state (an (N, 3) array), whose default is
the empty cloud: ``SetDefaultContext`` (DrakeGymEnv's reset) clears it.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem


class CloudState:
    """The accumulated points (``points``, (N, 3), m, world frame) and counts of merged
    and dropped samples."""

    def __init__(self, points=None, merged: int = 0, dropped: int = 0):
        self.points = np.empty((0, 3)) if points is None else points
        self.merged = merged
        self.dropped = dropped

    def __deepcopy__(self, memo):
        return CloudState(self.points.copy(), self.merged, self.dropped)


class ContactPointCloud(LeafSystem):
    """Accumulates the pads' touch points into a world-frame point cloud.

    Input ports:
      touch (n): per pad, 1 for a touch.
      p_WC (3 n): per pad, the contact point in the world (m).
    Output ports:
      point_cloud (abstract pydrake.perception.PointCloud, XYZ fields): the cloud.
      num_points (1): the number of points in the cloud.
    """

    def __init__(self, sample_period: float, capacity: int = 4096, merge_spacing: float = 0.002, num_pads: int = 2):
        super().__init__()
        sample_period = float(sample_period)
        if not math.isfinite(sample_period) or sample_period <= 0:
            raise ValueError(f"sample_period {sample_period!r} must be a finite time > 0 (s)")
        if int(capacity) != capacity or capacity < 1:
            raise ValueError(f"point cloud capacity {capacity!r} must be an integer >= 1")
        merge_spacing = float(merge_spacing)
        if not math.isfinite(merge_spacing) or merge_spacing < 0:
            raise ValueError(f"merge_spacing {merge_spacing!r} must be finite and >= 0 (m)")
        self.sample_period = sample_period
        self.capacity = int(capacity)
        self.merge_spacing = merge_spacing
        self.num_pads = int(num_pads)
        self._touch = self.DeclareVectorInputPort("touch", self.num_pads)
        self._p_WC = self.DeclareVectorInputPort("p_WC", 3 * self.num_pads)
        self._cloud = self.DeclareAbstractState(AbstractValue.Make(CloudState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(sample_period, 0.0, self._sample)
        state = {self.abstract_state_ticket(self._cloud)}
        self.DeclareAbstractOutputPort(
            "point_cloud", lambda: AbstractValue.Make(PointCloud(0, Fields(BaseField.kXYZs))), self._calc_cloud, state
        )
        self.DeclareVectorOutputPort("num_points", 1, self._calc_num_points, state)

    def _sample(self, context, state) -> EventStatus:
        touch = np.asarray(self._touch.Eval(context), dtype=float)
        if not np.all(np.isfinite(touch)):
            raise ValueError(f"ContactPointCloud input touch = {touch.tolist()} is not finite; valid are 0 and 1")
        if not np.any(touch > 0.5):
            return EventStatus.DidNothing()
        p_WC = np.asarray(self._p_WC.Eval(context), dtype=float).reshape(self.num_pads, 3)
        cloud: CloudState = state.get_mutable_abstract_state(self._cloud).get_mutable_value()
        for i in np.flatnonzero(touch > 0.5):
            p = p_WC[i]
            if not np.all(np.isfinite(p)):
                raise ValueError(f"ContactPointCloud input p_WC of pad {i} = {p.tolist()} is not finite while it touches")
            self.add_point(cloud, p)
        return EventStatus.Succeeded()

    def add_point(self, cloud: CloudState, p_W) -> str:
        """Adds ``p_W`` to ``cloud`` by the merge and capacity policy; returns what
        happened: "added", "merged" or "dropped"."""
        p_W = np.asarray(p_W, dtype=float)
        pts = cloud.points
        if len(pts):
            d2 = np.einsum("ij,ij->i", pts - p_W, pts - p_W)
            if d2.min() < self.merge_spacing**2:
                cloud.merged += 1
                return "merged"
        if len(pts) >= self.capacity:
            cloud.dropped += 1
            return "dropped"
        cloud.points = np.vstack([pts, p_W[None, :]])
        return "added"

    def cloud_state(self, context) -> CloudState:
        """The accumulated CloudState (``context``: the root context)."""
        return self.GetMyContextFromRoot(context).get_abstract_state(self._cloud).get_value()

    def _calc_cloud(self, context, output) -> None:
        pts = context.get_abstract_state(self._cloud).get_value().points
        cloud = PointCloud(len(pts), Fields(BaseField.kXYZs))
        if len(pts):
            cloud.mutable_xyzs()[:] = pts.T
        output.set_value(cloud)

    def _calc_num_points(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, len(context.get_abstract_state(self._cloud).get_value().points))
