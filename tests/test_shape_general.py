"""The general encoder's parts: the Chamfer term, the completion
memory (k-means patterns, beta chosen on held-out shapes) and its weights files."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import CloudSampler, contact_like, sample_surface, station_shapes
from drake_tactile.shape.encoder import ShapeVAE, masked_chamfer_x1000
from drake_tactile.shape.model import ShapeBeliefModel, WeightsMismatchError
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
    steps=20,
    kl_warmup_steps=10,
    train_objects=("box", "ball", "cone"),
    memory_objects=("box", "ball", "cone"),
)


def test_masked_chamfer_ignores_padding_and_matches_a_hand_computed_value():
    a = torch.tensor([[[0.0, 0, 0], [1.0, 0, 0]]])
    b = torch.tensor([[[0.0, 0, 0], [1.0, 0.1, 0], [9.0, 9.0, 9.0]]])
    mask = torch.tensor([[True, True, False]])
    # a->b: 0 and 0.01; b->a (valid points only): 0 and 0.01; means 0.005 each way.
    assert masked_chamfer_x1000(a, b, mask).item() == pytest.approx(10.0, rel=1e-5)
    assert masked_chamfer_x1000(a, b[:, :2], None).item() == pytest.approx(10.0, rel=1e-5)
    assert masked_chamfer_x1000(a, b, None).item() > 1000.0  # the padding point counts without the mask


def _tiny_vae_and_box_clouds(n: int):
    """A seeded untrained tiny VAE and ``n`` padded clouds (and their mask) of the box."""
    cfg = EncoderConfig(**TINY)
    sampler = CloudSampler(shape_pools(station_shapes(["box"]), 256, cfg), 64, 0.5, 0.0, seed=0)
    torch.manual_seed(0)
    vae = ShapeVAE.from_config(cfg)
    pts, mask, _ = sampler.batch(n)
    return vae, pts, mask


def test_elbo_is_the_papers_terms_of_one_seeded_draw():
    # Each term computed by hand from the same draws: z, then the GMM samples of the Chamfer term.
    vae, pts, mask = _tiny_vae_and_box_clouds(3)
    torch.manual_seed(7)
    terms = vae.elbo(pts, mask, 0.01, chamfer_weight=0.5, chamfer_points=16)
    torch.manual_seed(7)
    mu, logvar = vae.encode(pts, mask)
    gmm = vae.decode(mu + torch.randn_like(mu) * (0.5 * logvar).exp())
    m = mask.float()
    nll = -((gmm.log_prob(pts) * m).sum(-1) / m.sum(-1)).mean()
    kl = (0.5 * (mu**2 + logvar.exp() - 1 - logvar).sum(-1)).mean()
    chamfer = masked_chamfer_x1000(gmm.sample(16), pts, mask)
    for got, want in [(terms.nll, nll), (terms.kl, kl), (terms.chamfer, chamfer)]:
        assert got.item() == pytest.approx(want.item(), rel=1e-6)
    assert terms.loss.item() == pytest.approx((nll + 0.01 * kl + 0.5 * chamfer).item(), rel=1e-6)


def test_chamfer_term_enters_the_loss_with_gradients_to_the_decoder():
    vae, pts, mask = _tiny_vae_and_box_clouds(4)
    plain = vae.elbo(pts, mask, 0.0)
    assert plain.chamfer is None
    torch.manual_seed(0)
    terms = vae.elbo(pts, mask, 0.0, chamfer_weight=2.0, chamfer_points=32)
    assert terms.chamfer is not None and terms.chamfer.item() > 0
    assert terms.loss.item() == pytest.approx(terms.nll.item() + 2.0 * terms.chamfer.item(), rel=1e-5)
    terms.chamfer.backward()
    grad = vae.decoder.net[-1].weight.grad
    assert grad is not None and grad.abs().sum().item() > 0


@pytest.mark.parametrize(
    "field,value",
    [
        ("chamfer_weight", -1.0),
        ("chamfer_points", 0),
        ("completion_patterns", -2),
        ("sample_in_plane", "yes"),
        ("refine_steps", -1),
        ("refine_lr", 0.0),
    ],
)
def test_bad_general_fields_are_named(field, value):
    with pytest.raises(ValueError, match=field):
        EncoderConfig(**{field: value})


def test_completion_memory_needs_held_out_shapes_for_its_beta():
    with pytest.raises(ValueError, match="val_corpus"):
        EncoderConfig(completion_patterns=4)
    EncoderConfig(completion_patterns=4, completion_beta=10.0)  # an explicit beta needs none


@pytest.fixture(scope="module")
def general_tiny(tmp_path_factory) -> ShapeBeliefModel:
    cfg = EncoderConfig(
        **{
            **TINY,
            "train_objects": ("box", "ball", "cone", "cylinder", "bell"),
            "completion_patterns": 3,
            "val_corpus": "corpus:val:2",
            "chamfer_weight": 0.5,
            "chamfer_points": 32,
        }
    )
    return train_encoder(cfg, progress=False).model


def test_completion_memory_is_built_and_gives_z_prime(general_tiny):
    m = general_tiny
    assert m.completion_memory is not None and m.completion_memory.n_patterns == 3
    assert m.cfg.completion_beta > 0  # chosen on the val shapes
    errors = m.meta["completion_code_error"]
    assert "none" in errors and str(m.cfg.completion_beta) in errors
    assert errors[str(m.cfg.completion_beta)] == min(v for k, v in errors.items() if k != "none")
    assert m.memory_names == ["box", "ball", "cone"]  # the belief stays over the references
    pts = contact_like(sample_surface(station_shapes(["cone"])[0].mesh, 500, seed=1), 5, np.random.default_rng(0))
    out = m.encode(pts)
    zc, _ = m.completion_memory.retrieve(torch.as_tensor(out.z)[None])
    np.testing.assert_allclose(out.z_completed, zc[0].numpy(), rtol=1e-5, atol=1e-6)
    assert out.belief.shape == (3,)


def test_completion_memory_round_trips_through_the_weights_files(general_tiny, tmp_path):
    d = general_tiny.save_pretrained(tmp_path / "general")
    back = ShapeBeliefModel.from_pretrained(d)
    assert back.cfg.completion_beta == general_tiny.cfg.completion_beta
    torch.testing.assert_close(back.completion_memory.patterns, general_tiny.completion_memory.patterns)
    pts = sample_surface(station_shapes(["box"])[0].mesh, 200, seed=2)
    np.testing.assert_allclose(back.encode(pts).z_completed, general_tiny.encode(pts).z_completed, rtol=1e-5)


def test_completion_patterns_of_the_wrong_shape_are_refused(general_tiny, tmp_path):
    from safetensors.torch import load_file, save_file

    d = general_tiny.save_pretrained(tmp_path / "bad")
    tensors = load_file(str(d / "model.safetensors"))
    tensors["completion.patterns"] = torch.zeros(2, general_tiny.latent_dim)
    save_file(tensors, str(d / "model.safetensors"), metadata={"format": "drake-tactile-shape-belief/1"})
    with pytest.raises((WeightsMismatchError, ValueError), match="model.safetensors|completion"):
        ShapeBeliefModel.from_pretrained(d)


def test_corpus_table_writes_its_tables_and_reuses_finished_parts(general_tiny, tmp_path):
    from functools import partial

    from drake_tactile.shape.general import corpus_table

    weights = general_tiny.save_pretrained(tmp_path / "general")
    out = tmp_path / "table"
    table = partial(
        corpus_table, weights, out, test_spec="corpus:test:2", budget_s=1.0, station_dir=weights, progress=False
    )
    first = table(models=["Ours"])
    assert "table" in first and (out / "parts" / "Ours.npz").is_file()
    (out / "corpus_table.png").unlink()  # the second table must draw it again
    stamp = (out / "parts" / "Ours.npz").stat().st_mtime_ns
    res = table(models=["Ours", "TopNet"])
    assert (out / "parts" / "Ours.npz").stat().st_mtime_ns == stamp  # reused, not recomputed
    names = [r["model"] for r in res["table"]]
    assert names[1:] == ["Ours", "TopNet"] and names[0].startswith("oracle")
    assert res["table"][2]["cpu_seconds"] >= 1.0
    assert {r["touches"] for r in res["memory_ablation"]} == {5, 20, 60}
    md = (out / "corpus_table.md").read_text()
    assert "TopNet" in md and "Memory ablation" in md and "z' completion memory" in md
    from drake_tactile.shape.general import plot_corpus_table
    from drake_tactile.shape.train import corpus_shapes

    shapes = corpus_shapes("corpus:test:2")
    assert res["shapes"] == [s.name for s in shapes]
    assert {k: len(v) for k, v in res["per_shape_chamfer_full"].items()} == {"Ours": 2, "TopNet": 2}
    assert np.mean(res["per_shape_chamfer_full"]["Ours"]) == pytest.approx(res["table"][1]["chamfer_full"])
    assert (out / "corpus_table.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="the table's 2 test shapes, in its order"):
        plot_corpus_table(res, shapes[::-1], [np.zeros((4, 3))] * 2, tmp_path / "x.png")
    with pytest.raises(ValueError, match="1 reconstructions given"):
        plot_corpus_table(res, shapes, [np.zeros((4, 3))], tmp_path / "x.png")
    # The baseline's weights are kept beside its part, so its codes can be refined later.
    topnet = out / "parts" / "TopNet.npz"
    stamp_topnet = topnet.stat().st_mtime_ns
    refined = table(models=["Ours", "TopNet"], baseline_refinements={"TopNet": (3, 0.01)})
    assert topnet.stat().st_mtime_ns == stamp_topnet  # not trained again
    rows = {r["model"]: r for r in refined["table"]}
    label = "TopNet, codes refined (3 steps, lr 0.01)"
    assert rows[label]["refine_steps"] == 3 and rows[label]["chamfer_full"] != rows["TopNet"]["chamfer_full"]
    assert label in refined["per_family_chamfer_full"] and label in (out / "corpus_table.md").read_text()
    with pytest.raises(ValueError, match="'PCN', which is not a baseline of this table"):
        table(models=["Ours", "TopNet"], baseline_refinements={"PCN": (3, 0.01)})
    # A refined part is tied to the weights it was refined from.
    from drake_tactile.shape.baselines import TopNet
    from drake_tactile.shape.general import save_baseline_net

    save_baseline_net(TopNet(), out / "parts" / "TopNet.safetensors")
    with pytest.raises(ValueError, match="TopNet_refined.npz was made with other weights_sha256"):
        table(models=["Ours", "TopNet"], baseline_refinements={"TopNet": (3, 0.01)})
    # A part made at another budget is named, not reused or overwritten.
    with pytest.raises(ValueError, match=r"Ours.npz was made with other budget_cpu_seconds .*move it away"):
        table(models=["Ours"], budget_s=2.0)
    assert (out / "parts" / "Ours.npz").stat().st_mtime_ns == stamp


def test_the_gallery_takes_the_worst_first_and_the_best_last():
    from drake_tactile.shape.general import worst_and_best

    assert worst_and_best([5.0, 1.0, 9.0, 3.0, 7.0], n=2) == ([2, 4], [3, 1])
    assert worst_and_best([5.0, 1.0, 9.0, 3.0, 7.0], n=9) == ([2, 4], [3, 1])  # at most half at each end
    assert worst_and_best([2.0, 4.0], n=4) == ([1], [0])
    assert worst_and_best([2.0], n=4) == ([0], [])
    with pytest.raises(ValueError, match="n = 0 shapes at each end"):
        worst_and_best([1.0, 2.0], n=0)
    with pytest.raises(ValueError, match="no Chamfer distances"):
        worst_and_best([], n=1)


def test_corpus_table_names_a_missing_budget(general_tiny, tmp_path):
    from drake_tactile.shape.general import corpus_table

    general_tiny.meta.pop("loop_cpu_seconds", None)
    weights = general_tiny.save_pretrained(tmp_path / "general")
    with pytest.raises(ValueError, match="loop_cpu_seconds"):
        corpus_table(weights, tmp_path / "t", test_spec="corpus:test:2", station_dir=weights, progress=False)


def test_baseline_parts_are_shared_by_encoders_trained_on_the_same_data(general_tiny, tmp_path):
    from drake_tactile.shape.general import corpus_table

    first = general_tiny.save_pretrained(tmp_path / "first")
    out = tmp_path / "table"
    corpus_table(first, out, "corpus:test:2", models=["TopNet"], budget_s=1.0, station_dir=first, progress=False)
    topnet = out / "parts" / "TopNet.npz"
    stamp = topnet.stat().st_mtime_ns
    # Another encoder on the same data and input distribution reuses TopNet's part.
    same_data = EncoderConfig.from_dict({**general_tiny.cfg.to_dict(), "n_components": 4, "steps": 4})
    second = train_encoder(same_data, progress=False).model.save_pretrained(tmp_path / "second")
    res = corpus_table(
        second, out, "corpus:test:2", models=["Ours", "TopNet"], budget_s=1.0, station_dir=first, progress=False
    )
    assert [r["model"] for r in res["table"]][1:] == ["Ours", "TopNet"]
    assert topnet.stat().st_mtime_ns == stamp
    # Other training data: the part is named, not reused or overwritten.
    moved = EncoderConfig.from_dict({**general_tiny.cfg.to_dict(), "train_objects": ["box", "ball"]})
    moved_dir = ShapeBeliefModel(moved, general_tiny.vae, general_tiny.memory, general_tiny.meta).save_pretrained(
        tmp_path / "moved"
    )
    with pytest.raises(ValueError, match="TopNet.npz was made with other training_data"):
        corpus_table(moved_dir, out, "corpus:test:2", models=["TopNet"], budget_s=1.0, station_dir=first)
    assert topnet.stat().st_mtime_ns == stamp


def test_decoding_table_scores_every_decoding_of_the_same_codes(general_tiny, tmp_path):
    from drake_tactile.shape.general import DECODINGS, decoding_table

    weights = general_tiny.save_pretrained(tmp_path / "general")
    rows = decoding_table(weights, tmp_path / "dec", test_spec="corpus:val:2")
    assert sorted((r["sample_truncation"], r["sample_in_plane"]) for r in rows) == sorted(DECODINGS)
    assert [r["chamfer_full"] for r in rows] == sorted(r["chamfer_full"] for r in rows)
    assert len({r["chamfer_full"] for r in rows}) == len(DECODINGS)  # each decoding draws other points
    md = (tmp_path / "dec" / "decoding.md").read_text()
    assert md.count("\n| ") == len(DECODINGS) + 1 and "corpus:val:2" in md


def test_a_part_of_ours_is_keyed_by_its_decoding(general_tiny, tmp_path):
    from drake_tactile.shape.general import corpus_table

    plain = general_tiny.save_pretrained(tmp_path / "plain")
    out = tmp_path / "table"
    corpus_table(plain, out, "corpus:test:2", models=["Ours"], budget_s=1.0, station_dir=plain, progress=False)
    part = out / "parts" / "Ours.npz"
    stamp = part.stat().st_mtime_ns
    drawn = EncoderConfig.from_dict({**general_tiny.cfg.to_dict(), "sample_truncation": 1.5, "sample_in_plane": True})
    other = ShapeBeliefModel(drawn, general_tiny.vae, general_tiny.memory, general_tiny.meta).save_pretrained(
        tmp_path / "drawn"
    )
    with pytest.raises(ValueError, match="Ours.npz was made with other decoding"):
        corpus_table(other, out, "corpus:test:2", models=["Ours"], budget_s=1.0, station_dir=plain)
    assert part.stat().st_mtime_ns == stamp
    # The decoded table says how it was drawn; a plain encoder on its part is refused, naming it.
    decoded = tmp_path / "decoded"
    res = corpus_table(other, decoded, "corpus:test:2", models=["Ours"], budget_s=1.0, station_dir=plain)
    assert res["decoding"] == {"sample_truncation": 1.5, "sample_in_plane": True}
    assert "sample_truncation 1.5 and sample_in_plane true" in (decoded / "corpus_table.md").read_text()
    assert "decoding" not in json.loads((out / "corpus_table.json").read_text())
    with pytest.raises(ValueError, match=r"other decoding.*'sample_truncation': 1.5.* against {'decoding': None"):
        corpus_table(plain, decoded, "corpus:test:2", models=["Ours"], budget_s=1.0, station_dir=plain)


def _cloud_nll(model: ShapeBeliefModel, clouds: list, z: np.ndarray | None = None, gmm=None) -> np.ndarray:
    """Each cloud's mean negative log-likelihood under the GMM of its code (or under ``gmm``)."""
    from drake_tactile.shape.data import pad_clouds

    pts, _ = model._normalised(clouds)
    target, mask = pad_clouds(pts)
    with torch.no_grad():
        lp = (model.vae.decode(torch.as_tensor(z)) if gmm is None else gmm).log_prob(target)
    return -((lp * mask).sum(-1) / mask.sum(-1)).numpy()


