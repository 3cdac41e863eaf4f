"""Perception in the station: scripted touches of the box, free-space motion, no touch."""

from __future__ import annotations

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import StationConfig
from drake_tactile.objects import load_object_mesh
from drake_tactile.perception import (
    CLOUD_PORTS,
    SENSOR_PORTS,
    STATION_PORTS,
    VOXEL_MAP,
    VOXEL_PORTS,
    PerceptionConfig,
    make_perception_station,
    point_cloud_points,
    scalar,
)
from drake_tactile.station import X_WPad, arm_positions, reset_episode, set_action, station_of
from drake_tactile.systems.voxel_entropy_map import LN2

BOX_TOP = 0.10  # the box (0.12 x 0.08 x 0.10 m) stands at (0.45, 0, 0)


@pytest.fixture(scope="module")
def rig():
    ps = make_perception_station()
    context = ps.CreateDefaultContext()
    reset_episode(ps, context, "box")
    mesh = load_object_mesh("box")
    touches = scripted.poke_grid(mesh, StationConfig().object_position, n=2)[:2]
    waypoints = scripted.touch_waypoints(ps, touches, arm_positions(ps, context))
    return ps, context, mesh, touches, waypoints


def fresh(ps, context):
    reset_episode(ps, context, "box")
    return Simulator(ps, context)


def test_ports_are_exported(rig):
    ps = rig[0]
    for name in STATION_PORTS + SENSOR_PORTS + CLOUD_PORTS + VOXEL_PORTS:
        assert ps.HasOutputPort(name), name
    assert ps.GetInputPort("action").size() == 7
    assert ps.GetOutputPort("p_WC").size() == 6 and ps.GetOutputPort("touch").size() == 2
    assert ps.GetSubsystemByName(VOXEL_MAP).grid.shape == (32, 32, 32)


def test_no_touch_leaves_the_cloud_empty(rig):
    ps, context = rig[0], rig[1]
    simulator = fresh(ps, context)
    set_action(ps, context, np.zeros(7))
    for t in (1.0, 2.0, 3.0):
        simulator.AdvanceTo(t)
        assert scalar(ps, context, "num_points") == 0
        assert list(ps.GetOutputPort("touch").Eval(context)) == [0.0, 0.0]
    assert point_cloud_points(ps, context).shape == (0, 3)
    assert scalar(ps, context, "explored_cells") == 0
    assert ps.GetSubsystemByName(VOXEL_MAP).counters(context)[0].sum() == 0


def test_moving_through_free_space_marks_free_cells(rig):
    ps, context, mesh, touches, waypoints = rig
    simulator = fresh(ps, context)
    h0 = scalar(ps, context, "entropy")
    # Only the approach of the first touch: down to 3 cm above the box top, no contact.
    above = touches[0].p_W_surface + [0.0, 0.0, 0.03]
    q_above = scripted.solve_pad_ik(ps, touches[0].side, above, arm_positions(ps, context))
    path = scripted.interpolate(arm_positions(ps, context), q_above, 0.01) + [q_above] * 10
    scripted.track(simulator, ps, path, 0.05)
    assert scalar(ps, context, "num_points") == 0 and scalar(ps, context, "explored_cells") == 0
    n_o, n_f = ps.GetSubsystemByName(VOXEL_MAP).counters(context)
    assert n_o.sum() == 0 and np.count_nonzero(n_f) == scalar(ps, context, "observed_cells") > 20
    assert scalar(ps, context, "cumulative_gain") == pytest.approx(np.count_nonzero(n_f) * LN2, rel=1e-9)
    assert h0 - scalar(ps, context, "entropy") == pytest.approx(scalar(ps, context, "cumulative_gain"))
    # The cells under both pads' final poses are marked free; none is below the box top.
    grid = ps.GetSubsystemByName(VOXEL_MAP).grid
    for side in ("left", "right"):
        cells = grid.cells_overlapping_box(X_WPad(ps, context, side), ps.GetSubsystemByName(VOXEL_MAP).pad_size)
        assert cells.size > 0 and np.all(n_f.reshape(-1)[cells] > 0)
    marked = grid.cell_centres(np.flatnonzero(n_f))
    assert marked[:, 2].min() > BOX_TOP


