"""Evaluation: the paper's Table III analogue and the Fig. 11 belief plot.

Rows are objects (the 8 library objects, or mesh paths), columns are policies: the
five single-object policies (``box`` ... ``cone``), ``dr``, ``random`` and ``sdp``.
Each cell is the mean and standard deviation over N trials of

* ``contact_points``: the explored area as the paper's Table III measures it, "the total
  number of non-overlapping contact points" (cloud points, merged at 2 mm, above the
  table);
* ``information_gain``: Eq. 7 summed over the episode (nats);
* ``explored_cells``: distinct voxel cells holding a contact.

For policies with a shape belief (SDP), ``belief_top1`` is the fraction of trials whose
final belief puts strictly the most mass on the true object (training objects only). Trial i of
every policy uses the same seed, so the policies see the same sensor noise draws.
"""

from __future__ import annotations

import csv
import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Sequence

import numpy as np

from drake_tactile.objects import LIBRARY_OBJECTS, MESH_SUFFIXES, TRAINING_OBJECTS

MODELS_POLICIES = Path(__file__).resolve().parent.parent.parent / "models" / "policies"
POLICY_NAMES: tuple[str, ...] = TRAINING_OBJECTS + ("dr", "random", "sdp")
METRICS: tuple[str, ...] = ("contact_points", "information_gain", "explored_cells", "simulator_failures")
"""Per-episode metrics of every policy; ``belief_top1`` is added for policies with a belief."""


@dataclass
class PolicySpec:
    """A policy to evaluate: ``act(observation) -> action`` and the observation it takes."""

    name: str
    make_act: Callable[[int], Callable[[np.ndarray], np.ndarray]]  # seed -> act
    observation: str
    encoder: Path | None = None
    fingerprint: str = ""
    """sha256 of the files that fix its actions (weights, config, encoder); "" for random."""


def resolve_policy(name: str, policies_dir: str | Path = MODELS_POLICIES, stochastic: bool = False) -> PolicySpec:
    """The PolicySpec of ``name`` ("random", or a directory under ``policies_dir``, or a
    path to a policy directory). ``stochastic``: trained policies sample their actions,
    seeded per trial, instead of taking the mean action."""
    from drake_tactile.rl.policy_io import RandomPolicy, load_policy

    if name == "random":
        return PolicySpec("random", lambda seed: RandomPolicy(7, seed), "robot")
    directory = Path(name) if Path(name).is_dir() else Path(policies_dir) / name
    if not (directory / "policy.json").is_file():
        available = sorted(p.name for p in Path(policies_dir).glob("*") if (p / "policy.json").is_file())
        raise FileNotFoundError(
            f"no policy {name!r} (looked for {directory}/policy.json); available: "
            f"{', '.join(available + ['random']) or 'random'}"
        )
    policy = load_policy(directory)
    encoder = directory / policy.config["encoder"] if policy.config.get("encoder") else None
    make_act = (lambda seed: policy.stochastic(seed)) if stochastic else (lambda seed: policy)
    files = [directory / "policy.json", directory / "policy.safetensors"] + ([encoder] if encoder else [])
    return PolicySpec(policy.config.get("name", directory.name), make_act, policy.config["observation"], encoder,
                      _sha256(*files))  # fmt: skip


def _sha256(*paths: Path) -> str:
    """One digest of the files, the files under directories included (in name order)."""
    digest = hashlib.sha256()
    for path in map(Path, paths):
        for f in sorted(path.rglob("*")) if path.is_dir() else [path]:
            if f.is_file():
                digest.update(f.relative_to(path).as_posix().encode() if path.is_dir() else b"")
                digest.update(f.read_bytes())
    return digest.hexdigest()


def _object_key(obj: str) -> str:
    return Path(obj).stem if Path(obj).suffix.lower() in MESH_SUFFIXES else obj


def _check_objects(objects: Sequence[str]) -> None:
    for obj in objects:
        if Path(obj).suffix.lower() in MESH_SUFFIXES:
            if not Path(obj).is_file():
                raise FileNotFoundError(f"object mesh {obj!r} does not exist")
        elif obj not in LIBRARY_OBJECTS:
            raise ValueError(f"unknown object {obj!r}; valid are {', '.join(LIBRARY_OBJECTS)} or a mesh path")