def test_refined_codes_fit_their_clouds_better_and_leave_the_weights_alone(general_tiny):
    m = general_tiny
    shapes = station_shapes(("box", "cone", "bell"))
    clouds = [sample_surface(s.mesh, 600, seed=i) for i, s in enumerate(shapes)] + [np.zeros((0, 3))]
    z0 = m.encode_codes(clouds)
    before = {k: v.clone() for k, v in m.vae.state_dict().items()}
    z = m.refine_codes(clouds, steps=30, lr=0.03)
    assert all(torch.equal(v, m.vae.state_dict()[k]) for k, v in before.items())
    assert np.all(_cloud_nll(m, clouds[:3], z[:3]) < _cloud_nll(m, clouds[:3], z0[:3]))
    np.testing.assert_array_equal(z[3], z0[3])  # no points: no evidence to fit
    np.testing.assert_array_equal(m.refine_codes(clouds, steps=30, lr=0.03), z)  # seeded
    np.testing.assert_array_equal(m.refine_codes(clouds, steps=0), z0)
    assert m.cfg.refine_steps == 0  # so the default is the encoder's code
    np.testing.assert_array_equal(m.refine_codes(clouds), z0)


def test_gmms_fitted_to_their_clouds_fit_them_better_than_their_codes_gmms_and_leave_the_weights_alone(
    general_tiny,
):
    m = general_tiny
    shapes = station_shapes(("box", "cone", "bell"))
    clouds = [sample_surface(s.mesh, 600, seed=i) for i, s in enumerate(shapes)] + [np.zeros((0, 3))]
    z = m.refine_codes(clouds, steps=30, lr=0.03)
    before = {k: v.clone() for k, v in m.vae.state_dict().items()}
    fitted = m.fit_gmms(clouds, z, steps=30, lr=0.03)
    assert all(torch.equal(v, m.vae.state_dict()[k]) for k, v in before.items())
    assert np.all(_cloud_nll(m, clouds, gmm=fitted)[:3] < _cloud_nll(m, clouds, z)[:3])  # the 4th has no points
    with torch.no_grad():
        decoded = m.vae.decode(torch.as_tensor(z))
    assert torch.equal(fitted.mu[3], decoded.mu[3])  # no points: nothing to fit, the decoder's GMM
    assert not torch.equal(fitted.mu[0], decoded.mu[0])
    with torch.inference_mode():  # seeded, and the same under a caller's inference mode
        again = m.fit_gmms(clouds, z, steps=30, lr=0.03)
    assert torch.equal(again.mu, fitted.mu) and torch.equal(again.eig, fitted.eig)
    with pytest.raises(ValueError, match="3 codes for 4 clouds"):
        m.fit_gmms(clouds, z[:3], steps=1, lr=0.01)


