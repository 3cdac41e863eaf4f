"""The encoder's point-set decoder option (``EncoderConfig.decoder: tree``): TopNet's tree
decoder behind the local-projection encoder, trained by the Chamfer distance to the whole
shape; a CPU-second budget; baselines' parts shared by encoders trained on the same data."""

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


def test_baseline_parts_are_shared_by_encoders_trained_on_the_same_data(tree_tiny, tmp_path):
    from drake_tactile.shape.general import corpus_table

    model = tree_tiny[0]
    tree = model.save_pretrained(tmp_path / "tree")
    out = tmp_path / "table"
    corpus_table(tree, out, "corpus:test:2", models=["Ours", "TopNet"], budget_s=1.0, station_dir=tree, progress=False)
    topnet = out / "parts" / "TopNet.npz"
    stamp = topnet.stat().st_mtime_ns
    # Another encoder on the same data and input distribution: TopNet's part is reused,
    # and its own part is computed afresh.
    other_cfg = EncoderConfig.from_dict({**model.cfg.to_dict(), "decoder": "gmm", "n_components": 4})
    other = train_encoder(other_cfg, progress=False).model.save_pretrained(tmp_path / "gmm")
    other_out = tmp_path / "other"
    (other_out / "parts").mkdir(parents=True)
    (other_out / "parts" / "TopNet.npz").write_bytes(topnet.read_bytes())
    res = corpus_table(
        other, other_out, "corpus:test:2", models=["Ours", "TopNet"], budget_s=1.0, station_dir=tree, progress=False
    )
    assert [r["model"] for r in res["table"]][1:] == ["Ours", "TopNet"]
    assert topnet.stat().st_mtime_ns == stamp
    # Other training data: the part is named, not reused.
    moved = EncoderConfig.from_dict({**model.cfg.to_dict(), "train_objects": ["box", "ball"]})
    moved_dir = ShapeBeliefModel(moved, model.vae, model.memory, model.meta).save_pretrained(tmp_path / "moved")
    with pytest.raises(ValueError, match="TopNet.npz was made with other training_data"):
        corpus_table(moved_dir, out, "corpus:test:2", models=["TopNet"], budget_s=1.0, station_dir=tree)
