"""Perception systems on their own: analytic voxel-entropy checks, the point cloud's
merge and capacity policy, the sensor on a small two-body plant, configs and bad input."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    ProximityProperties,
    Sphere,
)
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, CoulombFriction, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia, UnitInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_tactile.config import ConfigError, load_config
from drake_tactile.perception import PerceptionConfig, PointCloudConfig, VoxelGridConfig
from drake_tactile.systems.contact_point_cloud import CloudState, ContactPointCloud
from drake_tactile.systems.fingertip_tactile_sensor import FingertipTactileSensor
from drake_tactile.systems.voxel_entropy_map import LN2, VoxelCounters, VoxelEntropyMap, VoxelGrid, cell_entropy

PAD = np.array([0.02, 0.015, 0.01])
FAR = RigidTransform([10.0, 10.0, 10.0])  # a pad pose outside every grid here


# ---- Eq. 6 ------------------------------------------------------------------------


def test_cell_entropy_values():
    assert cell_entropy(0, 0) == pytest.approx(LN2)  # never observed: p = 0.5
    assert cell_entropy(3, 3) == pytest.approx(LN2)  # N_o = N_f
    assert cell_entropy(7, 0) == 0.0 and cell_entropy(0, 5) == 0.0  # 0 log 0 = 0
    p = 0.25
    assert cell_entropy(1, 3) == pytest.approx(-p * math.log(p) - (1 - p) * math.log(1 - p))
    assert np.all(np.isfinite(cell_entropy(np.arange(5), np.arange(5)[::-1])))


# ---- the grid ---------------------------------------------------------------------


def test_grid_geometry_and_pad_cells():
    grid = VoxelGrid([0.0, 0.0, 0.0], [0.2, 0.2, 0.2], 0.005)
    assert grid.shape == (40, 40, 40) and grid.num_cells == 64000
    assert np.allclose(grid.lower, -0.1)
    # A pad aligned with the cell boundaries covers exactly 4 x 3 x 2 cells; cells
    # that only share a face with it are not marked.
    X = RigidTransform([0.0, 0.0025, 0.0])  # pad spans x [-0.01, 0.01], y [-0.005, 0.01], z [-0.005, 0.005]
    cells = grid.cells_overlapping_box(X, PAD)
    assert len(cells) == 24
    centres = grid.cell_centres(cells)
    assert np.all(np.abs(centres[:, 0]) < 0.01) and np.all(np.abs(centres[:, 2]) < 0.005)
    # A rotated pad: every cell holding a point of the pad is marked, and every marked
    # cell is near the pad.
    X = RigidTransform(RollPitchYaw(0.4, -0.3, 0.7), [0.011, -0.003, 0.02])
    cells = set(grid.cells_overlapping_box(X, PAD).tolist())
    pts_P = np.random.default_rng(0).uniform(-0.5, 0.5, (20000, 3)) * PAD
    hit = {grid.cell_of(X @ p) for p in pts_P}
    pts_dilated = np.random.default_rng(1).uniform(-0.5, 0.5, (100000, 3)) * (PAD + 0.001)
    near = set(
        ((X.rotation().matrix() @ pts_dilated.T).T + X.translation() - grid.lower)
        // grid.resolution
        @ grid._strides.astype(float)
    )
    assert hit <= cells <= {int(c) for c in near}
    # Outside the grid: nothing.
    assert grid.cells_overlapping_box(FAR, PAD).size == 0
    assert grid.cell_of([1.0, 0.0, 0.0]) == -1


@pytest.mark.parametrize("bad", [0.0, -0.01, float("nan")])
def test_grid_rejects_bad_resolution(bad):
    with pytest.raises(ValueError, match="resolution"):
        VoxelGrid([0, 0, 0], [0.2, 0.2, 0.2], bad)
    with pytest.raises(ConfigError, match="voxels.resolution"):
        VoxelGridConfig(resolution=bad).validate()


@pytest.mark.parametrize("bad", [[0.2, 0.0, 0.2], [0.2, -0.1, 0.2], [0.2, float("inf"), 0.2]])
def test_grid_rejects_bad_extent(bad):
    with pytest.raises(ValueError, match="extent"):
        VoxelGrid([0, 0, 0], bad, 0.01)
    with pytest.raises(ConfigError, match=r"voxels.extent\[1\]"):
        VoxelGridConfig(extent=bad).validate()


# ---- the voxel map on its own -------------------------------------------------------


class MapRig:
    """A standalone VoxelEntropyMap with fixed inputs, sampled at 20 Hz, 20 samples a step."""

    def __init__(self, grid=None):
        self.grid = grid or VoxelGrid([0.0, 0.0, 0.0], [0.2, 0.2, 0.2], 0.005)
        self.map = VoxelEntropyMap(self.grid, 0.05, 20, PAD)
        self.context = self.map.CreateDefaultContext()
        self.simulator = Simulator(self.map, self.context)
        self.set_inputs([0, 0], np.zeros(6), [FAR, FAR])

    def set_inputs(self, touch, p_WC, X_WP):
        self.map.GetInputPort("touch").FixValue(self.context, np.asarray(touch, float))
        self.map.GetInputPort("p_WC").FixValue(self.context, np.asarray(p_WC, float))
        self.map.GetInputPort("X_WP").FixValue(self.context, list(X_WP))

    def out(self, name):
        return float(self.map.GetOutputPort(name).Eval(self.context)[0])

    def advance(self, t):
        self.simulator.AdvanceTo(t)


def test_fresh_grid_entropy_is_n_ln2():
    rig = MapRig()
    assert rig.out("entropy") == pytest.approx(64000 * LN2)
    assert rig.out("information_gain") == 0.0 and rig.out("cumulative_gain") == 0.0
    assert rig.out("explored_cells") == 0 and rig.out("observed_cells") == 0


def test_one_free_observation_of_k_cells_gains_k_ln2():
    rig = MapRig()
    X = RigidTransform(RollPitchYaw(0.2, 0.1, 0.5), [0.013, 0.004, -0.021])
    k = len(rig.grid.cells_overlapping_box(X, PAD))
    assert k > 20
    rig.set_inputs([0, 0], np.zeros(6), [X, FAR])
    rig.advance(0.01)  # exactly the sample at t = 0
    assert rig.out("information_gain") == pytest.approx(k * LN2, rel=1e-12)
    assert rig.out("entropy") == pytest.approx((64000 - k) * LN2, rel=1e-12)
    assert rig.out("observed_cells") == k and rig.out("explored_cells") == 0
    n_o, n_f = rig.map.counters(rig.context)
    assert n_f.sum() == k and n_o.sum() == 0
    # The same cells again: p stays 0, no further gain.
    rig.advance(0.06)
    assert rig.out("information_gain") == pytest.approx(k * LN2, rel=1e-12)  # still the same step
    assert rig.map.counters(rig.context)[1].sum() == 2 * k


def test_two_pads_on_the_same_cells_count_twice():
    rig = MapRig()
    X = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [0.02, -0.01, 0.03])
    k = len(rig.grid.cells_overlapping_box(X, PAD))
    rig.set_inputs([0, 0], np.zeros(6), [X, X])
    rig.advance(0.01)
    n_o, n_f = rig.map.counters(rig.context)
    assert n_f.sum() == 2 * k and n_f.max() == 2 and np.count_nonzero(n_f) == k
    assert rig.out("information_gain") == pytest.approx(k * LN2, rel=1e-12)
    # Two pads side by side, partly sharing cells: the union, shared cells twice.
    Y = RigidTransform(RollPitchYaw(0.1, 0.2, 0.3), [0.035, -0.01, 0.03])
    a, b = (set(rig.grid.cells_overlapping_box(T, PAD).tolist()) for T in (X, Y))
    cells, counts = rig.grid.cells_overlapping_boxes(
        np.array([X.rotation().matrix(), Y.rotation().matrix()]), np.array([X.translation(), Y.translation()]), PAD
    )
    assert set(cells.tolist()) == a | b and a & b
    assert {int(c) for c, n in zip(cells, counts) if n == 2} == a & b


def test_touch_marks_only_the_contact_cell_and_equal_counts_give_ln2():
    rig = MapRig()
    X = RigidTransform([0.0, 0.0025, 0.0])
    cells = rig.grid.cells_overlapping_box(X, PAD)
    c = int(cells[0])
    p_c = rig.grid.cell_centres([c])[0]
    rig.set_inputs([0, 0], np.zeros(6), [X, FAR])
    rig.advance(0.01)  # one free sample: N_f(c) = 1
    rig.set_inputs([1, 0], np.r_[p_c, 0, 0, 0], [X, FAR])
    rig.advance(0.06)  # one touch sample in c: N_o(c) = 1
    n_o, n_f = rig.map.counters(rig.context)
    assert n_o.sum() == 1 and n_o.reshape(-1)[c] == 1 and n_f.reshape(-1)[c] == 1
    assert n_f.sum() == len(cells)  # the touching sample marked nothing free
    # H(c) is back to ln 2: the step's gain is (k - 1) ln 2.
    assert rig.out("information_gain") == pytest.approx((len(cells) - 1) * LN2, rel=1e-12)
    assert rig.out("explored_cells") == 1
    assert rig.map.probability_grid(rig.context).reshape(-1)[c] == 0.5
    snap = rig.map.GetOutputPort("voxel_cells").Eval(rig.context)
    assert len(snap.flat) == len(cells) and np.allclose(snap.p_W[snap.flat == c], p_c)
    assert np.all(snap.p[snap.flat != c] == 0.0) and snap.p[snap.flat == c][0] == 0.5


def test_step_gains_sum_to_the_entropy_drop_and_match_a_recount():
    rig = MapRig()
    rng = np.random.default_rng(3)
    h0 = rig.out("entropy")
    gains, entropies = [], [h0]
    for step in range(1, 9):
        X = [RigidTransform(RollPitchYaw(*rng.uniform(-1, 1, 3)), rng.uniform(-0.09, 0.09, 3)) for _ in range(2)]
        touch = rng.random(2) < 0.4
        p_WC = np.r_[X[0].translation(), X[1].translation()] + rng.normal(0, 0.004, 6)
        rig.set_inputs(touch.astype(float), p_WC, X)
        rig.advance(step * 1.0)
        gains.append(rig.out("information_gain"))
        entropies.append(rig.out("entropy"))
    # Each step's gain is the entropy drop over that step (samples at k-1 .. k - dt).
    assert np.allclose(gains, -np.diff(entropies), atol=1e-9)
    assert sum(gains) == pytest.approx(h0 - entropies[-1], abs=1e-8)
    assert rig.out("cumulative_gain") == pytest.approx(sum(gains), abs=1e-8)
    assert sum(gains) > 10 * LN2
    # The running total agrees with summing Eq. 6 over the whole grid.
    n_o, n_f = rig.map.counters(rig.context)
    assert rig.out("entropy") == pytest.approx(float(cell_entropy(n_o, n_f).sum()), abs=1e-7)
    assert rig.out("explored_cells") == np.count_nonzero(n_o)
    assert rig.out("observed_cells") == np.count_nonzero(n_o + n_f)
    assert (
        n_f.sum() + n_o.sum() > 0
        and int(rig.map.GetMyContextFromRoot(rig.context).get_discrete_state(0).get_value()[0]) == 160
    )


def test_map_resets_with_the_context_and_clones_are_independent():
    rig = MapRig()
    X = RigidTransform([0.0, 0.0, 0.0])
    rig.set_inputs([0, 0], np.zeros(6), [X, FAR])
    rig.advance(0.5)
    clone = rig.context.Clone()
    before = rig.map.counters(rig.context)[1].sum()
    Simulator(rig.map, clone).AdvanceTo(1.0)
    assert rig.map.counters(rig.context)[1].sum() == before  # the clone has its own counters
    assert rig.map.counters(clone)[1].sum() > before
    # SetDefaultContext (DrakeGymEnv's reset) restores the empty map ...
    rig.map.SetDefaultContext(rig.context)
    rig.context.SetTime(0.0)
    assert rig.out("entropy") == pytest.approx(64000 * LN2) and rig.map.counters(rig.context)[1].sum() == 0
    # ... and a state-only reset clears the counters at the next sample.
    rig.simulator = Simulator(rig.map, rig.context)
    rig.advance(0.5)
    default = rig.map.CreateDefaultContext().get_discrete_state_vector().CopyToVector()
    rig.context.get_mutable_discrete_state_vector().SetFromVector(default)  # state only
    rig.context.SetTime(0.0)
    rig.simulator = Simulator(rig.map, rig.context)
    rig.advance(0.01)
    k = len(rig.grid.cells_overlapping_box(X, PAD))
    assert rig.map.counters(rig.context)[1].sum() == k
    assert rig.out("entropy") == pytest.approx((64000 - k) * LN2)
    # Parameters reset without the state: the mismatch is an error, not silent corruption.
    rig.context.get_mutable_abstract_parameter(0).set_value(VoxelCounters(rig.grid.num_cells))
    with pytest.raises(RuntimeError, match="SetDefaultContext"):
        rig.advance(0.2)


def test_map_rejects_nan_contact_data():
    rig = MapRig()
    rig.set_inputs([1, 0], [np.nan, 0, 0, 0, 0, 0], [FAR, FAR])
    with pytest.raises(ValueError, match=r"p_WC of pad 0 .*nan"):
        rig.advance(0.01)
    rig = MapRig()
    rig.set_inputs([np.nan, 0], np.zeros(6), [FAR, FAR])
    with pytest.raises(ValueError, match="touch"):
        rig.advance(0.01)
    rig = MapRig()
    rig.set_inputs([0, 0], np.zeros(6), [RigidTransform([0.0, 0.0, 0.0]), RigidTransform([np.nan, 0, 0])])
    with pytest.raises(ValueError, match="X_WP of pad 1"):
        rig.advance(0.01)
    # Nothing was marked by the bad sample (not even the good pad's cells).
    assert rig.map.counters(rig.context)[1].sum() == 0 and rig.out("entropy") == pytest.approx(64000 * LN2)


def test_map_rejects_bad_construction():
    grid = VoxelGrid([0, 0, 0], [0.1, 0.1, 0.1], 0.01)
    with pytest.raises(ValueError, match="sample_period"):
        VoxelEntropyMap(grid, 0.0, 20, PAD)
    with pytest.raises(ValueError, match="samples_per_step"):
        VoxelEntropyMap(grid, 0.05, 0, PAD)


# ---- the point cloud ----------------------------------------------------------------


def cloud_rig(capacity=4, spacing=0.002):
    cloud = ContactPointCloud(0.05, capacity, spacing)
    context = cloud.CreateDefaultContext()
    return cloud, context, Simulator(cloud, context)


def test_cloud_accumulates_merges_and_caps():
    cloud, context, sim = cloud_rig(capacity=3)
    touch, p = cloud.GetInputPort("touch"), cloud.GetInputPort("p_WC")
    touch.FixValue(context, [0.0, 0.0])
    p.FixValue(context, np.zeros(6))
    sim.AdvanceTo(0.3)
    assert cloud.GetOutputPort("point_cloud").Eval(context).size() == 0
    touch.FixValue(context, [1.0, 1.0])
    p.FixValue(context, [0.1, 0, 0, 0.1, 0.0015, 0])  # the right pad's point is within 2 mm: merges
    sim.AdvanceTo(0.6)  # six samples of the same points: one point
    pc = cloud.GetOutputPort("point_cloud").Eval(context)
    assert pc.size() == 1 and np.allclose(pc.xyzs()[:, 0], [0.1, 0, 0])
    for k, y in enumerate([0.01, 0.02, 0.03]):
        p.FixValue(context, [0.1, y, 0, 0.1, y, 0])
        sim.AdvanceTo(0.65 + 0.05 * k)
    state: CloudState = cloud.cloud_state(context)
    assert cloud.GetOutputPort("num_points").Eval(context)[0] == 3
    assert np.allclose(state.points[:, 1], [0.0, 0.01, 0.02])  # the first three are kept
    assert state.dropped == 2 and state.merged >= 6
    cloud.SetDefaultContext(context)
    assert cloud.GetOutputPort("num_points").Eval(context)[0] == 0


def test_cloud_rejects_bad_input():
    with pytest.raises(ValueError, match="capacity 0"):
        ContactPointCloud(0.05, 0)
    with pytest.raises(ConfigError, match="cloud.capacity = 0"):
        PointCloudConfig(capacity=0).validate()
    with pytest.raises(ValueError, match="merge_spacing"):
        ContactPointCloud(0.05, 10, -1.0)
    cloud, context, sim = cloud_rig()
    cloud.GetInputPort("touch").FixValue(context, [1.0, 1.0])
    cloud.GetInputPort("p_WC").FixValue(context, [0, 0, 0, 0, np.nan, 0])
    with pytest.raises(ValueError, match=r"p_WC of pad 1"):
        sim.AdvanceTo(0.01)
    assert cloud.cloud_state(context).points.shape == (0, 3)


# ---- the sensor on a small plant ------------------------------------------------------


def block_on_ground(contact_model: str, compliant_pad: bool, weighting: str = "area", **noise):
    """A 0.5 kg block (the "pad": box PAD, compliant-hydroelastic, or a rigid ball for
    point contact) resting on a rigid ground; the second pad is a small box far away
    that touches nothing."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=0.01, discrete_contact_approximation="sap", contact_model=contact_model),
        builder,
    )
    ground = ProximityProperties()
    AddRigidHydroelasticProperties(0.01, ground)
    AddContactMaterial(dissipation=5.0, friction=CoulombFriction(0.5, 0.5), properties=ground)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform([0, 0, -0.05]), Box(1, 1, 0.1), "ground", ground)
    block = plant.AddRigidBody("block", SpatialInertia(0.5, np.zeros(3), UnitInertia.SolidBox(*PAD)))
    other = plant.AddRigidBody("other", SpatialInertia(0.1, np.zeros(3), UnitInertia.SolidBox(*PAD)))
    props = ProximityProperties()
    if compliant_pad:
        AddCompliantHydroelasticProperties(0.005, 2e5, props)
        shape, z0 = Box(*PAD), 0.0049
    else:
        # A rigid box on rigid ground would rock on a single deepest point: a ball rests.
        shape, z0 = Sphere(0.005), 0.005
    AddContactMaterial(dissipation=5.0, point_stiffness=2e4, friction=CoulombFriction(0.5, 0.5), properties=props)
    pad_id = plant.RegisterCollisionGeometry(block, RigidTransform(), shape, "pad", props)
    other_id = plant.RegisterCollisionGeometry(other, RigidTransform(), Box(*PAD), "other", ProximityProperties())
    plant.WeldFrames(plant.world_frame(), other.body_frame(), RigidTransform([1.0, 1.0, 1.0]))
    plant.Finalize()
    plant.SetDefaultFloatingBaseBodyPose(block, RigidTransform([0.01, -0.02, z0]))
    sensor = builder.AddSystem(
        FingertipTactileSensor(
            {"left": pad_id, "right": other_id},
            PAD,
            centroid_weighting=weighting,
            **noise,
        )
    )
    builder.Connect(plant.get_contact_results_output_port(), sensor.GetInputPort("contact_results"))
    builder.Connect(scene_graph.get_query_output_port(), sensor.GetInputPort("query_object"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    Simulator(diagram, context).AdvanceTo(1.0)
    return plant, sensor, sensor.GetMyContextFromRoot(context), context


@pytest.mark.parametrize(
    "contact_model, compliant, weighting",
    [
        ("hydroelastic_with_fallback", True, "area"),
        ("hydroelastic_with_fallback", True, "pressure"),
        ("point", False, "area"),
    ],
)
def test_sensor_reads_weight_point_and_normal(contact_model, compliant, weighting):
    plant, sensor, ctx, root = block_on_ground(contact_model, compliant, weighting)
    results = plant.get_contact_results_output_port().Eval(plant.GetMyContextFromRoot(root))
    if compliant:
        assert results.num_hydroelastic_contacts() == 1
    else:
        assert results.num_point_pair_contacts() == 1 and results.num_hydroelastic_contacts() == 0
    touch = sensor.GetOutputPort("touch").Eval(ctx)
    force = sensor.GetOutputPort("contact_force").Eval(ctx)
    p_WC = sensor.GetOutputPort("p_WC").Eval(ctx).reshape(2, 3)
    n_W = sensor.GetOutputPort("n_W").Eval(ctx).reshape(2, 3)
    assert list(touch) == [1.0, 0.0]
    assert force[0] == pytest.approx(0.5 * 9.81, rel=0.03) and force[1] == 0.0
    assert np.allclose(n_W[0], [0, 0, 1], atol=1e-6) and np.all(n_W[1] == 0)
    assert abs(p_WC[0, 2]) < 1e-3 and np.allclose(p_WC[0, :2], [0.01, -0.02], atol=2e-3)
    X_WP = sensor.GetOutputPort("X_WP").Eval(ctx)
    assert np.allclose(p_WC[1], X_WP[1] @ [0, 0, 0.005])  # no contact: the face centre
    assert X_WP[0].translation()[2] == pytest.approx(0.005, abs=1.5e-3)  # resting on z = 0


def test_sensor_noise_is_seeded():
    plant, sensor, ctx, root = block_on_ground("point", False, false_touch_probability=1.0, position_noise=0.001)
    touch = sensor.GetOutputPort("touch").Eval(ctx)
    p1 = sensor.GetOutputPort("p_WC").Eval(ctx).copy()
    assert list(touch) == [1.0, 1.0]  # the far pad reports a false touch
    X_WP = sensor.GetOutputPort("X_WP").Eval(ctx)
    assert 0 < np.linalg.norm(p1[3:] - X_WP[1] @ [0, 0, 0.005]) < 0.01
    sensor.set_seed(root, 7)
    p2 = sensor.GetOutputPort("p_WC").Eval(ctx).copy()
    assert not np.allclose(p1, p2)
    sensor.set_seed(root, 0)
    assert np.array_equal(sensor.GetOutputPort("p_WC").Eval(ctx), p1)
    plant, sensor, ctx, root = block_on_ground("point", False, miss_probability=1.0)
    assert list(sensor.GetOutputPort("touch").Eval(ctx)) == [0.0, 0.0]
    assert sensor.GetOutputPort("contact_force").Eval(ctx)[0] > 4.0  # the force is still read


def test_sensor_rejects_nan_poses_and_bad_settings():
    plant, sensor, ctx, root = block_on_ground("point", False)
    plant_context = plant.GetMyMutableContextFromRoot(root)
    block = plant.GetBodyByName("block")
    plant.SetFreeBodyPose(plant_context, block, RigidTransform([np.nan, 0.0, 0.0]))
    with pytest.raises(RuntimeError, match="non-finite"):  # SceneGraph's own check
        sensor.GetOutputPort("touch").Eval(ctx)
    with pytest.raises(ValueError, match="centroid_weighting"):
        FingertipTactileSensor({"left": 1, "right": 2}, PAD, centroid_weighting="max")
    with pytest.raises(ValueError, match="miss_probability"):
        FingertipTactileSensor({"left": 1, "right": 2}, PAD, miss_probability=2.0)
    with pytest.raises(ValueError, match="pad 'right'"):
        FingertipTactileSensor({"left": 1}, PAD)


# ---- configs --------------------------------------------------------------------------


def test_perception_config_defaults_yaml_and_errors():
    cfg = PerceptionConfig().validate(action_period=1.0)
    assert cfg.samples_per_step(1.0) == 20 and cfg.voxels.grid().shape == (32, 32, 32)
    loaded = load_config(
        "sample_rate: 10.0\ncloud: {capacity: 100}\nvoxels: {resolution: 0.015}\nsensor: {noise: {seed: 3}}",
        PerceptionConfig,
        from_string=True,
    )
    assert loaded.cloud.capacity == 100 and loaded.voxels.grid().shape == (16, 16, 16) and loaded.sensor.noise.seed == 3
    with pytest.raises(ConfigError, match="action_period 0.125 s holds 2.5 samples"):
        PerceptionConfig().validate(action_period=0.125)
    with pytest.raises(ConfigError, match="sample_rate"):
        PerceptionConfig(sample_rate=0.0).validate()
    bad = copy.deepcopy(PerceptionConfig())
    bad.sensor.noise.miss_probability = 1.5
    with pytest.raises(ConfigError, match="sensor.noise.miss_probability = 1.5"):
        bad.validate()
    with pytest.raises(ConfigError, match="voxels.centre"):
        VoxelGridConfig(centre=[0.0, 0.0]).validate()
    with pytest.raises(ConfigError):
        load_config("voxels: {resolution: -1.0}", PerceptionConfig, from_string=True)


def test_cloud_resets_with_the_context_and_clones_are_independent():
    cloud, context, sim = cloud_rig(capacity=10)
    cloud.GetInputPort("touch").FixValue(context, [1.0, 0.0])
    cloud.GetInputPort("p_WC").FixValue(context, [0.1, 0.0, 0.0, 0.0, 0.0, 0.0])
    sim.AdvanceTo(0.01)
    clone = context.Clone()
    sim_clone = Simulator(cloud, clone)
    cloud.GetInputPort("p_WC").FixValue(clone, [0.2, 0.0, 0.0, 0.0, 0.0, 0.0])
    sim_clone.AdvanceTo(0.06)
    assert len(cloud.cloud_state(context).points) == 1 and len(cloud.cloud_state(clone).points) == 2
    # A state-only reset clears the points at the next sample; parameters-only raises.
    default = cloud.CreateDefaultContext().get_discrete_state_vector().CopyToVector()
    clone.get_mutable_discrete_state_vector().SetFromVector(default)
    clone.SetTime(0.0)
    Simulator(cloud, clone).AdvanceTo(0.01)
    assert np.allclose(cloud.cloud_state(clone).points, [[0.2, 0.0, 0.0]])
    from drake_tactile.systems.contact_point_cloud import CloudStorage

    clone.get_mutable_abstract_parameter(0).set_value(CloudStorage(10))
    with pytest.raises(RuntimeError, match="SetDefaultContext"):
        Simulator(cloud, clone).AdvanceTo(0.06)


def test_pad_cells_match_a_brute_force_separating_axis_test():
    """cells_overlapping_box (face axes on the block, cross axes on survivors, closed-
    form radii) against all 15 axes evaluated directly on every nearby cell."""
    from drake_tactile.systems.voxel_entropy_map import _AXES_OF_R

    grid = VoxelGrid([0.0, 0.0, 0.0], [0.2, 0.2, 0.2], 0.005)
    ijk = np.indices(grid.shape).reshape(3, -1).T
    centres = grid.lower + (ijk + 0.5) * grid.resolution
    rng = np.random.default_rng(5)
    for trial in range(60):
        # Half random orientations, half nearly "hand down" (the common case).
        rpy = rng.uniform(-3, 3, 3) if trial % 2 else np.r_[np.pi, 0.0, rng.uniform(-3, 3)] + rng.normal(0, 0.01, 3)
        X = RigidTransform(RollPitchYaw(*rpy), rng.uniform(-0.05, 0.05, 3))
        R, c = X.rotation().matrix(), X.translation()
        near = np.all(np.abs(centres - c) < 0.03, axis=1)
        A = np.vstack([np.eye(3), (_AXES_OF_R @ R.reshape(9)).reshape(12, 3)])
        radius = 0.5 * grid.resolution * np.abs(A).sum(axis=1) + np.abs(A @ R) @ (PAD / 2)
        overlap = np.all(np.abs((centres[near] - c) @ A.T) < radius * (1 - 1e-9) + 1e-300, axis=1)
        expected = (ijk[near][overlap] @ grid._strides).tolist()
        assert grid.cells_overlapping_box(X, PAD).tolist() == sorted(expected), trial
