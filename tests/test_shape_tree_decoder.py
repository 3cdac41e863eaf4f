"""The encoder's point-set decoder option (``EncoderConfig.decoder: tree``): TopNet's tree
decoder behind either encoder, trained by the Chamfer distance to the whole shape; a
CPU-second budget."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from drake_tactile.shape.baselines import TopNet
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import sample_surface, station_shapes
from drake_tactile.shape.encoder import PointSetDecoder
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.train import train_encoder

torch.set_num_threads(1)

TINY_TREE = dict(
    decoder="tree",
    resolution=8,
    receptor_channels=(4, 4),
    encoder_hidden=32,
    latent_dim=8,
    decoder_hidden=32,
    pool_points=600,
    points_per_cloud=128,
    batch_size=4,
    steps=12,
    kl_warmup_steps=4,
    train_objects=("box", "ball", "cone"),
    memory_objects=("box", "ball", "cone"),
)


@pytest.mark.parametrize(
    "fields,named",
    [
        (dict(decoder="points"), "decoder 'points' must be one of"),
        (dict(decoder="tree", chamfer_weight=0.1), "chamfer_weight 0.1 applies to the 'gmm' decoder only"),
        (dict(cpu_seconds=-1.0), "cpu_seconds -1.0 must be"),
    ],
)
def test_bad_decoder_fields_are_named(fields, named):
    with pytest.raises(ValueError, match=named):
        EncoderConfig(**fields)


def test_topnet_and_the_point_set_decoder_share_the_tree_decoder():
    z = torch.randn(2, 8)
    dec = PointSetDecoder(8, code=32)
    assert dec(z).shape == (2, 1024, 3) and dec.n_points == 1024
    assert TopNet()(torch.rand(2, 50, 3))[0].shape == (2, 1024, 3)


@pytest.fixture(scope="module")
def tree_tiny() -> tuple[ShapeBeliefModel, list[dict]]:
    result = train_encoder(EncoderConfig(**TINY_TREE), progress=False)
    return result.model, result.history


def test_a_tree_encoder_learns_and_round_trips_through_its_weights_files(tree_tiny, tmp_path):
    model, history = tree_tiny
    assert not model.vae.is_gmm
    assert history[-1]["nll"] < history[0]["nll"]  # the Chamfer distance to the whole shape falls
    back = ShapeBeliefModel.from_pretrained(model.save_pretrained(tmp_path / "tree"))
    assert back.cfg.decoder == "tree" and not back.vae.is_gmm
    pts = sample_surface(station_shapes(["cone"])[0].mesh, 300, seed=3)
    np.testing.assert_allclose(back.encode(pts).z, model.encode(pts).z, rtol=1e-5, atol=1e-6)
    for n in (100, 1024, 1500):  # a subset, the decoder's own points, repeats
        rec = back.reconstruct(pts, n=n, seed=1)
        assert rec.shape == (n, 3) and np.isfinite(rec).all()
    np.testing.assert_allclose(back.reconstruct(pts, n=100, seed=1), model.reconstruct(pts, n=100, seed=1), atol=1e-6)


def test_a_gmm_config_does_not_load_tree_weights(tree_tiny, tmp_path):
    import json

    from drake_tactile.shape.model import WeightsMismatchError

    d = tree_tiny[0].save_pretrained(tmp_path / "tree")
    doc = json.loads((d / "config.json").read_text())
    doc["encoder_config"]["decoder"] = "gmm"
    (d / "config.json").write_text(json.dumps(doc))
    with pytest.raises(WeightsMismatchError, match="missing .*decoder"):
        ShapeBeliefModel.from_pretrained(d)


def test_cpu_seconds_bound_the_training_loop():
    cfg = EncoderConfig(**{**TINY_TREE, "steps": 10**6, "cpu_seconds": 1.0})
    model = train_encoder(cfg, progress=False, memory_shapes=[]).model
    assert 1.0 <= model.meta["loop_cpu_seconds"] < 30.0
    assert model.meta["steps_done"] < 10**6


def test_the_tree_decoder_behind_the_pointnet_encoder_trains_saves_and_loads(tmp_path):
    cfg = EncoderConfig(**{**TINY_TREE, "encoder": "pointnet", "steps": 4})
    model = train_encoder(cfg, progress=False).model
    assert type(model.vae.encoder).__name__ == "PointNetVAEEncoder" and not model.vae.is_gmm
    back = ShapeBeliefModel.from_pretrained(model.save_pretrained(tmp_path / "w"))
    assert (back.cfg.encoder, back.cfg.decoder) == ("pointnet", "tree")
    pts = sample_surface(station_shapes(["box"])[0].mesh, 200, seed=2)
    np.testing.assert_allclose(back.encode(pts).z, model.encode(pts).z, rtol=1e-5, atol=1e-6)
    assert back.reconstruct(pts, n=256, seed=1).shape == (256, 3)
