"""Subcommands of ``drake-tactile`` for the Shape-Belief Encoder.

drake-tactile train-encoder [--config C.yaml] [--seed S] [--steps N] [--out DIR]
drake-tactile eval-encoder --weights DIR [--meshes DIR] [--json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from drake_tactile.resources import models_dir, station_encoder_dir


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the encoder subcommands (train-encoder, eval-encoder) to the CLI."""
    p = subparsers.add_parser("train-encoder", help="train the Shape-Belief Encoder (safetensors + JSON config)")
    p.add_argument("--config", type=Path, help="EncoderConfig as JSON or YAML (fields of drake_tactile.shape.config)")
    p.add_argument("--seed", type=int, help="random seed (overrides the config)")
    p.add_argument("--steps", type=int, help="optimiser steps (overrides the config)")
    p.add_argument("--procedural", type=int, help="extra procedural shapes to train on (overrides the config)")
    p.add_argument(
        "--meshes",
        type=Path,
        help="train on every mesh (OBJ/STL/PLY/OFF) in this folder instead of the "
        "station objects; the memory then holds the first mesh of each category (sub-folder)",
    )
    p.add_argument(
        "--mesh-size",
        type=float,
        default=0.14,
        help="largest extent (m) that --meshes meshes are scaled to; 0 keeps their own size (default 0.14)",
    )
    p.add_argument("--out", type=Path, help="output folder (default models/encoder/station)")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_train)

    q = subparsers.add_parser("eval-encoder", help="reconstruction and recognition metrics of trained weights")
    q.add_argument(
        "--weights", type=Path, help="weights folder or its model.safetensors (default models/encoder/station)"
    )
    q.add_argument("--meshes", type=Path, help="evaluate on every mesh in this folder (default: the 8 station objects)")
    q.add_argument(
        "--mesh-size",
        type=float,
        default=0.14,
        help="largest extent (m) that --meshes meshes are scaled to; 0 keeps their own size (default 0.14)",
    )
    q.add_argument("--objects", nargs="+", help="library objects to evaluate (default: all 8)")
    q.add_argument("--trials", type=int, default=10, help="random partial clouds per shape and fraction")
    q.add_argument("--points", type=int, default=2048, help="points per input cloud and per reconstruction")
    q.add_argument("--gt-points", type=int, default=16384, help="ground-truth points compared with")
    q.add_argument("--partial", choices=("subset", "patch"), default="subset", help="kind of partial cloud")
    q.add_argument(
        "--truncate",
        type=float,
        help="GMM sampling truncation in standard deviations (default: the weights' sample_truncation; 0: untruncated)",
    )
    q.add_argument(
        "--in-plane",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="draw each point in its GMM component's principal plane (default: the weights' sample_in_plane)",
    )
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--threads", type=int, default=1)
    q.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    q.set_defaults(func=cmd_eval)

    t = subparsers.add_parser(
        "encoder-corpus-table", help="the general encoder against TopNet, PCN and FoldingNet on unseen corpus shapes"
    )
    t.add_argument("--weights", type=Path, help="encoder folder (default models/encoder/general)")
    t.add_argument("--test", default="corpus:test:100", help="corpus spec of the test shapes (default corpus:test:100)")
    t.add_argument("--models", nargs="+", default=None, help="subset of Ours TopNet PCN FoldingNet (default: all)")
    t.add_argument(
        "--budget",
        type=float,
        default=None,
        help="CPU seconds per baseline (default: the encoder's own optimisation CPU time)",
    )
    t.add_argument("--out", type=Path, default=Path("docs/results/general-encoder"), help="output folder")
    t.set_defaults(func=cmd_corpus_table)

    _encoder_table_parser(
        subparsers,
        "encoder-decoding-table",
        "the general encoder's reconstructions with each GMM decoding (truncation, in-plane), to choose one",
    ).set_defaults(func=cmd_decoding_table)

    r = _encoder_table_parser(
        subparsers,
        "encoder-refinement-table",
        "the general encoder's reconstructions with its codes refined to each cloud (Adam steps on z), to choose a setting",
    )
    r.add_argument("--model", default="Ours", help="whose codes: Ours (default) or a baseline, e.g. TopNet")
    r.add_argument(
        "--baseline-weights",
        type=Path,
        help="a baseline's weights, parts/NAME.safetensors of the encoder's corpus table (needed with a baseline --model)",
    )
    r.set_defaults(func=cmd_refinement_table)

    _encoder_table_parser(
        subparsers,
        "encoder-gmm-fit-table",
        "the general encoder's GMMs fitted to each cloud directly: how close its decoder could come, whatever the code",
    ).set_defaults(func=cmd_gmm_fit_table)


