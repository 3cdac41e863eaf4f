"""The general encoder on shapes it has never seen: the corpus table against the
point-set baselines at equal CPU time, and the ablation of the completion memory.

    drake-tactile encoder-corpus-table --out docs/results/general-encoder

Protocol (as ``drake_tactile.shape.experiments.decoder_table``): inputs of 2,048 surface
points, 1,024 predicted points, 16,384 ground-truth points, unit-sphere normalisation by
the ground truth, Chamfer = squared L2 x1000, F-score at 0.01. Touch-like inputs are
``contact_like`` clouds (touches of up to 8 points within 1 cm), as the pads give them.
Every baseline trains on the encoder's own training shapes and input distribution for
the CPU time that the encoder's optimisation took (``meta.loop_cpu_seconds``), so a
machine shared with other jobs does not change the comparison. Each model's predictions
are saved in ``OUT/parts/`` as soon as they exist, so a stopped run goes on from there.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Callable, Sequence

import numpy as np
import torch

from drake_tactile.checksums import sha256_file
from drake_tactile.resources import station_encoder_dir
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import Shape, contact_like, sample_surface, station_shapes
from drake_tactile.shape.evaluate import GT_POINTS, INPUT_POINTS, PRED_POINTS
from drake_tactile.shape.metrics import chamfer_and_fscore
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.projection import denormalize_points, normalize_points

TABLE_TOUCHES = 20
"""Touches of the touch-like inputs in the corpus table."""
ABLATION_TOUCHES: tuple[int, ...] = (5, 20, 60)
"""Touch counts of the partial inputs in the memory ablation."""
BASELINES: tuple[str, ...] = ("TopNet", "PCN", "FoldingNet")


def evaluation_clouds(shapes: Sequence[Shape], seed: int = 0) -> dict[str, list[np.ndarray]]:
    """Full inputs, touch-like inputs and ground truths of ``shapes`` (object frame, m)."""
    rng = np.random.default_rng(seed)
    full = [sample_surface(s.mesh, INPUT_POINTS, seed=seed + 3000 + i) for i, s in enumerate(shapes)]
    return {
        "full": full,
        "touches": [contact_like(p, TABLE_TOUCHES, rng) for p in full],
        "truth": [sample_surface(s.mesh, GT_POINTS, seed=seed + 4000 + i) for i, s in enumerate(shapes)],
    }


def score(preds: Sequence[np.ndarray], truths: Sequence[np.ndarray]) -> tuple[list[float], list[float]]:
    """Per-shape (Chamfer x1000, F-score@0.01) of predictions against ground truths."""
    pairs = [chamfer_and_fscore(p, g) for p, g in zip(preds, truths)]
    return [c for c, _ in pairs], [f for _, f in pairs]


def encoder_predictions(
    model: ShapeBeliefModel, clouds: Sequence[np.ndarray], completed: bool = False, seed: int = 1
) -> list[np.ndarray]:
    """1,024-point reconstructions (object frame, m) from z (refined to each cloud by the
    weights' ``refine_steps``), or from z' with ``completed``, drawn with the weights'
    decoding (``sample_truncation``, ``sample_in_plane``)."""
    out = []
    for batch in batches_of(clouds):
        z = np.stack([model.encode(c).z_completed for c in batch]) if completed else model.refine_codes(batch)
        out += list(model.sample_from_codes(z, PRED_POINTS, seed=seed))
    return out


def batches_of(clouds: Sequence[np.ndarray], size: int = 32) -> list[list[np.ndarray]]:
    """The clouds in batches of ``size``, as the encoder's tables encode and draw them (a
    batch's draws come from one generator, so the batching is part of a table's numbers)."""
    return [list(clouds[j : j + size]) for j in range(0, len(clouds), size)]


PLAIN_DECODING = {"sample_truncation": 0.0, "sample_in_plane": False}
"""The plain GMM of Fig. 2, as ``EncoderConfig`` fields."""


def decoding_of(cfg: EncoderConfig) -> dict | None:
    """How the config turns a cloud into a reconstruction: ``PLAIN_DECODING``'s fields, and
    ``refine_steps`` and ``refine_lr`` when it refines codes; None for the plain GMM of
    unrefined codes."""
    decoding = {k: getattr(cfg, k) for k in PLAIN_DECODING}
    if cfg.refine_steps:
        decoding |= {"refine_steps": cfg.refine_steps, "refine_lr": cfg.refine_lr}
    return None if decoding == PLAIN_DECODING else decoding


DECODINGS: tuple[tuple[float, bool], ...] = tuple((t, p) for p in (False, True) for t in (0.0, 1.0, 1.5, 2.0))
"""The (``sample_truncation``, ``sample_in_plane``) pairs that ``decoding_table`` compares."""


def decoding_table(
    encoder_dir: str | Path,
    out: str | Path,
    test_spec: str = "corpus:val:200",
    decodings: Sequence[tuple[float, bool]] = DECODINGS,
) -> list[dict]:
    """Chamfer x1000 and F-score@0.01 of the encoder's reconstructions from full clouds of
    ``test_spec`` drawn with each (truncation, in-plane) decoding of its GMM, the same codes
    and the same draws for all: ``OUT/decoding.{json,md}``, lowest Chamfer distance first.
    Clouds and scores are ``corpus_table``'s, but the codes are drawn from in one call, not
    in batches of 32, so the draws differ from the corpus table's. A recipe's decoding is
    chosen from this table and then fixed in its config."""
    from drake_tactile.shape.train import corpus_shapes

    out = Path(out)
    model = ShapeBeliefModel.from_pretrained(encoder_dir)
    clouds = evaluation_clouds(corpus_shapes(test_spec))
    z = np.concatenate([model.encode_codes(b) for b in batches_of(clouds["full"])])
    rows = []
    for truncate, in_plane in decodings:
        preds = list(model.sample_from_codes(z, PRED_POINTS, seed=1, truncate=truncate, in_plane=in_plane))
        cds, fs = score(preds, clouds["truth"])
        rows.append(
            {
                "sample_truncation": truncate,
                "sample_in_plane": in_plane,
                "chamfer_full": float(np.mean(cds)),
                "fscore_full": float(np.mean(fs)),
            }
        )
    rows.sort(key=lambda r: r["chamfer_full"])
    _write_choice_table(
        out / "decoding",
        {"encoder": str(encoder_dir), "test_spec": test_spec, "n_test": len(clouds["full"])},
        rows,
        f"Decodings of `{encoder_dir}`'s GMM on full clouds of {len(clouds['full'])} shapes (`{test_spec}`), "
        "lowest Chamfer distance first (truncation in standard deviations, 0: none).",
        [
            ("sample_truncation", lambda r: f"{r['sample_truncation']:g}"),
            ("sample_in_plane", lambda r: str(r["sample_in_plane"]).lower()),
            ("CD full", lambda r: f"{r['chamfer_full']:.2f}"),
            ("F@0.01 x100 full", lambda r: f"{100 * r['fscore_full']:.2f}"),
        ],
    )
    return rows


def _write_choice_table(
    stem: Path, record: dict, rows: list[dict], caption: str, columns: Sequence[tuple[str, Callable[[dict], str]]]
) -> None:
    """A table that a recipe's choice is read from: ``record`` with its ``rows`` as
    ``STEM.json``, and ``caption`` over a Markdown table of the rows' ``columns`` (header,
    cell of a row) as ``STEM.md``."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    stem.with_suffix(".json").write_text(json.dumps(record | {"rows": rows}, indent=2) + "\n")
    lines = [caption, "", "| " + " | ".join(h for h, _ in columns) + " |", "|---" * len(columns) + "|"]
    lines += ["| " + " | ".join(cell(r) for _, cell in columns) + " |" for r in rows]
    stem.with_suffix(".md").write_text("\n".join(lines) + "\n")