def test_scripted_touch_puts_points_on_the_box_and_gains(rig):
    ps, context, mesh, touches, waypoints = rig
    simulator = fresh(ps, context)
    h0 = scalar(ps, context, "entropy")
    step_gains, touching = [], []

    def on_waypoint(c):
        t = c.get_time()
        if t == round(t):  # an action-step boundary, as DrakeGymEnv reads the reward
            step_gains.append((round(t), scalar(ps, c, "information_gain"), scalar(ps, c, "cumulative_gain")))
        touch = ps.GetOutputPort("touch").Eval(c)
        if touch.any():
            touching.append(
                (touch.copy(), ps.GetOutputPort("contact_force").Eval(c).copy(), ps.GetOutputPort("n_W").Eval(c).copy())
            )

    # scripted.track's times drift by rounding (t + 0.05 + ...), which moves samples
    # across step boundaries; here the waypoint times are exact multiples of 1/20 s.
    commander = station_of(ps).GetSubsystemByName("commander")
    commander_context = commander.GetMyMutableContextFromRoot(context)
    set_action(ps, context, np.zeros(7))
    for k, q in enumerate(waypoints, start=1):
        commander.set_targets(commander_context, q)
        simulator.AdvanceTo(k / 20)
        on_waypoint(context)
    assert touching, "the scripted touches never touched"
    for touch, force, n_W in touching:
        for i in np.flatnonzero(touch):
            assert force[i] > PerceptionConfig().sensor.touch_threshold
            assert n_W[3 * i + 2] > 0.9  # the box top's normal, +z
    points = point_cloud_points(ps, context)
    assert len(points) >= len(touches)
    p_WO = np.asarray(StationConfig().object_position)
    _, distance, _ = mesh.nearest.on_surface(points - p_WO)
    assert np.all(distance < 0.003), distance
    assert np.all(np.abs(points[:, 2] - BOX_TOP) < 0.003)
    # The contact cells hold the points; the map gained information.
    n_o, n_f = ps.GetSubsystemByName(VOXEL_MAP).counters(context)
    explored = scalar(ps, context, "explored_cells")
    assert explored >= 1 and np.count_nonzero(n_o) == explored
    assert np.all(
        np.abs(ps.GetSubsystemByName(VOXEL_MAP).grid.cell_centres(np.flatnonzero(n_o))[:, 2] - BOX_TOP) < 0.0075
    )
    assert scalar(ps, context, "cumulative_gain") > 0
    assert scalar(ps, context, "entropy") == pytest.approx(h0 - scalar(ps, context, "cumulative_gain"))
    # Step gains read at the step boundaries sum to the entropy drop up to there.
    last_step, _, cumulative_then = step_gains[-1]
    assert len(step_gains) == last_step >= 3
    assert sum(g for _, g, _ in step_gains) == pytest.approx(cumulative_then, abs=1e-8)
    # The visualisation output, evaluated through the Diagram, agrees with the counters.
    snap = ps.GetOutputPort("voxel_cells").Eval(context)
    assert len(snap.flat) == scalar(ps, context, "observed_cells") == np.count_nonzero(n_o + n_f)
    assert np.array_equal(snap.n_o, n_o.reshape(-1)[snap.flat]) and np.all((snap.p > 0) == (snap.n_o > 0))
    # And reset clears everything.
    reset_episode(ps, context, "box")
    assert scalar(ps, context, "num_points") == 0 and scalar(ps, context, "entropy") == pytest.approx(h0)
    assert ps.GetSubsystemByName(VOXEL_MAP).counters(context)[0].sum() == 0


def test_drake_gym_env_rewards_sum_to_the_cumulative_gain(rig):
    gym = pytest.importorskip("gymnasium")
    from pydrake.gym import DrakeGymEnv

    ps, context = rig[0], rig[1]
    simulator = Simulator(ps, context)
    env = DrakeGymEnv(
        simulator,
        time_step=StationConfig().action_period,
        action_space=gym.spaces.Box(-1.0, 1.0, (7,)),
        observation_space=gym.spaces.Box(-np.inf, np.inf, (ps.GetOutputPort("state").size(),)),
        reward="information_gain",
        action_port_id="action",
        observation_port_id="state",
        reset_handler=lambda sim, ctx, seed: reset_episode(ps, ctx, "box"),
    )
    # Shoulder lift and elbow forward: the hand descends through the grid onto the box.
    action = np.array([0.0, 0.5, 0.5, 0.0, 0.0, 0.0, 0.0])
    for episode in range(2):
        env.reset(seed=episode)
        assert scalar(ps, context, "cumulative_gain") == 0.0 and scalar(ps, context, "num_points") == 0
        rewards = [env.step(action)[1] for _ in range(6)]
        assert sum(rewards) == pytest.approx(scalar(ps, context, "cumulative_gain"), abs=1e-8)
        assert sum(rewards) > 0, rewards
        assert scalar(ps, context, "num_points") > 0  # it touched the box


def test_sensor_noise_false_touches_are_seeded_per_episode():
    from drake_tactile.perception import SensorConfig, SensorNoiseConfig

    config = PerceptionConfig(
        sensor=SensorConfig(noise=SensorNoiseConfig(position_std=0.002, false_touch_probability=0.1, seed=4))
    )
    ps = make_perception_station(perception_config=config)
    context = ps.CreateDefaultContext()

    def episode(seed):
        reset_episode(ps, context, "box", seed=seed)
        simulator = Simulator(ps, context)
        set_action(ps, context, np.zeros(7))
        simulator.AdvanceTo(2.0)  # at the start pose, above the box: no real contact
        assert np.all(ps.GetOutputPort("contact_force").Eval(context) == 0)
        return point_cloud_points(ps, context)

    a, b, c = episode(4), episode(4), episode(5)
    assert 2 <= len(a) <= 30  # about 0.1 x 40 samples x 2 pads false touches
    assert np.array_equal(a, b) and not (len(a) == len(c) and np.allclose(a, c))
    # False touches are reported at the pads' face centres (plus the position noise).
    faces = [X_WPad(ps, context, side) @ np.array([0.0, 0.0, 0.005]) for side in ("left", "right")]
    distance = np.min([np.linalg.norm(a - f, axis=1) for f in faces], axis=0)
    assert np.all(distance < 0.012)
