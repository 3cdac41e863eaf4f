"""ShapeBeliefModel: training (tiny), inference API, bad input, weights files and CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from safetensors.torch import load_file, save_file

from drake_tactile.cli import main as cli_main
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import CloudSampler, random_subset, sample_surface, station_shapes
from drake_tactile.shape.encoder import ShapeVAE
from drake_tactile.shape.model import ShapeBeliefModel, WeightsMismatchError
from drake_tactile.shape.projection import BadPointCloudError
from drake_tactile.shape.train import shape_pools, train_encoder

torch.set_num_threads(1)

TINY = dict(
    resolution=8,
    receptor_channels=(4, 4),
    encoder_hidden=32,
    latent_dim=8,
    decoder_hidden=32,
    n_components=6,
    pool_points=256,
    points_per_cloud=128,
    batch_size=8,
    steps=30,
    kl_warmup_steps=10,
    train_objects=("box", "ball", "cone"),
    memory_objects=("box", "ball", "cone"),
)
STATION_WEIGHTS = Path(__file__).resolve().parents[1] / "models" / "encoder" / "station"


@pytest.fixture(scope="module")
def tiny_model() -> ShapeBeliefModel:
    return train_encoder(EncoderConfig(**TINY), progress=False).model


def test_elbo_training_lowers_the_loss():
    cfg = EncoderConfig(**{**TINY, "steps": 60})
    shapes = station_shapes(cfg.train_objects)
    sampler = CloudSampler(shape_pools(shapes, 256, cfg), 128, 0.5, 0.0, seed=0)
    torch.manual_seed(0)
    vae = ShapeVAE.from_config(cfg)
    fixed = sampler.batch(16)
    with torch.no_grad():
        before = vae.elbo(fixed[0], fixed[1], 0.0).nll.item()
    opt = torch.optim.Adam(vae.parameters(), lr=3e-3)
    for _ in range(60):
        p, m, _ = sampler.batch(8)
        loss = vae.elbo(p, m, 1e-3).loss
        opt.zero_grad()
        loss.backward()
        opt.step()
    torch.manual_seed(1)
    with torch.no_grad():
        after = vae.elbo(fixed[0], fixed[1], 0.0).nll.item()
    assert after < before - 0.5, (before, after)


def test_encode_outputs_and_empty_cloud_gives_uniform_belief(tiny_model):
    m = tiny_model
    assert m.memory_names == ["box", "ball", "cone"]
    assert m.cfg.hopfield_beta > 0  # chosen automatically at memory build
    pts = sample_surface(station_shapes(["box"])[0].mesh, 300, seed=3)
    out = m.encode(pts)
    assert out.z.shape == (8,) and out.z_completed.shape == (8,) and out.belief.shape == (3,)
    assert np.isclose(out.belief.sum(), 1.0) and np.isclose(out.belief_completed.sum(), 1.0)
    assert out.n_points == 300 and out.n_dropped == 0 and out.hopfield_steps >= 1
    empty = m.encode(np.zeros((0, 3)))
    assert np.all(empty.belief == 1.0 / 3) and empty.n_points == 0 and np.isfinite(empty.z).all()
    np.testing.assert_allclose(empty.z_completed, m.memory.patterns.mean(0).numpy(), rtol=1e-6)
    # All points outside the workspace: dropped, counted, and the cloud is empty.
    far = m.encode(np.array([[1.0, 0, 0], [0, 0, -0.5]]))
    assert far.n_dropped == 2 and np.all(far.belief == 1.0 / 3)
    mixed = m.encode(np.vstack([pts, [[1.0, 0, 0]]]))
    assert mixed.n_dropped == 1 and np.allclose(mixed.z, out.z)
    with pytest.raises(BadPointCloudError, match="non-finite"):
        m.encode(np.array([[0, 0, np.inf]]))
    assert m.reconstruct(pts, n=100).shape == (100, 3)


def test_save_load_roundtrip_and_mismatch_errors(tiny_model, tmp_path):
    d = tiny_model.save_pretrained(tmp_path / "w")
    loaded = ShapeBeliefModel.from_pretrained(d / "model.safetensors")
    pts = np.random.default_rng(0).uniform(-0.05, 0.05, size=(64, 3)) + [0, 0, 0.06]
    a, b = tiny_model.encode(pts), loaded.encode(pts)
    np.testing.assert_allclose(a.z, b.z, rtol=1e-6)
    np.testing.assert_allclose(a.belief, b.belief, rtol=1e-6)
    assert loaded.cfg.hopfield_beta == tiny_model.cfg.hopfield_beta
    # Config that does not match the tensors: a clear error, not a shape traceback.
    doc = json.loads((d / "config.json").read_text())
    doc["encoder_config"]["latent_dim"] = 9
    (d / "config.json").write_text(json.dumps(doc))
    with pytest.raises(WeightsMismatchError, match="do not match.*wrong shapes"):
        ShapeBeliefModel.from_pretrained(d)
    doc["encoder_config"]["latent_dim"] = 8
    (d / "config.json").write_text(json.dumps(doc))
    t = load_file(str(d / "model.safetensors"))
    t.pop(next(k for k in t if k.startswith("vae.decoder")))
    save_file(t, str(d / "model.safetensors"))
    with pytest.raises(WeightsMismatchError, match="missing"):
        ShapeBeliefModel.from_pretrained(d)
    with pytest.raises(FileNotFoundError, match="lacks"):
        ShapeBeliefModel.from_pretrained(tmp_path)


def test_cli_train_and_eval(tmp_path, capsys):
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps({**TINY, "steps": 5, "receptor_channels": [4, 4]}))
    out = tmp_path / "w"
    assert cli_main(["train-encoder", "--config", str(cfg), "--seed", "3", "--out", str(out), "--no-progress"]) == 0
    line = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert line["memory"] == ["box", "ball", "cone"] and (out / "model.safetensors").is_file()
    saved = json.loads((out / "config.json").read_text())
    assert saved["encoder_config"]["seed"] == 3 and "--seed 3" in saved["meta"]["command"]
    rc = cli_main(
        [
            "eval-encoder",
            "--weights",
            str(out),
            "--objects",
            "box",
            "screw",
            "--trials",
            "2",
            "--points",
            "128",
            "--gt-points",
            "256",
            "--json",
        ]
    )
    assert rc == 0
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    rows = {r["name"]: r for r in res["rows"]}
    assert rows["box"]["in_memory"] and not rows["screw"]["in_memory"]
    assert "recog_eighth_hopfield" in rows["box"] and "recog_eighth" not in rows["screw"]
    assert res["summary"]["cd_full"] > 0
    assert (res["summary"]["truncate"], res["summary"]["in_plane"]) == (0.0, False)  # the weights' decoding
    assert cli_main(["eval-encoder", "--weights", str(tmp_path / "none")]) == 2
    assert "lacks" in capsys.readouterr().err


def test_cli_on_a_mesh_folder(tmp_path, capsys):
    import trimesh

    meshes = tmp_path / "meshes"
    for cat, mesh in (("boxes", trimesh.creation.box(extents=(1, 2, 1))), ("balls", trimesh.creation.icosphere())):
        (meshes / cat).mkdir(parents=True)
        mesh.export(meshes / cat / "a.stl")
        mesh.apply_scale((1.0, 0.8, 1.2))
        mesh.export(meshes / cat / "b.off")
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps({**TINY, "steps": 5}))
    out = tmp_path / "w"
    assert (
        cli_main(["train-encoder", "--config", str(cfg), "--meshes", str(meshes), "--out", str(out), "--no-progress"])
        == 0
    )
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["memory"] == ["balls", "boxes"]
    assert (
        cli_main(
            [
                "eval-encoder",
                "--weights",
                str(out),
                "--meshes",
                str(meshes),
                "--trials",
                "1",
                "--points",
                "64",
                "--gt-points",
                "128",
                "--truncate",
                "1.5",
                "--in-plane",
                "--json",
            ]
        )
        == 0
    )
    res = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert (res["summary"]["truncate"], res["summary"]["in_plane"]) == (1.5, True)
    assert [r["category"] for r in res["rows"]] == ["balls", "balls", "boxes", "boxes"]
    assert all(r["in_memory"] and 0.0 <= r["recog_full_hopfield"] <= 1.0 for r in res["rows"])


@pytest.mark.skipif(not (STATION_WEIGHTS / "model.safetensors").is_file(), reason="station weights not trained")
def test_committed_station_weights_recognise_eighth_clouds():
    m = ShapeBeliefModel.from_pretrained(STATION_WEIGHTS)
    assert m.memory_names == ["box", "ball", "cylinder", "bell", "cone"]
    rng = np.random.default_rng(0)
    hits = []
    for s in station_shapes(m.memory_names):
        full = sample_surface(s.mesh, 2048, seed=99)
        for _ in range(4):
            out = m.encode(random_subset(full, 1 / 8, rng))
            hits.append(m.memory_names[int(np.argmax(out.belief_completed))] == s.name)
    assert np.mean(hits) >= 0.9


@pytest.mark.skipif(not (STATION_WEIGHTS / "model.safetensors").is_file(), reason="station weights not trained")
def test_shape_belief_system_completes_with_its_models_memory():
    """The LeafSystem's z' is its model's Hopfield retrieval, so changing ``model.memory``
    (e.g. to ablate the completion) changes the port."""
    from pydrake.common.value import AbstractValue
    from pydrake.perception import PointCloud

    from drake_tactile.systems.shape_belief import ShapeBelief

    m = ShapeBeliefModel.from_pretrained(STATION_WEIGHTS)
    p_WO = np.array([0.5, 0.0, 0.0])
    box = next(s for s in station_shapes(m.memory_names) if s.name == "box")
    p_OC = random_subset(sample_surface(box.mesh, 2048, seed=3), 1 / 16, np.random.default_rng(0))
    cloud = PointCloud(len(p_OC))
    cloud.mutable_xyzs()[:] = (p_OC + p_WO).T
    system = ShapeBelief(m, p_WO)
    assert system.model is m

    def ports():
        context = system.CreateDefaultContext()
        system.get_input_port().FixValue(context, AbstractValue.Make(cloud))
        return [system.GetOutputPort(n).Eval(context) for n in ("z", "z_completed")]

    z, z_converged = ports()
    np.testing.assert_allclose(z_converged, m.encode(p_OC).z_completed, rtol=1e-5, atol=1e-6)
    m.memory.max_iter = 1
    z, z_one_step = ports()
    one_step = m.memory.step(torch.as_tensor(z, dtype=torch.float32)[None])[0].numpy()
    np.testing.assert_allclose(z_one_step, one_step, rtol=1e-5, atol=1e-6)
    assert not np.allclose(z_one_step, z_converged, atol=1e-4)


def test_a_pointnet_encoder_trains_saves_and_loads(tmp_path):
    """``encoder: pointnet`` puts the PointNet on the coordinates in place of the local
    projections; its weights load back into the same encoder, and a bad name is named."""
    cfg = EncoderConfig(**{**TINY, "encoder": "pointnet", "steps": 4})
    model = train_encoder(cfg, progress=False).model
    assert type(model.vae.encoder).__name__ == "PointNetVAEEncoder"
    loaded = ShapeBeliefModel.from_pretrained(model.save_pretrained(tmp_path / "w"))
    assert loaded.cfg.encoder == "pointnet"
    pts = np.random.default_rng(0).uniform(-0.05, 0.05, size=(64, 3)) + [0, 0, 0.06]
    np.testing.assert_allclose(model.encode(pts).z, loaded.encode(pts).z, rtol=1e-6)
    assert loaded.encode(np.zeros((0, 3))).z.shape == (TINY["latent_dim"],)
    with pytest.raises(ValueError, match=r"encoder 'voxel' must be one of 'projection', 'pointnet'"):
        EncoderConfig(encoder="voxel")