REFINEMENTS: tuple[tuple[int, float], ...] = ((25, 0.01), (25, 0.03), (100, 0.01), (100, 0.03))
"""The (``refine_steps``, ``refine_lr``) settings that ``refinement_table`` compares."""


def refinement_table(
    encoder_dir: str | Path,
    out: str | Path,
    test_spec: str = "corpus:val:200",
    refinements: Sequence[tuple[int, float]] = REFINEMENTS,
    model: str = "Ours",
    baseline_weights: str | Path | None = None,
) -> list[dict]:
    """Chamfer x1000 and F-score@0.01 of reconstructions from full clouds and from 20
    touches of ``test_spec`` with the codes refined by each (steps, lr) setting, beside the
    unrefined codes (steps 0); CPU seconds per cloud of the refinement of full clouds.
    ``model`` "Ours": the encoder's, with its weights' sampling and the clouds, codes and
    draws of ``decoding_table``; a baseline name: that baseline with the weights
    ``baseline_weights`` (``parts/NAME.safetensors`` of a corpus table of the encoder), its
    code refined by ``predict_pointset``. ``OUT/refinement.{json,md}``, lowest Chamfer
    distance on full clouds first. A model's refinement is chosen from this table and then
    fixed (the encoder's in its config)."""
    from drake_tactile.shape.train import corpus_shapes

    if model not in ("Ours", *BASELINES):
        raise ValueError(f"model {model!r} must be Ours or a baseline ({', '.join(BASELINES)})")
    if (model == "Ours") != (baseline_weights is None):
        raise ValueError(
            f"the refinement table of {model!r} needs baseline_weights for a baseline and none for Ours "
            f"(got {str(baseline_weights)!r})"
        )
    out = Path(out)
    ours = ShapeBeliefModel.from_pretrained(encoder_dir)
    clouds = evaluation_clouds(corpus_shapes(test_spec))
    n = len(clouds["full"])
    if model == "Ours":
        batches = {kind: batches_of(clouds[kind]) for kind in ("full", "touches")}
        codes = {kind: [ours.encode_codes(b) for b in bs] for kind, bs in batches.items()}

        def predict(kind: str, steps: int, lr: float) -> list[np.ndarray]:
            lr_or_config = lr if steps else None  # the unrefined row has no learning rate
            z = np.concatenate(
                [ours.refine_codes(b, z, steps, lr_or_config) for b, z in zip(batches[kind], codes[kind])]
            )
            return list(ours.sample_from_codes(z, PRED_POINTS, seed=1))

        described = f"`{encoder_dir}`"
    else:
        net = load_baseline_net(model, Path(baseline_weights))

        def predict(kind: str, steps: int, lr: float) -> list[np.ndarray]:
            return baseline_predictions(net, ours.cfg, clouds[kind], (steps, lr) if steps else None)

        described = f"{model} (`{baseline_weights}`)"
    predict("full", 1, 0.01)  # warm-up, so the first row's time is like the others'
    rows = []
    for steps, lr in [(0, 0.0), *refinements]:
        row: dict = {"refine_steps": steps, "refine_lr": lr}
        for kind in ("full", "touches"):
            cpu0 = time.process_time()
            preds = predict(kind, steps, lr)
            if kind == "full":
                row["cpu_seconds_per_cloud"] = (time.process_time() - cpu0) / n
            cds, fs = score(preds, clouds["truth"])
            row[f"chamfer_{kind}"] = float(np.mean(cds))
            row[f"fscore_{kind}"] = float(np.mean(fs))
        rows.append(row)
    rows.sort(key=lambda r: r["chamfer_full"])
    record = {"encoder": str(encoder_dir), "test_spec": test_spec, "n_test": n}
    if model == "Ours":
        record["decoding"] = {k: getattr(ours.cfg, k) for k in PLAIN_DECODING}
    else:
        record |= {"model": model, "baseline_weights": str(baseline_weights)}
    _write_choice_table(
        out / "refinement",
        record,
        rows,
        f"Reconstructions of {described} from clouds of {n} shapes (`{test_spec}`) with the codes refined "
        f"to each cloud (Adam steps on {'z' if model == 'Ours' else 'the code'}; 0: the encoder's code), lowest "
        "Chamfer distance on full clouds first.",
        [
            ("refine_steps", lambda r: str(r["refine_steps"])),
            ("refine_lr", lambda r: f"{r['refine_lr']:g}"),
            ("CD full", lambda r: f"{r['chamfer_full']:.2f}"),
            ("F@0.01 x100 full", lambda r: f"{100 * r['fscore_full']:.2f}"),
            (f"CD {TABLE_TOUCHES} touches", lambda r: f"{r['chamfer_touches']:.2f}"),
            ("CPU s per cloud", lambda r: f"{r['cpu_seconds_per_cloud']:.3f}"),
        ],
    )
    return rows