def test_gmm_fit_table_starts_from_the_encoders_reconstruction(general_tiny, tmp_path):
    from drake_tactile.shape.general import encoder_predictions, evaluation_clouds, gmm_fit_table, score
    from drake_tactile.shape.train import corpus_shapes

    weights = general_tiny.save_pretrained(tmp_path / "general")
    spec = "corpus:val:33"  # two batches of the tables' 32
    rows = gmm_fit_table(weights, tmp_path / "fit", test_spec=spec, fits=((20, 0.03),))
    assert [(r["fit"], r["fit_steps"]) for r in rows] == [
        ("oracle", None),
        ("encoder (refined code)", 0),
        ("fitted to the cloud", 20),
    ]
    oracle, encoder, fitted = (r["chamfer_full"] for r in rows)
    clouds = evaluation_clouds(corpus_shapes(spec))
    model = ShapeBeliefModel.from_pretrained(weights)
    assert encoder == float(np.mean(score(encoder_predictions(model, clouds["full"]), clouds["truth"])[0]))
    assert oracle < fitted < encoder  # a tiny decoder's GMMs, fitted, come closer; the truth is closer still
    md = (tmp_path / "fit" / "gmm_fit.md").read_text()
    assert md.count("\n| ") == 3 + 1 and spec in md and "sample_truncation 0.0" in md
    assert json.loads((tmp_path / "fit" / "gmm_fit.json").read_text())["rows"] == rows
    with pytest.raises(ValueError, match=r"GMM fits \[\(0, 0.01\)\] must each be \(steps >= 1"):
        gmm_fit_table(weights, tmp_path / "bad", test_spec="corpus:val:1", fits=((0, 0.01),))
    assert not (tmp_path / "bad").exists()


