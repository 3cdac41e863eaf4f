"""Evaluation: the paper's Table III analogue and the Fig. 11 belief plot.

Rows are objects, columns are policies: the five single-object policies (``box`` ...
``cone``), ``dr``, ``random`` and ``sdp``. Objects (``resolve_objects``) are the library
objects (their own sizes), mesh files and folders of them (fitted to ``size``, rows named
``mesh:STEM`` so that a ``box.obj`` is not the library box) and corpus specs
(``corpus:test:50``; the shapes keep their sizes), all through the station's mesh slot.
Each cell is the mean and standard deviation over N trials of

* ``contact_points``: the explored area as the paper's Table III measures it, "the total
  number of non-overlapping contact points" (cloud points, merged at 2 mm, above the
  table);
* ``coverage``: the fraction of the object's surface within 5 mm of one of those points
  (``drake_tactile.coverage``), comparable across objects and sizes;
* ``information_gain``: Eq. 7 summed over the episode (nats);
* ``explored_cells``: distinct voxel cells holding a contact.

For policies with a shape belief (SDP), ``final_belief`` holds each trial's final belief
over the reference objects (every row, meshes included) and ``belief_top1`` the fraction of
trials whose final belief puts strictly the most mass on the true object (rows that are a
training object only). Trial i of every policy uses the same seed, so the policies see the
same sensor noise draws. Each trained policy runs in the scenario its recipe recorded
(policy.json's ``train_config``: ``station`` and ``perception``), ``random`` in the defaults.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from drake_tactile.config import EPISODE_STEPS, StationConfig, load_config
from drake_tactile.objects import (
    DEFAULT_MESH_SIZE,
    LIBRARY_OBJECTS,
    MESH_SUFFIXES,
    TRAINING_OBJECTS,
    check_mesh_size,
)
from drake_tactile.perception import PerceptionConfig
from drake_tactile.resources import models_dir


def __getattr__(name: str):
    # MODELS_POLICIES: the committed policies folder, resolved on use by drake_tactile.resources.
    if name == "MODELS_POLICIES":
        return models_dir("policies")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


POLICY_NAMES: tuple[str, ...] = TRAINING_OBJECTS + ("dr", "random", "sdp")
METRICS: tuple[str, ...] = ("contact_points", "coverage", "information_gain", "explored_cells", "simulator_failures")
"""Per-episode metrics of every policy; ``belief_top1`` and ``final_belief`` are added for
policies with a belief. Results without ``coverage`` still load."""


@dataclass
class PolicySpec:
    """A policy to evaluate: ``act(observation) -> action`` and the observation it takes."""

    name: str
    make_act: Callable[[int], Callable[[np.ndarray], np.ndarray]]  # seed -> act
    observation: str
    encoder: Path | None = None
    fingerprint: str = ""
    """sha256 of the files that fix its actions (weights, config, encoder); "" for random."""
    station: StationConfig = field(default_factory=StationConfig)
    """The station it was trained in (its object fields are set by the env)."""
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    """The perception it was trained with."""

    def make_env(self, objects, episode_steps: int, with_belief: bool = False):
        """A TactileExploreEnv over ``objects`` in this policy's scenario, with its observation."""
        from drake_tactile.rl.env import TactileExploreEnv

        return TactileExploreEnv(
            objects,
            self.observation,
            episode_steps,
            station_config=self.station,
            perception_config=self.perception,
            encoder=self.encoder,
            with_belief=with_belief,
        )


def recorded_scenario(policy_config: dict) -> tuple[StationConfig, PerceptionConfig]:
    """The station and perception a policy was trained in, from its policy.json
    (``train_config``'s ``station`` and ``perception``); the defaults where they are not
    recorded (policies exported before recipes held their scenario were trained in them)."""
    import yaml

    record = policy_config.get("train_config") or {}
    station, perception = StationConfig(), PerceptionConfig()
    if record.get("station") is not None:
        station = load_config(yaml.safe_dump(record["station"]), StationConfig, from_string=True)
    if record.get("perception") is not None:
        perception = load_config(yaml.safe_dump(record["perception"]), PerceptionConfig, from_string=True)
    return station, perception


