"""Sweeps on Ray: variants x training seeds x evaluation objects.

``drake-tactile sweep CONFIG.yaml`` (a ``SweepConfig``) trains every (variant, seed) from
its recipe (a ``TrainConfig`` YAML with ``seed`` replaced) and evaluates each trained
policy on each object, every training run and every (policy, object) evaluation cell a
Ray task of one CPU (a training with ``n_envs`` envs: ``n_envs`` CPUs). Ray runs them on a
local instance started in-process (``num_cpus`` = the machine's cores) or on an existing
cluster (``address``). An evaluation cell waits for its policy's training only. Results go
to the sweep's folder ``OUT``:

* ``runs/seedN/VARIANT/``: each training run (``drake_tactile.rl.train.train_policy``: its
  checkpoints, ``episodes.csv``, ``policy/``; the task's output in ``train.log``);
* ``parts/seedN/VARIANT/``: each finished evaluation cell, one JSON file
  (``drake_tactile.rl.evaluate``'s part cache);
* ``seedN/``: that seed's Table III of the variants (``write_table3``);
* ``seed_stats.md``, ``seed_stats.json``, ``per_seed.png``: the seed-level statistics
  (``drake_tactile.rl.seed_stats``) of ``compare`` (default: the first two variants);
* ``tasks.json``: every task, its status, attempts and whether it computed anything.

Faults: a task whose worker process dies (killed, out of memory, a node lost) is retried
by Ray up to ``max_retries`` times; a retried training resumes from its last checkpoint
(every ``checkpoint_every`` steps, with the replay buffer), so what it loses is the steps
since then. An evaluation cell once written is never computed again. A sweep that was
stopped (Ctrl+C, a reboot), run again with the same command, goes on: finished trainings
and cells are not submitted, unfinished trainings resume. For several machines, ``OUT``
must be on a filesystem every node sees (e.g. NFS), and each node needs drake-tactile
installed. See ``docs/sweeps.md``.
"""

import argparse
import contextlib
import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional

from drake_tactile.config import EPISODE_STEPS, ConfigError, dump_config, load_config
from drake_tactile.objects import LIBRARY_OBJECTS


@dataclass
class CommittedPolicy:
    """A policy already trained for one seed of a variant, used instead of training it."""

    seed: int = 0
    """The training seed it stands for."""

    policy: str = ""
    """Its policy directory (``policy.json``), e.g. ``models/policies/sdp``."""


@dataclass
class SweepVariant:
    """One column of the sweep's tables: a training recipe."""

    name: str = ""
    """The variant's column name in the tables and its folder name, e.g. "sdp"."""

    recipe: str = ""
    """A TrainConfig YAML file (relative to the sweep config's folder, or to the working
    directory), or the name of a recipe in ``configs/train`` (e.g. "sdp")."""

    committed: list[CommittedPolicy] = field(default_factory=list)
    """Seeds of this variant that are already trained (their policies are evaluated,
    nothing is trained for them)."""