def test_reconstructions_refine_by_the_config_and_the_codes_the_policies_read_do_not(general_tiny):
    from drake_tactile.shape.general import decoding_of

    refined_cfg = EncoderConfig.from_dict({**general_tiny.cfg.to_dict(), "refine_steps": 10, "refine_lr": 0.03})
    refined = ShapeBeliefModel(refined_cfg, general_tiny.vae, general_tiny.memory, general_tiny.meta)
    refined.completion_memory = general_tiny.completion_memory
    cloud = sample_surface(station_shapes(("cylinder",))[0].mesh, 500, seed=3)
    np.testing.assert_array_equal(refined.encode(cloud).z, general_tiny.encode(cloud).z)
    assert not np.array_equal(refined.reconstruct(cloud, 64), general_tiny.reconstruct(cloud, 64))
    np.testing.assert_array_equal(
        refined.reconstruct(cloud, 64, complete=True), general_tiny.reconstruct(cloud, 64, complete=True)
    )
    completed = refined.encode(cloud).z_completed
    np.testing.assert_array_equal(completed, general_tiny.encode(cloud).z_completed)  # z' is never refined
    assert decoding_of(general_tiny.cfg) is None
    assert decoding_of(refined_cfg) == {
        "sample_truncation": 0.0,
        "sample_in_plane": False,
        "refine_steps": 10,
        "refine_lr": 0.03,
    }