GMM_FITS: tuple[tuple[int, float], ...] = ((100, 0.01), (300, 0.01))
"""The (steps, lr) fits of ``gmm_fit_table``."""


def gmm_fit_table(
    encoder_dir: str | Path,
    out: str | Path,
    test_spec: str = "corpus:val:200",
    fits: Sequence[tuple[int, float]] = GMM_FITS,
) -> list[dict]:
    """How close the encoder's GMM decoder could come to unseen shapes whatever the code:
    Chamfer x1000 and F-score@0.01 on full clouds of ``test_spec`` of the GMMs fitted to
    each cloud directly (``ShapeBeliefModel.fit_gmms``, from the decoder's GMM of the
    refined code, for each (steps, lr) of ``fits``), beside the encoder's reconstruction
    (fit steps 0: ``encoder_predictions``'s, the same codes and draws as the corpus table)
    and the oracle (a true 1,024-point sample). Drawn with the weights' decoding.
    The fit sees the cloud that it is scored against a sample of, so its rows show that
    the family can come this close, not what a code can. ``OUT/gmm_fit.{json,md}``."""
    from drake_tactile.shape.train import corpus_shapes

    if any(not (isinstance(steps, int) and steps >= 1 and lr > 0) for steps, lr in fits):
        raise ValueError(f"GMM fits {list(fits)!r} must each be (steps >= 1, lr > 0); steps 0 is the encoder's row")
    out = Path(out)
    model = ShapeBeliefModel.from_pretrained(encoder_dir)
    shapes = corpus_shapes(test_spec)
    clouds = evaluation_clouds(shapes)
    n = len(clouds["full"])
    batches = batches_of(clouds["full"])
    codes = [model.refine_codes(b) for b in batches]
    oracle = [sample_surface(s.mesh, PRED_POINTS, seed=5000 + i) for i, s in enumerate(shapes)]
    cds, fs = score(oracle, clouds["truth"])
    rows = [
        {
            "fit": "oracle",
            "fit_steps": None,
            "fit_lr": None,
            "chamfer_full": float(np.mean(cds)),
            "fscore_full": float(np.mean(fs)),
            "cpu_seconds_per_cloud": None,
        }
    ]
    for steps, lr in [(0, 0.0), *fits]:
        cpu = 0.0
        preds = []
        for b, z in zip(batches, codes):
            if steps:
                cpu0 = time.process_time()
                gmm = model.fit_gmms(b, z, steps, lr)
                cpu += time.process_time() - cpu0
            else:
                with torch.inference_mode():
                    gmm = model.vae.decode(torch.as_tensor(z))
            preds += list(model.sample_from_gmm(gmm, PRED_POINTS, seed=1))
        cds, fs = score(preds, clouds["truth"])
        rows.append(
            {
                "fit": "fitted to the cloud" if steps else "encoder (refined code)",
                "fit_steps": steps,
                "fit_lr": lr,
                "chamfer_full": float(np.mean(cds)),
                "fscore_full": float(np.mean(fs)),
                "cpu_seconds_per_cloud": cpu / n if steps else None,
            }
        )
    _write_choice_table(
        out / "gmm_fit",
        {"encoder": str(encoder_dir), "test_spec": test_spec, "n_test": n, "decoding": decoding_of(model.cfg)},
        rows,
        f"`{encoder_dir}`'s {model.cfg.n_components}-component GMM decoder on full clouds of {n} shapes "
        f"(`{test_spec}`): its reconstruction, and its GMMs fitted to each cloud directly (Adam steps on the "
        "decoder's last-layer outputs, from the reconstruction's GMM), each drawn with the weights' decoding "
        f"({', '.join(f'{k} {v}' for k, v in (decoding_of(model.cfg) or PLAIN_DECODING).items())}).",
        [
            ("GMM", lambda r: r["fit"]),
            ("fit steps", lambda r: "" if r["fit_steps"] is None else str(r["fit_steps"])),
            ("fit lr", lambda r: f"{r['fit_lr']:g}" if r["fit_steps"] else ""),
            ("CD full", lambda r: f"{r['chamfer_full']:.2f}"),
            ("F@0.01 x100 full", lambda r: f"{100 * r['fscore_full']:.2f}"),
            (
                "fit CPU s per cloud",
                lambda r: "" if r["cpu_seconds_per_cloud"] is None else f"{r['cpu_seconds_per_cloud']:.3f}",
            ),
        ],
    )
    return rows