def _check_policy_names(policies: Sequence[str], specs: Sequence[PolicySpec]) -> None:
    """Each policy's column is named by its ``policy.json`` name: two with one name would
    pour their episodes into one column."""
    names: dict[str, str] = {}
    for p, spec in zip(policies, specs):
        name = spec.name
        if name in names:
            raise ValueError(f"policies {names[name]!r} and {p!r} are both named {name!r}, so their results would "
                             "share a column; evaluate them in separate calls, or give one another name with "
                             "drake-tactile export-checkpoint RUN OUT --name NAME")  # fmt: skip
        names[name] = p


def run_episode(env, act, object_name: str, seed: int, record_belief: bool = False) -> dict:
    """One episode on ``object_name``; returns the METRICS (plus ``final_belief`` when the
    env has a belief, and the belief after every step when ``record_belief``)."""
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
    out = {"contact_points": info["contact_points"], "information_gain": info["cumulative_gain"],
           "explored_cells": info["explored_cells"], "simulator_failures": failures}  # fmt: skip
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

    def _key(self, spec: PolicySpec, obj: str) -> dict:
        is_mesh = obj not in LIBRARY_OBJECTS
        return {"policy": spec.name, "policy_sha256": spec.fingerprint, "object": _object_key(obj),
                "object_sha256": _sha256(Path(obj)) if is_mesh else "", **self.settings}  # fmt: skip

    def _path(self, key: dict) -> Path:
        return self.directory / (hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:20] + ".json")

    def load(self, spec: PolicySpec, obj: str) -> dict | None:
        """The cell's results (``{metric: {obj: {policy: [values]}}}``), or None."""
        if self.directory is None:
            return None
        key = self._key(spec, obj)
        try:
            part = json.loads(self._path(key).read_text())
        except (OSError, ValueError):
            return None  # absent, or cut short by a kill: run it again
        return part["results"] if part.get("key") == key else None

    def save(self, spec: PolicySpec, obj: str, results: dict) -> None:
        if self.directory is None:
            return
        self.directory.mkdir(parents=True, exist_ok=True)
        key = self._key(spec, obj)
        path = self._path(key)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps({"key": key, "results": results}))
        os.replace(tmp, path)  # atomic: a kill leaves the old part or the new one, never half of one


def _cell(results: dict, policy: str, obj: str) -> dict:
    """The (policy, object) cell of a results dict, as a results dict of its own."""
    key = _object_key(obj)
    return {m: {key: ({policy: table[key][policy]} if policy in table[key] else {})} for m, table in results.items()}