def test_refinement_table_scores_every_setting_on_the_same_codes(general_tiny, tmp_path):
    from drake_tactile.shape.general import REFINEMENTS, refinement_table

    weights = general_tiny.save_pretrained(tmp_path / "general")
    rows = refinement_table(weights, tmp_path / "ref", test_spec="corpus:val:2", refinements=REFINEMENTS[:2])
    assert sorted((r["refine_steps"], r["refine_lr"]) for r in rows) == sorted([(0, 0.0), *REFINEMENTS[:2]])
    assert [r["chamfer_full"] for r in rows] == sorted(r["chamfer_full"] for r in rows)
    assert len({r["chamfer_full"] for r in rows}) == 3  # each setting gives other codes
    assert all(r["cpu_seconds_per_cloud"] >= 0 and r["chamfer_touches"] > 0 for r in rows)
    md = (tmp_path / "ref" / "refinement.md").read_text()
    assert md.count("\n| ") == 3 + 1 and "corpus:val:2" in md
    # Its unrefined row is the decoding table's row of the weights' decoding: the same codes and draws.
    from drake_tactile.shape.general import decoding_table

    dec = decoding_table(weights, tmp_path / "dec", "corpus:val:2")
    plain = next(r for r in dec if r["sample_truncation"] == 0 and not r["sample_in_plane"])
    assert next(r for r in rows if r["refine_steps"] == 0)["chamfer_full"] == plain["chamfer_full"]