def _encoder_table_parser(subparsers: argparse._SubParsersAction, name: str, help: str) -> argparse.ArgumentParser:
    """A sub-command of a table of the general encoder's reconstructions: ``--weights``,
    ``--test`` (default the validation shapes the encoder's choices are made on), ``--out``."""
    parser = subparsers.add_parser(name, help=help)
    parser.add_argument("--weights", type=Path, help="encoder folder (default models/encoder/general)")
    parser.add_argument("--test", default="corpus:val:200", help="corpus spec of the shapes (default corpus:val:200)")
    parser.add_argument("--out", type=Path, required=True, help="output folder")
    return parser


def _train_command(args: argparse.Namespace) -> str:
    """The canonical command line that reproduces a training run."""
    parts = ["drake-tactile", "train-encoder"]
    for flag in ("config", "seed", "steps", "procedural", "meshes", "out"):
        v = getattr(args, flag)
        if v is not None:
            if isinstance(v, Path) and v.is_absolute():
                try:
                    v = v.relative_to(Path.cwd())
                except ValueError:
                    pass
            parts += [f"--{flag}", str(v)]
    return " ".join(parts)


def cmd_train(args: argparse.Namespace) -> int:
    """``train-encoder``: trains, saves weights + config, prints a JSON summary line."""
    import torch

    from drake_tactile.shape.config import EncoderConfig
    from drake_tactile.shape.data import Shape, mesh_folder_shapes
    from drake_tactile.shape.train import train_encoder

    torch.set_num_threads(args.threads)
    args.out = args.out or station_encoder_dir()
    cfg = EncoderConfig.load(args.config) if args.config else EncoderConfig()
    over = {
        k: v
        for k, v in (("seed", args.seed), ("steps", args.steps), ("procedural_shapes", args.procedural))
        if v is not None
    }
    if over:
        cfg = EncoderConfig.from_dict({**cfg.to_dict(), **over})
    shapes = memory = None
    if args.meshes:
        # A user mesh folder: the memory holds the first mesh of every category, named
        # by its category (so that recognition is by category).
        if args.mesh_size < 0:
            raise ValueError(f"--mesh-size {args.mesh_size} must be >= 0 (m; 0 keeps the meshes' size)")
        shapes = mesh_folder_shapes(args.meshes, target_size=args.mesh_size or None)
        firsts = {}
        for s in shapes:
            firsts.setdefault(s.category, s)
        memory = [Shape(c, c, s.mesh) for c, s in firsts.items()]
    res = train_encoder(cfg, shapes=shapes, progress=not args.no_progress, memory_shapes=memory)
    res.model.meta["command"] = _train_command(args)
    out = res.model.save_pretrained(args.out)
    (out / "history.json").write_text(json.dumps(res.history) + "\n")
    print(
        json.dumps(
            {
                "out": str(out),
                "train_seconds": round(res.train_seconds, 2),
                "loop_seconds": round(res.loop_seconds, 2),
                "final_nll": res.history[-1]["nll"],
                "hopfield_beta": res.model.cfg.hopfield_beta,
                "memory": res.model.memory_names,
            }
        )
    )
    return 0


