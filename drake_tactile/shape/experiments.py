"""The encoder experiments of the report: the paper's Table I/II, Fig. 7 and Fig. 8 analogues.

Each function runs one experiment, writes its CSVs and figure into ``out`` and returns its
summary rows; ``markdown_tables`` turns the CSVs into the report's Markdown tables.
``drake-tactile reproduce encoder-tables`` (``drake_tactile.reproduce``) runs them all
with the committed settings.

Metric protocol (everywhere): Chamfer distance = squared L2 nearest-neighbour distances,
mean each way, summed, x1000; F-score at 0.01; both clouds normalised to the unit sphere by
the ground truth (``drake_tactile.shape.metrics``).
"""

from __future__ import annotations

import csv
import itertools
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from drake_tactile.objects import TRAINING_OBJECTS
from drake_tactile.shape.baselines import (
    DECODER_BASELINES,
    DeepSetsEncoder,
    PointNet2Encoder,
    fit_pointset,
    n_parameters,
    predict_pointset,
)
from drake_tactile.shape.config import EncoderConfig
from drake_tactile.shape.data import CloudSampler, make_partial, random_subset, sample_surface, station_shapes
from drake_tactile.shape.encoder import ShapeVAE
from drake_tactile.shape.evaluate import FRACTIONS, GT_POINTS, INPUT_POINTS, PRED_POINTS, complete_codes
from drake_tactile.shape.gmm import GMMDecoder
from drake_tactile.shape.metrics import chamfer_and_fscore, chamfer_x1000
from drake_tactile.shape.model import ShapeBeliefModel
from drake_tactile.shape.projection import denormalize_points, normalize_points
from drake_tactile.shape.train import fit_vae, shape_pools
from drake_tactile.shapes import CLASSIC_FAMILIES, procedural_shapes