def test_random_subsets_keep_small_clouds_whole_and_put_padding_last():
    from drake_tactile.shape.data import pad_clouds
    from drake_tactile.shape.refine import random_subsets

    clouds = [np.arange(30, dtype=np.float32).reshape(10, 3), np.ones((2, 3), np.float32), np.zeros((0, 3))]
    points, mask = pad_clouds(clouds)
    sub, sub_mask = random_subsets(points, mask, 4, torch.Generator().manual_seed(0))
    assert sub.shape == (3, 4, 3) and sub_mask.sum(-1).tolist() == [4, 2, 0]
    assert sub_mask[1].tolist() == [True, True, False, False]
    assert {tuple(r) for r in sub[0].tolist()} <= {tuple(r) for r in clouds[0].tolist()}
    assert len({tuple(r) for r in sub[0].tolist()}) == 4  # without replacement


def test_a_baselines_codes_refined_to_their_clouds_fit_them_better():
    from drake_tactile.shape.baselines import TopNet, predict_pointset
    from drake_tactile.shape.metrics import chamfer_x1000

    torch.manual_seed(0)
    net = TopNet().eval()
    clouds = [sample_surface(s.mesh, 400, seed=i) / 0.1 for i, s in enumerate(station_shapes(("box", "bell")))]
    clouds = [c.astype(np.float32) for c in clouds] + [np.zeros((0, 3), np.float32)]
    before = {k: v.clone() for k, v in net.state_dict().items()}
    plain = predict_pointset(net, clouds)
    refined = predict_pointset(net, clouds, refine_steps=20, refine_lr=0.03, refine_points=128)
    assert all(torch.equal(v, net.state_dict()[k]) for k, v in before.items())
    for c, p, r in zip(clouds[:2], plain, refined):
        assert chamfer_x1000(r, c, normalize=False) < chamfer_x1000(p, c, normalize=False)
    np.testing.assert_array_equal(refined[2], plain[2])  # no points: the code is kept
    again = predict_pointset(net, clouds, refine_steps=20, refine_lr=0.03, refine_points=128)
    np.testing.assert_array_equal(again, refined)  # seeded