def policy_directory(name: str | Path, policies_dir: str | Path | None = None, also: str = "") -> Path:
    """The directory of policy ``name``: a path to a directory holding a policy.json, else a
    directory's name under ``policies_dir`` (default the committed ``models/policies``).
    FileNotFoundError naming the available ones (and ``also``, a name the caller accepts
    besides) if none."""
    if (Path(name) / "policy.json").is_file():
        return Path(name)
    listed = Path(policies_dir) if policies_dir is not None else models_dir("policies")
    directory = listed / name  # an absolute path stays itself
    if not (directory / "policy.json").is_file():
        available = sorted(p.name for p in listed.glob("*") if (p / "policy.json").is_file()) + ([also] if also else [])
        raise FileNotFoundError(
            f"no policy {str(name)!r} (looked for {directory}/policy.json); available: {', '.join(available) or 'none'}"
        )
    return directory


def resolve_policy(name: str, policies_dir: str | Path | None = None, stochastic: bool = False) -> PolicySpec:
    """The PolicySpec of ``name`` ("random", or a directory under ``policies_dir``, or a
    path to a policy directory). ``stochastic``: trained policies sample their actions,
    seeded per trial, instead of taking the mean action. ``policies_dir`` defaults to the
    committed ``models/policies``."""
    from drake_tactile.rl.policy_io import RandomPolicy, load_policy

    if name == "random":
        return PolicySpec("random", lambda seed: RandomPolicy(7, seed), "robot")
    directory = policy_directory(name, policies_dir, also="random")
    policy = load_policy(directory)
    encoder = directory / policy.config["encoder"] if policy.config.get("encoder") else None
    make_act = (lambda seed: policy.stochastic(seed)) if stochastic else (lambda seed: policy)
    files = [directory / "policy.json", directory / "policy.safetensors"] + ([encoder] if encoder else [])
    station, perception = recorded_scenario(policy.config)
    return PolicySpec(
        policy.config.get("name", directory.name),
        make_act,
        policy.config["observation"],
        encoder,
        _sha256(*files),
        station,
        perception,
    )


def _sha256(*paths: Path) -> str:
    """One digest of the files, the files under directories included (in name order)."""
    digest = hashlib.sha256()
    for path in map(Path, paths):
        for f in sorted(path.rglob("*")) if path.is_dir() else [path]:
            if f.is_file():
                digest.update(f.relative_to(path).as_posix().encode() if path.is_dir() else b"")
                digest.update(f.read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True, eq=False)
class EvalObject:
    """One row of an evaluation.

    Attributes:
      row: the row's name, unique in the evaluation (a library name, ``mesh:STEM`` for a
        mesh file, the shape's name for a corpus shape).
      entry: what the env explores: a library name, or a shape with ``name`` and ``mesh``.
      label: the library object it is (for the belief's top-1), None for meshes.
      fingerprint: sha256 of what fixes its episodes besides the name ("" for library objects).
    """

    row: str
    entry: object
    label: str | None = None
    fingerprint: str = ""