@dataclass
class SweepConfig:
    """A sweep: ``variants`` x ``seeds`` trained, each policy x ``objects`` evaluated."""

    variants: list[SweepVariant] = field(default_factory=list)
    """The recipes to train and compare."""

    seeds: list[int] = field(default_factory=lambda: [0, 1, 2])
    """Training seeds (each replaces the recipe's ``seed``)."""

    objects: list[str] = field(default_factory=lambda: list(LIBRARY_OBJECTS))
    """Evaluation rows (anything ``drake-tactile evaluate --objects`` takes); empty: train only."""

    trials: int = 10
    """Evaluation episodes per (policy, object) cell."""

    episode_steps: int = EPISODE_STEPS
    """Action steps per evaluation episode."""

    eval_seed: int = 0
    """Trial i of every cell is seeded ``eval_seed + i`` (the same noise for every policy)."""

    stochastic: bool = True
    """Evaluate with sampled actions (seeded per trial), as Table III; False: mean actions."""

    train_steps: Optional[int] = None
    """None: each recipe's own steps; else every recipe shrunk to this many
    (``drake_tactile.reproduce.quick_recipe``: a path check, not a policy)."""

    train_episode_steps: Optional[int] = None
    """With ``train_steps``: training episodes of at most this many steps."""

    compare: list[str] = field(default_factory=list)
    """[A, B]: the pair of the seed statistics' A − B (default: the first two variants)."""

    metric: str = "contact_points"
    """The metric of the seed statistics (one of ``drake_tactile.rl.evaluate.METRICS``)."""

    max_retries: int = 3
    """Ray's retries of a task whose worker died."""

    def validate(self) -> "SweepConfig":
        """Checks every field; raises ConfigError naming the bad value."""
        from drake_tactile.rl.evaluate import METRICS

        if not self.variants:
            raise ConfigError("variants is empty; give at least one {name, recipe}")
        names = [v.name for v in self.variants]
        for v in self.variants:
            if not v.name or not all(c.isalnum() or c in "_-." for c in v.name) or v.name.startswith("."):
                raise ConfigError(
                    f"variant name {v.name!r} must be a non-empty folder name of letters, digits, '_', '-' or '.'"
                )
            if not v.recipe and len(v.committed) < len(self.seeds):
                raise ConfigError(
                    f"variant {v.name!r} has no recipe; give a TrainConfig YAML or the name of one in configs/train"
                )
            for c in v.committed:
                if not (Path(c.policy) / "policy.json").is_file():
                    raise ConfigError(
                        f"variant {v.name!r}: committed seed {c.seed} policy {c.policy!r} has no policy.json"
                    )
        if len(set(names)) != len(names):
            raise ConfigError(f"variant names {names} must be unique")
        if not self.seeds or len(set(self.seeds)) != len(self.seeds):
            raise ConfigError(f"seeds = {self.seeds!r} must be a non-empty list of distinct integers")
        if any(int(s) != s or s < 0 for s in self.seeds):
            raise ConfigError(f"seeds = {self.seeds!r} must be integers >= 0")
        for name in ("trials", "episode_steps"):
            if int(getattr(self, name)) != getattr(self, name) or getattr(self, name) < 1:
                raise ConfigError(f"{name} = {getattr(self, name)!r} must be an integer >= 1")
        if self.train_steps is not None and (int(self.train_steps) != self.train_steps or self.train_steps < 4):
            raise ConfigError(f"train_steps = {self.train_steps!r} must be an integer >= 4 (or null: the recipes')")
        if self.train_episode_steps is not None and self.train_episode_steps < 1:
            raise ConfigError(f"train_episode_steps = {self.train_episode_steps!r} must be >= 1 (or null)")
        if self.compare and (len(self.compare) != 2 or any(c not in names for c in self.compare)):
            raise ConfigError(f"compare = {self.compare!r} must name two of the variants ({', '.join(names)})")
        if self.metric not in METRICS:
            raise ConfigError(f"metric {self.metric!r}; valid are {', '.join(METRICS)}")
        if int(self.max_retries) != self.max_retries or self.max_retries < 0:
            raise ConfigError(f"max_retries = {self.max_retries!r} must be an integer >= 0")
        return self

    def pair(self) -> "tuple[str, str] | tuple[None, None]":
        """The (A, B) of the seed statistics, or (None, None) with a single variant."""
        if self.compare:
            return self.compare[0], self.compare[1]
        return (self.variants[0].name, self.variants[1].name) if len(self.variants) > 1 else (None, None)


def load_sweep_config(path: "str | Path") -> SweepConfig:
    """A SweepConfig from YAML, with recipe and committed paths made relative to the
    working directory (they are given relative to the file's folder, or to it)."""
    path = Path(path)
    cfg = load_config(path, SweepConfig)
    for v in cfg.variants:
        if v.recipe and not Path(v.recipe).is_file() and (path.parent / v.recipe).is_file():
            v.recipe = str(path.parent / v.recipe)
        for c in v.committed:
            if not Path(c.policy).is_dir() and (path.parent / c.policy).is_dir():
                c.policy = str(path.parent / c.policy)
    return cfg.validate()


