"""The ``drake-tactile`` command."""

from __future__ import annotations

import argparse
import signal
import sys
import time

from drake_tactile.config import EPISODE_STEPS, ConfigError, StationConfig, load_config
from drake_tactile.errors import InputError
from drake_tactile.objects import DEFAULT_MESH_SIZE


def _station_config(args, default: StationConfig | None = None) -> StationConfig:
    """The station of ``--config`` (else ``default``, else the defaults) with ``--object``."""
    from pathlib import Path

    from drake_tactile.objects import MESH_SUFFIXES, check_mesh_size, check_object_name
    from drake_tactile.viz import station_config_for

    base = load_config(args.config) if args.config else default
    if Path(args.object).suffix.lower() not in MESH_SUFFIXES:
        check_object_name(args.object)
        for flag, value in (("--size", args.size), ("--scale", args.scale)):
            if value is not None:
                raise InputError(
                    f"{flag} {value:g} is for a mesh path (--object FILE.obj); the library object "
                    f"{args.object!r} has its own size"
                )
    if args.size is not None:
        try:
            check_mesh_size(args.size)
        except ValueError as e:
            raise InputError(f"--size: {e}") from None
    if args.scale is not None and not args.scale > 0:
        raise InputError(f"--scale {args.scale:g} must be > 0")
    return station_config_for(args.object, base, size=args.size, scale=args.scale)


def _add_station_args(p: argparse.ArgumentParser, default_object: str = "box") -> None:
    p.add_argument(
        "--object",
        default=default_object,
        help="library object (box, ball, cylinder, bell, cone, screw, tetrahedron, diamond) "
        "or a mesh path (OBJ, STL, PLY, OFF)",
    )
    p.add_argument(
        "--size", type=float, default=None, help=f"largest extent (m) for a user mesh (default {DEFAULT_MESH_SIZE})"
    )
    p.add_argument("--scale", type=float, default=None, help="uniform scale for a user mesh")
    p.add_argument("--config", default=None, help="StationConfig YAML file")


def cmd_view(args) -> int:
    """Shows the station in Meshcat, or writes a standalone HTML replay and exits."""
    from drake_tactile.station import make_station, reset_episode
    from drake_tactile.viz import record_scripted_exploration, start_meshcat

    config = _station_config(args)
    if args.html:
        path = record_scripted_exploration(config, args.html, n=2)
        print(f"wrote {path}")
        return 0
    try:
        meshcat = start_meshcat(args.port)
    except RuntimeError as e:  # Drake: "Meshcat failed to open a websocket port."
        if args.port is None:
            raise
        raise InputError(
            f"--port {args.port}: Meshcat could not listen on it ({e}); it is probably in use: "
            "give another port in 1024..65535, or leave --port out to let Drake pick a free one"
        ) from None
    station = make_station(config, meshcat)
    context = station.CreateDefaultContext()
    reset_episode(station, context, config.object)
    station.ForcedPublish(context)
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    if args.duration is None:
        print("Press Ctrl+C to stop.", flush=True)
    try:
        end = float("inf") if args.duration is None else time.monotonic() + args.duration
        while time.monotonic() < end:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    return 0


def cmd_demo(args) -> int:
    """A trained policy (default: the committed SDP) explores an object; writes a
    Meshcat HTML replay. ``--scripted`` runs the scripted poke grid instead."""

    from drake_tactile.demo import run_policy_demo, trained_station

    # A policy runs in the station it was trained in unless --config gives another.
    config = _station_config(args, None if args.scripted else trained_station(args.policy))
    if args.scripted:
        from drake_tactile.viz import record_layered_exploration

        if args.encoder is not None:
            raise InputError(f"--encoder {args.encoder!r} is for a policy demo; the scripted grid has no policy")

        path = record_layered_exploration(config, args.html, n=args.grid)
        print(f"wrote {path} (open it in a browser)")
        return 0
    summary = run_policy_demo(
        args.html,
        config.object,
        args.policy,
        args.steps,
        base_config=config,
        seed=None if args.mean_action else args.seed,
        encoder=args.encoder,
    )
    from drake_tactile.demo import format_summary

    print(format_summary(summary))
    return 0