def _mesh_fingerprint(mesh) -> str:
    digest = hashlib.sha256(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return digest.hexdigest()


def mesh_row(stem: str) -> str:
    """The row name of a mesh file (``mesh:STEM``), never a library object's."""
    return "mesh:" + stem


def resolve_objects(objects: Sequence, size: float = DEFAULT_MESH_SIZE) -> list[EvalObject]:
    """The rows of an evaluation of ``objects``: library names, mesh files (OBJ, STL, PLY,
    OFF), folders of them (their mesh files, recursively), corpus specs
    (``corpus:test:50``), shapes (``name`` and ``mesh``) or EvalObjects. Mesh files are
    fitted to largest extent ``size`` (m); library objects and corpus shapes keep theirs.
    Row names are unique: ``box.obj`` is ``mesh:box``, a second one ``mesh:box_2``.
    Raises before any simulation for an unknown name, a missing file or a bad size."""
    from drake_tactile.shapes import (
        CorpusShape,
        is_objects_spec,
        load_fitted_mesh,
        load_objects_spec,
        mesh_files,
    )

    size = check_mesh_size(size)
    found: list[tuple[str, object, str | None, str]] = []

    def add_file(path: Path, row: str) -> None:
        mesh = load_fitted_mesh(path, size)
        found.append((row, CorpusShape(row, path.stem, mesh, source=path), None, _mesh_fingerprint(mesh)))

    for obj in objects:
        if isinstance(obj, EvalObject):
            found.append((obj.row, obj.entry, obj.label, obj.fingerprint))
        elif hasattr(obj, "mesh") and hasattr(obj, "name"):
            found.append((obj.name, obj, None, _mesh_fingerprint(obj.mesh)))
        elif isinstance(obj, str) and is_objects_spec(obj):
            found += [(s.name, s, None, _mesh_fingerprint(s.mesh)) for s in load_objects_spec(obj)]
        elif isinstance(obj, str) and obj in LIBRARY_OBJECTS:
            found.append((obj, obj, obj, ""))
        elif Path(obj).is_dir():
            root = Path(obj)
            for path in mesh_files(root):
                add_file(path, mesh_row(path.relative_to(root).with_suffix("").as_posix()))
        elif Path(obj).suffix.lower() in MESH_SUFFIXES:
            if not Path(obj).is_file():
                raise FileNotFoundError(f"object mesh {str(obj)!r} does not exist")
            add_file(Path(obj), mesh_row(Path(obj).stem))
        else:
            raise ValueError(
                f"unknown object {obj!r}; valid are {', '.join(LIBRARY_OBJECTS)}, a mesh path "
                f"({', '.join(MESH_SUFFIXES)}), a folder of meshes or a corpus spec (corpus:SPLIT[:N])"
            )
    rows: list[EvalObject] = []
    used: set[str] = set()
    for row, entry, label, fingerprint in found:
        unique, k = row, 1
        while unique in used:
            k += 1
            unique = f"{row}_{k}"
        used.add(unique)
        if unique != row and not isinstance(entry, str):  # the env tells shapes apart by name
            entry = CorpusShape(unique, getattr(entry, "family", ""), entry.mesh, getattr(entry, "source", None))
        rows.append(EvalObject(unique, entry, label, fingerprint))
    return rows


def _check_policy_names(policies: Sequence[str], specs: Sequence[PolicySpec]) -> None:
    """Each policy's column is named by its ``policy.json`` name: two with one name would
    pour their episodes into one column."""
    names: dict[str, str] = {}
    for p, spec in zip(policies, specs):
        name = spec.name
        if name in names:
            raise ValueError(
                f"policies {names[name]!r} and {p!r} are both named {name!r}, so their results would "
                "share a column; evaluate them in separate calls, or give one another name with "
                "drake-tactile export-checkpoint RUN OUT --name NAME"
            )
        names[name] = p


def run_episode(env, act, object_name, seed: int, record_belief: bool = False) -> dict:
    """One episode on ``object_name`` (a name among the env's objects, or a shape); returns
    the METRICS (plus ``final_belief`` when the env has a belief, and the belief after
    every step when ``record_belief``)."""
    from drake_tactile.coverage import surface_coverage

    observation, info = env.reset(seed=seed, options={"object": object_name})
    beliefs = [info["belief"]] if record_belief else []
    failures = 0
    while True:
        observation, _, terminated, truncated, info = env.step(act(observation))
        failures += int(info["simulator_failure"])
        if record_belief:
            beliefs.append(info["belief"])
        if terminated or truncated:
            break
    reward = env.exploration.GetSubsystemByName("reward")
    above_table = reward.counted_points(reward.GetMyContextFromRoot(env.simulator.get_context()))
    out = {
        "contact_points": info["contact_points"],
        "information_gain": info["cumulative_gain"],
        "explored_cells": info["explored_cells"],
        "simulator_failures": failures,
        "coverage": surface_coverage(env.current_mesh, above_table, env.station_config.object_position),
    }
    if "belief" in info:
        out["final_belief"] = np.asarray(info["belief"])
    if record_belief:
        out["belief"] = np.array(beliefs)
    return out


class _PartCache:
    """Finished (policy, object) cells of an evaluation, one JSON file each in
    ``directory``, so that an evaluation stopped partway goes on where it stopped.

    A part is reused only when everything that fixes its episodes matches: the policy's
    files (by sha256), the object (a mesh by sha256), trials, seed, episode steps and
    whether the actions are sampled."""

    def __init__(self, directory: str | Path | None, trials: int, seed: int, episode_steps: int, stochastic: bool):
        self.directory = Path(directory) if directory is not None else None
        self.settings = {"trials": trials, "seed": seed, "episode_steps": episode_steps, "stochastic": stochastic}

    def _key(self, spec: PolicySpec, obj: EvalObject) -> dict:
        return {
            "policy": spec.name,
            "policy_sha256": spec.fingerprint,
            "object": obj.row,
            "object_sha256": obj.fingerprint,
            **self.settings,
        }

    def _path(self, key: dict) -> Path:
        return self.directory / (hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20] + ".json")

    def load(self, spec: PolicySpec, obj: EvalObject) -> dict | None:
        """The cell's results (``{metric: {obj: {policy: [values]}}}``), or None."""
        if self.directory is None:
            return None
        key = self._key(spec, obj)
        try:
            part = json.loads(self._path(key).read_text())
        except (OSError, ValueError):
            return None  # absent, or cut short by a kill: run it again
        return part["results"] if part.get("key") == key else None

    def save(self, spec: PolicySpec, obj: EvalObject, results: dict) -> None:
        if self.directory is None:
            return
        self.directory.mkdir(parents=True, exist_ok=True)
        key = self._key(spec, obj)
        path = self._path(key)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"key": key, "results": results}))
        os.replace(tmp, path)  # atomic: a kill leaves the old part or the new one, never half of one