def test_a_baselines_refinement_table_reads_its_kept_weights(general_tiny, tmp_path):
    from drake_tactile.shape.baselines import TopNet
    from drake_tactile.shape.general import load_baseline_net, refinement_table, save_baseline_net

    weights = general_tiny.save_pretrained(tmp_path / "general")
    torch.manual_seed(0)
    save_baseline_net(TopNet(), tmp_path / "parts" / "TopNet.safetensors")
    rows = refinement_table(
        weights,
        tmp_path / "ref",
        "corpus:val:2",
        refinements=[(3, 0.03)],
        model="TopNet",
        baseline_weights=tmp_path / "parts" / "TopNet.safetensors",
    )
    assert sorted(r["refine_steps"] for r in rows) == [0, 3]
    record = json.loads((tmp_path / "ref" / "refinement.json").read_text())
    assert record["model"] == "TopNet" and "decoding" not in record
    assert "TopNet (`" in (tmp_path / "ref" / "refinement.md").read_text()
    with pytest.raises(ValueError, match="needs baseline_weights for a baseline and none for Ours"):
        refinement_table(weights, tmp_path / "ref2", "corpus:val:2", model="TopNet")
    with pytest.raises(ValueError, match="model 'ours' must be Ours or a baseline"):
        refinement_table(weights, tmp_path / "ref2", "corpus:val:2", model="ours")
    with pytest.raises(ValueError, match="baseline 'TopNut' must be one of"):
        load_baseline_net("TopNut", tmp_path / "parts" / "TopNet.safetensors")
    with pytest.raises(FileNotFoundError, match="written beside its part"):
        load_baseline_net("PCN", tmp_path / "parts" / "PCN.safetensors")