def _parse_object_weights(text: str) -> list[float]:
    """ "box=1,cone=3" -> weights in TRAINING_OBJECTS order (unnamed objects weigh 1)."""
    from drake_tactile.objects import TRAINING_OBJECTS

    weights = dict.fromkeys(TRAINING_OBJECTS, 1.0)
    for item in text.split(","):
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or name not in weights:
            raise ValueError(
                f"--object-weights: bad item {item!r}; give NAME=WEIGHT with NAME in {', '.join(TRAINING_OBJECTS)}"
            )
        try:
            weights[name] = float(value)
        except ValueError:
            raise ValueError(f"--object-weights: weight {value!r} of {name} is not a number") from None
    return list(weights.values())


def cmd_train_policy(args) -> int:
    """Trains (or resumes) one SAC exploration policy."""
    import dataclasses

    from drake_tactile.rl.train import TrainConfig, TrainingInterrupted, train_policy
    from drake_tactile.shapes.corpus import is_objects_spec

    cfg = load_config(args.config, TrainConfig) if args.config else TrainConfig()
    # A flag overrides the config only when it is given (every default is None).
    fields = {
        "algo": "algo",
        "gradient_steps": "gradient_steps",
        "object": "object",
        "seed": "seed",
        "steps": "total_steps",
        "n_envs": "n_envs",
        "contact_reward": "contact_reward",
        "init_from": "init_from",
        "objects": "objects",
        "size": "mesh_size",
        "name": "policy_name",
    }
    changes = {field: getattr(args, flag) for flag, field in fields.items() if getattr(args, flag) is not None}
    if args.objects and not is_objects_spec(args.objects):
        import os

        changes["objects"] = os.path.normpath(args.objects)  # my_meshes/ and my_meshes are one run
    if args.variant is not None:
        changes["variant"] = args.variant
        if args.variant != "single" and args.object is None:
            changes["object"] = None  # e.g. --config configs/train/box.yaml --variant dr
    if args.steps is not None and len(cfg.stages) > 1 and args.steps <= cfg.stages[-2].total_steps:
        raise InputError(
            f"--steps {args.steps} must be above {cfg.stages[-2].total_steps}, where the config's stage before "
            f"its last ends (stages end at {[st.total_steps for st in cfg.stages]}); for a short run leave out "
            "--config (e.g. --variant dr --steps 500)"
        )
    if args.steps is not None and cfg.stages:  # the run's total is where its last stage ends
        changes["stages"] = cfg.stages[:-1] + [dataclasses.replace(cfg.stages[-1], total_steps=args.steps)]
    if args.object_weights is not None:
        changes["object_weights"] = _parse_object_weights(args.object_weights)
    cfg = dataclasses.replace(cfg, **changes).validate()
    if args.print_config:
        from drake_tactile.config import dump_config

        print(dump_config(cfg), end="")
        return 0
    out = args.out or f"runs/{cfg.name}"
    try:
        policy = train_policy(cfg, out, resume=not args.no_resume)
    except TrainingInterrupted as e:
        print(f"drake-tactile train-policy: {e}", file=sys.stderr)
        return 128 + signal.Signals[e.signal_name].value  # the shell's code for death by that signal
    print(f"wrote {policy}")
    return 0


def cmd_export_checkpoint(args) -> int:
    """Writes a run's checkpoint as a policy directory (actor and critics)."""
    from drake_tactile.rl.train import export_checkpoint

    policy = export_checkpoint(args.run, args.out, steps=args.steps, name=args.name, with_history=args.with_history)
    print(f"wrote {policy}")
    return 0