def _cell(results: dict, policy: str, obj: EvalObject) -> dict:
    """The (policy, object) cell of a results dict, as a results dict of its own."""
    key = obj.row
    return {m: {key: ({policy: table[key][policy]} if policy in table[key] else {})} for m, table in results.items()}


def evaluate(
    policies: Sequence[str] = POLICY_NAMES,
    objects: Sequence[str] = LIBRARY_OBJECTS,
    trials: int = 10,
    seed: int = 0,
    episode_steps: int = EPISODE_STEPS,
    policies_dir: str | Path | None = None,
    progress: bool = True,
    workers: int = 1,
    stochastic: bool = False,
    parts_dir: str | Path | None = None,
    size: float = DEFAULT_MESH_SIZE,
) -> dict:
    """Runs every policy on every object ``trials`` times (``stochastic``: see
    ``resolve_policy``). ``objects``: anything ``resolve_objects`` takes; mesh files are
    fitted to largest extent ``size`` (m). Returns ``{metric: {row: {policy: [values]}}}``
    for each of METRICS, ``belief_top1`` (only the policies with a belief, on the training
    objects) and ``final_belief`` (those policies, every row: one ``{reference: mass}`` per
    trial).

    ``workers`` > 1 spreads the (policy, object) pairs over that many processes, so one
    policy's evaluation uses them too. Each (object, trial) episode is seeded on its own
    (``seed`` + trial), so the results are the same for any ``workers``.

    ``parts_dir``: each finished (policy, object) cell is saved there at once, and cells
    already there from an earlier call with the same settings are loaded, not run again
    (see ``_PartCache``); an evaluation that is stopped loses only its unfinished cells."""
    from tqdm import tqdm

    if trials < 1:
        raise ValueError(f"trials = {trials!r} must be >= 1")
    objects = resolve_objects(objects, size)
    specs = [resolve_policy(p, policies_dir, stochastic) for p in policies]  # fail before any simulation
    _check_policy_names(policies, specs)
    if workers > 1 and len(policies) * len(objects) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        cache = _PartCache(parts_dir, trials, seed, episode_steps, stochastic)
        cells = {(p, o): cache.load(spec, o) for p, spec in zip(policies, specs) for o in objects}
        todo = [pair for pair, part in cells.items() if part is None]
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {
                pool.submit(
                    _evaluate_star,
                    ([p], [o], trials, seed, episode_steps, policies_dir, False, 1, stochastic, parts_dir, size),
                ): (p, o)
                for p, o in todo
            }
            with tqdm(
                total=len(cells) * trials,
                initial=(len(cells) - len(todo)) * trials,
                desc="evaluating",
                unit="episode",
                disable=not progress,
            ) as bar:
                for done in as_completed(futures):
                    cells[futures[done]] = done.result()
                    bar.update(trials)
        return merge_results(*cells.values())

    from drake_tactile.exploration import reference_names

    cache = _PartCache(parts_dir, trials, seed, episode_steps, stochastic)
    results = {k: {o.row: {} for o in objects} for k in METRICS + ("belief_top1", "final_belief")}
    bar = tqdm(total=len(specs) * len(objects) * trials, desc="evaluating", unit="episode", disable=not progress)
    for spec in specs:
        todo = []
        for obj in objects:
            part = cache.load(spec, obj)
            if part is None:
                todo.append(obj)
                continue
            for metric, table in part.items():
                results.setdefault(metric, {}).setdefault(obj.row, {}).update(table.get(obj.row, {}))
            bar.update(trials)
        # Library objects in a plant of their own, as for Table III; every mesh in one
        # plant through its mesh slot (no rebuild per mesh).
        library = [o for o in todo if isinstance(o.entry, str)]
        meshes = [o for o in todo if not isinstance(o.entry, str)]
        envs = []
        for group in (library, meshes):
            if group:
                entries = list({_entry_name(o.entry): o.entry for o in group}.values())
                envs.append((spec.make_env(entries, episode_steps), group))
        for env, objs in envs:
            for obj in objs:
                for trial in range(trials):
                    act = spec.make_act(seed + trial)
                    ep = run_episode(env, act, obj.entry, seed + trial)
                    for k in METRICS:
                        results[k][obj.row].setdefault(spec.name, []).append(ep[k])
                    names = reference_names(env.exploration)
                    if "final_belief" in ep:
                        b = ep["final_belief"]
                        belief = {n: round(float(v), 4) for n, v in zip(names, b)}
                        results["final_belief"][obj.row].setdefault(spec.name, []).append(belief)
                        if obj.label in names:
                            # Strictly highest: a uniform belief (nothing touched) names no object.
                            k = names.index(obj.label)
                            top1 = float(b[k] > np.delete(b, k).max())
                            results["belief_top1"][obj.row].setdefault(spec.name, []).append(top1)
                    bar.update()
                cache.save(spec, obj, _cell(results, spec.name, obj))
            env.close()
    bar.close()
    return results