def train_config(sweep: SweepConfig, variant: SweepVariant, seed: int):
    """The TrainConfig of ``variant`` with ``seed`` (shrunk by ``train_steps``, if set)."""
    from drake_tactile.resources import configs_dir
    from drake_tactile.rl.train import TrainConfig

    path = Path(variant.recipe)
    if not path.is_file():
        path = configs_dir("train", f"{variant.recipe}.yaml")
        if not path.is_file():
            known = sorted(p.stem for p in configs_dir("train").glob("*.yaml"))
            raise ConfigError(
                f"variant {variant.name!r}: recipe {variant.recipe!r} is neither a file nor one of {', '.join(known)}"
            )
    cfg = dataclasses.replace(load_config(path, TrainConfig), seed=seed)
    for name in ("init_from", "encoder"):  # absolute, for tasks that run in another working directory
        value = getattr(cfg, name)
        if value and Path(value).exists():
            cfg = dataclasses.replace(cfg, **{name: str(Path(value).resolve())})
    if sweep.train_steps is not None:
        from drake_tactile.reproduce import quick_recipe

        cfg = quick_recipe(cfg, sweep.train_steps, sweep.train_episode_steps)
    return cfg.validate()


def finished_policy(cfg, run_dir: "str | Path") -> "Path | None":
    """The ``policy/`` of ``run_dir`` if it holds run ``cfg`` trained to its end, else None."""
    from drake_tactile.rl.train import TrainConfig

    run_dir = Path(run_dir)
    try:
        if load_config(run_dir / "config.yaml", TrainConfig) != cfg:
            return None
    except ConfigError:
        return None
    policy = run_dir / (f"stage{len(cfg.stages)}" if cfg.stages else "") / "policy"
    try:
        done = json.loads((policy / "policy.json").read_text()).get("total_steps", 0) >= cfg.total_steps
    except (OSError, ValueError):
        return None
    return policy if done else None


def _task_key(kind: str, variant: str, seed: int, row: str | None = None) -> str:
    return f"{kind} seed{seed} {variant}" + (f" {row}" if row is not None else "")


def _progress_actor():
    import ray

    @ray.remote(num_cpus=0)
    class Progress:
        """Which tasks started (and in which process), and which cells computed anything."""

        def __init__(self):
            self.started, self.computed = {}, set()

        def start(self, key: str, pid: int) -> None:
            self.started.setdefault(key, []).append(pid)

        def compute(self, key: str) -> None:
            self.computed.add(key)

        def snapshot(self) -> dict:
            return {"started": self.started, "computed": sorted(self.computed)}

    return Progress.remote()


def _train_task(cfg, run_dir: str, progress, key: str) -> str:
    """A Ray task: trains (or resumes) ``cfg`` in ``run_dir``; its output goes to
    ``run_dir/train.log``. Returns the policy directory."""

    from drake_tactile.rl.train import train_policy

    progress.start.remote(key, os.getpid())  # not waited for: a task blocked in ray.get lends its CPU to another
    Path(run_dir).mkdir(parents=True, exist_ok=True)
    with (
        open(Path(run_dir) / "train.log", "a") as log,
        contextlib.redirect_stdout(log),
        contextlib.redirect_stderr(log),
    ):
        policy = train_policy(cfg, run_dir)
    progress.compute.remote(key)
    return str(policy)