def train_baseline(name: str, cfg: EncoderConfig, pools: np.ndarray, budget_s: float, progress: bool = True):
    """Trains baseline ``name`` for ``budget_s`` CPU seconds on ``pools`` (normalised)
    with the encoder's input distribution (``cfg``); returns (network, info)."""
    from drake_tactile.shape.baselines import DECODER_BASELINES, fit_pointset, n_parameters
    from drake_tactile.shape.train import training_sampler

    if name not in DECODER_BASELINES:
        raise ValueError(f"baseline {name!r} must be one of {', '.join(DECODER_BASELINES)}")
    torch.manual_seed(cfg.seed)
    sampler = training_sampler(pools, cfg)
    net = DECODER_BASELINES[name]()
    hist, secs = fit_pointset(
        net,
        sampler,
        pools,
        0,
        batch_size=cfg.batch_size,
        time_budget_s=budget_s,
        target_points=min(512, pools.shape[1]),
        seed=cfg.seed,
        schedule_by_time=True,
        progress=progress,
        clock=time.process_time,
    )
    return net, {"cpu_seconds": round(secs, 1), "steps": hist[-1]["step"] + 1, "params": n_parameters(net)}


def save_baseline_net(net: torch.nn.Module, path: Path) -> None:
    """A trained baseline's weights beside its part (``parts/NAME.safetensors``), so that
    its codes can be refined later without training it again."""
    from safetensors.torch import save_file

    path.parent.mkdir(parents=True, exist_ok=True)
    save_file({k: v.contiguous() for k, v in net.state_dict().items()}, str(path))