def _entry_name(entry) -> str:
    return entry if isinstance(entry, str) else entry.name


def merge_results(*parts: dict) -> dict:
    """One results dict from several ``evaluate`` results of different policies on the
    same objects (for example runs made on different machines or at different times)."""
    merged = {metric: {obj: dict(row) for obj, row in table.items()} for metric, table in parts[0].items()}
    for part in parts[1:]:
        for metric, table in part.items():
            for obj, row in table.items():
                merged.setdefault(metric, {}).setdefault(obj, {}).update(row)
    return merged


SETTINGS_FILE = "settings.json"
"""Beside an ``evaluate`` command's results.json: the settings its columns were run with."""


def evaluation_settings(trials: int, seed: int, episode_steps: int, stochastic: bool, size: float | None) -> dict:
    """The settings that make two evaluations' columns comparable (the objects aside);
    ``size``: the mesh files' largest extent, None when no object is a mesh file (library
    objects and corpus shapes keep their own sizes)."""
    return {
        "trials": int(trials),
        "seed": int(seed),
        "episode_steps": int(episode_steps),
        "stochastic": bool(stochastic),
        "size": None if size is None else float(size),
    }


def write_settings(out_dir: str | Path, settings: dict) -> Path:
    """``settings`` (``evaluation_settings``) as ``OUT/settings.json``."""
    path = Path(out_dir) / SETTINGS_FILE
    path.write_text(json.dumps(settings, indent=1) + "\n")
    return path