def cmd_evaluate(args) -> int:
    """Runs the Table III analogue and writes CSV, Markdown and a heatmap."""
    import json
    import shutil
    from pathlib import Path

    from drake_tactile.objects import check_mesh_size
    from drake_tactile.rl import evaluate as ev

    try:
        check_mesh_size(args.size)
    except ValueError as e:
        raise ValueError(f"--size: {e}") from None
    objects = ev.resolve_objects(args.objects, args.size)  # once: meshes loaded, corpus shapes made
    with_meshes = any(o.row.startswith(ev.mesh_row("")) for o in objects)
    settings = ev.evaluation_settings(
        args.trials, args.seed, args.episode_steps, args.stochastic, args.size if with_meshes else None
    )
    done = Path(args.out) / "results.json"
    if done.is_file() and not (args.update or args.overwrite):
        raise FileExistsError(
            f"{done} already holds an evaluation; pass --update to merge these policies' columns into it, "
            "--overwrite to replace it, or another --out"
        )
    old = ev.load_results_for_update(args.out, objects, args.trials, args.size, settings) if args.update else {}
    # Settings are recorded only for columns that were all checked against them.
    record_settings = not old or (Path(args.out) / ev.SETTINGS_FILE).is_file()
    parts = Path(args.out) / "parts"  # finished cells, kept until the table is written
    if args.no_resume and parts.is_dir():
        shutil.rmtree(parts)
    elif parts.is_dir():
        print(f"resuming: reusing the finished cells in {parts} that match these settings", file=sys.stderr)
    results = ev.evaluate(
        args.policies,
        objects,
        args.trials,
        args.seed,
        args.episode_steps,
        args.policies_dir,
        workers=args.workers,
        stochastic=args.stochastic,
        parts_dir=parts,
        size=args.size,
    )
    if old:
        results = ev.merge_results(old, results)
    belief = None  # before the table: a stopped plot leaves the cells to resume from, not a written table
    if "sdp" in args.policies and args.belief_plot and "box" in args.objects:
        belief = ev.belief_plot(
            "sdp",
            "box",
            args.seed,
            f"{args.out}/belief_box.png",
            args.episode_steps,
            args.policies_dir,
            stochastic=args.stochastic,
        )
    paths = ev.write_table3(results, args.out)
    if record_settings:
        paths["settings"] = ev.write_settings(args.out, settings)
    if belief is not None:
        paths["belief"] = belief
    shutil.rmtree(parts, ignore_errors=True)
    summary = ev.summarize(results)
    if args.json:
        means = {
            m: {o: {p: round(v[0], 3) for p, v in row.items()} for o, row in t.items()} for m, t in summary.items()
        }
        keys = ("information_gain", "contact_points", "coverage", "explored_cells")
        out = {k: means[k] for k in keys if k in means}  # results.json may lack coverage
        out["belief_top1"] = {o: row for o, row in means["belief_top1"].items() if row}
        print(json.dumps({**out, "trials": args.trials, "files": {k: str(v) for k, v in paths.items()}}))
    else:
        print(paths["md"].read_text())
        print("wrote " + ", ".join(str(p) for p in paths.values()))
    return 0


def _port(text: str) -> int:
    """argparse type of --port: a TCP port that Drake's Meshcat accepts."""
    try:
        port = int(text)
    except ValueError:
        port = None
    if port is None or not 1024 <= port <= 65535:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a port Meshcat can use: give an integer in 1024..65535 "
            "(or leave --port out to let Drake pick a free one)"
        )
    return port


def _count(text: str) -> int:
    """argparse type of a count that must be at least 1."""
    try:
        value = int(text)
    except ValueError:
        value = None
    if value is None or value < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: give an integer >= 1")
    return value


