"""JointDeltaCommander: turns the 7-value action into joint targets for the PD actuators."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

ACTION_SIZE = 7
"""Six arm joint increments and one gripper command, each in [-1, 1]."""


def check_action(action) -> np.ndarray:
    """Returns ``action`` as a float array of length 7, clipped to [-1, 1].

    Raises ValueError naming the bad value for a wrong length or a non-finite entry.
    Values outside [-1, 1] are clipped, as Gymnasium's Box action spaces are by agents.
    """
    a = np.asarray(action, dtype=float).reshape(-1)
    if a.shape != (ACTION_SIZE,):
        raise ValueError(
            f"action has {a.size} values; it needs {ACTION_SIZE} "
            "(6 arm joint increments and 1 gripper command, each in [-1, 1])"
        )
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"action[{bad[0]}] = {a[bad[0]]} is not finite; valid values are in [-1, 1]")
    return np.clip(a, -1.0, 1.0)


class JointDeltaCommander(LeafSystem):
    """Holds the joint targets and steps them by the action once per action period.

    At each period, theta <- clip(theta + max_joint_step * a[:6], q_lower, q_upper),
    and the gripper opens when a[6] > 0 and closes otherwise (a pneumatic gripper has
    two states). The targets live in the Context (discrete state), so a reset to the
    default context restores the start pose.

    .. pydrake_system::

        name: JointDeltaCommander
        input_ports:
        - action
        output_ports:
        - arm_desired_state
        - gripper_desired_state
        - joint_targets

    Input ports:
      action (7)
    Output ports:
      arm_desired_state (12): [theta, 0] for the arm's PD actuators.
      gripper_desired_state (4): [q_left, q_right, 0, 0] for the finger actuators.
      joint_targets (7): [theta, gripper_open (0 or 1)].
    """

    def __init__(
        self,
        q_start: np.ndarray,
        q_lower: np.ndarray,
        q_upper: np.ndarray,
        max_joint_step: float,
        action_period: float,
        gripper_open_width: float,
        gripper_start_open: bool = False,
    ):
        super().__init__()
        self._q_lower = np.asarray(q_lower, dtype=float)
        self._q_upper = np.asarray(q_upper, dtype=float)
        self._max_step = float(max_joint_step)
        self._open_width = float(gripper_open_width)
        self._action_period = float(action_period)
        q0 = np.clip(np.asarray(q_start, dtype=float), self._q_lower, self._q_upper)
        self._action = self.DeclareVectorInputPort("action", ACTION_SIZE)
        self._targets = self.DeclareDiscreteState(np.r_[q0, 1.0 if gripper_start_open else 0.0])
        self.DeclarePeriodicDiscreteUpdateEvent(action_period, 0.0, self._step_targets)
        self.DeclareVectorOutputPort(
            "arm_desired_state", 12, self._calc_arm, {self.discrete_state_ticket(self._targets)}
        )
        self.DeclareVectorOutputPort(
            "gripper_desired_state", 4, self._calc_gripper, {self.discrete_state_ticket(self._targets)}
        )
        self.DeclareStateOutputPort("joint_targets", self._targets)

    @property
    def q_lower(self) -> np.ndarray:
        """Lower limits (rad) of the arm's joint targets."""
        return self._q_lower.copy()

    @property
    def q_upper(self) -> np.ndarray:
        """Upper limits (rad) of the arm's joint targets."""
        return self._q_upper.copy()

    @property
    def action_period(self) -> float:
        """Seconds between two steps of the targets (one action)."""
        return self._action_period

    @property
    def gripper_open_width(self) -> float:
        """Each finger's target (m) when the gripper is open."""
        return self._open_width

    def _step_targets(self, context, discrete_state) -> EventStatus:
        if not self._action.HasValue(context):
            return EventStatus.DidNothing()
        a = check_action(self._action.Eval(context))
        x = context.get_discrete_state(self._targets).get_value()
        theta = np.clip(x[:6] + self._max_step * a[:6], self._q_lower, self._q_upper)
        discrete_state.set_value(self._targets, np.r_[theta, 1.0 if a[6] > 0 else 0.0])
        return EventStatus.Succeeded()

    def _calc_arm(self, context, output: BasicVector) -> None:
        x = context.get_discrete_state(self._targets).get_value()
        output.SetFromVector(np.r_[x[:6], np.zeros(6)])

    def _calc_gripper(self, context, output: BasicVector) -> None:
        w = self._open_width * context.get_discrete_state(self._targets).get_value()[6]
        output.SetFromVector([w, w, 0.0, 0.0])

    def set_targets(self, context, theta: np.ndarray, gripper_open: bool | None = None) -> None:
        """Sets the targets directly (clipped to the limits), e.g. for scripted motions."""
        x = context.get_mutable_discrete_state(self._targets)
        value = x.get_value().copy()
        value[:6] = np.clip(np.asarray(theta, dtype=float), self._q_lower, self._q_upper)
        if gripper_open is not None:
            value[6] = 1.0 if gripper_open else 0.0
        x.set_value(value)

    def get_targets(self, context) -> np.ndarray:
        """[theta (6), gripper_open (0 or 1)]."""
        return context.get_discrete_state(self._targets).get_value().copy()