def write_csv(path: str | Path, rows: list[dict]) -> Path:
    """Writes dict rows (the union of their keys, in first-seen order); floats to 5 digits."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.5g}" if isinstance(v, float) else v) for k, v in r.items()})
    return path


def read_csv(path: str | Path) -> list[dict]:
    """The rows of a CSV file as dicts of strings."""
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def scatter_grid(
    path: str | Path,
    grid: list[list[np.ndarray | None]],
    row_labels: list[str],
    col_labels: list[str],
    title: str = "",
    max_points: int = 1200,
) -> Path:
    """A grid of 3-D scatter plots of point clouds in metres (None leaves a cell empty)."""
    from matplotlib.figure import Figure

    from drake_tactile.figures import save_figure

    nr, nc = len(grid), len(grid[0])
    fig = Figure(figsize=(1.9 * nc, 1.9 * nr))
    rng = np.random.default_rng(0)
    for i, row in enumerate(grid):
        for j, pts in enumerate(row):
            ax = fig.add_subplot(nr, nc, i * nc + j + 1, projection="3d")
            ax.set_axis_off()
            if pts is not None and len(pts):
                p = pts if len(pts) <= max_points else pts[rng.choice(len(pts), max_points, replace=False)]
                ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=0.6, c=p[:, 2], cmap="viridis", depthshade=False)
            ax.set_xlim(-0.08, 0.08)
            ax.set_ylim(-0.08, 0.08)
            ax.set_zlim(0.0, 0.16)
            ax.view_init(elev=20, azim=35)
            if i == 0:
                ax.set_title(col_labels[j], fontsize=7)
            if j == 0:
                ax.text2D(-0.1, 0.5, row_labels[i], transform=ax.transAxes, rotation=90, va="center", fontsize=7)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / (1.9 * nr)))
    if title:
        fig.suptitle(title, fontsize=9, y=0.998)
    return save_figure(fig, path, dpi=110, tight_layout=False)


def decoder_table(
    out: str | Path,
    budget_s: float = 60.0,
    train_per_family: int = 10,
    test_per_family: int = 3,
    models: Sequence[str] = ("Ours", *DECODER_BASELINES),
    seed: int = 0,
    tag: str | None = None,
    progress: bool = True,
) -> list[dict]:
    """Table I/II analogue: per procedural shape family, Chamfer distance and F-score of the
    Shape-Belief Encoder (GMM decoder) against FoldingNet, PCN and TopNet at equal training
    wall time (``budget_s`` each, one thread; each model's cosine learning-rate decay
    follows the elapsed fraction of the budget, so every run ends at its final rate).

    Training and test instances of every family (``drake_tactile.shapes.CLASSIC_FAMILIES``)
    are drawn with different seeds, so the test shapes are unseen. Input: 2,048 surface
    points of the test shape; every model outputs 1,024; ground truth: 16,384 other
    surface points. ``oracle`` is 1,024 true surface samples (the floor at that count);
    "Ours (1.5 sigma trunc.)" is the same trained model sampled with truncated Gaussians.
    Writes ``table_<tag>.csv`` (per family), ``table_<tag>_summary.csv`` and
    ``table_<tag>.png`` (reconstructions) in ``out``; ``tag`` defaults to e.g. "60s".
    Returns the summary rows."""
    if budget_s <= 0 or train_per_family < 1 or test_per_family < 1:
        raise ValueError(
            f"budget_s {budget_s!r}, train_per_family {train_per_family!r} and test_per_family "
            f"{test_per_family!r} must be > 0"
        )
    unknown = [m for m in models if m != "Ours" and m not in DECODER_BASELINES]
    if unknown:
        raise ValueError(f"unknown models {unknown}; valid are Ours, {', '.join(DECODER_BASELINES)}")
    out = Path(out)
    tag = tag or f"{budget_s:g}s"
    cfg = EncoderConfig(train_objects=(), memory_objects=(), seed=seed)
    train = procedural_shapes(train_per_family * len(CLASSIC_FAMILIES), seed=1000 + seed)
    test = procedural_shapes(test_per_family * len(CLASSIC_FAMILIES), seed=2000 + seed)
    pools = shape_pools(train, cfg.pool_points, cfg, seed=seed)
    test_in = [sample_surface(s.mesh, INPUT_POINTS, seed=3000 + i) for i, s in enumerate(test)]
    test_gt = [sample_surface(s.mesh, GT_POINTS, seed=4000 + i) for i, s in enumerate(test)]
    test_or = [sample_surface(s.mesh, PRED_POINTS, seed=5000 + i) for i, s in enumerate(test)]
    norm_in = [normalize_points(p, cfg).astype(np.float32) for p in test_in]

    preds: dict[str, list[np.ndarray]] = {"oracle": test_or}
    info: dict[str, dict] = {"oracle": {"train_seconds": 0.0, "steps": 0, "params": 0}}
    for name in models:
        torch.manual_seed(seed)
        sampler = CloudSampler(pools, cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=seed)
        if name == "Ours":
            vae = ShapeVAE.from_config(cfg)
            hist, secs = fit_vae(vae, cfg, sampler, progress=progress, time_budget_s=budget_s, schedule_by_time=True)
            model = ShapeBeliefModel(cfg, vae)
            z = model.encode_codes(test_in)
            pred = list(model.sample_from_codes(z, PRED_POINTS, seed=1, truncate=0.0))
            params = n_parameters(vae)
            preds["Ours (1.5 sigma trunc.)"] = list(model.sample_from_codes(z, PRED_POINTS, seed=1, truncate=1.5))
            info["Ours (1.5 sigma trunc.)"] = {
                "train_seconds": round(secs, 1),
                "steps": hist[-1]["step"] + 1,
                "params": params,
            }
        else:
            net = DECODER_BASELINES[name]()
            hist, secs = fit_pointset(
                net,
                sampler,
                pools,
                0,
                batch_size=cfg.batch_size,
                time_budget_s=budget_s,
                progress=progress,
                seed=seed,
                schedule_by_time=True,
            )
            pred = [denormalize_points(p, cfg) for p in predict_pointset(net, norm_in)]
            params = n_parameters(net)
        preds[name] = pred
        info[name] = {"train_seconds": round(secs, 1), "steps": hist[-1]["step"] + 1, "params": params}

    rows, summary = [], []
    for name, pred in preds.items():
        per = [chamfer_and_fscore(p, g) for p, g in zip(pred, test_gt)]
        for fam in CLASSIC_FAMILIES:
            idx = [i for i, s in enumerate(test) if s.category == fam]
            rows.append(
                {
                    "model": name,
                    "category": fam,
                    "n_test": len(idx),
                    "chamfer_x1000": float(np.mean([per[i][0] for i in idx])),
                    "fscore": float(np.mean([per[i][1] for i in idx])),
                    **info[name],
                }
            )
        summary.append(
            {
                "model": name,
                "chamfer_x1000": float(np.mean([c for c, _ in per])),
                "fscore": float(np.mean([f for _, f in per])),
                **info[name],
            }
        )
    write_csv(out / f"table_{tag}.csv", rows)
    write_csv(out / f"table_{tag}_summary.csv", summary)
    first = [next(i for i, s in enumerate(test) if s.category == fam) for fam in CLASSIC_FAMILIES]
    names = [n for n in preds if n != "oracle"]
    grid = [[test_in[i]] + [preds[n][i] for n in names] for i in first]
    scatter_grid(
        out / f"table_{tag}.png",
        grid,
        list(CLASSIC_FAMILIES),
        ["input", *names],
        title=f"Unseen procedural shapes, {budget_s:.0f} s of training each (Fig. 6 analogue)",
    )
    return summary


def recognition_figure(
    out: str | Path, weights: Sequence[str | Path], trials: int = 20, seed: int = 0, progress: bool = True
) -> list[dict]:
    """Fig. 7 analogue: reconstruction from full, 1/2 and 1/8 clouds of the five training
    objects, without and with Hopfield completion, and recognition from partial clouds.

    For every weights folder, object, partial kind (random subset / connected patch) and
    fraction, ``trials`` partial clouds of a 2,048-point surface sample (one full cloud):

    - ``recog_recon_nn``: recognition without the memory: the reconstruction from z is
      compared (Chamfer) with every reference object's full cloud; the nearest wins;
    - ``recog_belief_z``: top-1 of Eq. 9 on z; ``recog_hopfield``: on the completed z';
    - ``cd`` / ``cd_hopfield``: Chamfer x1000 of the reconstruction from z / z' against the
      full ground truth (1,024 reconstructed against 16,384 ground-truth points).

    Writes ``fig7_recognition.csv``, ``fig7_summary.csv`` and ``fig7_<weights>_<kind>.png``
    in ``out`` (``<weights>`` is the folder's name); returns the summary rows."""
    from tqdm import tqdm

    if trials < 1:
        raise ValueError(f"trials {trials!r} must be >= 1")
    out = Path(out)
    shapes = station_shapes(TRAINING_OBJECTS)
    inputs = [sample_surface(s.mesh, INPUT_POINTS, seed=500 + i) for i, s in enumerate(shapes)]
    gts = [sample_surface(s.mesh, GT_POINTS, seed=600 + i) for i, s in enumerate(shapes)]
    refs = [sample_surface(s.mesh, INPUT_POINTS, seed=700 + i) for i, s in enumerate(shapes)]
    rows = []
    for wdir in map(Path, weights):
        model = ShapeBeliefModel.from_pretrained(wdir)
        names = model.memory_names
        tag = wdir.name
        for kind in ("subset", "patch"):
            rng = np.random.default_rng(seed)
            grid = []
            for si, s in enumerate(tqdm(shapes, desc=f"{tag}/{kind}", disable=not progress)):
                grow = []
                for label, frac in FRACTIONS.items():
                    n = 1 if frac == 1.0 else trials
                    clouds = [make_partial(inputs[si], "full" if frac == 1.0 else kind, frac, rng) for _ in range(n)]
                    z = model.encode_codes(clouds)
                    b, zc, bc = complete_codes(model, z)
                    rec = model.sample_from_codes(z, PRED_POINTS, seed=1)
                    rec_c = model.sample_from_codes(zc, PRED_POINTS, seed=1)
                    nn_hits = [int(np.argmin([chamfer_x1000(r, ref) for ref in refs])) == si for r in rec]
                    rows.append(
                        {
                            "weights": tag,
                            "object": s.name,
                            "kind": kind,
                            "fraction": label,
                            "trials": n,
                            "points_in": len(clouds[0]),
                            "recog_recon_nn": float(np.mean(nn_hits)),
                            "recog_belief_z": float(np.mean([names[k] == s.name for k in b.argmax(1)])),
                            "recog_hopfield": float(np.mean([names[k] == s.name for k in bc.argmax(1)])),
                            "cd": float(np.mean([chamfer_x1000(r, gts[si]) for r in rec])),
                            "cd_hopfield": float(np.mean([chamfer_x1000(r, gts[si]) for r in rec_c])),
                        }
                    )
                    grow += [clouds[0], rec[0]]
                    if label == "eighth":
                        grow.append(rec_c[0])
                grid.append(grow)
            cols = ["full in", "recon", "1/2 in", "recon", "1/8 in", "recon", "recon + Hopfield"]
            scatter_grid(
                out / f"fig7_{tag}_{kind}.png",
                grid,
                [s.name for s in shapes],
                cols,
                title=f"{tag}: reconstructions from {kind} clouds (Fig. 7 analogue)",
            )
    write_csv(out / "fig7_recognition.csv", rows)
    summary = []
    for key in sorted({(r["weights"], r["kind"], r["fraction"]) for r in rows}):
        sel = [r for r in rows if (r["weights"], r["kind"], r["fraction"]) == key]
        summary.append(
            {
                "weights": key[0],
                "kind": key[1],
                "fraction": key[2],
                **{
                    k: float(np.mean([r[k] for r in sel]))
                    for k in ("recog_recon_nn", "recog_belief_z", "recog_hopfield", "cd", "cd_hopfield")
                },
            }
        )
    write_csv(out / "fig7_summary.csv", summary)
    return summary


def encoder_comparison(
    out: str | Path, steps: int = 1800, seed: int = 0, pair_steps: int | None = 600, progress: bool = True
) -> list[dict]:
    """Fig. 8 analogue: one encoder trained on the five station training objects at once;
    the local-projection encoder against DeepSets and PointNet++ (single-scale grouping),
    all feeding the same GMM decoder and trained by the same ELBO, data and ``steps``.

    ``distinctness`` = mean pairwise Chamfer between the reconstructions of different
    objects over the same for the ground-truth clouds (1: as distinct as the objects; 0:
    one average shape for all); ``recog_recon_nn``: the reconstruction's nearest reference
    object is the right one. ``pair_steps`` (None: skip) also trains one model per object
    and encoder for that many steps (the paper's "trained in pair" case).
    Writes ``fig8.csv``, ``fig8_summary.csv``, ``fig8.png`` and ``fig8_pair.csv`` in
    ``out``; returns the summary rows."""
    if steps < 1 or (pair_steps is not None and pair_steps < 1):
        raise ValueError(f"steps {steps!r} and pair_steps {pair_steps!r} must be >= 1 (pair_steps None: skip)")
    out = Path(out)
    cfg = replace(EncoderConfig(seed=seed), steps=steps)
    shapes = station_shapes(TRAINING_OBJECTS)
    n = len(shapes)
    pools = shape_pools(shapes, cfg.pool_points, cfg, seed=seed)
    inputs = [sample_surface(s.mesh, INPUT_POINTS, seed=800 + i) for i, s in enumerate(shapes)]
    gts = [sample_surface(s.mesh, GT_POINTS, seed=900 + i) for i, s in enumerate(shapes)]
    refs = [sample_surface(s.mesh, PRED_POINTS, seed=1000 + i) for i, s in enumerate(shapes)]
    gt_pair = np.mean([chamfer_x1000(refs[i], refs[j]) for i, j in itertools.permutations(range(n), 2)])

    def decoder() -> GMMDecoder:
        return GMMDecoder(cfg.latent_dim, cfg.n_components, cfg.decoder_hidden, cfg.eig_floor, cfg.eig_init)

    encoders = {
        "Ours (local projection)": lambda: ShapeVAE.from_config(cfg),
        "DeepSets": lambda: ShapeVAE(DeepSetsEncoder(cfg.latent_dim), decoder()),
        "PointNet++ (SSG)": lambda: ShapeVAE(PointNet2Encoder(cfg.latent_dim), decoder()),
    }
    rows, summary, recs_all = [], [], {}
    rng = np.random.default_rng(seed)
    for name, make in encoders.items():
        torch.manual_seed(seed)
        vae = make()
        sampler = CloudSampler(pools, cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=seed)
        hist, secs = fit_vae(vae, cfg, sampler, progress=progress)
        model = ShapeBeliefModel(replace(cfg, memory_objects=()), vae)
        recs = list(model.sample_from_codes(model.encode_codes(inputs), PRED_POINTS, seed=1))
        recs_all[name] = recs
        z8 = model.encode_codes([random_subset(p, 1 / 8, rng) for p in inputs])
        recs8 = list(model.sample_from_codes(z8, PRED_POINTS, seed=2))
        pair = np.mean([chamfer_x1000(recs[i], recs[j]) for i, j in itertools.permutations(range(n), 2)])
        for i, s in enumerate(shapes):
            cd, f = chamfer_and_fscore(recs[i], gts[i])
            rows.append(
                {
                    "encoder": name,
                    "object": s.name,
                    "chamfer_x1000": cd,
                    "fscore": f,
                    "chamfer_x1000_eighth": chamfer_x1000(recs8[i], gts[i]),
                    "nearest_ref": shapes[int(np.argmin([chamfer_x1000(recs[i], r) for r in refs]))].name,
                }
            )
        sel = [r for r in rows if r["encoder"] == name]
        summary.append(
            {
                "encoder": name,
                "chamfer_x1000": float(np.mean([r["chamfer_x1000"] for r in sel])),
                "fscore": float(np.mean([r["fscore"] for r in sel])),
                "chamfer_x1000_eighth": float(np.mean([r["chamfer_x1000_eighth"] for r in sel])),
                "recog_recon_nn": float(np.mean([r["nearest_ref"] == r["object"] for r in sel])),
                "distinctness": float(pair / gt_pair),
                "train_seconds": round(secs, 1),
                "steps": hist[-1]["step"] + 1,
                "final_nll": hist[-1]["nll"],
                "params": n_parameters(vae),
            }
        )
    if pair_steps is not None:
        pair_rows = []
        pcfg = replace(cfg, steps=pair_steps)
        for name, make in encoders.items():
            for i, s in enumerate(shapes):
                torch.manual_seed(seed)
                vae = make()
                sampler = CloudSampler(pools[i : i + 1], cfg.points_per_cloud, cfg.min_fraction, 0.0, seed=seed)
                hist, secs = fit_vae(vae, pcfg, sampler, progress=False)
                model = ShapeBeliefModel(replace(cfg, memory_objects=()), vae)
                rec = model.sample_from_codes(model.encode_codes([inputs[i]]), PRED_POINTS, seed=1)[0]
                cd, f = chamfer_and_fscore(rec, gts[i])
                pair_rows.append(
                    {
                        "encoder": name,
                        "object": s.name,
                        "chamfer_x1000": cd,
                        "fscore": f,
                        "steps": pair_steps,
                        "train_seconds": round(secs, 1),
                    }
                )
        write_csv(out / "fig8_pair.csv", pair_rows)
    write_csv(out / "fig8.csv", rows)
    write_csv(out / "fig8_summary.csv", summary)
    grid = [[inputs[i]] + [recs_all[name][i] for name in encoders] for i in range(n)]
    scatter_grid(
        out / "fig8.png",
        grid,
        [s.name for s in shapes],
        ["original", *encoders],
        title=f"One encoder for five objects, {steps} steps each (Fig. 8 analogue)",
    )
    return summary


def _md_table(header: Sequence[str], rows: Sequence[Sequence]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|---" * len(header) + "|"] + [
        "| " + " | ".join(str(c) for c in r) + " |" for r in rows
    ]


def decoder_table_markdown(out: str | Path, tag: str) -> str:
    """The Markdown of ``decoder_table``'s CSVs in ``out`` (Chamfer and F-score per family)."""
    out = Path(out)
    rows = read_csv(out / f"table_{tag}.csv")
    summary = {r["model"]: r for r in read_csv(out / f"table_{tag}_summary.csv")}
    cats = list(dict.fromkeys(r["category"] for r in rows))
    lines = []
    for metric, label, fmt, scale in (
        ("chamfer_x1000", "Chamfer x1000 (lower is better)", "{:.1f}", 1.0),
        ("fscore", "F-score@0.01 x100 (higher is better)", "{:.2f}", 100.0),
    ):
        lines += [f"{label}, {tag} of training each:", ""]
        body = []
        for m in summary:
            vals = {r["category"]: float(r[metric]) * scale for r in rows if r["model"] == m}
            s = summary[m]
            body.append(
                [
                    m,
                    *(fmt.format(vals[c]) for c in cats),
                    f"**{fmt.format(float(s[metric]) * scale)}**",
                    s["train_seconds"],
                    s["steps"],
                ]
            )
        lines += _md_table(["model", *cats, "mean", "train s", "steps"], body) + [""]
    return "\n".join(lines)


def markdown_tables(out: str | Path) -> str:
    """The Markdown of every encoder experiment whose CSVs are in ``out``."""
    out = Path(out)
    parts = []

    def seconds(tag: str) -> float:  # "60s" -> 60 (other tags last)
        try:
            return float(tag.removesuffix("s"))
        except ValueError:
            return float("inf")

    tags = [p.stem[len("table_") : -len("_summary")] for p in out.glob("table_*_summary.csv")]
    for tag in sorted(tags, key=seconds):
        parts += [
            f"## Table I/II analogue: unseen procedural shapes, {tag} of training per model",
            "",
            decoder_table_markdown(out, tag),
        ]
    if (out / "fig7_summary.csv").exists():
        body = [
            [
                r["weights"],
                r["kind"],
                r["fraction"],
                *(f"{float(r[k]):.2f}" for k in ("recog_recon_nn", "recog_belief_z", "recog_hopfield")),
                f"{float(r['cd']):.1f}",
                f"{float(r['cd_hopfield']):.1f}",
            ]
            for r in read_csv(out / "fig7_summary.csv")
        ]
        parts += [
            "## Fig. 7 analogue: recognition and reconstruction from partial clouds (5 training objects)",
            "",
            *_md_table(
                [
                    "weights",
                    "kind",
                    "fraction",
                    "top-1 by reconstruction",
                    "top-1 belief on z",
                    "top-1 belief on z'",
                    "CD x1000 from z",
                    "CD x1000 from z'",
                ],
                body,
            ),
            "",
        ]
    if (out / "fig8_summary.csv").exists():
        body = [
            [
                r["encoder"],
                f"{float(r['chamfer_x1000']):.1f}",
                f"{100 * float(r['fscore']):.2f}",
                f"{float(r['chamfer_x1000_eighth']):.1f}",
                f"{float(r['recog_recon_nn']):.2f}",
                f"{float(r['distinctness']):.2f}",
                r["steps"],
                r["train_seconds"],
                r["params"],
            ]
            for r in read_csv(out / "fig8_summary.csv")
        ]
        parts += [
            "## Fig. 8 analogue: one encoder for the five training objects",
            "",
            *_md_table(
                [
                    "encoder",
                    "CD x1000",
                    "F@0.01 x100",
                    "CD x1000 from 1/8",
                    "top-1 by reconstruction",
                    "distinctness",
                    "steps",
                    "train s",
                    "params",
                ],
                body,
            ),
            "",
        ]
    if (out / "fig8_pair.csv").exists():
        pair = read_csv(out / "fig8_pair.csv")
        encoders = list(dict.fromkeys(r["encoder"] for r in pair))
        objects = list(dict.fromkeys(r["object"] for r in pair))
        cd = {(r["encoder"], r["object"]): float(r["chamfer_x1000"]) for r in pair}
        body = [
            [e, *(f"{cd[e, o]:.1f}" for o in objects), f"{np.mean([cd[e, o] for o in objects]):.1f}"] for e in encoders
        ]
        parts += [
            f"Trained in pair (one model per object, {pair[0]['steps']} steps), CD x1000:",
            "",
            *_md_table(["encoder", *objects, "mean"], body),
            "",
        ]
    return "\n".join(parts)
