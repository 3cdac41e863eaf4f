"""PolicySystem: a policy closing the loop inside a plain Simulator (no gym)."""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_tactile import checks

POLICY_LEAD = 1e-3
"""How long (s) before each action step's start the PolicySystem picks its action. Less
than one plant step (StationConfig.plant.time_step, 0.01 s), so the policy sees the state
the gym env observes at the step's start."""


class PolicySystem(LeafSystem):
    """Evaluates ``policy(observation) -> action`` once per action period and holds the
    action (a zero-order hold, as the gym env's steps do).

    The JointDeltaCommander reads its action at t = k * period, ``period`` being the
    station's ``StationConfig.action_period``. So that it reads the action chosen for
    step k (and not the one of step k - 1, as two updates at the same instant would
    give), the policy updates ``lead`` seconds earlier, at t = k * period - lead, and
    once at initialization for step 0.

    .. pydrake_system::

        name: PolicySystem
        input_ports:
        - observation
        output_ports:
        - action

    Input ports:
      observation (observation_size)
    Output ports:
      action (action_size)
    """

    def __init__(
        self,
        policy: Callable[[np.ndarray], np.ndarray],
        observation_size: int,
        action_size: int,
        period: float,
        lead: float = POLICY_LEAD,
    ):
        super().__init__()
        period = checks.period("period", period)
        if not 0 < lead < period:
            raise ValueError(f"lead {lead!r} must be in (0, period={period})")
        self._policy = policy
        self._observation = self.DeclareVectorInputPort("observation", observation_size)
        self._action = self.DeclareDiscreteState(action_size)
        self._action_size = action_size
        self.DeclareInitializationDiscreteUpdateEvent(self._update)
        self.DeclarePeriodicDiscreteUpdateEvent(period, period - lead, self._update)
        self.DeclareStateOutputPort("action", self._action)

    def _update(self, context, discrete_state) -> EventStatus:
        action = np.asarray(self._policy(self._observation.Eval(context)), dtype=float).reshape(-1)
        if action.shape != (self._action_size,) or not np.all(np.isfinite(action)):
            raise ValueError(f"policy returned {action!r}; it must return {self._action_size} finite values")
        discrete_state.set_value(self._action, np.clip(action, -1.0, 1.0))
        return EventStatus.Succeeded()