def load_baseline_net(name: str, path: Path) -> torch.nn.Module:
    """The baseline ``name`` with the weights that ``save_baseline_net`` wrote to ``path``."""
    from safetensors.torch import load_file

    from drake_tactile.shape.baselines import DECODER_BASELINES

    if name not in DECODER_BASELINES:
        raise ValueError(f"baseline {name!r} must be one of {', '.join(DECODER_BASELINES)}")
    if not path.is_file():
        raise FileNotFoundError(
            f"{str(path)!r} does not exist: a baseline's weights are written beside its part when it is "
            "trained: move its part (NAME.npz) away, so that the corpus table trains it again and keeps them"
        )
    net = DECODER_BASELINES[name]()
    net.load_state_dict(load_file(str(path)))
    return net.eval()


def baseline_predictions(
    net, cfg: EncoderConfig, inputs: Sequence[np.ndarray], refinement: tuple[int, float] | None = None
) -> list[np.ndarray]:
    """A trained baseline's 1,024-point predictions (object frame, m) for ``inputs``, with
    each code refined to its cloud by ``refinement`` = (Adam steps, learning rate) when
    given (``predict_pointset``, on subsets of ``cfg.points_per_cloud`` points, as
    ``ShapeBeliefModel.refine_codes``)."""
    from drake_tactile.shape.baselines import predict_pointset

    steps, lr = refinement or (0, 0.01)
    norm = [normalize_points(p, cfg).astype(np.float32) for p in inputs]
    preds = []
    for j in range(0, len(norm), 32):
        batch = predict_pointset(net, norm[j : j + 32], steps, lr, refine_points=cfg.points_per_cloud)
        preds += [denormalize_points(p, cfg) for p in batch]
    return preds


def memory_ablation(model: ShapeBeliefModel, shapes: Sequence[Shape], seed: int = 0) -> list[dict]:
    """Chamfer x1000 of reconstructions from touch-like partial clouds of ``shapes``: from
    z alone, from z' of the completion memory, and from z' of the memory of the five
    reference objects (the paper's memory, in the same encoder). One row per touch count.
    The codes are the encoder's, never refined (``refine_steps``), so every memory retrieves
    from the same ones."""
    rng = np.random.default_rng(seed)
    clouds = evaluation_clouds(shapes, seed)
    memories = {"z (no memory)": None, "z' reference objects": model.memory}
    if model.completion_memory is not None:
        memories["z' completion memory"] = model.completion_memory
    rows = []
    for n in ABLATION_TOUCHES:
        z = torch.as_tensor(model.encode_codes([contact_like(p, n, rng) for p in clouds["full"]]))
        row: dict = {"touches": n}
        for label, mem in memories.items():
            zc = z if mem is None else mem.retrieve(z)[0]
            preds = list(model.sample_from_codes(zc.numpy(), PRED_POINTS, seed=1))
            row[label] = float(np.mean(score(preds, clouds["truth"])[0]))
        rows.append(row)
    return rows


TRAINING_DATA_FIELDS = (
    "train_objects",
    "procedural_shapes",
    "train_corpus",
    "pool_points",
    "points_per_cloud",
    "min_fraction",
    "patch_probability",
    "contact_probability",
    "max_contacts",
    "contact_radius",
    "batch_size",
    "seed",
    "workspace_center",
    "workspace_half_extent",
)
"""The ``EncoderConfig`` fields that a baseline's training reads (its shapes, input
distribution, batch and seed): encoders that agree on them share their baselines."""


def _part_key(name: str, encoder_dir: Path, cfg: EncoderConfig, test_spec: str, budget_s: float) -> dict:
    """What model ``name``'s predictions depend on: ours on the encoder's weights, a
    baseline on the training data of the encoder's config (``TRAINING_DATA_FIELDS``) and its
    CPU seconds; both on the test shapes. As JSON gives it back."""
    from drake_tactile.checksums import sha256_file

    if name == "Ours":
        source = {"encoder_sha256": sha256_file(encoder_dir / "model.safetensors")}
        if decoding_of(cfg):
            source["decoding"] = decoding_of(cfg)  # the plain GMM adds nothing to the key
    else:
        source = {"training_data": {f: getattr(cfg, f) for f in TRAINING_DATA_FIELDS}}
    return json.loads(json.dumps({**source, "test_spec": test_spec, "budget_cpu_seconds": budget_s}))


