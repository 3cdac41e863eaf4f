"""ExplorationReward: Eq. 7 plus the contact-point term, and the explored-area count."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.perception import PointCloud
from pydrake.systems.analysis import Simulator

from drake_tactile.systems.exploration_reward import ExplorationReward


def cloud(points):
    c = PointCloud(len(points))
    if len(points):
        c.mutable_xyzs()[:] = np.asarray(points, dtype=np.float32).T
    return c


def test_reward_adds_the_new_points_of_the_step_above_the_table():
    system = ExplorationReward(action_period=1.0, contact_reward=2.5, min_height=0.005)
    context = system.CreateDefaultContext()
    system.GetInputPort("information_gain").FixValue(context, [4.0])
    start = [[0.4, 0.0, 0.1], [0.5, 0.0, 0.05], [0.45, 0.01, 0.002]]  # the last is on the table
    system.GetInputPort("point_cloud").FixValue(context, AbstractValue.Make(cloud(start)))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.5)  # the latch at t = 0 saw 2 points above the table
    assert system.GetOutputPort("contact_points").Eval(context)[0] == 2
    assert system.GetOutputPort("reward").Eval(context)[0] == pytest.approx(4.0)
    more = start + [[0.45, 0.02, 0.08], [0.45, 0.03, 0.08], [0.3, 0.0, 0.004]]
    system.GetInputPort("point_cloud").FixValue(context, AbstractValue.Make(cloud(more)))
    assert system.GetOutputPort("contact_points").Eval(context)[0] == 4
    assert system.GetOutputPort("reward").Eval(context)[0] == pytest.approx(4.0 + 2.5 * 2)
    system.GetInputPort("information_gain").FixValue(context, [-1.0])  # Eq. 7 can be negative; it passes through
    assert system.GetOutputPort("reward").Eval(context)[0] == pytest.approx(-1.0 + 2.5 * 2)
    simulator.AdvanceTo(1.5)  # the latch at t = 1 starts a new step: no new points yet
    assert system.GetOutputPort("reward").Eval(context)[0] == pytest.approx(-1.0)


def test_zero_contact_reward_is_eq7_and_bad_arguments_are_named():
    system = ExplorationReward(1.0)
    context = system.CreateDefaultContext()
    system.GetInputPort("information_gain").FixValue(context, [3.0])
    system.GetInputPort("point_cloud").FixValue(context, AbstractValue.Make(cloud([[0, 0, -1.0]])))
    assert system.GetOutputPort("reward").Eval(context)[0] == 3.0 - 0.0
    assert system.GetOutputPort("contact_points").Eval(context)[0] == 1  # no table: every point counts
    with pytest.raises(ValueError, match="contact_reward = -1"):
        ExplorationReward(1.0, contact_reward=-1)
    with pytest.raises(ValueError, match="action_period = 0"):
        ExplorationReward(0.0)


def test_reward_scale_multiplies_the_whole_reward():
    system = ExplorationReward(1.0, contact_reward=2.0, reward_scale=0.05)
    context = system.CreateDefaultContext()
    system.GetInputPort("information_gain").FixValue(context, [3.0])
    system.GetInputPort("point_cloud").FixValue(context, AbstractValue.Make(cloud([])))
    simulator = Simulator(system, context)
    simulator.AdvanceTo(0.5)  # the latch at t = 0 saw no points
    system.GetInputPort("point_cloud").FixValue(context, AbstractValue.Make(cloud([[0, 0, 0.1], [0, 0.1, 0.1]])))
    assert system.GetOutputPort("reward").Eval(context)[0] == 0.05 * (3.0 + 2.0 * 2)
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match=rf"reward_scale = {bad!r} must be (finite|> 0 \(reward per nat\))"):
            ExplorationReward(1.0, reward_scale=bad)