def _evaluate_task(policy_dir: str, obj, sweep: SweepConfig, parts_dir: str, progress, key: str) -> dict:
    """A Ray task: one (policy, object) cell, from the part cache if it is there."""
    import torch

    from drake_tactile.rl import evaluate as ev

    progress.start.remote(key, os.getpid())  # not waited for: a task blocked in ray.get lends its CPU to another
    torch.set_num_threads(1)
    cache = ev._PartCache(parts_dir, sweep.trials, sweep.eval_seed, sweep.episode_steps, sweep.stochastic)
    cached = cache.load(ev.resolve_policy(policy_dir, stochastic=sweep.stochastic), obj) is not None
    results = ev.evaluate(
        [policy_dir],
        [obj],
        sweep.trials,
        sweep.eval_seed,
        sweep.episode_steps,
        progress=False,
        stochastic=sweep.stochastic,
        parts_dir=parts_dir,
    )
    if not cached:
        progress.compute.remote(key)
    return results


def start_ray(address: str | None = None, num_cpus: int | None = None, log: Callable[[str], None] = print) -> bool:
    """Connects to the Ray cluster at ``address``, or starts a local one of ``num_cpus``
    CPUs (default: this machine's cores); nothing if Ray is already initialised.
    Returns whether it started or connected (so the caller shuts it down)."""
    import ray

    if ray.is_initialized():
        return False
    common = dict(log_to_driver=False, logging_level="warning")
    if address:
        context = ray.init(address=address, **common)
    else:
        if num_cpus is not None and num_cpus < 1:
            raise ValueError(f"num_cpus = {num_cpus!r} must be >= 1")
        # The tasks pass a few small dicts; Ray's default object store is 30% of memory.
        context = ray.init(num_cpus=num_cpus or os.cpu_count(), object_store_memory=200 * 1024**2, **common)
    resources = ray.cluster_resources()
    where = f"the cluster at {address}" if address else "a local Ray"
    log(f"Ray: {where}, {int(resources.get('CPU', 0))} CPUs")
    if context.dashboard_url:
        log(f"Ray dashboard: http://{context.dashboard_url}")
    else:
        log("Ray dashboard: not installed (pip install 'ray[default]' adds it)")
    return True


@dataclass
class SweepResult:
    """What ``run_sweep`` did and wrote."""

    tasks: dict
    """``tasks.json``: key -> {kind, status, attempts, computed, error}."""

    paths: dict
    """The files written: ``tasks``, ``seedN`` (each seed's table3.md), ``md``, ``json``, ``png``."""

    results: dict
    """Seed label ("seed N") -> that seed's ``evaluate`` results, columns named by variant."""


class SweepFailed(RuntimeError):
    """Some tasks failed (after Ray's retries); the rest are kept: run the sweep again."""