def load_results_for_update(
    out_dir: str | Path,
    objects: Sequence[str],
    trials: int,
    size: float = DEFAULT_MESH_SIZE,
    settings: dict | None = None,
) -> dict:
    """The results.json already in ``out_dir``, checked to be mergeable with a new
    evaluation of ``objects`` over ``trials`` (same objects, same trial count, and, when
    both this call and the folder's settings.json give them, the same ``settings``: seed,
    episode steps, sampled or mean actions, mesh size), so that a retrained policy's column
    can replace the old one without re-running the others. Raises before any simulation
    when it is not; an absent file gives ``{}``."""
    path = Path(out_dir) / "results.json"
    if not path.is_file():
        return {}
    saved = Path(out_dir) / SETTINGS_FILE
    if settings is not None and saved.is_file():
        before = json.loads(saved.read_text())
        differ = {k: (before[k], v) for k, v in settings.items() if k in before and before[k] != v}
        if differ:
            named = ", ".join(f"{k} {new!r} (its columns: {old!r})" for k, (old, new) in differ.items())
            raise ValueError(
                f"{path}'s columns were run with other settings: {named}; "
                "evaluate with the same settings or use another --out"
            )
    try:
        old = json.loads(path.read_text())
        rows = old["contact_points"]
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path} is not an evaluate results.json ({e!r}); use another --out") from None
    keys = [o.row for o in resolve_objects(objects, size)]
    if sorted(rows) != sorted(keys):
        raise ValueError(
            f"{path} holds objects {sorted(rows)}, not the requested {sorted(keys)}; "
            "evaluate the same objects or use another --out"
        )
    counts = {len(v) for row in rows.values() for v in row.values()}
    if counts != {trials}:
        raise ValueError(
            f"{path} holds {'/'.join(map(str, sorted(counts)))} trials per cell, not --trials {trials}; "
            "use the same --trials or another --out"
        )
    return old


def _evaluate_star(args):
    import torch

    torch.set_num_threads(1)  # one worker per core: no oversubscription by torch's pool
    return evaluate(*args)


def summarize(results: dict) -> dict:
    """Means and standard deviations of the scalar metrics: {metric: {obj: {policy: (mean, std)}}}
    (``final_belief``, one vector per trial, is left out: see ``belief_summary``)."""
    return {
        metric: {obj: {p: (float(np.mean(v)), float(np.std(v))) for p, v in row.items()} for obj, row in table.items()}
        for metric, table in results.items()
        if metric != "final_belief"
    }


def belief_summary(results: dict) -> dict:
    """{row: {policy: (reference object with the highest mean final belief, that mean)}}
    for every row and policy with a belief ("uniform" when the belief never moved)."""
    out = {}
    for obj, row in results.get("final_belief", {}).items():
        for policy, beliefs in row.items():
            if beliefs:
                names = list(beliefs[0])
                mean = np.mean([[b[n] for n in names] for b in beliefs], axis=0)
                top = names[int(np.argmax(mean))] if np.ptp(mean) > 1e-6 else "uniform"  # nothing touched
                out.setdefault(obj, {})[policy] = (top, float(np.max(mean)))
    return out


def compare_policies(results: dict, a: str, b: str, metric: str = "contact_points") -> dict:
    """Per object, is policy ``a`` above policy ``b`` on ``metric`` beyond trial noise?

    Welch's t-test (unequal variances) on the trials of the two columns of ``results``
    (as returned by ``evaluate``). Returns ``{obj: {"difference": mean(a) - mean(b),
    "ci95": (low, high) of that difference, "p_value": two-sided p}}`` for every object
    on which both policies have at least two trials.

    Raises:
        KeyError: ``metric`` is not in ``results``.
    """
    from scipy import stats

    if metric not in results:
        raise KeyError(f"metric {metric!r} is not in the results; they hold {', '.join(results)}")
    out = {}
    for obj, row in results[metric].items():
        if a not in row or b not in row or min(len(row[a]), len(row[b])) < 2:
            continue
        x, y = np.asarray(row[a], float), np.asarray(row[b], float)
        if np.ptp(x) == 0 and np.ptp(y) == 0:  # no spread: the t statistic is undefined
            d = float(x[0] - y[0])
            out[obj] = {"difference": d, "ci95": (d, d), "p_value": 1.0 if d == 0 else 0.0}
            continue
        test = stats.ttest_ind(x, y, equal_var=False)
        ci = test.confidence_interval(0.95)
        out[obj] = {
            "difference": float(x.mean() - y.mean()),
            "ci95": (float(ci.low), float(ci.high)),
            "p_value": float(test.pvalue),
        }
    return out


