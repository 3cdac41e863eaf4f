"""``drake-tactile reproduce ARTEFACT``: the report's tables and figures from the committed configs.

Each artefact (``ARTEFACTS``) trains what it needs and is missing, from the recipes in
``configs/`` (resumable: rerun the same command to go on), evaluates, and writes its
tables and figures, with a ``reproduce.json`` of the settings and the wall time, to
``docs/results/<artefact>/`` (what ``docs/REPORT.md`` shows) or to ``out``:

* ``encoder-tables``: the Table I/II, Fig. 7 and Fig. 8 analogues
  (``drake_tactile.shape.experiments``) and their Markdown, ``tables.md``;
* ``table3``: the Table III analogue (``drake_tactile.rl.evaluate``) of the committed
  policies in ``models/policies`` (a policy missing there, or all with ``retrain``, is
  trained from ``configs/train/NAME.yaml`` into ``runs/NAME``), with sampled actions over
  10 trials, and with the mean actions in ``deterministic/``; with ``--seeds N`` instead,
  SDP and DR over training seeds 0..N-1 as a sweep on Ray with seed-level statistics
  (``drake_tactile.sweep.table3_seeds``, ``docs/sweeps.md``) in ``docs/results/table3-seeds``;
* ``table3-60k``: the cheaper 60,000-step recipe of SDP and DR beside the committed ones,
  and its adoption rule (``CHEAPER_TABLE3``, ``docs/learner.md``);
* ``encoder-recognition``: the station encoder's belief over the Hopfield beta and from
  touches (``drake_tactile.shape.recognition``);
* ``general-encoder``, ``general-encoder-long``, ``general-encoder-pointnet``,
  ``general-encoder-pointnet-cd1``, ``general-encoder-pointnet-2x`` and
  ``general-encoder-pointnet-4x``
  (``GENERAL_ENCODERS``): an encoder trained on the shape
  corpus, on unseen corpus shapes,
  against the point-set baselines at equal CPU time, and its completion memory's ablation;
* ``fig11``: the Fig. 11 analogue, SDP's belief over one episode on the box;
* ``seeds``: SDP − DR per training seed (``models/policies`` and ``models/seed1``);
* ``corpus-policies`` (recipe 1), ``corpus-policies-warm`` (recipe 2, from the committed DR),
  ``corpus-policies-touch`` (recipe 3, recipe 2 with a reward weighted towards touching),
  ``corpus-policies-scaled`` (recipe 4, recipe 3 with the shape codes scaled) and
  ``corpus-policies-long`` (recipe 5, recipe 4 with the longer-trained encoder;
  ``CORPUS_RECIPES``): sdp_gen and dr_gen, trained on the shape corpus, on
  unseen corpus shapes and the library objects, and the generalisation rule's verdict per
  training seed (``models/policies`` and ``models/seed1``; ``--seed N`` for one).

``quick`` runs a small version of each (``QUICK``: few objects, trials and steps; any
training a few hundred steps, into ``OUT/runs``) that checks the whole path in minutes;
its numbers mean nothing. See ``docs/reproduce.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import platform
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from drake_tactile.config import EPISODE_STEPS
from drake_tactile.objects import LIBRARY_OBJECTS
from drake_tactile.resources import configs_dir, models_dir

ROOT = Path(__file__).resolve().parent.parent
"""The checkout (the git commit recorded with each artefact, the report's folders)."""
RESULTS = ROOT / "docs" / "results"
"""Where the report's artefacts live: ``RESULTS / <artefact>``."""
QUICK_RESULTS = Path("out") / "quick"
"""Where ``--quick`` writes without ``--out``: never over the report's committed results."""


@dataclass(frozen=True)
class PolicyBudget:
    """How much of the Table III / Fig. 11 analogues to run."""

    policies: tuple[str, ...] = ("box", "ball", "cylinder", "bell", "cone", "dr", "random", "sdp")
    """Table III's columns: policy names (committed under models/policies, or "random")."""
    objects: tuple[str, ...] = LIBRARY_OBJECTS
    """Table III's rows."""
    trials: int = 10
    """Episodes per (policy, object), with sampled actions seeded per trial."""
    episode_steps: int = EPISODE_STEPS
    """Action steps per evaluation episode (the paper's 120 s)."""
    deterministic: bool = True
    """Also the table of the mean actions (one trial: policy and simulation are deterministic)."""
    train_steps: int | None = None
    """None: a policy that must be trained gets its recipe's steps; else this many (``quick_recipe``)."""
    workers: int = 1
    """Processes the evaluation is spread over (the results do not depend on it)."""
    corpus_objects: str = "corpus:test:50"
    """``corpus-policies``: the unseen corpus shapes sdp_gen and dr_gen are judged on."""
    corpus_trials: int = 3
    """``corpus-policies``: sampled-action trials per corpus shape."""
    library_trials: int = 5
    """``corpus-policies``: sampled-action trials per library object (the noise test needs >= 2)."""


@dataclass(frozen=True)
class EncoderBudget:
    """How much of the encoder experiments to run."""

    table_budgets_s: tuple[float, ...] = (60.0, 300.0)
    """Training wall time per model of each decoder table (Table I/II analogue)."""
    train_per_family: int = 10
    """Training instances per procedural shape family."""
    test_per_family: int = 3
    """Unseen test instances per family."""
    fig7_trials: int = 20
    """Partial clouds per object, kind and fraction in the Fig. 7 analogue."""
    fig8_steps: int = 1800
    """Training steps of each encoder in the Fig. 8 analogue."""
    fig8_pair_steps: int | None = 600
    """Steps of the per-object models of Fig. 8 (None: skip them)."""
    encoder_steps: int | None = None
    """None: an encoder that must be trained gets its recipe's steps; else this many."""
    general_test: str = "corpus:test:100"
    """The unseen corpus shapes of the general encoder's table."""
    general_budget_s: float | None = None
    """CPU seconds of each baseline in the general encoder's table (None: the encoder's own)."""
    general_corpus: dict | None = None
    """None: the general encoder's recipe as it is; else fields that replace its corpus
    (``train_corpus``, ``val_corpus``, ``completion_patterns``) for a small check."""
    beta_sweep_trials: int = 40
    """``encoder-recognition``: 1/8 clouds per object and kind at each Hopfield beta."""
    touch_trials: int = 20
    """``encoder-recognition``: contact-like clouds per object and touch count."""


@dataclass(frozen=True)
class Budget:
    """The settings of every artefact."""

    policy: PolicyBudget = PolicyBudget()
    encoder: EncoderBudget = EncoderBudget()


FULL = Budget()
"""The report's settings."""

QUICK = Budget(
    PolicyBudget(
        objects=("box", "cone"),
        trials=2,
        episode_steps=30,
        deterministic=False,
        train_steps=300,
        corpus_objects="corpus:test:2",
        corpus_trials=1,
        library_trials=2,
    ),
    EncoderBudget(
        table_budgets_s=(10.0,),
        train_per_family=2,
        test_per_family=1,
        fig7_trials=3,
        fig8_steps=40,
        fig8_pair_steps=None,
        encoder_steps=40,
        general_test="corpus:test:3",
        general_budget_s=2.0,
        general_corpus={"train_corpus": "corpus:train:12", "val_corpus": "corpus:val:2", "completion_patterns": 6},
        beta_sweep_trials=2,
        touch_trials=2,
    ),
)
"""``--quick``: a check of the whole path in minutes; its numbers mean nothing."""

EVALUATION_CELLS = "evaluation-cells"
"""The folder of ``runs`` where every artefact keeps its evaluation cells, one per policy,
object and trial settings (``_PartCache`` keys a cell by the policy's and the object's
hashes): a cell shared by two artefacts (the committed pair in ``table3`` and ``seeds``,
the reference DR of each corpus recipe) is run once, and after one policy changes a
rerun evaluates only its column."""

ENCODERS: tuple[str, ...] = ("station", "full_only")
"""The encoders of the Fig. 7 analogue: models/encoder/NAME, recipe configs/encoder/NAME.yaml."""

TOUCH_ENCODERS: dict[str, str] = {"station": "station", "station_contacts": "contacts"}
"""The encoders of the recognition-from-touches study (name -> recipe in configs/encoder):
the committed station encoder and the same recipe trained also on contact-like clouds
(not committed: trained into runs/encoder/station_contacts when missing)."""


def quick_recipe(cfg, total_steps: int, episode_steps: int | None = None):
    """A TrainConfig shrunk to ``total_steps`` (after a warm start's own steps): the same
    stages, their ends scaled in proportion, SAC's warm-up, checkpoint period and buffer
    cut to fit, episodes of at most ``episode_steps``, and a checkpoint selection among
    every checkpoint on one validation shape. For checking the training path, not for a
    policy."""
    from drake_tactile.rl.train import start_steps
    from drake_tactile.shapes.corpus import objects_spec, parse_objects_spec

    begin = start_steps(cfg)
    scale = total_steps / (cfg.total_steps - begin)
    stages, end = [], begin
    for i, stage in enumerate(cfg.stages):
        last = i == len(cfg.stages) - 1
        end = begin + total_steps if last else max(end + 1, begin + round((stage.total_steps - begin) * scale))
        stages.append(dataclasses.replace(stage, total_steps=end))
    selection = cfg.selection
    if selection is not None:
        split, _, corpus_seed = parse_objects_spec(selection.objects)
        selection = dataclasses.replace(selection, objects=objects_spec(split, 1, corpus_seed), every=1, trials=1)
    return dataclasses.replace(
        cfg,
        total_steps=begin + total_steps,
        stages=stages,
        selection=selection,
        learning_starts=min(cfg.learning_starts, max(1, total_steps // 4)),
        checkpoint_every=max(1, min(cfg.checkpoint_every, total_steps // 4)),
        buffer_size=min(cfg.buffer_size, total_steps),
        episode_steps=min(cfg.episode_steps, episode_steps or cfg.episode_steps),
    ).validate()


def train_recipe(
    name: str,
    runs: str | Path,
    total_steps: int | None = None,
    episode_steps: int | None = None,
    seed: int | None = None,
) -> Path:
    """Trains (or resumes) the policy ``name`` from ``configs/train/NAME.yaml`` in
    ``runs/NAME``; returns its policy directory. ``total_steps``: ``quick_recipe``;
    ``seed``: instead of the recipe's (a seed replicate, named NAME_seedN)."""
    from drake_tactile.config import load_config
    from drake_tactile.rl.train import TrainConfig, train_policy

    path = configs_dir("train", f"{name}.yaml")
    if not path.is_file():
        known = sorted(p.stem for p in configs_dir("train").glob("*.yaml"))
        raise ValueError(f"no recipe for policy {name!r} ({path} missing); the recipes are {', '.join(known)}")
    cfg = load_config(path, TrainConfig)
    if seed is not None and seed != cfg.seed:
        cfg = dataclasses.replace(cfg, seed=seed, policy_name=f"{cfg.name}_seed{seed}")
    if total_steps is not None:
        cfg = quick_recipe(cfg, total_steps, episode_steps)
    return train_policy(cfg, Path(runs) / name)


def _policy_dirs(
    budget: PolicyBudget,
    runs: Path,
    retrain: bool,
    log: Callable[[str], None],
    folder: Path | None = None,
    seed: int | None = None,
) -> dict[str, str]:
    """The policy directory (or "random") of each of ``budget.policies``: the committed
    one in ``folder`` (default models/policies), or one trained now (with ``seed``
    instead of the recipe's, if given) if it is missing or ``retrain``."""
    dirs = {}
    for name in budget.policies:
        committed = (folder or models_dir("policies")) / name
        if name == "random":
            dirs[name] = name
        elif not retrain and (committed / "policy.json").is_file():
            dirs[name] = str(committed)
        else:
            seeded = "" if seed is None else f" with seed {seed}"
            log(f"training {name} from configs/train/{name}.yaml{seeded} into {runs / name}")
            dirs[name] = str(train_recipe(name, runs, budget.train_steps, budget.episode_steps, seed))
    return dirs


def _record(out: Path, artefact: str, settings, started: float, own: Path | None = None, **extra) -> Path:
    """``reproduce.json``: what made the artefact (settings, commit, machine, wall time).
    Changes under ``own`` (default ``out``: the files the artefact has just written) do not
    make the commit "uncommitted"."""
    own_dir = Path(own or out).resolve()
    skip = [] if own_dir == ROOT or not own_dir.is_relative_to(ROOT) else [own_dir.relative_to(ROOT)]
    try:
        commit = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True, timeout=10
        ).stdout.strip()
        changed = subprocess.run(
            [
                "git",
                "status",
                "--porcelain",
                "--untracked-files=no",
                "--",
                ".",
                *(f":(exclude,literal){d}" for d in skip),
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
        if commit and changed:
            commit += " with uncommitted changes"
    except (OSError, subprocess.SubprocessError):
        commit = ""

    def relative(value):
        # The checkout's own paths without the machine's prefix, so records compare across clones.
        if isinstance(value, dict):
            return {k: relative(v) for k, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [relative(v) for v in value]
        if isinstance(value, str) and value.startswith(f"{ROOT}/"):
            return value[len(str(ROOT)) + 1 :]
        return value

    extra = relative(extra)
    record = {
        "artefact": artefact,
        "commit": commit or None,
        "settings": dataclasses.asdict(settings),
        "wall_seconds": round(time.monotonic() - started, 1),
        "machine": {"python": platform.python_version(), "processor": platform.machine()},
        **extra,
    }
    path = out / "reproduce.json"
    path.write_text(json.dumps(record, indent=1) + "\n")
    return path


def _evaluate_table(
    dirs: dict[str, str],
    objects: "list[str] | tuple[str, ...]",
    trials: int,
    budget: PolicyBudget,
    directory: Path,
    cells: Path,
    stochastic: bool = True,
) -> tuple[dict, dict[str, Path]]:
    """Evaluates the policies ``dirs`` (name -> directory) on ``objects`` into a Table III in
    ``directory``, each finished cell kept in ``cells`` (``EVALUATION_CELLS``: keyed by the
    policy's and the object's hashes and the trial settings, so a stopped evaluation goes
    on and tables that share a cell run it once). Its columns are the names of ``dirs``
    (a policy.json name may carry the seed, e.g. sdp_seed1). Returns the results and the
    files written."""
    from drake_tactile.rl import evaluate as ev
    from drake_tactile.rl.seed_stats import rename_columns

    columns = {ev.resolve_policy(d).name: name for name, d in dirs.items()}
    if len(columns) != len(dirs):
        raise ValueError(f"the policies {dirs} share a policy.json name; each needs its own")
    results = ev.evaluate(
        list(dirs.values()),
        list(objects),
        trials,
        0,
        budget.episode_steps,
        workers=budget.workers,
        stochastic=stochastic,
        parts_dir=cells,
    )
    results = rename_columns(results, columns)
    written = ev.write_table3(results, directory)
    return results, written


def table3(
    out: str | Path,
    budget: PolicyBudget = FULL.policy,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """The Table III analogue in ``out`` (``table3.md``, ``table3.csv``, ``results.json``,
    ``table3_heatmap.png``; the mean-action table in ``out/deterministic``). Resumable:
    finished (policy, object) cells are kept in ``runs/evaluation-cells`` (``EVALUATION_CELLS``)."""

    started = time.monotonic()
    out = Path(out)
    dirs = _policy_dirs(budget, Path(runs), retrain, log)
    runs_list = [(out, budget.trials, True)] + ([(out / "deterministic", 1, False)] if budget.deterministic else [])
    paths = {}
    for directory, trials, stochastic in runs_list:
        log(
            f"evaluating {', '.join(budget.policies)} on {', '.join(budget.objects)}, {trials} trials "
            f"({'sampled' if stochastic else 'mean'} actions) into {directory}"
        )
        cells = Path(runs) / EVALUATION_CELLS
        _, written = _evaluate_table(dirs, budget.objects, trials, budget, directory, cells, stochastic)
        paths.update({f"{key}{'' if stochastic else '_deterministic'}": p for key, p in written.items()})
    paths["record"] = _record(out, "table3", budget, started, policies=dirs)
    return paths


def fig11(
    out: str | Path,
    budget: PolicyBudget = FULL.policy,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """The Fig. 11 analogue in ``out``: ``belief_box.png`` and ``.json``, the belief over
    the reference objects during one SDP episode on the box (sampled actions, seed 0)."""
    from drake_tactile.rl.evaluate import belief_plot

    started = time.monotonic()
    out = Path(out)
    sdp = _policy_dirs(dataclasses.replace(budget, policies=("sdp",)), Path(runs), retrain, log)["sdp"]
    png = belief_plot(sdp, "box", 0, out / "belief_box.png", budget.episode_steps, stochastic=True)
    return {"png": png, "json": png.with_suffix(".json"), "record": _record(out, "fig11", budget, started, policy=sdp)}


def _encoder_dirs(
    budget: EncoderBudget,
    runs: Path,
    retrain: bool,
    log: Callable[[str], None],
    names: dict[str, str] | None = None,
    artefact: str = "encoder-tables",
) -> list[Path]:
    """The weights folder of each encoder of ``names`` (NAME -> recipe in configs/encoder;
    default ``ENCODERS``, each its own recipe): the committed models/encoder/NAME, or one
    trained now from its recipe if it is missing or ``retrain`` (kept in ``runs/encoder/NAME``)."""
    import torch

    from drake_tactile.shape.config import EncoderConfig
    from drake_tactile.shape.train import train_encoder

    dirs = []
    for name, recipe in (names or {n: n for n in ENCODERS}).items():
        committed = models_dir("encoder", name)
        trained = runs / "encoder" / name
        if not retrain and (committed / "model.safetensors").is_file():
            dirs.append(committed)
            continue
        cfg = EncoderConfig.load(configs_dir("encoder", f"{recipe}.yaml"))
        if budget.encoder_steps is not None:
            cfg = EncoderConfig.from_dict({**cfg.to_dict(), "steps": budget.encoder_steps})
        saved = trained / "config.json"
        if not (saved.is_file() and json.loads(saved.read_text()).get("encoder_config", {}).get("steps") == cfg.steps):
            log(f"training encoder {name} from configs/encoder/{recipe}.yaml into {trained}")
            torch.set_num_threads(1)
            result = train_encoder(cfg, progress=False)
            result.model.meta["command"] = f"drake-tactile reproduce {artefact} (configs/encoder/{recipe}.yaml)"
            result.model.save_pretrained(trained)
            (trained / "history.json").write_text(json.dumps(result.history) + "\n")
        dirs.append(trained)
    return dirs


def encoder_tables(
    out: str | Path,
    budget: EncoderBudget = FULL.encoder,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """The encoder experiments in ``out``: ``table_<budget>s*`` (Table I/II analogue),
    ``fig7_*`` (with the committed station and full-clouds-only encoders), ``fig8*``, and
    all their tables in ``tables.md``."""
    import torch

    from drake_tactile.shape import experiments as ex

    started = time.monotonic()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    torch.set_num_threads(1)  # the protocol of every committed encoder number
    for budget_s in budget.table_budgets_s:
        log(f"decoder table: 4 models, {budget_s:g} s of training each")
        ex.decoder_table(out, budget_s, budget.train_per_family, budget.test_per_family, progress=False)
    weights = _encoder_dirs(budget, Path(runs), retrain, log)
    log(f"Fig. 7: {', '.join(str(w) for w in weights)}, {budget.fig7_trials} trials")
    ex.recognition_figure(out, weights, budget.fig7_trials, progress=False)
    log(f"Fig. 8: 3 encoders, {budget.fig8_steps} steps each")
    ex.encoder_comparison(out, budget.fig8_steps, pair_steps=budget.fig8_pair_steps, progress=False)
    md = out / "tables.md"
    md.write_text(
        "# Encoder tables\n\nWritten by `drake-tactile reproduce encoder-tables` (settings and wall time: "
        "`reproduce.json`).\n\n" + ex.markdown_tables(out)
    )
    return {"md": md, "record": _record(out, "encoder-tables", budget, started, encoders=[str(w) for w in weights])}


def encoder_recognition(
    out: str | Path,
    budget: EncoderBudget = FULL.encoder,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """How the station encoder's belief recognises the five training objects
    (``drake_tactile.shape.recognition``): over the Hopfield beta (``beta_sweep.{csv,png}``)
    and from touches, beside the encoder trained also on contact-like clouds
    (``contacts.{csv,png}``, ``TOUCH_ENCODERS``)."""
    import torch

    from drake_tactile.shape.recognition import beta_sweep, touch_recognition

    started = time.monotonic()
    out = Path(out)
    torch.set_num_threads(1)
    station, contacts = _encoder_dirs(budget, Path(runs), retrain, log, TOUCH_ENCODERS, "encoder-recognition")
    log(f"Hopfield beta sweep of {station}, {budget.beta_sweep_trials} clouds per object and kind")
    beta_csv = beta_sweep(station, out, budget.beta_sweep_trials)
    log(f"recognition from touches: {station}, {contacts}; {budget.touch_trials} clouds per object and count")
    touch_csv = touch_recognition([station, contacts], out, budget.touch_trials)
    record = _record(out, "encoder-recognition", budget, started, encoders=[str(station), str(contacts)])
    return {"beta_sweep": beta_csv, "contacts": touch_csv, "record": record}


@dataclass(frozen=True)
class GeneralEncoderRecipe:
    """The encoder of one general-encoder artefact: ``models/encoder/NAME``, recipe
    ``configs/encoder/NAME.yaml`` (docs/general_encoder.md)."""

    encoder: str
    baselines_of: str | None = None
    """An encoder whose table's baselines this one reuses: trained on the same data for that
    encoder's CPU seconds, so the two tables share their parts. None: the baselines get this
    encoder's own CPU seconds."""
    baseline_refinements: tuple[tuple[str, int, float], ...] = ()
    """(baseline, Adam steps, learning rate) triples: the table adds each baseline with its codes
    refined to the cloud (``corpus_table``'s ``baseline_refinements``), each setting the
    lowest of its refinement table on validation shapes (docs/general_encoder.md)."""

    def baselines_budget_s(self) -> float | None:
        """The baselines' CPU seconds that ``baselines_of`` fixes (its committed
        ``loop_cpu_seconds``), or None when the baselines take this encoder's own."""
        if self.baselines_of is None:
            return None
        shared = json.loads((models_dir("encoder", self.baselines_of) / "config.json").read_text())
        return float(shared["meta"]["loop_cpu_seconds"])


BASELINE_REFINEMENTS: tuple[tuple[str, int, float], ...] = (
    ("TopNet", 100, 0.01),
    ("PCN", 100, 0.01),
    ("FoldingNet", 100, 0.01),
)
"""Each baseline's code refinement (Adam steps, learning rate): the lowest of its
``drake-tactile encoder-refinement-table --model NAME`` on validation shapes."""


GENERAL_ENCODERS: dict[str, GeneralEncoderRecipe] = {
    "general-encoder": GeneralEncoderRecipe("general"),
    "general-encoder-long": GeneralEncoderRecipe("general_long"),
    "general-encoder-pointnet": GeneralEncoderRecipe(
        "general_pointnet",
        baselines_of="general_long",
        baseline_refinements=BASELINE_REFINEMENTS,
    ),
    "general-encoder-pointnet-cd1": GeneralEncoderRecipe("general_pointnet_cd1", baselines_of="general_long"),
    "general-encoder-pointnet-2x": GeneralEncoderRecipe(
        "general_pointnet_2x",
        baselines_of="general_long",
        baseline_refinements=BASELINE_REFINEMENTS,
    ),
    "general-encoder-pointnet-4x": GeneralEncoderRecipe(
        "general_pointnet_4x",
        baselines_of="general_long",
        baseline_refinements=BASELINE_REFINEMENTS,
    ),
}
"""Each general-encoder artefact and its encoder's recipe."""


def general_encoder(
    out: str | Path,
    budget: EncoderBudget = FULL.encoder,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
    artefact: str = "general-encoder",
) -> dict[str, Path]:
    """The general encoder of ``GENERAL_ENCODERS[artefact]`` (``models/encoder/NAME``,
    recipe ``configs/encoder/NAME.yaml``) on unseen corpus shapes against TopNet, PCN and
    FoldingNet at equal CPU time, with the completion-memory ablation
    (``drake_tactile.shape.general.corpus_table``): ``corpus_table.{md,json}``. Each
    model's predictions are kept in ``out/parts`` and reused, so the baselines can be
    trained apart (``drake-tactile encoder-corpus-table --weights models/encoder/NAME
    --models MODEL --out OUT``: the weights set the baselines' CPU seconds)."""
    import torch

    from drake_tactile.shape.config import EncoderConfig
    from drake_tactile.shape.general import corpus_table
    from drake_tactile.shape.train import train_encoder

    started = time.monotonic()
    out = Path(out)
    recipe = GENERAL_ENCODERS[artefact]
    name = recipe.encoder
    torch.set_num_threads(1)
    weights = models_dir("encoder", name)
    small = budget.encoder_steps is not None or budget.general_corpus is not None
    if retrain or small or not (weights / "model.safetensors").is_file():
        weights = Path(runs) / "encoder" / name
        cfg = EncoderConfig.load(configs_dir("encoder", f"{name}.yaml"))
        changes = dict(budget.general_corpus or {})
        if budget.encoder_steps is not None:
            changes["steps"] = budget.encoder_steps
        cfg = EncoderConfig.from_dict({**cfg.to_dict(), **changes})
        if not (weights / "model.safetensors").is_file() or retrain:
            log(f"training the general encoder from configs/encoder/{name}.yaml into {weights}")
            result = train_encoder(cfg, progress=False)
            result.model.meta["command"] = f"drake-tactile reproduce {artefact} (configs/encoder/{name}.yaml)"
            result.model.save_pretrained(weights)
            (weights / "history.json").write_text(json.dumps(result.history) + "\n")
    budget_s = budget.general_budget_s
    if budget_s is None:
        budget_s = recipe.baselines_budget_s()
    log(f"{name} encoder table on {budget.general_test}")
    corpus_table(
        weights,
        out,
        test_spec=budget.general_test,
        budget_s=budget_s,
        progress=False,
        baseline_refinements={name: (steps, lr) for name, steps, lr in recipe.baseline_refinements},
    )
    return {
        "md": out / "corpus_table.md",
        "record": _record(out, artefact, budget, started, encoder=str(weights)),
    }


SEED_REPLICATES: dict[int, str] = {0: "policies", 1: "seed1"}
"""The committed policies of each training seed (folders of ``models/``: SDP and DR and the
corpus policies of ``CORPUS_RECIPES`` that have the seed; the same recipes, ``seed`` changed)."""


def seeds(
    out: str | Path,
    budget: PolicyBudget = FULL.policy,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """SDP − DR per training seed in ``out``: each seed's pair evaluated as Table III
    (sampled actions) into ``out/seedN``, ``seeds.md`` and ``sdp_minus_dr.png`` (per seed),
    and ``seed_stats.{md,json}`` and ``per_seed.png`` (over seeds: mean, interval, paired
    test; ``drake_tactile.rl.seed_stats``), and the policies' training curves,
    ``learning_curves.png`` and per object ``learning_curves_by_object.png``. A pair missing
    from ``SEED_REPLICATES`` (or with ``retrain``) is trained from its recipe with that seed
    into ``runs`` (seed 0) or ``runs/seedN``."""

    from drake_tactile.rl.seed_stats import plot_seed_differences, seed_table, write_seed_stats
    from drake_tactile.rl.train import plot_learning_curves

    if budget.trials < 2:
        raise ValueError(f"seeds needs at least 2 trials per cell for Welch's test; the budget has {budget.trials}")
    started = time.monotonic()
    out = Path(out)
    pair = dataclasses.replace(budget, policies=("sdp", "dr"))
    by_seed, used, curves_of = {}, {}, {}
    for seed, folder in SEED_REPLICATES.items():
        train_dir = Path(runs) / f"seed{seed}" if seed else Path(runs)
        dirs = _policy_dirs(pair, train_dir, retrain, log, models_dir(folder), seed)
        directory = out / f"seed{seed}"
        log(f"evaluating seed {seed}'s SDP and DR on {', '.join(budget.objects)}, {budget.trials} trials")
        by_seed[f"seed {seed}"], _ = _evaluate_table(
            dirs, budget.objects, budget.trials, budget, directory, cells=Path(runs) / EVALUATION_CELLS
        )
        used[f"seed{seed}"] = dirs
        curves_of.update({f"{name.upper()} seed {seed}": d for name, d in dirs.items()})
    md = out / "seeds.md"
    md.write_text(
        "# SDP − DR per training seed\n\nWritten by `drake-tactile reproduce seeds`; contact points, "
        f"{budget.trials} trials with sampled actions per cell; each seed's Table III in `seedN/`.\n\n"
        + seed_table(by_seed)
    )
    png = plot_seed_differences(by_seed, out / "sdp_minus_dr.png")
    over_seeds = write_seed_stats(
        by_seed,
        out,
        title="Table III over training seeds",
        intro="Written by `drake-tactile reproduce seeds`: the seed-level view of `seeds.md`.",
    )
    curves = {
        f"learning_curves{suffix}": plot_learning_curves(
            list(curves_of.values()), out / f"learning_curves{suffix}.png", labels=list(curves_of), by_object=by_object
        )
        for suffix, by_object in (("", False), ("_by_object", True))
    }
    return {
        "md": md,
        "png": png,
        "seed_stats": over_seeds["md"],
        **curves,
        "record": _record(out, "seeds", budget, started, policies=used),
    }


@dataclass(frozen=True)
class CorpusRecipe:
    """The policies of one corpus artefact: the pair the generalisation rule judges, each
    trained from ``configs/train/NAME.yaml`` into ``models/<seed folder>/NAME``, and a
    committed reference reported beside them (random is always the last column)."""

    pair: tuple[str, str]
    reference: str | None = None
    """A policy of ``models/policies`` evaluated beside the pair for every seed (not judged)."""
    seeds: tuple[int, ...] | None = None
    """The training seeds judged when none is asked for (None: every ``SEED_REPLICATES``
    seed); a recipe whose rule trains seed 1 only after seed 0 passes has (0,)."""

    def judged_seeds(self, asked: "list[int] | None" = None) -> list[int]:
        """The training seeds to judge: ``asked`` (``--seed``), else the recipe's ``seeds``,
        else every seed of ``SEED_REPLICATES``; a ValueError names a seed with no models folder."""
        if asked is not None:
            chosen = list(asked)
        else:
            chosen = list(SEED_REPLICATES if self.seeds is None else self.seeds)
        unknown = [s for s in chosen if s not in SEED_REPLICATES]
        if unknown or not chosen:
            raise ValueError(
                f"training seed(s) {unknown or chosen} have no models folder; the seeds are "
                f"{', '.join(map(str, SEED_REPLICATES))} (SEED_REPLICATES)"
            )
        return chosen


CORPUS_RECIPES: dict[str, CorpusRecipe] = {
    "corpus-policies": CorpusRecipe(("sdp_gen", "dr_gen")),
    "corpus-policies-warm": CorpusRecipe(("sdp_gen_warm", "dr_gen_warm"), reference="dr"),
    "corpus-policies-touch": CorpusRecipe(("sdp_gen_touch", "dr_gen_touch"), reference="dr"),
    "corpus-policies-scaled": CorpusRecipe(("sdp_gen_scaled", "dr_gen_touch"), reference="dr"),
    "corpus-policies-long": CorpusRecipe(("sdp_gen_long", "dr_gen_touch"), reference="dr"),
}
"""Recipe 1 (trained on the corpus from scratch), recipe 2 (from the committed DR, the
checkpoint chosen on validation shapes, reported against that DR), recipe 3 (recipe 2
with Eq. 7 weighted a tenth against the contact points), recipe 4 (recipe 3 with the
shape codes scaled by 0.1 inside SAC's networks; its DR twin is recipe 3's) and recipe 5
(recipe 4 with the longer-trained general encoder, the same DR twin); recipes 6-10 are in
git history: docs/corpus_policies.md."""


def corpus_policies(
    out: str | Path,
    budget: PolicyBudget = FULL.policy,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
    training_seeds: "list[int] | None" = None,
    artefact: str = "corpus-policies",
) -> dict[str, Path]:
    """The pair of ``CORPUS_RECIPES[artefact]`` (and its reference, and random) of each
    training seed of ``CorpusRecipe.judged_seeds(training_seeds)``, on unseen corpus
    shapes and on the library objects with sampled actions, judged by the generalisation
    rule (``drake_tactile.rl.generalisation``): per seed ``out/seedN/{corpus,library}/``
    and ``out/seedN/verdict.{md,json,png}``; then ``out/verdict.{md,json,png}``, the rule
    seed by seed over every ``out/seedN`` there is. A policy missing from its models
    folder (or all, with ``retrain``) is trained from its recipe with that seed into
    ``runs`` (seed 0) or ``runs/seedN``. Evaluation cells are kept in ``runs/evaluation-cells``
    (``EVALUATION_CELLS``) and reused by every seed and recipe that has them."""
    from drake_tactile.rl.generalisation import write_seed_summary

    started = time.monotonic()
    out = Path(out)
    recipe = CORPUS_RECIPES[artefact]
    used = {}
    for seed in recipe.judged_seeds(training_seeds):
        train_dir = Path(runs) / f"seed{seed}" if seed else Path(runs)
        used[f"seed{seed}"] = _corpus_policies_of_seed(
            out / f"seed{seed}",
            budget,
            seed,
            models_dir(SEED_REPLICATES[seed]),
            train_dir,
            retrain,
            log,
            artefact,
            cells=Path(runs) / EVALUATION_CELLS,
        )
    paths = write_seed_summary(
        out, *recipe.pair, command=f"drake-tactile reproduce {artefact}", reference=recipe.reference
    )
    return {**paths, "record": _record(out, artefact, budget, started, policies=used)}


def _corpus_policies_of_seed(
    out: Path,
    budget: PolicyBudget,
    seed: int,
    folder: Path,
    runs: Path,
    retrain: bool,
    log: Callable[[str], None],
    artefact: str,
    cells: Path,
) -> dict[str, str]:
    """One seed of ``corpus_policies`` into ``out`` (evaluation cells kept in ``cells``);
    returns the policy directories used."""

    from drake_tactile.rl.generalisation import write_verdict
    from drake_tactile.shapes import load_objects_spec

    started = time.monotonic()
    recipe = CORPUS_RECIPES[artefact]
    dirs = _policy_dirs(dataclasses.replace(budget, policies=recipe.pair), runs, retrain, log, folder, seed)
    if recipe.reference is not None:
        dirs[recipe.reference] = str(models_dir("policies") / recipe.reference)
    dirs["random"] = "random"
    tables = {}
    for part, objects, trials in (
        ("corpus", [budget.corpus_objects], budget.corpus_trials),
        ("library", list(budget.objects), budget.library_trials),
    ):
        directory = out / part
        log(f"seed {seed}: evaluating {', '.join(dirs)} on {', '.join(objects)}, {trials} trials (sampled actions)")
        tables[part], _ = _evaluate_table(dirs, objects, trials, budget, directory, cells)
    reference = "" if recipe.reference is None else f"; beside them, not judged, models/policies/{recipe.reference}"
    intro = (
        f"Training seed {seed}, written by `drake-tactile reproduce {artefact} --seed {seed}`; "
        f"{budget.corpus_trials} sampled trials per corpus shape ({budget.corpus_objects}), "
        f"{budget.library_trials} per library object{reference}; the rule is in docs/corpus_policies.md."
    )
    shapes = load_objects_spec(budget.corpus_objects)
    write_verdict(tables["corpus"], tables["library"], out, intro, *recipe.pair, shapes=shapes)
    _record(out, artefact, budget, started, own=out.parent, policies=dirs, seed=seed)
    return dirs


CHEAPER_TABLE3: dict[str, str] = {"sdp_60k": "sdp", "dr_60k": "dr"}
"""The cheaper Table III recipe of docs/learner.md: each candidate (``configs/train/NAME.yaml``,
committed in ``models/policies/NAME``) and the committed policy it would replace."""


def table3_60k(
    out: str | Path,
    budget: PolicyBudget = FULL.policy,
    runs: str | Path = "runs",
    retrain: bool = False,
    log: Callable[[str], None] = print,
) -> dict[str, Path]:
    """The cheaper Table III recipe against the committed one (docs/learner.md): the
    candidates of ``CHEAPER_TABLE3`` (trained from their recipes into ``runs`` if missing
    from models/policies, or with ``retrain``) and the committed SDP and DR, evaluated as
    Table III (sampled actions) into ``out``, and the adoption rule's result
    (``drake_tactile.rl.recipe_adoption``) in ``out/adoption.{md,json,png}``."""
    from drake_tactile.rl.recipe_adoption import judge_adoption, write_adoption

    if budget.trials < 2:
        raise ValueError(
            f"the adoption rule's noise test needs at least 2 trials per cell; the budget has {budget.trials}"
        )
    started = time.monotonic()
    out = Path(out)
    dirs = _policy_dirs(dataclasses.replace(budget, policies=tuple(CHEAPER_TABLE3)), Path(runs), retrain, log)
    dirs.update({name: str(models_dir("policies") / name) for name in CHEAPER_TABLE3.values()})
    log(
        f"evaluating {', '.join(dirs)} on {', '.join(budget.objects)}, {budget.trials} trials (sampled actions) into {out}"
    )
    results, written = _evaluate_table(
        dirs, budget.objects, budget.trials, budget, out, cells=Path(runs) / EVALUATION_CELLS
    )
    intro = (
        "Written by `drake-tactile reproduce table3-60k`: the 60,000-step recipe "
        f"({', '.join(f'configs/train/{c}.yaml' for c in CHEAPER_TABLE3)}) against the committed one, "
        f"{budget.trials} sampled trials per object; the rule, fixed before this result, is in docs/learner.md. "
        "The Table III of all four is in `table3.md`."
    )
    adoption = write_adoption(judge_adoption(results, CHEAPER_TABLE3), out, intro)
    record = _record(out, "table3-60k", budget, started, policies=dirs)
    return {**written, **{f"adoption_{k}": p for k, p in adoption.items()}, "record": record}


ARTEFACTS: dict[str, tuple[Callable[..., dict], str]] = {
    "encoder-tables": (encoder_tables, "encoder"),
    **{name: (functools.partial(general_encoder, artefact=name), "encoder") for name in GENERAL_ENCODERS},
    "encoder-recognition": (encoder_recognition, "encoder"),
    "table3": (table3, "policy"),
    "table3-60k": (table3_60k, "policy"),
    "fig11": (fig11, "policy"),
    "seeds": (seeds, "policy"),
    **{name: (functools.partial(corpus_policies, artefact=name), "policy") for name in CORPUS_RECIPES},
}
"""Each artefact's function and the part of ``Budget`` it takes."""


def reproduce(
    artefact: str,
    out: str | Path | None = None,
    quick: bool = False,
    budget: Budget | None = None,
    runs: str | Path | None = None,
    retrain: bool = False,
    log: Callable[[str], None] = print,
    seeds: int | None = None,
    address: str | None = None,
    num_cpus: int | None = None,
    training_seeds: "list[int] | None" = None,
) -> dict[str, dict[str, Path]]:
    """Makes ``artefact`` (a key of ``ARTEFACTS``, or "all") into ``out`` (default
    ``docs/results/<artefact>``, or ``out/quick/<artefact>`` when quick; for "all",
    ``out/<artefact>`` each). ``budget``: the
    settings (default ``QUICK`` if ``quick`` else ``FULL``); ``runs``: where training
    goes (default ``runs``, or ``out/runs`` when quick). Returns the files written.

    ``seeds``: ``table3`` only, SDP and DR over training seeds 0 .. seeds-1 as a sweep on
    Ray (``drake_tactile.sweep.table3_seeds``; default out ``docs/results/table3-seeds``),
    on a local Ray of ``num_cpus`` CPUs or the cluster at ``address``. ``training_seeds``:
    ``corpus-policies`` only, evaluate only these seeds' pairs (the summary still covers
    every seed folder in ``out``)."""
    if artefact != "all" and artefact not in ARTEFACTS:
        raise ValueError(f"unknown artefact {artefact!r}; valid are {', '.join(ARTEFACTS)}, all")
    if seeds is not None and artefact != "table3":
        raise ValueError(f"--seeds is for table3 (SDP and DR over training seeds), not for {artefact!r}")
    if seeds is not None and seeds < 2:
        raise ValueError(f"--seeds {seeds} must be >= 2: an interval over seeds needs two at least")
    if training_seeds is not None and artefact not in CORPUS_RECIPES:
        raise ValueError(f"--seed is for {' and '.join(CORPUS_RECIPES)} (one training seed's pair), not {artefact!r}")
    if seeds is None and (address is not None or num_cpus is not None):
        raise ValueError("--address and --num-cpus are for the Ray sweep of --seeds N; give --seeds too")
    budget = budget or (QUICK if quick else FULL)
    names = list(ARTEFACTS) if artefact == "all" else [artefact]
    written = {}
    for name in names:
        if out is None:
            target = (QUICK_RESULTS if quick else RESULTS) / (name if seeds is None else "table3-seeds")
        else:
            target = Path(out) / name if artefact == "all" else Path(out)
        train_dir = Path(runs) if runs is not None else (target / "runs" if quick else Path("runs"))
        function, part = ARTEFACTS[name]
        log(f"== reproduce {name} -> {target}")
        if seeds is not None:
            from drake_tactile.sweep import table3_seeds

            written[name] = table3_seeds(target, budget.policy, seeds, train_dir, retrain, log, address, num_cpus)
        else:
            extra = {"training_seeds": training_seeds} if training_seeds is not None else {}
            written[name] = function(target, getattr(budget, part), runs=train_dir, retrain=retrain, log=log, **extra)
        record = json.loads(written[name]["record"].read_text())
        flags = " --quick" * quick + " --retrain" * retrain + (f" --out {out}" if out is not None else "")
        flags += f" --seeds {seeds}" if seeds is not None else ""
        flags += "".join(f" --seed {s}" for s in training_seeds or ())
        record["command"] = f"drake-tactile reproduce {artefact}{flags}"
        record["budget"] = "quick" if budget == QUICK else "full" if budget == FULL else "custom"
        written[name]["record"].write_text(json.dumps(record, indent=1) + "\n")
    return written


def register(subparsers: argparse._SubParsersAction) -> None:
    """Adds the ``reproduce`` subcommand to the CLI."""
    p = subparsers.add_parser(
        "reproduce",
        help="regenerate the report's tables and figures from the committed configs",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("artefact", help=f"one of {', '.join(ARTEFACTS)}, all")
    p.add_argument(
        "--quick", action="store_true", help="a small version in minutes (checks the path; numbers mean nothing)"
    )
    p.add_argument(
        "--out",
        default=None,
        help="output folder (default docs/results/ARTEFACT, with --quick out/quick/ARTEFACT; for all: OUT/ARTEFACT)",
    )
    p.add_argument(
        "--retrain",
        action="store_true",
        help="train every policy and encoder from its recipe instead of using the committed one",
    )
    p.add_argument("--runs", default=None, help="training folder (default runs/, with --quick OUT/runs)")
    p.add_argument("--workers", type=int, default=None, help="evaluation processes (default 1)")
    p.add_argument(
        "--seeds",
        type=int,
        default=None,
        metavar="N",
        help="table3: SDP and DR of training seeds 0..N-1 (committed ones as they are, the others "
        "trained), every training and evaluation cell a Ray task; seed statistics",
    )
    p.add_argument(
        "--seed",
        type=int,
        action="append",
        default=None,
        dest="training_seeds",
        metavar="N",
        help="corpus-policies(-warm, -touch, -scaled): only training seed N's pair (repeatable; default every committed seed)",
    )
    from drake_tactile.sweep import add_ray_args

    add_ray_args(p)
    p.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args: argparse.Namespace) -> int:
    """``reproduce``: runs ``reproduce`` and lists what it wrote."""
    budget = QUICK if args.quick else FULL
    if args.workers is not None:
        if args.workers < 1:
            raise ValueError(f"--workers {args.workers} must be >= 1")
        budget = dataclasses.replace(budget, policy=dataclasses.replace(budget.policy, workers=args.workers))
    written = reproduce(
        args.artefact,
        args.out,
        budget=budget,
        quick=args.quick,
        runs=args.runs,
        retrain=args.retrain,
        log=lambda s: print(s, flush=True),
        seeds=args.seeds,
        address=args.address,
        num_cpus=args.num_cpus,
        training_seeds=args.training_seeds,
    )
    for name, paths in written.items():
        print(f"{name}: wrote " + ", ".join(str(p) for p in paths.values()))
    return 0