def run_sweep(
    sweep: SweepConfig,
    out: "str | Path",
    address: str | None = None,
    num_cpus: int | None = None,
    runs: "str | Path | None" = None,
    progress: bool = True,
    log: Callable[[str], None] = print,
    title: str = "Sweep: seed statistics",
) -> SweepResult:
    """Runs ``sweep`` on Ray (see the module's docstring) into ``out``; training runs go
    to ``runs/seedN/VARIANT`` (default ``out/runs``). Returns what it did; raises
    SweepFailed naming the failed tasks (the finished ones are kept) and ConfigError
    before starting anything for a bad recipe or object."""
    import ray
    from tqdm import tqdm

    from drake_tactile.rl import evaluate as ev
    from drake_tactile.rl.seed_stats import rename_columns, write_seed_stats

    sweep.validate()
    # Absolute paths: the tasks of a cluster's other nodes run in other working directories.
    out = Path(out).resolve()
    runs = Path(runs).resolve() if runs is not None else out / "runs"
    try:
        objects = ev.resolve_objects(sweep.objects)
    except (ValueError, FileNotFoundError) as e:
        raise ConfigError(f"sweep objects: {e}") from None
    # Every recipe is loaded and checked before Ray starts.
    policies, trainings = {}, {}
    for v in sweep.variants:
        committed = {c.seed: c.policy for c in v.committed}
        for seed in sweep.seeds:
            if seed in committed:
                policies[v.name, seed] = str(Path(committed[seed]).resolve())
                continue
            cfg = train_config(sweep, v, seed)
            run_dir = runs / f"seed{seed}" / v.name
            done = finished_policy(cfg, run_dir)
            if done is not None:
                policies[v.name, seed] = str(done)
            else:
                trainings[v.name, seed] = (cfg, run_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sweep.yaml").write_text(dump_config(sweep))
    tasks: dict[str, dict] = {}
    cells: dict[tuple, dict] = {}  # (variant, seed, row) -> results
    for (name, seed), policy in policies.items():
        tasks[_task_key("train", name, seed)] = {"kind": "train", "status": "skipped", "policy": policy}
    cache_of = {(v.name, s): str(out / "parts" / f"seed{s}" / v.name) for v in sweep.variants for s in sweep.seeds}
    todo_cells = []
    for v in sweep.variants:
        for seed in sweep.seeds:
            spec = None
            if (v.name, seed) in policies:
                spec = ev.resolve_policy(policies[v.name, seed], stochastic=sweep.stochastic)
                cache = ev._PartCache(
                    cache_of[v.name, seed], sweep.trials, sweep.eval_seed, sweep.episode_steps, sweep.stochastic
                )
            for obj in objects:
                key = _task_key("evaluate", v.name, seed, obj.row)
                part = cache.load(spec, obj) if spec is not None else None
                if part is not None:
                    cells[v.name, seed, obj.row] = part
                    tasks[key] = {"kind": "evaluate", "status": "skipped"}
                else:
                    todo_cells.append((v.name, seed, obj))
    total = len(tasks) + len(trainings) + len(todo_cells)
    if not trainings and not todo_cells:
        log(f"sweep: all {total} tasks were done before")
    else:
        started_ray = start_ray(address, num_cpus, log)
        try:
            _run_tasks(sweep, trainings, todo_cells, policies, cache_of, tasks, cells, total, progress, log, tqdm)
        finally:
            (out / "tasks.json").write_text(json.dumps(tasks, indent=1) + "\n")
            if started_ray:
                ray.shutdown()
    (out / "tasks.json").write_text(json.dumps(tasks, indent=1) + "\n")
    failed = {k: t for k, t in tasks.items() if t["status"] == "failed"}
    if failed:
        lines = "\n".join(f"  {k}: {t.get('error', '')}" for k, t in failed.items())
        raise SweepFailed(
            f"{len(failed)} of {total} tasks failed (the others are kept in {out}; run the same "
            f"command again to retry them):\n{lines}"
        )
    paths: dict = {"tasks": out / "tasks.json"}
    by_seed = {}
    if objects:
        for seed in sweep.seeds:
            parts = []
            for v in sweep.variants:
                for obj in objects:
                    part = cells[v.name, seed, obj.row]
                    column = next(iter(part["contact_points"][obj.row]))  # its policy.json name
                    parts.append(rename_columns(part, {column: v.name}))
            by_seed[f"seed {seed}"] = ev.merge_results(*parts)
            paths[f"seed{seed}"] = ev.write_table3(by_seed[f"seed {seed}"], out / f"seed{seed}")["md"]
        a, b = sweep.pair()
        intro = (
            f"{len(sweep.variants)} variants x {len(sweep.seeds)} seeds x {len(objects)} objects, "
            f"{sweep.trials} trials per cell ({'sampled' if sweep.stochastic else 'mean'} actions, "
            f"{sweep.episode_steps} steps); each seed's Table III in `seedN/`."
        )
        paths.update(write_seed_stats(by_seed, out, a, b, sweep.metric, title, intro))
    return SweepResult(tasks, paths, by_seed)


def _run_tasks(sweep, trainings, todo_cells, policies, cache_of, tasks, cells, total, progress, log, tqdm) -> None:
    """Submits the trainings and the cells (each cell after its training), and follows
    them to the end with a progress bar; fills ``tasks`` and ``cells``."""
    import ray

    actor = _progress_actor()
    train = ray.remote(_train_task)
    evaluate = ray.remote(_evaluate_task)
    pending: dict = {}  # ObjectRef -> (key, cell or None)
    train_refs = {}

    def submit_cell(name, seed, obj, policy) -> None:
        key = _task_key("evaluate", name, seed, obj.row)
        ref = evaluate.options(num_cpus=1, max_retries=sweep.max_retries, name=key).remote(
            policy, obj, sweep, cache_of[name, seed], actor, key
        )
        pending[ref] = (key, (name, seed, obj.row))
        tasks[key] = {"kind": "evaluate", "status": "pending"}

    # Ray starts tasks of equal resources roughly in submission order: the cells of policies
    # that exist come first, so their tables fill while the trainings run.
    for name, seed, obj in todo_cells:
        if (name, seed) in policies:
            submit_cell(name, seed, obj, policies[name, seed])
    for (name, seed), (cfg, run_dir) in trainings.items():
        key = _task_key("train", name, seed)
        ref = train.options(num_cpus=cfg.n_envs, max_retries=sweep.max_retries, name=key).remote(
            cfg, str(run_dir), actor, key
        )
        train_refs[name, seed] = ref
        pending[ref] = (key, None)
        tasks[key] = {"kind": "train", "status": "pending", "run_dir": str(run_dir)}
    for name, seed, obj in todo_cells:
        if (name, seed) not in policies:
            submit_cell(name, seed, obj, train_refs[name, seed])
    done_before = total - len(pending)
    bar = tqdm(total=total, initial=done_before, desc="sweep", unit="task", disable=not progress, dynamic_ncols=True)
    snapshot = {"started": {}, "computed": []}
    try:
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=len(pending), timeout=1.0)
            for ref in ready:
                key, cell = pending.pop(ref)
                try:
                    value = ray.get(ref)
                except Exception as e:  # the task's own error, or its worker died more than max_retries times
                    tasks[key].update(status="failed", error=str(e).strip().splitlines()[-1][:500])
                    log(f"sweep: {key} failed: {tasks[key]['error']}")
                else:
                    tasks[key]["status"] = "done"
                    if cell is None:
                        tasks[key]["policy"] = value
                    else:
                        cells[cell] = value
                bar.update()
            snapshot = ray.get(actor.snapshot.remote())
            running = sum(key in snapshot["started"] for key, _ in pending.values())
            failed = sum(t["status"] == "failed" for t in tasks.values())
            retried = sum(len(p) > 1 for p in snapshot["started"].values())
            bar.set_postfix(running=running, failed=failed, retried=retried, refresh=False)
            bar.refresh()
    except KeyboardInterrupt:
        # ray.cancel interrupts a training like Ctrl+C does: it stops with a checkpoint.
        for ref in pending:
            ray.cancel(ref)
        for key, _ in pending.values():
            tasks[key]["status"] = "stopped"
        log("\nsweep: stopping; the trainings save a checkpoint first (Ctrl+C again: stop at once)")
        ray.wait(list(pending), num_returns=len(pending), timeout=300)  # before ray.shutdown kills the workers
        log("sweep: stopped; run the same command again to go on (finished tasks are kept)")
        raise
    finally:
        bar.close()
        snapshot = ray.get(actor.snapshot.remote()) if ray.is_initialized() else snapshot
        for key, pids in snapshot["started"].items():
            if key in tasks:
                tasks[key]["attempts"] = len(pids)
                tasks[key]["computed"] = key in snapshot["computed"]


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the ``sweep`` subcommand to the CLI."""
    p = subparsers.add_parser(
        "sweep",
        help="train and evaluate variants x seeds x objects on Ray (local, or a cluster with --address)",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("config", help="SweepConfig YAML file (see docs/sweeps.md)")
    p.add_argument("--out", default=None, help="sweep folder (default out/sweeps/CONFIG_STEM)")
    p.add_argument("--runs", default=None, help="training runs folder (default OUT/runs)")
    add_ray_args(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)


def add_ray_args(p: argparse.ArgumentParser) -> None:
    """``--address`` and ``--num-cpus``, for every command that runs on Ray."""
    p.add_argument(
        "--address",
        default=None,
        help="an existing Ray cluster (e.g. auto, or HOST:6379); default: a local Ray started here",
    )
    p.add_argument(
        "--num-cpus",
        type=int,
        default=None,
        help="CPUs of the local Ray (default: this machine's cores); one task per CPU",
    )


def cmd_sweep(args: argparse.Namespace) -> int:
    """``sweep``: runs the sweep and lists what it wrote."""
    sweep = load_sweep_config(args.config)
    out = Path(args.out) if args.out else Path("out") / "sweeps" / Path(args.config).stem
    try:
        result = run_sweep(
            sweep,
            out,
            args.address,
            args.num_cpus,
            args.runs,
            progress=not args.no_progress,
            log=lambda s: print(s, flush=True),
        )
    except SweepFailed as e:
        print(f"drake-tactile sweep: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:  # stopped with checkpoints; the message says how to go on
        return 130
    counts = {}
    for t in result.tasks.values():
        counts[t["status"]] = counts.get(t["status"], 0) + 1
    print("sweep: " + ", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    print("wrote " + ", ".join(str(p) for p in result.paths.values()))
    return 0


def table3_seeds(
    out: "str | Path",
    budget,
    n_seeds: int,
    runs: "str | Path" = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
    address: str | None = None,
    num_cpus: int | None = None,
) -> dict:
    """``drake-tactile reproduce table3 --seeds N``: SDP and DR of training seeds 0 .. N-1
    by their committed recipes (``configs/train/{sdp,dr}.yaml``, ``seed`` replaced), each
    evaluated as Table III (``budget``: a ``reproduce.PolicyBudget``, sampled actions), as
    a sweep on Ray into ``out``, with the seed statistics of SDP − DR. The committed
    seeds (``reproduce.SEED_REPLICATES``: models/policies, models/seed1) are evaluated
    as they are unless ``retrain``; the others train into ``runs/seedN/{sdp,dr}``."""
    from drake_tactile.reproduce import SEED_REPLICATES, _record
    from drake_tactile.resources import models_dir

    if int(n_seeds) != n_seeds or n_seeds < 2:
        raise ValueError(f"--seeds {n_seeds!r} must be an integer >= 2: an interval over seeds needs two at least")
    if budget.trials < 2:
        raise ValueError(f"--seeds needs at least 2 trials per cell for Welch's test; the budget has {budget.trials}")
    variants = []
    for name in ("sdp", "dr"):
        committed = []
        for seed, folder in SEED_REPLICATES.items():
            policy = models_dir(folder, name)
            if not retrain and seed < n_seeds and (policy / "policy.json").is_file():
                committed.append(CommittedPolicy(seed, str(policy)))
        variants.append(SweepVariant(name, name, committed))
    sweep = SweepConfig(
        variants,
        seeds=list(range(n_seeds)),
        objects=list(budget.objects),
        trials=budget.trials,
        episode_steps=budget.episode_steps,
        stochastic=True,
        train_steps=budget.train_steps,
        train_episode_steps=budget.episode_steps if budget.train_steps is not None else None,
    )
    started = time.monotonic()
    result = run_sweep(
        sweep, out, address, num_cpus, runs=runs, log=log, title=f"Table III over {n_seeds} training seeds: SDP and DR"
    )
    policies = {key: task.get("policy") for key, task in result.tasks.items() if task["kind"] == "train"}
    return {
        **result.paths,
        "record": _record(
            Path(out),
            "table3",
            dataclasses.replace(budget, policies=("sdp", "dr")),
            started,
            seeds=n_seeds,
            policies=policies,
        ),
    }