def _save_part(
    path: Path, preds: dict[str, list[np.ndarray]], info: dict, key: dict
) -> tuple[dict[str, np.ndarray], dict]:
    """Writes a part and returns it as ``_load_part`` would read it back."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    arrays = {k: np.stack(v) for k, v in preds.items()}
    np.savez_compressed(tmp, **arrays, info=json.dumps(info), key=json.dumps(key))
    tmp.replace(path)
    return arrays, info


def _load_part(path: Path, key: dict) -> tuple[dict[str, np.ndarray], dict] | None:
    """A saved part, or None if there is none; raises ValueError for a part made with
    another encoder or training data, test split or budget (kept, so that nothing computed
    is lost)."""
    if not path.is_file():
        return None
    with np.load(path) as f:
        saved = json.loads(str(f["key"])) if "key" in f.files else {}
        if saved != key:
            differ = sorted(k for k in set(key) | set(saved) if saved.get(k) != key.get(k))
            raise ValueError(
                f"{path} was made with other {', '.join(differ)} ({ {k: saved.get(k) for k in differ} } "
                f"against { {k: key.get(k) for k in differ} }); move it away or give another --out"
            )
        return {k: f[k] for k in f.files if k not in ("info", "key")}, json.loads(str(f["info"]))


def corpus_table(
    encoder_dir: str | Path,
    out: str | Path,
    test_spec: str = "corpus:test:100",
    models: Sequence[str] = ("Ours", *BASELINES),
    budget_s: float | None = None,
    station_dir: str | Path | None = None,
    progress: bool = True,
    baseline_refinements: dict[str, tuple[int, float]] | None = None,
) -> dict:
    """The general encoder (``encoder_dir``) against the baselines on ``test_spec``.

    Writes ``OUT/parts/<model>.npz`` per model (reused when present, also by another
    encoder trained on the same data; a ValueError for one made with another encoder or
    training data, test split or budget) and ``OUT/corpus_table.{json,md}`` of the models
    in ``models`` with the memory ablation and the five training objects (ours against
    the station encoder). ``budget_s``: the baselines' CPU seconds (default: the CPU
    seconds of the encoder's training loop).
    ``station_dir``: the station encoder that the five training objects compare with
    (default the committed one, ``models/encoder/station``).
    ``baseline_refinements``: {baseline: (Adam steps, learning rate)} adds a row "NAME,
    codes refined" for each, from the weights kept beside its part (``parts/NAME.safetensors``;
    its part ``parts/NAME_refined.npz``).
    """
    from drake_tactile.shape.train import corpus_shapes, shape_pools, training_shapes

    out = Path(out)
    model = ShapeBeliefModel.from_pretrained(encoder_dir)
    cfg = model.cfg
    if budget_s is None:
        budget_s = model.meta.get("loop_cpu_seconds")
        if budget_s is None:
            raise ValueError(f"{str(encoder_dir)!r} records no loop_cpu_seconds; give budget_s")
    for name in baseline_refinements or {}:
        if name not in models or name == "Ours":
            raise ValueError(f"a refinement for {name!r}, which is not a baseline of this table ({', '.join(models)})")
    test = corpus_shapes(test_spec)
    clouds = evaluation_clouds(test)
    pools = None
    parts = {}
    for name in models:
        path = out / "parts" / f"{name}.npz"
        key = _part_key(name, Path(encoder_dir), cfg, test_spec, budget_s)
        parts[name] = _load_part(path, key)
        if parts[name] is not None:
            continue
        if name == "Ours":
            preds = {
                "full": encoder_predictions(model, clouds["full"]),
                "touches": encoder_predictions(model, clouds["touches"]),
                "touches_completed": encoder_predictions(model, clouds["touches"], completed=True),
            }
            info = {
                "cpu_seconds": model.meta.get("loop_cpu_seconds"),
                "steps": model.meta.get("steps_done"),
                "params": sum(p.numel() for p in model.vae.parameters()),
            }
        else:
            if pools is None:
                pools = shape_pools(training_shapes(cfg), cfg.pool_points, cfg, seed=cfg.seed * 1000)
            net, info = train_baseline(name, cfg, pools, budget_s, progress=progress)
            save_baseline_net(net, path.with_suffix(".safetensors"))
            preds = {
                "full": baseline_predictions(net, cfg, clouds["full"]),
                "touches": baseline_predictions(net, cfg, clouds["touches"]),
            }
        parts[name] = _save_part(path, preds, info, key)
    for name, (steps, lr) in (baseline_refinements or {}).items():
        weights = out / "parts" / f"{name}.safetensors"
        net = load_baseline_net(name, weights)
        path = out / "parts" / f"{name}_refined.npz"
        key = {
            **_part_key(name, Path(encoder_dir), cfg, test_spec, budget_s),
            "refinement": [steps, lr],
            "weights_sha256": sha256_file(weights),  # the weights it was refined from
        }
        refined = _load_part(path, key)
        if refined is None:
            preds = {kind: baseline_predictions(net, cfg, clouds[kind], (steps, lr)) for kind in ("full", "touches")}
            refined = _save_part(path, preds, {**parts[name][1], "refine_steps": steps, "refine_lr": lr}, key)
        parts[f"{name}, codes refined ({steps} steps, lr {lr:g})"] = refined
    oracle = [sample_surface(s.mesh, PRED_POINTS, seed=5000 + i) for i, s in enumerate(test)]
    table = [{"model": "oracle (true 1,024-point sample)", **_scores({"full": oracle}, clouds["truth"])}]
    for name, (preds, info) in parts.items():
        table.append({"model": name, **_scores(preds, clouds["truth"]), **info})
    families = sorted({s.category for s in test})
    per_family, per_shape = {}, {}
    for name, (preds, _) in parts.items():
        cds, _ = score(list(preds["full"]), clouds["truth"])
        per_shape[name] = [float(c) for c in cds]
        per_family[name] = {f: float(np.mean([c for c, s in zip(cds, test) if s.category == f])) for f in families}
    station = ShapeBeliefModel.from_pretrained(station_dir or station_encoder_dir())
    training = station_shapes(cfg.memory_objects)
    tc = evaluation_clouds(training, seed=1)
    library = {
        label: float(np.mean(score(encoder_predictions(m, tc["full"]), tc["truth"])[0]))
        for label, m in (("general", model), ("station", station))
    }
    result = {
        "test_spec": test_spec,
        "n_test": len(test),
        "budget_cpu_seconds": budget_s,
        "table": table,
        "per_family_chamfer_full": per_family,
        "shapes": [s.name for s in test],
        "per_shape_chamfer_full": per_shape,
        "memory_ablation": memory_ablation(model, test),
        "training_objects_chamfer_full": library,
    }
    if decoding_of(cfg):  # a plain table reads as before decodings existed
        result["decoding"] = decoding_of(cfg)
    out.mkdir(parents=True, exist_ok=True)
    (out / "corpus_table.json").write_text(json.dumps(result, indent=2) + "\n")
    write_markdown(out / "corpus_table.md", result)
    if "Ours" in parts:
        plot_corpus_table(result, test, parts["Ours"][0]["full"], out / "corpus_table.png")
    return result


GALLERY_SHAPES = 4
"""Shapes at each end of the corpus table's gallery."""