def evaluate(
    policies: Sequence[str] = POLICY_NAMES,
    objects: Sequence[str] = LIBRARY_OBJECTS,
    trials: int = 10,
    seed: int = 0,
    episode_steps: int = 120,
    policies_dir: str | Path = MODELS_POLICIES,
    progress: bool = True,
    workers: int = 1,
    stochastic: bool = False,
    parts_dir: str | Path | None = None,
) -> dict:
    """Runs every policy on every object ``trials`` times (``stochastic``: see
    ``resolve_policy``). Returns ``{metric: {obj: {policy: [values]}}}`` for each of
    METRICS and ``belief_top1`` (which holds only the policies with a belief, on the
    training objects).

    ``workers`` > 1 spreads the (policy, object) pairs over that many processes, so one
    policy's evaluation uses them too. Each (object, trial) episode is seeded on its own
    (``seed`` + trial), so the results are the same for any ``workers``.

    ``parts_dir``: each finished (policy, object) cell is saved there at once, and cells
    already there from an earlier call with the same settings are loaded, not run again
    (see ``_PartCache``); an evaluation that is stopped loses only its unfinished cells."""
    import dataclasses

    from tqdm import tqdm

    if trials < 1:
        raise ValueError(f"trials = {trials!r} must be >= 1")
    _check_objects(objects)
    specs = [resolve_policy(p, policies_dir, stochastic) for p in policies]  # fail before any simulation
    _check_policy_names(policies, specs)
    if workers > 1 and len(policies) * len(objects) > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        cache = _PartCache(parts_dir, trials, seed, episode_steps, stochastic)
        cells = {(p, o): cache.load(spec, o) for p, spec in zip(policies, specs) for o in objects}
        todo = [pair for pair, part in cells.items() if part is None]
        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(_evaluate_star, ([p], [o], trials, seed, episode_steps, policies_dir, False, 1,
                                                    stochastic, parts_dir)): (p, o) for p, o in todo}  # fmt: skip
            with tqdm(total=len(cells) * trials, initial=(len(cells) - len(todo)) * trials, desc="evaluating",
                      unit="episode", disable=not progress) as bar:  # fmt: skip
                for done in as_completed(futures):
                    cells[futures[done]] = done.result()
                    bar.update(trials)
        return merge_results(*cells.values())

    from drake_tactile.config import StationConfig
    from drake_tactile.rl.env import TactileExploreEnv

    cache = _PartCache(parts_dir, trials, seed, episode_steps, stochastic)
    results = {k: {_object_key(o): {} for o in objects} for k in METRICS + ("belief_top1",)}
    bar = tqdm(total=len(specs) * len(objects) * trials, desc="evaluating", unit="episode", disable=not progress)
    for spec in specs:
        todo = []
        for obj in objects:
            part = cache.load(spec, obj)
            if part is None:
                todo.append(obj)
                continue
            for metric, table in part.items():
                results[metric][_object_key(obj)].update(table[_object_key(obj)])
            bar.update(trials)
        library = [o for o in todo if o in LIBRARY_OBJECTS]
        meshes = [o for o in todo if o not in LIBRARY_OBJECTS]
        envs = []
        if library:
            envs.append((TactileExploreEnv(library, spec.observation, episode_steps, encoder=spec.encoder,
                                           with_belief=False), library))  # fmt: skip
        for mesh in meshes:
            cfg = dataclasses.replace(StationConfig(), objects=[], object="user", user_mesh=str(mesh),
                                      user_mesh_size=0.12)  # fmt: skip
            envs.append((TactileExploreEnv(["user"], spec.observation, episode_steps, station_config=cfg,
                                           encoder=spec.encoder, with_belief=False), [mesh]))  # fmt: skip
        for env, objs in envs:
            for obj in objs:
                for trial in range(trials):
                    act = spec.make_act(seed + trial)
                    name = obj if obj in LIBRARY_OBJECTS else "user"
                    ep = run_episode(env, act, name, seed + trial)
                    for k in METRICS:
                        results[k][_object_key(obj)].setdefault(spec.name, []).append(ep[k])
                    names = env.exploration.reference_names
                    if "final_belief" in ep and obj in names:
                        # Strictly highest: a uniform belief (nothing touched) names no object.
                        b = ep["final_belief"]
                        k = names.index(obj)
                        top1 = float(b[k] > np.delete(b, k).max())
                        results["belief_top1"][obj].setdefault(spec.name, []).append(top1)
                    bar.update()
                cache.save(spec, obj, _cell(results, spec.name, obj))
            env.close()
    bar.close()
    return results


def merge_results(*parts: dict) -> dict:
    """One results dict from several ``evaluate`` results of different policies on the
    same objects (for example runs made on different machines or at different times)."""
    merged = {metric: {obj: dict(row) for obj, row in table.items()} for metric, table in parts[0].items()}
    for part in parts[1:]:
        for metric, table in part.items():
            for obj, row in table.items():
                merged.setdefault(metric, {}).setdefault(obj, {}).update(row)
    return merged