def build_parser() -> argparse.ArgumentParser:
    """The ``drake-tactile`` argument parser: one sub-command per task, each with its ``func``."""
    from drake_tactile.demo import DEMO_POLICY

    parser = argparse.ArgumentParser(prog="drake-tactile", description="Active tactile exploration in Drake.")
    sub = parser.add_subparsers(dest="command", required=True)

    view = sub.add_parser("view", help="show the station with an object in Meshcat")
    _add_station_args(view)
    view.add_argument("--html", default=None, help="write a standalone HTML replay of a short scripted motion")
    view.add_argument("--port", type=_port, default=None, help="Meshcat port (default: Drake picks 7000+)")
    view.add_argument("--duration", type=float, default=None, help="seconds to serve (default: until Ctrl+C)")
    view.set_defaults(func=cmd_view)

    demo = sub.add_parser("demo", help="explore an object and write a Meshcat HTML replay")
    _add_station_args(demo)
    demo.add_argument(
        "--html", default="out/demo.html", help="output HTML file, the per-step CSV beside it (default out/demo.html)"
    )
    demo.add_argument("--grid", type=_count, default=3, help="touches per side of the scripted poke grid")
    demo.add_argument("--scripted", action="store_true", help="scripted poke grid instead of a trained policy")
    demo.add_argument(
        "--policy", default=None, help=f"policy directory, or a name under models/policies (default {DEMO_POLICY})"
    )
    demo.add_argument(
        "--steps",
        type=_count,
        default=EPISODE_STEPS,
        help=f"action steps of the policy episode (default {EPISODE_STEPS})",
    )
    demo.add_argument("--seed", type=int, default=0, help="seed of the policy's sampled actions")
    demo.add_argument("--mean-action", action="store_true", help="take the policy's mean action instead of sampling")
    demo.add_argument(
        "--encoder",
        default=None,
        help="encoder weights of the belief and predicted shape for a policy without a shape input "
        "(default models/encoder/general_pointnet_4x; a shape policy uses its own)",
    )
    demo.set_defaults(func=cmd_demo)

    train = sub.add_parser("train-policy", help="train an exploration policy with SAC (resumes by default)")
    train.add_argument(
        "--variant",
        choices=("sdp", "dr", "single"),
        default=None,
        help="policy variant (default: the config's; without --config sdp)",
    )
    train.add_argument("--object", default=None, help="the object of a single-object policy")
    train.add_argument(
        "--objects",
        default=None,
        metavar="SPEC_OR_PATH",
        help="sdp and dr: draw each episode's object from a corpus spec (corpus:train), a folder of mesh "
        "files (its train/ sub-folder if it has one) or a mesh file (default: the config's; without "
        "--config the five training objects)",
    )
    train.add_argument(
        "--size",
        type=float,
        default=None,
        help="largest extent in m that the mesh files of --objects are fitted to (default: the config's; "
        f"without --config {DEFAULT_MESH_SIZE})",
    )
    train.add_argument(
        "--algo",
        default=None,
        help="learner: sac (the paper's; default: the config's, without --config sac) or crossq (sb3-contrib's CrossQ)",
    )
    train.add_argument(
        "--gradient-steps",
        type=int,
        default=None,
        metavar="N",
        help="gradient steps per env step, the update-to-data ratio (default: the config's; without --config 1)",
    )
    train.add_argument(
        "--steps",
        type=int,
        default=None,
        help="total env steps (default: the config's; of a staged config: where its last stage ends)",
    )
    train.add_argument(
        "--seed", type=int, default=None, help="training seed (default: the config's; without --config 0)"
    )
    train.add_argument("--n-envs", type=int, default=None, help="parallel envs (SubprocVecEnv)")
    train.add_argument(
        "--contact-reward",
        type=float,
        default=None,
        help="extra reward in nats per new contact point (default: the config's, 0 = Eq. 7 alone)",
    )
    train.add_argument(
        "--object-weights",
        default=None,
        metavar="NAME=W,...",
        help="draw weights of the training objects, e.g. cone=3 (others 1; default uniform)",
    )
    train.add_argument(
        "--init-from",
        default=None,
        metavar="DIR",
        help="warm start from a run directory's newest checkpoint (model and replay buffer) or "
        "from a policy directory with its training_state.safetensors (empty replay buffer)",
    )
    train.add_argument(
        "--config",
        default=None,
        help="TrainConfig YAML file, e.g. configs/train/sdp.yaml (the committed SDP's recipe); "
        "the flags given override it",
    )
    train.add_argument(
        "--name",
        default=None,
        help="the trained policy's name, its column in evaluations (default: the config's, without the variant)",
    )
    train.add_argument("--print-config", action="store_true", help="print the resolved config (YAML) and exit")
    train.add_argument("--out", default=None, help="run directory (default runs/NAME)")
    train.add_argument("--no-resume", action="store_true", help="start over even if checkpoints exist")
    train.set_defaults(func=cmd_train_policy)

    export = sub.add_parser(
        "export-checkpoint", help="write a run's checkpoint as a policy directory, to evaluate it or go on from it"
    )
    export.add_argument("run", help="run directory (holds config.yaml and checkpoints/)")
    export.add_argument("out", help="policy directory to write")
    export.add_argument("--steps", type=int, default=None, help="the checkpoint's step count (default: the newest)")
    export.add_argument("--name", default=None, help="the policy's name in evaluations (default NAME@STEPS)")
    export.add_argument(
        "--with-history",
        action="store_true",
        help="also copy config.yaml, timing.json and episodes.csv (up to the checkpoint), "
        "so that a run continued with --init-from OUT keeps its learning curve",
    )
    export.set_defaults(func=cmd_export_checkpoint)

    from drake_tactile.objects import LIBRARY_OBJECTS
    from drake_tactile.rl.evaluate import POLICY_NAMES

    ev = sub.add_parser("evaluate", help="the Table III analogue: policies x objects")
    ev.add_argument(
        "--policies",
        nargs="+",
        default=list(POLICY_NAMES),
        help="policy names under --policies-dir, policy directories, or 'random'",
    )
    ev.add_argument(
        "--objects",
        nargs="+",
        default=list(LIBRARY_OBJECTS),
        help="library objects, mesh files (OBJ, STL, PLY, OFF), folders of them, or a corpus spec "
        "corpus:SPLIT[:N] (e.g. corpus:test:50); see docs/own_objects.md",
    )
    ev.add_argument(
        "--size",
        type=float,
        default=DEFAULT_MESH_SIZE,
        help=f"largest extent (m) mesh files are fitted to (default {DEFAULT_MESH_SIZE}); "
        "library objects and corpus shapes keep their own sizes",
    )
    ev.add_argument("--trials", type=_count, default=10, help="episodes per (policy, object) cell (default 10)")
    ev.add_argument("--seed", type=int, default=0, help="trial k of every cell is seeded with SEED + k (default 0)")
    ev.add_argument(
        "--workers",
        type=_count,
        default=1,
        help="processes to spread the (policy, object) pairs over (the results do not depend on it)",
    )
    ev.add_argument(
        "--stochastic",
        action="store_true",
        help="trained policies sample their actions (seeded per trial) instead of the mean action",
    )
    ev.add_argument(
        "--episode-steps",
        type=_count,
        default=EPISODE_STEPS,
        help=f"action steps per episode (default {EPISODE_STEPS})",
    )
    ev.add_argument("--policies-dir", default=None, help="folder of policy directories (default models/policies)")
    ev.add_argument("--out", default="out/evaluation", help="output directory (default out/evaluation)")
    ev.add_argument(
        "--no-belief-plot",
        dest="belief_plot",
        action="store_false",
        help="skip the Fig. 11 belief plot (an SDP episode on the box)",
    )
    existing = ev.add_mutually_exclusive_group()
    existing.add_argument(
        "--update",
        action="store_true",
        help="merge into the results.json in --out: these policies' columns are replaced, "
        "the others kept (same objects, --trials, --seed, --episode-steps, --stochastic and --size required)",
    )
    existing.add_argument(
        "--overwrite",
        action="store_true",
        help="replace the results already in --out (without it, an --out holding results is refused)",
    )
    ev.add_argument(
        "--no-resume",
        action="store_true",
        help="run every (policy, object) cell again, even those a stopped evaluation saved in OUT/parts",
    )
    ev.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    ev.set_defaults(func=cmd_evaluate)

    from drake_tactile.shape import commands as shape_commands

    shape_commands.register(sub)
    from drake_tactile import reproduce

    reproduce.register(sub)
    from drake_tactile import sweep
    from drake_tactile.rl import checkpoint_selection, seed_stats

    sweep.register(sub)
    seed_stats.register(sub)
    checkpoint_selection.register(sub)
    from drake_tactile.shapes import commands as corpus_commands

    corpus_commands.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """The ``drake-tactile`` entry point; returns the exit status (2 for bad input, named on stderr)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (InputError, ConfigError, ValueError, FileNotFoundError, FileExistsError) as e:  # bad input: no traceback
        print(f"drake-tactile {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(
            f"drake-tactile {args.command}: interrupted; what was saved is kept "
            "(train-policy, evaluate and reproduce go on from it when run again)",
            file=sys.stderr,
        )
        return 130


if __name__ == "__main__":
    sys.exit(main())
