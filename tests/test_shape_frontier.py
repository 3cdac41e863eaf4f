"""ShapeFrontier: the unexplored predicted surface seen from the hand, and the SDP
variant that observes it instead of the codes (``TrainConfig.shape_input``)."""

import numpy as np
import pytest
from pydrake.math import RigidTransform
from pydrake.perception import PointCloud
from tiny_sac import tiny_config

from drake_tactile.config import ConfigError
from drake_tactile.exploration import load_shape_model, observation_variant
from drake_tactile.resources import models_dir
from drake_tactile.systems.shape_frontier import FRONTIER_SIZE, ShapeFrontier

P_WO = [0.45, 0.0, 0.0]
P_BFACE = [0.0, 0.0, 0.01]


@pytest.fixture(scope="module")
def frontier():
    return ShapeFrontier(load_shape_model(models_dir("encoder", "general")), P_WO, [1, 2], P_BFACE)


def _evaluate(system, z, cloud_points, p_WB1, p_WB2):
    context = system.CreateDefaultContext()
    cloud = PointCloud(len(cloud_points))
    if len(cloud_points):
        cloud.mutable_xyzs()[:] = np.asarray(cloud_points, dtype=np.float32).T
    poses = [RigidTransform(), RigidTransform(p_WB1), RigidTransform(p_WB2)]
    system.GetInputPort("z_completed").FixValue(context, z)
    system.GetInputPort("point_cloud").FixValue(context, cloud)
    system.GetInputPort("body_poses").FixValue(context, poses)
    return system.GetOutputPort("frontier").Eval(context)


def test_the_frontier_points_from_the_hand_to_the_nearest_unexplored_predicted_point(frontier):
    z = np.random.default_rng(0).normal(size=32)
    p_WS = frontier.predicted_surface(z)
    assert p_WS.shape == (256, 3) and np.array_equal(p_WS, frontier.predicted_surface(z))  # deterministic
    p_WM = np.array([0.45, 0.0, 0.3]) + P_BFACE  # midpoint of the two pad faces
    hand = ([0.44, 0.0, 0.3], [0.46, 0.0, 0.3])

    # Nothing touched: all of the predicted surface is unexplored.
    out = _evaluate(frontier, z, [], *hand)
    assert out.shape == (FRONTIER_SIZE,) and out[3] == 1.0
    nearest = p_WS[np.argmin(np.linalg.norm(p_WS - p_WM, axis=1))]
    np.testing.assert_allclose(out[:3], nearest - p_WM, atol=1e-6)

    # The half of the surface nearest the hand touched: the target is in the other half.
    order = np.argsort(np.linalg.norm(p_WS - p_WM, axis=1))
    touched = p_WS[order[:128]]
    out = _evaluate(frontier, z, touched, *hand)
    assert 0 < out[3] <= 0.5
    target = out[:3] + p_WM
    assert np.min(np.linalg.norm(touched - target, axis=1)) > frontier.explored_radius

    # Everything touched: no frontier.
    out = _evaluate(frontier, z, p_WS, *hand)
    np.testing.assert_array_equal(out, np.zeros(FRONTIER_SIZE))


def test_the_frontier_leaves_out_what_no_touch_can_reach():
    """Predicted points below the table's contact band or outside the encoder's workspace
    cube are not part of the predicted surface."""
    model = load_shape_model(models_dir("encoder", "general"))
    above = ShapeFrontier(model, P_WO, [1, 2], P_BFACE, min_height=0.005, n_samples=2048)
    z = np.random.default_rng(1).normal(size=32) * 3  # far from the training codes: a loose GMM
    all_points = model.sample_from_codes(z[None], 2048, seed=0)[0] + P_WO
    kept = above.predicted_surface(z)
    assert 0 < len(kept) < len(all_points) and kept[:, 2].min() >= 0.005
    inside = np.abs(kept - P_WO - np.asarray(model.cfg.workspace_center)) <= model.cfg.workspace_half_extent
    assert inside.all()
    out = _evaluate(above, z, [], [0.44, 0.0, 0.3], [0.46, 0.0, 0.3])
    assert out[3] == 1.0  # the fraction is of the reachable points


def test_bad_frontier_arguments_are_named():
    model = load_shape_model(models_dir("encoder", "general"))
    with pytest.raises(ValueError, match="explored_radius = 0 must be > 0"):
        ShapeFrontier(model, P_WO, [1, 2], P_BFACE, explored_radius=0)
    with pytest.raises(ValueError, match="n_samples = 0 must be an integer >= 1"):
        ShapeFrontier(model, P_WO, [1, 2], P_BFACE, n_samples=0)
    with pytest.raises(ValueError, match="min_height = nan must be a number or -inf"):
        ShapeFrontier(model, P_WO, [1, 2], P_BFACE, min_height=float("nan"))


