"""The station: build, ports, contact, limits, determinism and bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import trimesh
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import ConfigError, StationConfig, dump_config, load_config
from drake_tactile.objects import LIBRARY_OBJECTS, UnknownObjectError, load_object_mesh
from drake_tactile.station import (
    arm_positions,
    current_object,
    joint_limits,
    make_station,
    object_body,
    object_names,
    pad_geometry_ids,
    reset_episode,
    set_action,
    set_object,
    user_mesh,
)


@pytest.fixture(scope="module")
def station():
    return make_station(StationConfig())


def new_simulator(station, object_name="box"):
    context = station.CreateDefaultContext()
    reset_episode(station, context, object_name)
    simulator = Simulator(station, context)
    simulator.Initialize()
    return simulator, context


def pad_contacts(station, context, side):
    """Hydroelastic contact infos that involve pad ``side``."""
    gid = pad_geometry_ids(station)[side]
    results = station.GetOutputPort("contact_results").Eval(context)
    infos = [results.hydroelastic_contact_info(i) for i in range(results.num_hydroelastic_contacts())]
    return [c for c in infos if gid in (c.contact_surface().id_M(), c.contact_surface().id_N())]


def test_ports_have_documented_sizes(station):
    plant = station.GetSubsystemByName("plant")
    assert station.GetInputPort("action").size() == 7
    assert station.GetOutputPort("state").size() == plant.num_multibody_states()
    assert station.GetOutputPort("joint_targets").size() == 7
    context = station.CreateDefaultContext()
    reset_episode(station, context)
    assert len(station.GetOutputPort("body_poses").Eval(context)) == plant.num_bodies()
    assert station.GetOutputPort("contact_results").Eval(context).num_hydroelastic_contacts() == 0
    station.GetOutputPort("query_object").Eval(context)


@pytest.mark.parametrize("name", LIBRARY_OBJECTS)
def test_every_library_object_sits_at_the_centre(station, name):
    context = station.CreateDefaultContext()
    reset_episode(station, context, name)
    assert current_object(station, context) == name
    plant = station.GetSubsystemByName("plant")
    X_WO = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), object_body(station, name))
    np.testing.assert_allclose(X_WO.translation(), StationConfig().object_position, atol=1e-12)
    for other in object_names(station):
        if other != name:
            X = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), object_body(station, other))
            assert X.translation()[2] < -1.0  # parked below the floor


def test_user_mesh_becomes_the_object(tmp_path):
    path = tmp_path / "capsule.stl"
    trimesh.creation.capsule(height=0.3, radius=0.1).export(path)  # 0.5 m tall: too big
    config = dataclasses.replace(
        StationConfig(), objects=["box"], object="user", user_mesh=str(path), user_mesh_size=0.12
    )
    station = make_station(config)
    assert object_names(station) == ["box", "user"]
    assert max(user_mesh(config).extents) == pytest.approx(0.12)
    assert user_mesh(config).bounds[0][2] == pytest.approx(0.0)
    simulator, context = new_simulator(station, "user")
    simulator.AdvanceTo(1.0)
    assert current_object(station, context) == "user"


def test_scripted_touch_makes_a_pad_contact_on_the_box_surface(station):
    simulator, context = new_simulator(station, "box")
    simulator.AdvanceTo(1.0)
    assert not pad_contacts(station, context, "left") and not pad_contacts(station, context, "right")

    p_W_top = np.array([0.45, 0.0, 0.10])  # centre of the box's top face
    waypoints = scripted.touch_waypoints(
        station, [scripted.Touch("left", p_W_top, dwell=20)], arm_positions(station, context)
    )
    seen = []

    def record(c):
        for info in pad_contacts(station, c, "left"):
            seen.append((info.contact_surface().centroid(), np.linalg.norm(info.F_Ac_W().translational())))

    scripted.track(simulator, station, waypoints, 0.05, record)
    assert len(seen) >= 5, "the left pad never touched the box"
    centroids = np.array([p for p, _ in seen])
    forces = np.array([f for _, f in seen])
    assert np.all(np.abs(centroids[:, 2] - 0.10) < 3e-3)  # on the top face
    assert np.all(np.abs(centroids[:, 0] - 0.45) < 0.06) and np.all(np.abs(centroids[:, 1]) < 0.04)
    assert np.max(centroids[:, :2] - p_W_top[:2], axis=0).max() < 0.02  # where we aimed
    assert forces.max() > 0.5  # a real press, not a graze
    assert not pad_contacts(station, context, "left")  # retreated


@pytest.mark.parametrize("name", LIBRARY_OBJECTS)
def test_random_actions_keep_targets_in_limits_for_120_steps(station, name):
    simulator, context = new_simulator(station, name)
    q_lower, q_upper = joint_limits(station)
    rng = np.random.default_rng(7)
    for _ in range(120):
        set_action(station, context, rng.uniform(-1, 1, 7))
        simulator.AdvanceTo(context.get_time() + 1.0)
        targets = station.GetOutputPort("joint_targets").Eval(context)[:6]
        assert np.all(targets >= q_lower - 1e-12) and np.all(targets <= q_upper + 1e-12)
    assert context.get_time() == pytest.approx(120.0)
    assert np.all(np.isfinite(station.GetOutputPort("state").Eval(context)))
    assert current_object(station, context) == name  # the object stayed locked in place


def test_same_actions_give_the_same_trajectory(station):
    def run():
        simulator, context = new_simulator(station, "cylinder")
        rng = np.random.default_rng(3)
        for _ in range(10):
            set_action(station, context, rng.uniform(-1, 1, 7))
            simulator.AdvanceTo(context.get_time() + 1.0)
        return station.GetOutputPort("state").Eval(context).copy()

    np.testing.assert_array_equal(run(), run())


def test_object_switch_at_reset_needs_no_rebuild(station):
    context = station.CreateDefaultContext()
    for name in ("ball", "screw", "box"):
        reset_episode(station, context, name)
        assert current_object(station, context) == name


# ---- bad input -----------------------------------------------------------------------


def test_unknown_object_lists_the_valid_ones(station):
    with pytest.raises(UnknownObjectError, match="valid library objects are box, ball"):
        load_object_mesh("sphere")
    with pytest.raises(ConfigError, match="'sphere'.*box, ball, cylinder"):
        dataclasses.replace(StationConfig(), object="sphere").validate()
    with pytest.raises(ValueError, match="'sphere'.*box"):
        set_object(station, station.CreateDefaultContext(), "sphere")


def test_missing_and_unreadable_meshes(tmp_path):
    with pytest.raises(ConfigError, match="does not exist"):
        dataclasses.replace(StationConfig(), object="user", user_mesh=str(tmp_path / "nope.stl")).validate()
    garbage = tmp_path / "garbage.ply"
    garbage.write_bytes(b"this is not a mesh")
    with pytest.raises(ValueError, match="garbage.ply"):
        make_station(dataclasses.replace(StationConfig(), object="user", user_mesh=str(garbage)))
    with pytest.raises(ConfigError, match="suffix"):
        dataclasses.replace(StationConfig(), object="user", user_mesh=str(tmp_path / "mesh.fbx")).validate()


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(action_period=0.0), "action_period = 0.0 must be > 0"),
        (dict(user_mesh_size=0.0), "user_mesh_size = 0.0 must be > 0"),
        (dict(max_joint_step=float("nan")), "max_joint_step = nan must be finite"),
        (dict(q_start=[0.0] * 5), "q_start has 5 values; it needs 6"),
        (dict(gripper_open_width=0.1), "exceeds the finger travel"),
    ],
)
def test_out_of_range_config_values_are_named(change, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(")):
        dataclasses.replace(StationConfig(), **change).validate()


def test_negative_time_step_and_unknown_yaml_field(tmp_path):
    cfg = StationConfig()
    cfg.plant.time_step = -0.01
    with pytest.raises(ConfigError, match="plant.time_step = -0.01 must be > 0"):
        cfg.validate()
    with pytest.raises(ConfigError, match="frobnicate"):
        load_config("object: box\nfrobnicate: 3\n", from_string=True)
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "missing.yaml")


def test_config_yaml_round_trip(tmp_path):
    cfg = dataclasses.replace(StationConfig(), object="bell", max_joint_step=0.05)
    path = tmp_path / "station.yaml"
    path.write_text(dump_config(cfg))
    loaded = load_config(path)
    assert loaded.object == "bell" and loaded.max_joint_step == 0.05
    assert loaded.plant.time_step == cfg.plant.time_step


def test_bad_actions_are_rejected_before_drake(station):
    context = station.CreateDefaultContext()
    with pytest.raises(ValueError, match="action has 6 values; it needs 7"):
        set_action(station, context, np.zeros(6))
    with pytest.raises(ValueError, match=r"action\[2\] = nan is not finite"):
        set_action(station, context, [0, 0, np.nan, 0, 0, 0, 0])


def test_pad_geometry_is_read_from_the_gripper_sdf(station):
    """pad_geometry() reads the pads from the SDF through SceneGraph: the numbers the
    sensor, the voxel map, the IK and the observation used as constants before, and
    the boxes the station simulates."""
    from pydrake.math import RigidTransform

    from drake_tactile.station import pad_geometry

    pad = pad_geometry()
    assert pad.size == (0.02, 0.015, 0.01)
    assert pad.X_FP.IsExactlyEqualTo(RigidTransform([0.0, 0.0, 0.085]))
    assert pad.p_FFace == (0.0, 0.0, 0.09)
    inspector = station.GetSubsystemByName("scene_graph").model_inspector()
    for gid in pad_geometry_ids(station).values():
        box = inspector.GetShape(gid)
        assert (box.width(), box.depth(), box.height()) == pad.size
        assert inspector.GetPoseInFrame(gid).IsExactlyEqualTo(pad.X_FP)