def write_table3(results: dict, out_dir: str | Path) -> dict[str, Path]:
    """results.json, table3.csv, table3.md (contact points, coverage, information gain,
    explored cells, the belief's top-1 rate where there is one, the most believed
    reference object per row, and SDP − DR with Welch's test where both are there) and
    table3_heatmap.png (contact points, coverage and information gain) in ``out_dir``.
    Results without coverage give tables without it."""
    from drake_tactile.figures import save_figure, subplots

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summarize(results)
    objects = list(summary["information_gain"])
    policies = list(next(iter(summary["information_gain"].values())))
    metrics = [m for m in ("contact_points", "coverage", "information_gain", "explored_cells") if m in summary]
    digits = {"coverage": 3}  # a fraction; the others are counts and nats
    paths = {"json": out_dir / "results.json"}
    paths["json"].write_text(json.dumps(results, indent=1))
    with (out_dir / "table3.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["metric", "object"] + [f"{p}_{s}" for p in policies for s in ("mean", "std")])
        for metric in metrics:
            for obj in objects:
                w.writerow(
                    [metric, obj]
                    + [f"{x:.{digits.get(metric, 2)}f}" for p in policies for x in summary[metric][obj][p]]
                )
    paths["csv"] = out_dir / "table3.csv"
    lines = []
    titles = {
        "contact_points": "Explored area (non-overlapping contact points, the paper's Table III measure)",
        "coverage": "Surface coverage (fraction of the object's surface within 5 mm of a contact point)",
        "information_gain": "Accumulated information gain (Eq. 7, nats)",
        "explored_cells": "Explored voxel cells (distinct cells with a contact)",
    }
    for metric in metrics:
        title = titles[metric]
        lines += [
            f"### {title}, mean ± std over {len(next(iter(results[metric].values()))[policies[0]])} trials",
            "",
            "| object | " + " | ".join(policies) + " |",
            "|---" * (len(policies) + 1) + "|",
        ]
        for obj in objects:
            row = summary[metric][obj]
            best = max(row[p][0] for p in policies)
            d = 3 if metric == "coverage" else 1
            cells = [
                (f"**{row[p][0]:.{d}f}**" if row[p][0] == best else f"{row[p][0]:.{d}f}") + f" ± {row[p][1]:.{d}f}"
                for p in policies
            ]
            lines.append(f"| {obj} | " + " | ".join(cells) + " |")
        lines.append("")
    belief = {o: row for o, row in results.get("belief_top1", {}).items() if row}
    if belief:
        lines += [
            "### Belief: fraction of trials whose final belief is strictly highest on the true object",
            "",
            "| object | " + " | ".join(next(iter(belief.values()))) + " |",
            "|---" * (len(next(iter(belief.values()))) + 1) + "|",
        ]
        for obj, row in belief.items():
            lines.append(f"| {obj} | " + " | ".join(f"{np.mean(v):.2f}" for v in row.values()) + " |")
        lines.append("")
    believed = belief_summary(results)
    if believed:
        belief_policies = list(dict.fromkeys(p for row in believed.values() for p in row))
        lines += [
            "### Belief: the reference object with the highest mean final belief, and that mean",
            "",
            "| object | " + " | ".join(belief_policies) + " |",
            "|---" * (len(belief_policies) + 1) + "|",
        ]
        for obj, row in believed.items():
            lines.append(
                f"| {obj} | "
                + " | ".join(f"{row[p][0]} {row[p][1]:.2f}" if p in row else "–" for p in belief_policies)
                + " |"
            )
        lines.append("")
    sdp_vs_dr = compare_policies(results, "sdp", "dr") if "contact_points" in results else {}
    if sdp_vs_dr:
        # The paper's central claim is SDP above DR; say per object whether the trials show it.
        lines += [
            "### SDP − DR, contact points: difference of means, its 95% interval and Welch's p",
            "",
            "| object | SDP − DR | 95% interval | p |",
            "|---|---|---|---|",
        ]
        for obj, c in sdp_vs_dr.items():
            lines.append(
                f"| {obj} | {c['difference']:+.1f} | [{c['ci95'][0]:+.1f}, {c['ci95'][1]:+.1f}] | {c['p_value']:.3f} |"
            )
        lines.append("")
    (out_dir / "table3.md").write_text("\n".join(lines))
    paths["md"] = out_dir / "table3.md"

    panels = [m for m in ("contact_points", "coverage", "information_gain") if m in summary]
    fig, axes = subplots(
        1, len(panels), figsize=(len(panels) * (1.5 + 0.9 * len(policies)), 0.8 + 0.5 * len(objects)), squeeze=False
    )
    for ax, metric in zip(axes[0], panels):
        data = np.array([[summary[metric][o][p][0] for p in policies] for o in objects])
        im = ax.imshow(data, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(policies)), policies)
        ax.set_yticks(range(len(objects)), objects)
        for i in range(len(objects)):
            for j in range(len(policies)):
                label = f"{data[i, j]:.2f}" if metric == "coverage" else f"{data[i, j]:.0f}"
                ax.text(
                    j,
                    i,
                    label,
                    ha="center",
                    va="center",
                    color="white" if data[i, j] < data.max() * 0.6 else "black",
                    fontsize=8,
                )
        ax.set_xlabel("policy")
        ax.set_ylabel("test object")
        ax.set_title(
            {
                "contact_points": "Contact points (Table III measure)",
                "coverage": "Surface coverage (5 mm)",
                "information_gain": "Information gain (nats)",
            }[metric]
        )
        fig.colorbar(im, ax=ax)
    paths["png"] = save_figure(fig, out_dir / "table3_heatmap.png", dpi=100)
    return paths