def worst_and_best(chamfer: Sequence[float], n: int = GALLERY_SHAPES) -> tuple[list[int], list[int]]:
    """The indices of the ``n`` highest Chamfer distances (worst first) and of the ``n``
    lowest (best last): fewer when there are under 2n values, and no index twice (one
    value: it is the worst, and there is no best)."""
    from drake_tactile.figures import ranked_ends

    return ranked_ends(-np.asarray(chamfer, float), n, what="Chamfer distances")


def plot_corpus_table(
    result: dict,
    shapes: Sequence[Shape],
    reconstructions: Sequence[np.ndarray],
    path: str | Path,
    n: int = GALLERY_SHAPES,
) -> Path:
    """Writes ``corpus_table``'s figure to ``path`` and returns it: Ours' Chamfer distance
    on full clouds per test shape as bars, worst first (each baseline as trained, when the
    table has it, a mark on the same shape), and below them a gallery of the ``n`` shapes
    Ours reconstructs worst and the ``n`` it reconstructs best (``worst_and_best``), each
    shape above the points Ours draws from its full cloud. ``shapes`` and
    ``reconstructions`` (object frame, m) are the table's test shapes, in its order;
    anything else is a ValueError."""
    from matplotlib.figure import Figure

    from drake_tactile.figures import save_figure
    from drake_tactile.shapes.gallery import draw_points, draw_shape

    names = result["shapes"]
    if [s.name for s in shapes] != names or len(reconstructions) != len(names):
        raise ValueError(
            f"{len(shapes)} shapes and {len(reconstructions)} reconstructions given; they must be the "
            f"table's {len(names)} test shapes, in its order"
        )
    per_shape = result["per_shape_chamfer_full"]
    ours = np.asarray(per_shape["Ours"])
    worst, best = worst_and_best(ours, n)
    ends = worst + best
    order = np.argsort(-ours, kind="stable")
    extent = 1.05 * max(shapes[i].mesh.extents.max() for i in ends)
    fig = Figure(figsize=(max(12, 1.7 * len(ends)), 8.5))
    bars = fig.add_subplot(fig.add_gridspec(1, 1, left=0.06, right=0.99, top=0.96, bottom=0.6)[0])
    gallery = fig.add_gridspec(2, len(ends), left=0.0, right=1.0, top=0.47, bottom=0.0, hspace=0.0, wspace=0.0)
    x = np.arange(len(order))
    bars.bar(x, ours[order], color="tab:purple", label=f"Ours (mean {ours.mean():.1f})")
    for name, marker in zip(BASELINES, "v^s"):
        if name in per_shape:
            values = np.asarray(per_shape[name])
            bars.plot(x, values[order], marker, ms=3, ls="none", label=f"{name} as trained (mean {values.mean():.1f})")
    oracle = next(r for r in result["table"] if r["model"].startswith("oracle"))["chamfer_full"]
    bars.axhline(oracle, color="k", ls=":", lw=0.8, label=f"a true 1,024-point sample (mean {oracle:.1f})")
    bars.set_xticks(x, [names[i] for i in order] if len(order) <= 120 else [], rotation=90, fontsize=4.5)
    bars.set_xlim(-0.6, len(order) - 0.4)
    bars.set_ylabel("Chamfer x1000, full cloud")
    bars.set_title(f"{result['n_test']} unseen shapes ({result['test_spec']}), sorted by Ours' Chamfer distance")
    bars.grid(axis="y", alpha=0.3)
    bars.legend(fontsize=7, loc="upper right")
    for column, i in enumerate(ends):
        side = "worst" if column < len(worst) else "best"
        ax_mesh = fig.add_subplot(gallery[0, column], projection="3d")
        draw_shape(ax_mesh, shapes[i].mesh, f"{side}\n{names[i]}", extent)
        ax_points = fig.add_subplot(gallery[1, column], projection="3d")
        draw_points(ax_points, reconstructions[i], f"Ours: {ours[i]:.1f}", extent)
    return save_figure(fig, path, dpi=100, tight_layout=False)