def load_results_for_update(out_dir: str | Path, objects: Sequence[str], trials: int) -> dict:
    """The results.json already in ``out_dir``, checked to be mergeable with a new
    evaluation of ``objects`` over ``trials`` (same objects, same trial count), so that a
    retrained policy's column can replace the old one without re-running the others.
    Raises before any simulation when it is not; an absent file gives ``{}``."""
    path = Path(out_dir) / "results.json"
    if not path.is_file():
        return {}
    try:
        old = json.loads(path.read_text())
        rows = old["contact_points"]
    except (ValueError, KeyError, TypeError) as e:
        raise ValueError(f"{path} is not an evaluate results.json ({e!r}); use another --out") from None
    keys = [_object_key(o) for o in objects]
    if sorted(rows) != sorted(keys):
        raise ValueError(f"{path} holds objects {sorted(rows)}, not the requested {sorted(keys)}; "
                         "evaluate the same objects or use another --out")  # fmt: skip
    counts = {len(v) for row in rows.values() for v in row.values()}
    if counts != {trials}:
        raise ValueError(f"{path} holds {'/'.join(map(str, sorted(counts)))} trials per cell, not --trials {trials}; "
                         "use the same --trials or another --out")  # fmt: skip
    return old


def _evaluate_star(args):
    import torch

    torch.set_num_threads(1)  # one worker per core: no oversubscription by torch's pool
    return evaluate(*args)


def summarize(results: dict) -> dict:
    """Means and standard deviations: {metric: {obj: {policy: (mean, std)}}}."""
    return {
        metric: {obj: {p: (float(np.mean(v)), float(np.std(v))) for p, v in row.items()} for obj, row in table.items()}
        for metric, table in results.items()
    }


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
        out[obj] = {"difference": float(x.mean() - y.mean()), "ci95": (float(ci.low), float(ci.high)),
                    "p_value": float(test.pvalue)}  # fmt: skip
    return out


