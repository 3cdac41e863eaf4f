"""Choosing a run's policy among its checkpoints by validation shapes.

A SAC run's last checkpoint need not be its best: a policy trained on the shape corpus
can fall apart in its last few thousand steps (docs/corpus_policies.md). ``select_checkpoint``
evaluates every ``every``-th checkpoint of a run (and its last) with sampled actions on
validation shapes (``corpus:val:N``: never the test shapes that judge the policy) and
keeps the one with the most contact points per episode, the issue's primary measure;
a tie goes to the later checkpoint. It writes, in ``out`` (default ``RUN/selection``):

* ``candidates/N/``: each checkpoint as a policy directory (``export_checkpoint``);
* ``validation.csv`` and ``validation.png``: mean contact points and coverage per checkpoint;
* ``best/``: the chosen policy directory, named ``name`` (default the run's policy name),
  with the two files above as ``checkpoint_validation.{csv,png}``, so that a committed
  policy keeps the evidence of its choice.

Evaluation cells are cached in ``out/parts``, so a stopped selection, run again, goes on.

    drake-tactile select-checkpoint runs/dr_gen --objects corpus:val:20 --every 10000 --workers 2
"""

import argparse
import csv
import json
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from drake_tactile.config import EPISODE_STEPS, ConfigError


@dataclass
class CheckpointSelection:
    """How a recipe chooses its policy among its run's checkpoints (``TrainConfig.selection``)."""

    objects: str = "corpus:val:20"
    """The validation shapes: a corpus spec, never the test split that judges the policy."""
    every: int = 10000
    """Steps between the checkpoints compared (the run's last is always one)."""
    trials: int = 1
    """Sampled-action episodes per shape."""

    def validate(self) -> "CheckpointSelection":
        """Checks every field; raises ConfigError naming the bad value."""
        from drake_tactile.shapes.corpus import parse_objects_spec

        try:
            split = parse_objects_spec(self.objects)[0]
        except ValueError as e:
            raise ConfigError(f"selection.objects must be a corpus spec such as 'corpus:val:20': {e}") from None
        if split == "test":
            raise ConfigError(
                f"selection.objects {self.objects!r}: the test split judges the policy; "
                "choose its checkpoint on 'corpus:val:N'"
            )
        for name in ("every", "trials"):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ConfigError(f"selection.{name} = {value!r} must be an integer >= 1")
        return self


