"""Projection, GMM, Hopfield, metrics and data of the Shape-Belief Encoder."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
import trimesh

from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import (
    contact_like,
    mesh_folder_shapes,
    random_subset,
    sample_surface,
    surface_patch,
)
from drake_tactile.shape.gmm import GMM, GMMDecoder, rpy_to_matrix
from drake_tactile.shape.hopfield import HopfieldMemory, auto_beta
from drake_tactile.shape.metrics import chamfer_x1000, fscore
from drake_tactile.shape.projection import BadPointCloudError, local_projection, prepare_cloud
from drake_tactile.shapes import CLASSIC_FAMILIES, make_family_shape

torch.set_num_threads(1)


# ---------------------------------------------------------------- projection
def test_projection_puts_a_point_in_the_expected_pixels():
    # x in cell 1 (>= 0), y in cell 0, z in cell 1; C = 2, R = 4.
    p = torch.tensor([[[0.6, -0.9, 0.1]]])
    maps = local_projection(p, cells_per_axis=2, resolution=4)
    assert maps.shape == (1, 24, 4, 4)
    assert maps.sum() == 3
    cell = (1 * 2 + 0) * 2 + 1
    # local coords: x 0.6 -> s=1.6 -> u=0.6 -> px=2; y -0.9 -> s=0.1 -> py=0; z 0.1 -> s=1.1 -> pz=0
    assert maps[0, 3 * cell + 0, 2, 0] == 1  # xy
    assert maps[0, 3 * cell + 1, 0, 0] == 1  # yz
    assert maps[0, 3 * cell + 2, 2, 0] == 1  # xz


def test_projection_batch_mask_empty_and_outside():
    g = torch.Generator().manual_seed(0)
    pts = torch.rand(3, 50, 3, generator=g) * 2 - 1
    mask = torch.ones(3, 50, dtype=torch.bool)
    mask[1, 10:] = False
    full = local_projection(pts, mask)
    alone = local_projection(pts[1:2, :10])
    assert torch.equal(full[1], alone[0])
    perm = pts[:, torch.randperm(50, generator=g)]
    assert torch.equal(local_projection(perm), local_projection(pts))
    assert local_projection(torch.zeros(2, 0, 3)).sum() == 0
    outside = torch.tensor([[[1.5, 0.0, 0.0], [0.0, -1.01, 0.0]]])
    assert local_projection(outside).sum() == 0
    assert set(full.unique().tolist()) <= {0.0, 1.0}


def test_prepare_cloud_rejects_nan_and_counts_outside():
    cfg = EncoderConfig()
    with pytest.raises(BadPointCloudError, match="non-finite.*index 1"):
        prepare_cloud(np.array([[0, 0, 0.05], [np.nan, 0, 0]]), cfg)
    with pytest.raises(BadPointCloudError, match=r"shape \(N, 3\)"):
        prepare_cloud(np.zeros((4, 2)), cfg)
    pc = prepare_cloud(np.array([[0, 0, 0.05], [0.5, 0, 0.05], [0, 0, 0.179]]), cfg)
    assert pc.n_dropped == 1 and pc.points.shape == (2, 3)
    np.testing.assert_allclose(pc.points[1], [0.0, 0.0, 0.99], atol=1e-6)
    assert prepare_cloud(np.zeros((0, 3)), cfg).points.shape == (0, 3)


def test_config_errors_name_the_bad_value(tmp_path):
    with pytest.raises(ValueError, match="resolution"):
        EncoderConfig(resolution=4, receptor_channels=(4, 4, 4))
    with pytest.raises(ValueError, match="hopfield_similarity 'l1'"):
        EncoderConfig(hopfield_similarity="l1")
    with pytest.raises(ValueError, match="unknown encoder config keys"):
        EncoderConfig.from_dict({"latent": 3})
    p = tmp_path / "c.yaml"
    p.write_text("latent_dim: 5\nworkspace_center: [0, 0, 0.1]\n")
    c = EncoderConfig.load(p)
    assert c.latent_dim == 5 and c.workspace_center == (0.0, 0.0, 0.1)


# ---------------------------------------------------------------- GMM
def test_rpy_matrix_matches_rz_ry_rx():
    a, b, c = 0.3, -1.1, 2.0  # roll, pitch, yaw
    R = rpy_to_matrix(torch.tensor(a), torch.tensor(b), torch.tensor(c)).double().numpy()
    rx = trimesh.transformations.rotation_matrix(a, (1, 0, 0))[:3, :3]
    ry = trimesh.transformations.rotation_matrix(b, (0, 1, 0))[:3, :3]
    rz = trimesh.transformations.rotation_matrix(c, (0, 0, 1))[:3, :3]
    np.testing.assert_allclose(R, rz @ ry @ rx, atol=1e-6)


def test_gmm_log_prob_matches_torch_distributions_and_sampling():
    torch.manual_seed(0)
    dec = GMMDecoder(6, 4, hidden=16)
    with torch.no_grad():
        dec.net[-1].weight.normal_(0, 1.0)  # spread the components out
    gmm = dec(torch.randn(2, 6))
    assert (gmm.eig >= dec.eig_floor).all()
    x = torch.rand(2, 9, 3) * 2 - 1
    ref = torch.stack(
        [
            torch.distributions.MixtureSameFamily(
                torch.distributions.Categorical(logits=gmm.log_pi[b]),
                torch.distributions.MultivariateNormal(gmm.mu[b].double(), gmm.covariance()[b].double()),
            ).log_prob(x[b].double())
            for b in range(2)
        ]
    )
    torch.testing.assert_close(gmm.log_prob(x).double(), ref, rtol=1e-4, atol=1e-3)
    # One component: sample covariance matches Sigma.
    R = rpy_to_matrix(torch.tensor([[0.4]]), torch.tensor([[0.2]]), torch.tensor([[-0.7]]))
    one = GMM(torch.zeros(1, 1), torch.tensor([[[0.1, -0.2, 0.3]]]), torch.tensor([[[0.04, 0.01, 0.0025]]]), R)
    s = one.sample(20000, generator=torch.Generator().manual_seed(1))[0].double()
    torch.testing.assert_close(torch.cov(s.T), one.covariance()[0, 0].double(), atol=2e-3, rtol=0.05)


def test_truncated_sampling_stays_within_the_truncation():
    R = torch.eye(3).expand(1, 1, 3, 3)
    g = GMM(torch.zeros(1, 1), torch.zeros(1, 1, 3), torch.tensor([[[0.04, 0.01, 0.0001]]]), R)
    x = g.sample(5000, generator=torch.Generator().manual_seed(0), truncate=1.5)[0]
    assert (x.abs() <= 1.5 * torch.tensor([0.2, 0.1, 0.01]) + 1e-6).all()
    assert x[:, 0].std() > 0.1  # still spread along the axis (not collapsed)
    with pytest.raises(ValueError, match="truncation"):
        g.sample(3, truncate=-1.0)


def test_in_plane_sampling_drops_only_the_thinnest_axis():
    R = rpy_to_matrix(torch.tensor([[0.4]]), torch.tensor([[0.2]]), torch.tensor([[-0.7]]))
    mu = torch.tensor([[[0.1, -0.2, 0.3]]])
    g = GMM(torch.zeros(1, 1), mu, torch.tensor([[[0.01, 0.0004, 0.04]]]), R)  # thinnest: the second axis
    x = g.sample(2000, generator=torch.Generator().manual_seed(0), in_plane=True)[0]
    y = (x - mu[0]) @ R[0, 0]  # coordinates along the principal axes
    assert y[:, 1].abs().max() < 1e-6
    assert y[:, 0].std() == pytest.approx(0.1, rel=0.1) and y[:, 2].std() == pytest.approx(0.2, rel=0.1)
    within = g.sample(2000, generator=torch.Generator().manual_seed(0), truncate=1.0, in_plane=True)[0]
    assert (((within - mu[0]) @ R[0, 0]).abs() <= torch.tensor([0.1, 1e-6, 0.2]) + 1e-6).all()


def test_gmm_log_prob_is_finite_far_from_thin_components():
    R = torch.eye(3).expand(1, 2, 3, 3)
    g = GMM(torch.log(torch.tensor([[0.5, 0.5]])), torch.zeros(1, 2, 3), torch.full((1, 2, 3), 1e-6), R)
    lp = g.log_prob(torch.tensor([[[1.0, 1.0, 1.0]]]))
    assert torch.isfinite(lp).all() and lp.item() < -1e5


# ---------------------------------------------------------------- Hopfield
def test_hopfield_retrieves_stored_pattern_from_noisy_query():
    g = torch.Generator().manual_seed(0)
    Z = torch.randn(5, 16, generator=g)
    beta = auto_beta(Z, "cosine", 0.01)
    mem = HopfieldMemory(Z, beta=beta, similarity="cosine", max_iter=50)
    # Every stored pattern is (nearly) a fixed point: it keeps >= 1 - eps of the weight.
    assert (mem.belief(Z).diagonal() >= 0.99 - 1e-6).all()
    q = Z[2] + 0.3 * torch.randn(16, generator=g)
    zc, steps = mem.retrieve(q[None])
    assert steps < 50
    torch.testing.assert_close(zc[0], Z[2], atol=0.05, rtol=0.0)
    b = mem.belief(q[None])
    assert b.argmax().item() == 2 and math.isclose(b.sum().item(), 1.0, rel_tol=1e-6)


def test_hopfield_completed_patterns_are_each_objects_own_z_completed():
    g = torch.Generator().manual_seed(1)
    Z = torch.randn(4, 8, generator=g)
    mem = HopfieldMemory(Z, similarity="cosine", names=["a", "b", "c", "d"])
    completed = mem.completed_patterns()
    assert list(completed) == ["a", "b", "c", "d"]
    for k, name in enumerate(mem.names):
        expected, _ = mem.retrieve(Z[k : k + 1])
        torch.testing.assert_close(completed[name], expected[0])
        # With the automatic beta each stored code is nearly a fixed point of Eq. 1.
        assert torch.nn.functional.cosine_similarity(completed[name], Z[k], dim=0) > 0.95


def test_hopfield_bad_arguments():
    with pytest.raises(ValueError, match="shape"):
        HopfieldMemory(torch.zeros(3))
    with pytest.raises(ValueError, match="not separable"):
        auto_beta(torch.ones(2, 4))
    with pytest.raises(ValueError, match="beta"):
        HopfieldMemory(torch.randn(2, 3), beta=-1.0)


# ---------------------------------------------------------------- metrics
def test_chamfer_and_fscore_values():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(500, 3))
    assert chamfer_x1000(a, a) == 0.0 and fscore(a, a) == 1.0
    # Two single points at distance d in unit-sphere units: CD = 2 d^2 (x1000).
    gt = np.array([[0.0, 0, 0], [1.0, 0, 0]])  # centroid (0.5,0,0), radius 0.5
    pred = gt + np.array([0.05, 0, 0])  # 0.1 in normalised units
    assert math.isclose(chamfer_x1000(pred, gt), 1000 * 2 * 0.1**2, rel_tol=1e-9)
    assert fscore(pred, gt) == 0.0
    # Scale-invariant (normalised by the ground truth), and symmetric in the d^2 sense.
    assert math.isclose(chamfer_x1000(3 * pred, 3 * gt), chamfer_x1000(pred, gt), rel_tol=1e-9)
    with pytest.raises(ValueError, match="non-empty"):
        chamfer_x1000(np.zeros((0, 3)), gt)


# ---------------------------------------------------------------- data
def test_procedural_families_fit_the_workspace():
    rng = np.random.default_rng(0)
    cfg = EncoderConfig()
    for fam in CLASSIC_FAMILIES:
        m = make_family_shape(fam, rng)
        lo, hi = m.bounds
        assert abs(lo[2]) < 1e-9, fam
        assert 0.079 < max(hi - lo) < 0.161, fam
        pts = sample_surface(m, 200, seed=1)
        assert prepare_cloud(pts, cfg).n_dropped == 0, fam
    with pytest.raises(ValueError, match="shape family 'blob'"):
        make_family_shape("blob", rng)


def test_partial_clouds():
    rng = np.random.default_rng(0)
    pts = rng.uniform(size=(800, 3))
    assert len(random_subset(pts, 0.125, rng)) == 100
    patch = surface_patch(pts, 0.25, rng)
    assert len(patch) == 200
    # A patch is local: its spread is smaller than the cloud's.
    assert np.ptp(patch, axis=0).max() < np.ptp(pts, axis=0).max()
    c = contact_like(pts * 0.1, 5, rng, radius=0.01, per_contact=4)
    assert 5 <= len(c) <= 20


def test_cloud_sampler_contact_inputs_are_sparse_touches():
    from drake_tactile.shape.data import CloudSampler

    rng = np.random.default_rng(0)
    pools = rng.uniform(-1, 1, size=(2, 2000, 3))
    s = CloudSampler(pools, 256, 0.5, 0.0, seed=0, contact_probability=1.0, max_contacts=3, contact_radius=0.2)
    pts, mask, ids = s.batch(6)
    counts = mask.sum(1)
    assert (counts >= 1).all() and (counts <= 3 * 8).all()
    for b in range(6):
        # every point is one of its shape's pool points
        p = pts[b, mask[b]].numpy()
        d = np.min(np.linalg.norm(pools[ids[b]][None] - p[:, None], axis=-1), axis=1)
        assert d.max() < 1e-6
    full = CloudSampler(pools, 256, 1.0, 0.0, seed=0).batch(2)[1].sum(1)
    assert (full == 256).all()


def test_mesh_folder_loader_reads_all_formats(tmp_path):
    box = trimesh.creation.box(extents=(1, 2, 3))
    (tmp_path / "mugs").mkdir()
    box.export(tmp_path / "mugs" / "a.obj")
    box.export(tmp_path / "mugs" / "b.stl")
    trimesh.creation.icosphere().export(tmp_path / "ball.ply")
    trimesh.creation.cone(1, 2).export(tmp_path / "c.off")
    (tmp_path / "notes.txt").write_text("not a mesh")
    shapes = mesh_folder_shapes(tmp_path, target_size=0.12)
    assert sorted(s.category for s in shapes) == ["ball", "c", "mugs", "mugs"]
    for s in shapes:
        assert math.isclose(max(s.mesh.extents), 0.12, rel_tol=1e-6)
    kept = {s.name: s.mesh for s in mesh_folder_shapes(tmp_path, target_size=None)}
    assert math.isclose(max(kept["mugs/a"].extents), 3.0, rel_tol=1e-6) and abs(kept["mugs/a"].bounds[0, 2]) < 1e-9
    with pytest.raises(FileNotFoundError, match="does not exist"):
        mesh_folder_shapes(tmp_path / "nope")