def test_the_true_frontier_reads_the_objects_own_surface():
    """Without a model the frontier is on the surface that ``set_true_surface`` gives (a
    fixed-seed sample of the mesh), has no z' input, and says what is missing before it."""
    import trimesh

    true = ShapeFrontier(None, P_WO, [1, 2], P_BFACE, min_height=0.005)
    assert true.is_true and not true.HasInputPort("z_completed")
    context = true.CreateDefaultContext()
    true.GetInputPort("point_cloud").FixValue(context, PointCloud(0))
    hand = [RigidTransform(), RigidTransform([0.44, 0.0, 0.3]), RigidTransform([0.46, 0.0, 0.3])]
    true.GetInputPort("body_poses").FixValue(context, hand)
    with pytest.raises(RuntimeError, match="has no surface: call set_true_surface"):
        true.GetOutputPort("frontier").Eval(context)

    box = trimesh.creation.box([0.1, 0.1, 0.1]).apply_translation([0, 0, 0.05])  # on the table
    true.set_true_surface(context, box)
    out = true.GetOutputPort("frontier").Eval(context)
    p_WM = np.array([0.45, 0.0, 0.3]) + P_BFACE
    p_WT = out[:3] + p_WM
    assert out[3] == 1.0 and abs(p_WT[2] - 0.1) < 1e-9  # the nearest point is on the top face
    assert np.all(np.abs(p_WT[:2] - P_WO[:2]) <= 0.05 + 1e-9)
    samples, _ = trimesh.sample.sample_surface(box, 256, seed=0)
    reachable = samples[samples[:, 2] + P_WO[2] >= 0.005] + P_WO
    cloud = PointCloud(len(reachable))
    cloud.mutable_xyzs()[:] = reachable.T.astype(np.float32)
    true.GetInputPort("point_cloud").FixValue(context, cloud)
    np.testing.assert_array_equal(true.GetOutputPort("frontier").Eval(context), np.zeros(FRONTIER_SIZE))

    decoded = ShapeFrontier(load_shape_model(models_dir("encoder", "general")), P_WO, [1, 2], P_BFACE)
    with pytest.raises(ValueError, match="set_true_surface is for the true frontier"):
        decoded.set_true_surface(decoded.CreateDefaultContext(), box)


def test_the_true_frontier_env_gives_each_episode_its_objects_surface():
    """A library object and a corpus shape in the mesh slot: the frontier's target lies on
    the surface of the episode's object, placed at the station's object position."""
    from drake_tactile.objects import load_object_mesh
    from drake_tactile.rl.env import TactileExploreEnv
    from drake_tactile.shapes import load_objects_spec

    (shape,) = load_objects_spec("corpus:test:1")
    env = TactileExploreEnv(["box", shape], "true_frontier", 1)
    assert env.observation_space.shape == (44,) and observation_variant(env.exploration) == "true_frontier"
    for name, mesh in (("box", load_object_mesh("box")), (shape.name, shape.mesh)):
        observation, _ = env.reset(seed=0, options={"object": name})
        layout = env.observation_layout
        frontier = observation[layout["frontier"]]
        p_WT = frontier[:3] + observation[layout["p_WPadFace"]].reshape(2, 3).mean(axis=0)
        p_OT = p_WT - np.asarray(env.station_config.object_position)
        distance = abs(mesh.nearest.signed_distance(p_OT[None])[0])
        assert frontier[3] == 1.0 and distance < 1e-6, (name, distance)
    env.close()


@pytest.mark.parametrize("shape_input", ["frontier", "true_frontier"])
def test_the_frontier_variant_trains_exports_and_evaluates(tmp_path, shape_input):
    """``shape_input: frontier`` (or ``true_frontier``): the env observes 40 + 4 values, the
    policy records that observation, and evaluate builds that env for it."""
    from drake_tactile.rl import evaluate as ev
    from drake_tactile.rl.env import TactileExploreEnv
    from drake_tactile.rl.train import SHAPE_INPUTS, train_policy

    observation_name = SHAPE_INPUTS[shape_input]
    env = TactileExploreEnv(["box"], observation_name, 2)
    assert env.observation_space.shape == (44,) and env.observation_layout["frontier"] == slice(40, 44)
    assert observation_variant(env.exploration) == observation_name
    observation, _ = env.reset(seed=0)
    assert observation[43] == 1.0  # nothing explored yet
    env.close()

    cfg = tiny_config(variant="sdp", shape_input=shape_input, total_steps=10, objects="corpus:train:2")
    policy = train_policy(cfg, tmp_path / "run")
    spec = ev.resolve_policy(str(policy))
    assert spec.observation == observation_name
    results = ev.evaluate([str(policy)], ["box"], trials=1, episode_steps=2, progress=False)
    assert len(results["contact_points"]["box"][spec.name]) == 1


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(shape_input="voxels"), "shape_input 'voxels'; valid are codes, frontier, true_frontier"),
        (dict(variant="dr", shape_input="frontier"), "shape_input 'frontier' is for variant 'sdp'"),
    ],
)
def test_a_bad_shape_input_is_named(changes, message):
    with pytest.raises(ConfigError, match=message):
        tiny_config(**changes).validate()
