"""ExplorationReward: the training reward and the paper's explored-area count.

Table III of the paper reports "the total number of non-overlapping contact points";
here that is ``contact_points``: the points of the ContactPointCloud (already merged at
its spacing) that lie above the table plane, so that rubbing the table is not counted
as exploring the object (the sensor itself cannot tell the two apart).

This is the one place the reward is assembled. The reward of one action step is

    reward = reward_scale * (information_gain + contact_reward * (new contact points in the step))

With ``contact_reward = 0`` and ``reward_scale = 1`` (the defaults) it is exactly Eq. 7,
in nats. Training gives ``reward_scale`` < 1 (``TrainConfig.reward_scale``): Eq. 7 reaches
~100 nats per step, which SAC learns from poorly. Why a contact term at
all: with the pads marking every cell they sweep as free (Section IV-C), newly seen
free space earns ~98% of Eq. 7's gain (random motion collects hundreds of nats without
touching anything), and free space looks the same whatever the object, so Eq. 7 alone
gives a shape-dependent policy nothing to gain over a shape-independent one.

The step's start count is latched by a periodic update at the action period, which
fires together with the VoxelEntropyMap's step latch (both see the state before the
samples at that time), so after ``AdvanceTo(k T)`` both terms cover the same samples
k T - T, ..., k T - dt.
"""

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import PointCloud
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from drake_tactile import checks


class ExplorationReward(LeafSystem):
    """Eq. 7's information gain plus a contact-point term: the env's one reward.

    .. pydrake_system::

        name: ExplorationReward
        input_ports:
        - information_gain
        - point_cloud
        output_ports:
        - reward
        - contact_points

    Input ports:
      information_gain (1): Eq. 7 over the action step (from the VoxelEntropyMap).
      point_cloud (abstract PointCloud): the contact cloud.
    Output ports:
      reward (1): reward_scale x (information_gain + contact_reward x new contact points).
      contact_points (1): cloud points above ``min_height`` (the explored area).

    Args:
      action_period: the action step T (s).
      contact_reward: nats per new contact point, >= 0.
      min_height: points at or below this z (m) are on the table and not counted.
      reward_scale: the factor on the whole reward, > 0 (1: nats).
    """

    def __init__(
        self,
        action_period: float,
        contact_reward: float = 0.0,
        min_height: float = -math.inf,
        reward_scale: float = 1.0,
    ):
        super().__init__()
        action_period = checks.period("action_period", action_period)
        self.contact_reward = checks.nonnegative("contact_reward", contact_reward, "nats per point")
        self.reward_scale = checks.positive("reward_scale", reward_scale, "reward per nat")
        self.min_height = float(min_height)
        self._gain = self.DeclareVectorInputPort("information_gain", 1)
        self._cloud = self.DeclareAbstractInputPort("point_cloud", AbstractValue.Make(PointCloud(0)))
        self._start = self.DeclareDiscreteState(1)  # contact points at the step start
        self.DeclarePeriodicDiscreteUpdateEvent(action_period, 0.0, self._latch)
        self.DeclareVectorOutputPort("reward", 1, self._calc_reward)
        self.DeclareVectorOutputPort("contact_points", 1, self._calc_points)

    def count(self, context) -> int:
        """Cloud points above ``min_height``."""
        xyz = self._cloud.Eval(context).xyzs()
        return int(np.count_nonzero(xyz[2] > self.min_height))

    def counted_points(self, context) -> np.ndarray:
        """The cloud points that ``count`` counts, p_WC as a (3, N) array."""
        xyz = self._cloud.Eval(context).xyzs()
        return xyz[:, xyz[2] > self.min_height]

    def _latch(self, context, discrete_state) -> EventStatus:
        discrete_state.set_value(self._start, [self.count(context)])
        return EventStatus.Succeeded()

    def _calc_reward(self, context, output: BasicVector) -> None:
        gain = float(self._gain.Eval(context)[0])
        new = self.count(context) - context.get_discrete_state(self._start).get_value()[0]
        output.SetAtIndex(0, self.reward_scale * (gain + self.contact_reward * new))

    def _calc_points(self, context, output: BasicVector) -> None:
        output.SetAtIndex(0, self.count(context))