def select_checkpoint(
    run_dir: str | Path,
    objects: str = "corpus:val:20",
    every: int = 10000,
    trials: int = 1,
    episode_steps: int = EPISODE_STEPS,
    workers: int = 1,
    out: str | Path | None = None,
    name: str | None = None,
    progress: bool = True,
) -> Path:
    """Evaluates the checkpoints of ``run_dir`` at multiples of ``every`` steps (or, where
    a multiple has none, the first checkpoint after it, less than the run's
    ``checkpoint_every`` later) and its last
    on ``objects`` (``trials`` sampled-action episodes each) and copies the one with the
    highest mean contact points to ``out/best``; returns that policy directory.

    Raises:
        ConfigError: ``objects`` not a corpus spec or the test split, ``every`` or
            ``trials`` below 1 (``CheckpointSelection.validate``).
        ValueError: a run without checkpoints.
        FileNotFoundError: ``run_dir`` is not a run directory.
    """
    from drake_tactile.config import load_config
    from drake_tactile.rl import evaluate as ev
    from drake_tactile.rl.train import TrainConfig, export_checkpoint, run_checkpoints

    CheckpointSelection(objects, every, trials).validate()
    run_dir = Path(run_dir)
    folder, checkpoints = run_checkpoints(run_dir)
    steps = sorted(checkpoints)
    if not steps:
        raise ValueError(f"{run_dir} has no checkpoint (checkpoints/sac_*_steps.zip)")
    # Each multiple's own checkpoint, or the first less than one checkpoint interval after
    # it where a run resumed from a stop between checkpoints saved off the multiples (as
    # runs before the aligned saves did). A checkpoint a whole interval after a multiple is
    # the next one's: the multiple was the run's start (a warm start), not a candidate.
    window = min(every, load_config(folder / "config.yaml", TrainConfig).checkpoint_every)
    multiples = range(max(every, steps[0] // every * every), steps[-1] + 1, every)
    firsts = (next((s for s in steps if m <= s < m + window), None) for m in multiples)
    chosen = sorted({s for s in firsts if s is not None} | {steps[-1]})
    out = Path(out) if out is not None else run_dir / "selection"
    final = ev.resolve_policy(str(run_dir / "policy")).name if (run_dir / "policy").is_dir() else run_dir.name
    name = name or final
    candidates = {}
    for n in chosen:
        directory = out / "candidates" / str(n)
        exported = directory / "policy.json"
        if not exported.is_file() or json.loads(exported.read_text()).get("name") != f"{name}@{n}":
            shutil.rmtree(directory, ignore_errors=True)
            export_checkpoint(run_dir, directory, steps=n, name=f"{name}@{n}")
        candidates[n] = directory
    results = ev.evaluate(
        [str(d) for d in candidates.values()],
        [objects],
        trials,
        0,
        episode_steps,
        progress=progress,
        workers=workers,
        stochastic=True,
        parts_dir=out / "parts",
    )
    rows = []
    for n in chosen:
        column = f"{name}@{n}"
        points = [np.mean(cells[column]) for cells in results["contact_points"].values()]
        coverage = [np.mean(cells[column]) for cells in results["coverage"].values()]
        rows.append({"steps": n, "contact_points": float(np.mean(points)), "coverage": float(np.mean(coverage))})
    best = max(rows, key=lambda r: (r["contact_points"], r["steps"]))
    with (out / "validation.csv").open("w", newline="") as f:
        writer = csv.DictWriter(f, ["steps", "contact_points", "coverage", "chosen"])
        writer.writeheader()
        writer.writerows({**r, "chosen": r is best} for r in rows)
    _plot(rows, best, objects, out / "validation.png")
    target = out / "best"
    shutil.rmtree(target, ignore_errors=True)
    export_checkpoint(run_dir, target, steps=best["steps"], name=name, with_history=True)
    for evidence in ("validation.csv", "validation.png"):  # the choice travels with the policy
        shutil.copyfile(out / evidence, target / f"checkpoint_{evidence}")
    return target


def _plot(rows: list[dict], best: dict, objects: str, path: Path) -> None:
    from drake_tactile.figures import save_figure, subplots

    fig, axes = subplots(1, 2, figsize=(9, 3.4))
    steps = [r["steps"] for r in rows]
    for ax, key, label in zip(axes, ("contact_points", "coverage"), ("contact points", "coverage")):
        ax.plot(steps, [r[key] for r in rows], "o-")
        ax.plot([best["steps"]], [best[key]], "r*", ms=14, label=f"chosen: {best['steps']} steps")
        ax.set_xlabel("env steps of the checkpoint")
        ax.set_ylabel(f"mean {label} per episode")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"Checkpoints on {objects} (sampled actions)")
    save_figure(fig, path, dpi=100)


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the ``select-checkpoint`` subcommand to the CLI."""
    p = subparsers.add_parser(
        "select-checkpoint",
        help="choose a run's policy among its checkpoints by contact points on validation shapes",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("run", help="run directory (config.yaml, checkpoints/)")
    p.add_argument("--objects", default="corpus:val:20", help="validation shapes (default corpus:val:20)")
    p.add_argument("--every", type=int, default=10000, help="steps between compared checkpoints (default 10000)")
    p.add_argument("--trials", type=int, default=1, help="sampled-action episodes per shape (default 1)")
    p.add_argument(
        "--episode-steps", type=int, default=EPISODE_STEPS, help=f"action steps per episode (default {EPISODE_STEPS})"
    )
    p.add_argument("--workers", type=int, default=1, help="evaluation processes (default 1)")
    p.add_argument("--out", default=None, help="output folder (default RUN/selection)")
    p.add_argument("--name", default=None, help="the chosen policy's name (default the run's)")
    p.set_defaults(func=cmd_select_checkpoint)


def cmd_select_checkpoint(args: argparse.Namespace) -> int:
    """``select-checkpoint``: prints the validation table and the chosen policy."""
    best = select_checkpoint(
        args.run, args.objects, args.every, args.trials, args.episode_steps, args.workers, args.out, args.name
    )
    print((best.parent / "validation.csv").read_text())
    print(f"chose {best}")
    return 0