def belief_plot(
    policy: str = "sdp",
    object_name: str = "box",
    seed: int = 0,
    out: str | Path = "belief.png",
    episode_steps: int = EPISODE_STEPS,
    policies_dir: str | Path | None = None,
    stochastic: bool = False,
) -> Path:
    """The Fig. 11 analogue: the belief over the reference objects after each step of
    one episode of ``policy`` on ``object_name``, as a PNG (and the numbers as JSON).
    ``stochastic``: sampled actions seeded with ``seed`` (see ``resolve_policy``)."""
    from drake_tactile.exploration import reference_names
    from drake_tactile.figures import save_figure, subplots

    spec = resolve_policy(policy, policies_dir, stochastic)
    env = spec.make_env([object_name], episode_steps, with_belief=True)
    ep = run_episode(env, spec.make_act(seed), object_name, seed, record_belief=True)
    names = reference_names(env.exploration)
    env.close()
    t = np.arange(len(ep["belief"])) * env.station_config.action_period
    fig, ax = subplots(figsize=(6, 3.5))
    for k, name in enumerate(names):
        ax.plot(t, ep["belief"][:, k], label=name, lw=2 if name == object_name else 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("belief")
    ax.set_ylim(0, 1)
    actions = f"sampled actions, seed {seed}" if stochastic else "mean actions"
    ax.set_title(f"Belief during a {spec.name} episode ({actions}); ground truth: {object_name}", fontsize=10)
    ax.legend(loc="upper left", ncol=len(names), fontsize=8)
    out = save_figure(fig, out, dpi=100)
    (out.with_suffix(".json")).write_text(
        json.dumps(
            {
                "object": object_name,
                "policy": spec.name,
                "names": names,
                "stochastic": stochastic,
                "seed": seed,
                "contact_points": ep["contact_points"],
                "belief": ep["belief"].tolist(),
            }
        )
    )
    return out