def _scores(preds: dict, truths: list[np.ndarray]) -> dict:
    row = {}
    for kind, p in preds.items():
        cds, fs = score(list(p), truths)
        row[f"chamfer_{kind}"] = float(np.mean(cds))
        row[f"fscore_{kind}"] = float(np.mean(fs))
    return row


def write_markdown(path: str | Path, result: dict) -> Path:
    """``corpus_table``'s result as Markdown tables."""

    def cell(r, k, scale=1.0, fmt="{:.1f}"):
        return fmt.format(scale * r[k]) if k in r and r[k] is not None else ""

    lines = [
        f"Unseen corpus shapes ({result['n_test']}, `{result['test_spec']}`); every model trained on the "
        "encoder's training shapes for the CPU seconds in its row (the encoder's optimisation: "
        f"{result['budget_cpu_seconds']:.0f} s).",
        "",
    ]
    if "decoding" in result:
        d = result["decoding"]
        refined = (
            f", its codes from z refined by {d['refine_steps']} Adam steps of lr {d['refine_lr']:g}"
            if "refine_steps" in d
            else ""
        )
        lines += [
            f"Ours is drawn from its GMM with sample_truncation {d['sample_truncation']:g} and sample_in_plane "
            f"{str(d['sample_in_plane']).lower()}{refined}; the station encoder of the last line with its own "
            "weights' decoding." + (" The memory ablation's codes are not refined." if refined else ""),
            "",
        ]
    lines += [
        f"| model | CD full | F@0.01 x100 full | CD {TABLE_TOUCHES} touches | CD {TABLE_TOUCHES} touches, z' "
        "| CPU s | steps | params |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in result["table"]:
        lines.append(
            f"| {r['model']} | {cell(r, 'chamfer_full')} | {cell(r, 'fscore_full', 100, '{:.2f}')} "
            f"| {cell(r, 'chamfer_touches')} | {cell(r, 'chamfer_touches_completed')} "
            f"| {r.get('cpu_seconds', '')} | {r.get('steps', '')} | {r.get('params', '')} |"
        )
    fam = result["per_family_chamfer_full"]
    names = list(fam)
    families = list(next(iter(fam.values())))
    lines += [
        "",
        "Chamfer x1000 per family (full inputs):",
        "",
        "| family | " + " | ".join(names) + " |",
        "|---" * (len(names) + 1) + "|",
    ]
    for f in families:
        lines.append(f"| {f} | " + " | ".join(f"{fam[n][f]:.1f}" for n in names) + " |")
    abl = result["memory_ablation"]
    keys = [k for k in abl[0] if k != "touches"]
    lines += [
        "",
        "Memory ablation: Chamfer x1000 of the reconstruction from touch-like partial clouds:",
        "",
        "| touches | " + " | ".join(keys) + " |",
        "|---" * (len(keys) + 1) + "|",
    ]
    for r in abl:
        lines.append(f"| {r['touches']} | " + " | ".join(f"{r[k]:.1f}" for k in keys) + " |")
    lib = result["training_objects_chamfer_full"]
    lines += [
        "",
        "Five training objects, Chamfer x1000 from full clouds: "
        + ", ".join(f"{k} encoder {v:.1f}" for k, v in lib.items()),
    ]
    path = Path(path)
    path.write_text("\n".join(lines) + "\n")
    return path