def cmd_eval(args: argparse.Namespace) -> int:
    """``eval-encoder``: prints reconstruction (CD, F-score) and recognition metrics."""
    import torch

    from drake_tactile.objects import LIBRARY_OBJECTS
    from drake_tactile.shape.data import mesh_folder_shapes, station_shapes
    from drake_tactile.shape.evaluate import evaluate_model, format_table
    from drake_tactile.shape.model import ShapeBeliefModel

    torch.set_num_threads(args.threads)
    if args.trials < 1 or args.points < 1:
        raise ValueError(f"--trials {args.trials} and --points {args.points} must be >= 1")
    args.weights = args.weights or station_encoder_dir()
    model = ShapeBeliefModel.from_pretrained(args.weights)
    if args.mesh_size < 0:
        raise ValueError(f"--mesh-size {args.mesh_size} must be >= 0 (m; 0 keeps the meshes' size)")
    shapes = (
        mesh_folder_shapes(args.meshes, target_size=args.mesh_size or None)
        if args.meshes
        else station_shapes(args.objects or LIBRARY_OBJECTS)
    )
    res = evaluate_model(
        model,
        shapes,
        n_points=args.points,
        trials=args.trials,
        seed=args.seed,
        kind=args.partial,
        progress=not args.json,
        gt_points=args.gt_points,
        truncate=args.truncate,
        in_plane=args.in_plane,
    )
    res["weights"] = str(args.weights)
    res["memory"] = model.memory_names
    if args.json:
        print(json.dumps(res))
    else:
        print(format_table(res))
    return 0


def cmd_corpus_table(args: argparse.Namespace) -> int:
    """``encoder-corpus-table``: trains the baselines whose parts are missing, writes the table."""
    import torch

    from drake_tactile.shape.general import BASELINES, corpus_table

    torch.set_num_threads(1)
    models = args.models or ["Ours", *BASELINES]
    args.weights = args.weights or models_dir("encoder", "general")
    bad = [m for m in models if m not in ("Ours", *BASELINES)]
    if bad:
        raise ValueError(f"--models {bad} must be among Ours, {', '.join(BASELINES)}")
    res = corpus_table(args.weights, args.out, test_spec=args.test, models=models, budget_s=args.budget)
    print(json.dumps({"out": str(args.out), "table": res["table"]}))
    return 0


def cmd_decoding_table(args: argparse.Namespace) -> int:
    """``encoder-decoding-table``: every decoding of ``DECODINGS`` on the same codes."""
    import torch

    from drake_tactile.shape.general import decoding_table

    torch.set_num_threads(1)
    rows = decoding_table(args.weights or models_dir("encoder", "general"), args.out, test_spec=args.test)
    print(json.dumps({"out": str(args.out), "rows": rows}))
    return 0


def cmd_refinement_table(args: argparse.Namespace) -> int:
    """``encoder-refinement-table``: every refinement of ``REFINEMENTS`` on the same codes."""
    import torch

    from drake_tactile.shape.general import refinement_table

    torch.set_num_threads(1)
    rows = refinement_table(
        args.weights or models_dir("encoder", "general"),
        args.out,
        test_spec=args.test,
        model=args.model,
        baseline_weights=args.baseline_weights,
    )
    print(json.dumps({"out": str(args.out), "rows": rows}))
    return 0


def cmd_gmm_fit_table(args: argparse.Namespace) -> int:
    """``encoder-gmm-fit-table``: the decoder's GMMs fitted to each cloud, each of ``GMM_FITS``."""
    import torch

    from drake_tactile.shape.general import gmm_fit_table

    torch.set_num_threads(1)
    rows = gmm_fit_table(args.weights or models_dir("encoder", "general"), args.out, test_spec=args.test)
    print(json.dumps({"out": str(args.out), "rows": rows}))
    return 0