def write_table3(results: dict, out_dir: str | Path) -> dict[str, Path]:
    """results.json, table3.csv, table3.md (contact points, information gain, explored
    cells, the belief's top-1 rate where there is one, and SDP − DR with Welch's test
    where both are there) and table3_heatmap.png
    (contact points and information gain) in ``out_dir``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = summarize(results)
    objects = list(summary["information_gain"])
    policies = list(next(iter(summary["information_gain"].values())))
    metrics = [m for m in ("contact_points", "information_gain", "explored_cells") if m in summary]
    paths = {"json": out_dir / "results.json"}
    paths["json"].write_text(json.dumps(results, indent=1))
    with (out_dir / "table3.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["metric", "object"] + [f"{p}_{s}" for p in policies for s in ("mean", "std")])
        for metric in metrics:
            for obj in objects:
                w.writerow([metric, obj] + [f"{x:.2f}" for p in policies for x in summary[metric][obj][p]])
    paths["csv"] = out_dir / "table3.csv"
    lines = []
    titles = {"contact_points": "Explored area (non-overlapping contact points, the paper's Table III measure)",
              "information_gain": "Accumulated information gain (Eq. 7, nats)",
              "explored_cells": "Explored voxel cells (distinct cells with a contact)"}  # fmt: skip
    for metric in metrics:
        title = titles[metric]
        lines += [f"### {title}, mean ± std over {len(next(iter(results[metric].values()))[policies[0]])} trials",
                  "", "| object | " + " | ".join(policies) + " |", "|---" * (len(policies) + 1) + "|"]  # fmt: skip
        for obj in objects:
            row = summary[metric][obj]
            best = max(row[p][0] for p in policies)
            cells = [(f"**{row[p][0]:.1f}**" if row[p][0] == best else f"{row[p][0]:.1f}") + f" ± {row[p][1]:.1f}"
                     for p in policies]  # fmt: skip
            lines.append(f"| {obj} | " + " | ".join(cells) + " |")
        lines.append("")
    belief = {o: row for o, row in results.get("belief_top1", {}).items() if row}
    if belief:
        lines += ["### Belief: fraction of trials whose final belief is strictly highest on the true object", "",
                  "| object | " + " | ".join(next(iter(belief.values()))) + " |",
                  "|---" * (len(next(iter(belief.values()))) + 1) + "|"]  # fmt: skip
        for obj, row in belief.items():
            lines.append(f"| {obj} | " + " | ".join(f"{np.mean(v):.2f}" for v in row.values()) + " |")
        lines.append("")
    sdp_vs_dr = compare_policies(results, "sdp", "dr") if "contact_points" in results else {}
    if sdp_vs_dr:
        # The paper's central claim is SDP above DR; say per object whether the trials show it.
        lines += ["### SDP − DR, contact points: difference of means, its 95% interval and Welch's p", "",
                  "| object | SDP − DR | 95% interval | p |", "|---|---|---|---|"]  # fmt: skip
        for obj, c in sdp_vs_dr.items():
            lines.append(f"| {obj} | {c['difference']:+.1f} | [{c['ci95'][0]:+.1f}, {c['ci95'][1]:+.1f}] | "
                         f"{c['p_value']:.3f} |")  # fmt: skip
        lines.append("")
    (out_dir / "table3.md").write_text("\n".join(lines))
    paths["md"] = out_dir / "table3.md"

    panels = [m for m in ("contact_points", "information_gain") if m in summary]
    fig, axes = plt.subplots(1, len(panels), figsize=(len(panels) * (1.5 + 0.9 * len(policies)),
                                                      0.8 + 0.5 * len(objects)), squeeze=False)  # fmt: skip
    for ax, metric in zip(axes[0], panels):
        data = np.array([[summary[metric][o][p][0] for p in policies] for o in objects])
        im = ax.imshow(data, cmap="viridis", aspect="auto")
        ax.set_xticks(range(len(policies)), policies)
        ax.set_yticks(range(len(objects)), objects)
        for i in range(len(objects)):
            for j in range(len(policies)):
                ax.text(j, i, f"{data[i, j]:.0f}", ha="center", va="center",
                        color="white" if data[i, j] < data.max() * 0.6 else "black", fontsize=8)  # fmt: skip
        ax.set_xlabel("policy")
        ax.set_ylabel("test object")
        ax.set_title({"contact_points": "Contact points (Table III measure)",
                      "information_gain": "Information gain (nats)"}[metric])  # fmt: skip
        fig.colorbar(im, ax=ax)
    fig.tight_layout()
    fig.savefig(out_dir / "table3_heatmap.png", dpi=100)
    plt.close(fig)
    paths["png"] = out_dir / "table3_heatmap.png"
    return paths


def belief_plot(policy: str = "sdp", object_name: str = "box", seed: int = 0, out: str | Path = "belief.png",
                episode_steps: int = 120, policies_dir: str | Path = MODELS_POLICIES,
                stochastic: bool = False) -> Path:  # fmt: skip
    """The Fig. 11 analogue: the belief over the reference objects after each step of
    one episode of ``policy`` on ``object_name``, as a PNG (and the numbers as JSON).
    ``stochastic``: sampled actions seeded with ``seed`` (see ``resolve_policy``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from drake_tactile.rl.env import TactileExploreEnv

    spec = resolve_policy(policy, policies_dir, stochastic)
    env = TactileExploreEnv([object_name], spec.observation, episode_steps, encoder=spec.encoder, with_belief=True)
    ep = run_episode(env, spec.make_act(seed), object_name, seed, record_belief=True)
    names = env.exploration.reference_names
    env.close()
    t = np.arange(len(ep["belief"])) * env.exploration.config.action_period
    fig, ax = plt.subplots(figsize=(6, 3.5))
    for k, name in enumerate(names):
        ax.plot(t, ep["belief"][:, k], label=name, lw=2 if name == object_name else 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("belief")
    ax.set_ylim(0, 1)
    actions = f"sampled actions, seed {seed}" if stochastic else "mean actions"
    ax.set_title(f"Belief during a {spec.name} episode ({actions}); ground truth: {object_name}", fontsize=10)
    ax.legend(loc="upper left", ncol=len(names), fontsize=8)
    fig.tight_layout()
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=100)
    plt.close(fig)
    (out.with_suffix(".json")).write_text(json.dumps({"object": object_name, "policy": spec.name, "names": names,
                                                      "stochastic": stochastic, "seed": seed,
                                                      "contact_points": ep["contact_points"],
                                                      "belief": ep["belief"].tolist()}))  # fmt: skip
    return out
