"""The plant's time step, chosen by a measured study (docs/time_step_study.md).

For every library object and every trial, the committed DR policy (``models/policies/dr``,
actions sampled from its squashed Gaussian with the trial's seed, as Table III's sampled
trials) runs one 120-step episode at each time step: the reference 0.01 s (main at
56b974d, ``configs/station/main_56b974d.yaml``) and the candidates. Everything else in
the StationConfig is the reference's. Per episode it records

* ``contact_points``: Table III's measure (cloud points above the table);
* ``touch_samples``: the (sample, pad) pairs whose touch flag was set (every one is
  added to, merged into or dropped by the cloud: points + merged + dropped);
* the distance of every object point of the cloud to the object's surface (mm);
* the first contact point of the episode (the cloud's first point) and the distance
  between it and the reference's first point of the same trial (mm);
* simulator failures, and the CPU time of the episode.

The acceptance rule is fixed in docs/time_step_study.md before any result and applied
by ``verdict()`` below; the script prints the verdict and writes the numbers to
``benchmarks/results/time_step_study/`` (``episodes.jsonl``: every episode; ``results.json``: the
verdicts; ``summary.md``: the tables) and the plots to ``docs/img/time_step_*.png``.

Usage: python benchmarks/time_step_study.py [--trials 3] [--time-steps 0.02 0.025] [--unsampled] [--jobs 2]
"""

from __future__ import annotations

import argparse
import json
import math
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BASELINE_CONFIG = ROOT / "configs" / "station" / "main_56b974d.yaml"
REFERENCE_TIME_STEP = 0.01
TABLE_HEIGHT = 0.005  # points at or below this z are table contacts (as ExplorationReward)


def config_label(time_step: float, sampled: bool) -> str:
    """ "0.02" for a time step with sampled output ports (Drake's default), "0.02u" without."""
    return f"{time_step:g}" + ("" if sampled else "u")


def parse_label(label: str) -> tuple[float, bool]:
    """Inverse of config_label."""
    return (float(label[:-1]), False) if label.endswith("u") else (float(label), True)


REFERENCE = config_label(REFERENCE_TIME_STEP, True)


def run_trial(args) -> dict:
    """One episode: (object, config label, trial) -> its measures."""
    obj, label, trial, policy_dir, episode_steps = args
    time_step, sampled = parse_label(label)
    import torch
    import trimesh

    from drake_tactile.config import load_config
    from drake_tactile.objects import load_object_mesh
    from drake_tactile.perception import CLOUD
    from drake_tactile.rl.env import TactileExploreEnv
    from drake_tactile.rl.policy_io import load_policy

    torch.set_num_threads(1)
    cfg = load_config(BASELINE_CONFIG)
    cfg.plant.time_step = time_step  # MultibodyPlantConfig is a pybind class, not a dataclass
    cfg.plant.use_sampled_output_ports = sampled
    cfg.validate()
    env = TactileExploreEnv(
        objects=[obj], observation="robot", with_belief=False, station_config=cfg, episode_steps=episode_steps
    )
    act = load_policy(policy_dir).stochastic(trial)
    start = time.process_time()
    observation, info = env.reset(seed=trial, options={"object": obj})
    failures = 0
    for _ in range(episode_steps):
        observation, _, terminated, truncated, info = env.step(act(observation))
        failures += int(info["simulator_failure"])
        if terminated or truncated:
            break
    cpu = time.process_time() - start
    context = env.simulator.get_context()
    state = env.exploration.GetSubsystemByName(CLOUD).cloud_state(context)
    points = state.points
    p_WO = np.asarray(cfg.object_position, dtype=float)
    on_object = points[points[:, 2] > TABLE_HEIGHT]
    mesh = load_object_mesh(obj)
    if len(on_object):
        _, dist, _ = trimesh.proximity.closest_point(mesh, on_object - p_WO)
    else:
        dist = np.zeros(0)
    env.close()
    return {
        "object": obj,
        "config": label,
        "time_step": time_step,
        "sampled_output_ports": sampled,
        "trial": trial,
        "episode_steps": episode_steps,
        "contact_points": int(info["contact_points"]),
        "touch_samples": int(len(points) + state.merged + state.dropped),
        "surface_distance_mm": (1e3 * dist).tolist(),
        "first_point": points[0].tolist() if len(points) else None,
        "simulator_failures": failures,
        "cpu_s": cpu,
    }


def two_sample_se(a, b) -> float:
    """Standard error of mean(a) - mean(b) for independent samples."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return math.sqrt(a.var(ddof=1) / len(a) + b.var(ddof=1) / len(b))


def _label(row: dict) -> str:
    return row.get("config") or config_label(row["time_step"], row.get("sampled_output_ports", True))


def verdict(rows: list[dict], objects, candidate: str) -> dict:
    """The acceptance rule of docs/time_step_study.md for one candidate configuration."""
    ref = [r for r in rows if _label(r) == REFERENCE]
    cand = [r for r in rows if _label(r) == candidate]
    checks = {}
    per_object = {}
    for obj in objects:
        a = [r["contact_points"] for r in cand if r["object"] == obj]
        b = [r["contact_points"] for r in ref if r["object"] == obj]
        se = two_sample_se(a, b)
        diff = float(np.mean(a) - np.mean(b))
        per_object[obj] = {
            "ref_mean": float(np.mean(b)),
            "cand_mean": float(np.mean(a)),
            "diff": diff,
            "se": se,
            "within_3se": abs(diff) <= 3 * se,
        }
    checks["per_object_contact_points_within_3se"] = all(v["within_3se"] for v in per_object.values())
    pooled = {}
    for measure in ("contact_points", "touch_samples"):
        total_ref = sum(r[measure] for r in ref)
        total_cand = sum(r[measure] for r in cand)
        change = (total_cand - total_ref) / total_ref if total_ref else float("inf")
        pooled[measure] = {"ref_total": total_ref, "cand_total": total_cand, "relative_change": change}
        checks[f"pooled_{measure}_within_15pct"] = abs(change) <= 0.15
    d_ref = np.concatenate([r["surface_distance_mm"] for r in ref] or [np.zeros(0)])
    d_cand = np.concatenate([r["surface_distance_mm"] for r in cand] or [np.zeros(0)])

    def q(d, p):  # NaN (so the check fails) without any object point
        return float(np.percentile(d, p)) if d.size else float("nan")

    dist = {
        "ref_median": q(d_ref, 50),
        "cand_median": q(d_cand, 50),
        "ref_p95": q(d_ref, 95),
        "cand_p95": q(d_cand, 95),
    }
    checks["median_surface_distance_within_0.5mm"] = dist["cand_median"] <= dist["ref_median"] + 0.5
    checks["p95_surface_distance_within_1mm"] = dist["cand_p95"] <= dist["ref_p95"] + 1.0
    checks["no_simulator_failures"] = sum(r["simulator_failures"] for r in cand) == 0
    first = []
    by_key = {(r["object"], r["trial"]): r for r in ref}
    for r in cand:
        other = by_key.get((r["object"], r["trial"]))
        if other and r["first_point"] and other["first_point"]:
            first.append(1e3 * float(np.linalg.norm(np.subtract(r["first_point"], other["first_point"]))))
    cpu_ref = sum(r["cpu_s"] for r in ref)
    cpu_cand = sum(r["cpu_s"] for r in cand)
    return {
        "config": candidate,
        "accepted": all(checks.values()),
        "checks": checks,
        "per_object": per_object,
        "pooled": pooled,
        "surface_distance_mm": dist,
        "first_point_shift_mm": {
            "median": float(np.median(first)) if first else None,
            "p90": float(np.percentile(first, 90)) if first else None,
            "n": len(first),
        },
        "cpu_ratio_ref_over_cand": cpu_ref / cpu_cand if cpu_cand else None,
    }


def plot(rows: list[dict], objects, labels, out_dir: Path) -> list[Path]:
    from drake_tactile.figures import save_figure, subplots

    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    fig, ax = subplots(figsize=(10, 4))
    width = 0.8 / len(labels)
    for j, label in enumerate(labels):
        means, errs = [], []
        for obj in objects:
            v = np.array([r["contact_points"] for r in rows if r["object"] == obj and _label(r) == label], float)
            means.append(v.mean())
            errs.append(v.std(ddof=1) / math.sqrt(len(v)))
        ax.bar(
            np.arange(len(objects)) + (j - (len(labels) - 1) / 2) * width,
            means,
            width,
            yerr=errs,
            capsize=2,
            label=_legend(label),
        )
    ax.set_xticks(np.arange(len(objects)), objects)
    ax.set_ylabel("contact points (mean ± SE)")
    ax.set_title("DR policy, sampled actions: contact points per object")
    ax.legend(fontsize=8)
    paths.append(save_figure(fig, out_dir / "time_step_contact_points.png", dpi=110))

    fig, axes = subplots(1, 2, figsize=(10, 3.8))
    bins = np.linspace(0, 6, 61)
    ref = {(r["object"], r["trial"]): r["touch_samples"] for r in rows if _label(r) == REFERENCE}
    for label in labels:
        sel = [r for r in rows if _label(r) == label]
        d = np.concatenate([r["surface_distance_mm"] for r in sel])
        axes[0].hist(d, bins=bins, histtype="step", density=True, label=_legend(label))
        if label != REFERENCE:
            axes[1].scatter(
                [ref[(r["object"], r["trial"])] for r in sel],
                [r["touch_samples"] for r in sel],
                s=8,
                label=_legend(label),
            )
    lim = max(r["touch_samples"] for r in rows) * 1.05
    axes[1].plot([0, lim], [0, lim], "k:", lw=1)
    axes[0].set_xlabel("distance of a cloud point to the object surface (mm)")
    axes[0].set_ylabel("density")
    axes[0].set_yscale("log")
    axes[0].legend(fontsize=8)
    axes[1].set_xlabel("touch samples at 0.01 s (same trial)")
    axes[1].set_ylabel("touch samples at the candidate")
    axes[1].legend(fontsize=8)
    paths.append(save_figure(fig, out_dir / "time_step_points_touch.png", dpi=110))
    return paths


def markdown(rows: list[dict], objects, labels, verdicts) -> str:
    """The study's tables in markdown (what docs/time_step_study.md quotes)."""
    lines = ["| object | " + " | ".join(_legend(label) for label in labels) + " |", "|---|" + "---|" * len(labels)]
    for obj in objects:
        cells = []
        for label in labels:
            v = np.array([r["contact_points"] for r in rows if r["object"] == obj and _label(r) == label], float)
            cells.append(f"{v.mean():.1f} ± {v.std(ddof=1):.1f}")
        lines.append(f"| {obj} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "| check | " + " | ".join(_legend(v["config"]) for v in verdicts) + " |",
        "|---|" + "---|" * len(verdicts),
    ]
    for check in verdicts[0]["checks"]:
        lines.append(
            f"| {check} | " + " | ".join("pass" if v["checks"][check] else "**fail**" for v in verdicts) + " |"
        )
    rows_of = [
        (
            "objects within 3 SE",
            lambda v: f"{sum(p['within_3se'] for p in v['per_object'].values())} of {len(objects)}",
        ),
        ("pooled contact points change", lambda v: f"{100 * v['pooled']['contact_points']['relative_change']:+.1f}%"),
        ("pooled touch samples change", lambda v: f"{100 * v['pooled']['touch_samples']['relative_change']:+.1f}%"),
        (
            "surface distance median / p95 (mm), reference",
            lambda v: f"{v['surface_distance_mm']['ref_median']:.3f} / {v['surface_distance_mm']['ref_p95']:.2f}",
        ),
        (
            "surface distance median / p95 (mm), candidate",
            lambda v: f"{v['surface_distance_mm']['cand_median']:.3f} / {v['surface_distance_mm']['cand_p95']:.2f}",
        ),
        (
            "first contact point shift, median / p90 (mm)",
            lambda v: f"{v['first_point_shift_mm']['median']:.1f} / {v['first_point_shift_mm']['p90']:.1f}",
        ),
        ("episode CPU time, reference / candidate", lambda v: f"{v['cpu_ratio_ref_over_cand']:.2f}x"),
        ("**accepted**", lambda v: "**yes**" if v["accepted"] else "no"),
    ]
    for name, fn in rows_of:
        lines.append(f"| {name} | " + " | ".join(fn(v) for v in verdicts) + " |")
    return "\n".join(lines) + "\n"


def _legend(label: str) -> str:
    dt, sampled = parse_label(label)
    return f"{dt:g} s" + ("" if sampled else ", unsampled ports")


def main() -> None:
    from drake_tactile.objects import LIBRARY_OBJECTS

    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=3, help="sampled DR trials per object and time step")
    parser.add_argument("--time-steps", type=float, nargs="+", default=[0.02, 0.025], help="candidate time steps (s)")
    parser.add_argument("--objects", nargs="+", default=list(LIBRARY_OBJECTS))
    parser.add_argument("--episode-steps", type=int, default=120)
    parser.add_argument("--policy", default=str(ROOT / "models" / "policies" / "dr"))
    parser.add_argument(
        "--unsampled",
        action="store_true",
        help="also every time step (0.01 included) with use_sampled_output_ports false",
    )
    parser.add_argument("--jobs", type=int, default=2, help="worker processes")
    parser.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "time_step_study"))
    parser.add_argument("--img", default=str(ROOT / "docs" / "img"))
    args = parser.parse_args()
    if args.trials < 2:
        parser.error(f"--trials {args.trials}: need at least 2 for a standard error")
    labels = [REFERENCE] + [config_label(dt, True) for dt in args.time_steps if dt != REFERENCE_TIME_STEP]
    if args.unsampled:
        labels += [config_label(dt, False) for dt in [REFERENCE_TIME_STEP] + args.time_steps]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    # Episodes already run with the same key are reused (the study can be extended or resumed).
    cache = out / "episodes.jsonl"
    done = {}
    if cache.is_file():
        for line in cache.read_text().splitlines():
            r = json.loads(line)
            done[(r["object"], _label(r), r["trial"], r.get("episode_steps", 120))] = r
    jobs = [
        (obj, label, trial, args.policy, args.episode_steps)
        for trial in range(args.trials)
        for obj in args.objects
        for label in labels
        if (obj, label, trial, args.episode_steps) not in done
    ]
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool, cache.open("a") as f:
        for r in pool.map(run_trial, jobs):
            f.write(json.dumps(r) + "\n")
            f.flush()
            done[(r["object"], r["config"], r["trial"], r["episode_steps"])] = r
    rows = [
        done[(obj, label, trial, args.episode_steps)]
        for trial in range(args.trials)
        for obj in args.objects
        for label in labels
    ]
    verdicts = [verdict(rows, args.objects, label) for label in labels[1:]]
    result = {
        "command": "python benchmarks/time_step_study.py "
        + " ".join(
            [
                f"--trials {args.trials}",
                "--time-steps " + " ".join(map(str, args.time_steps)),
                f"--episode-steps {args.episode_steps}",
            ]
            + (["--unsampled"] if args.unsampled else [])
        ),
        "objects": args.objects,
        "configs": labels,
        "trials": args.trials,
        "policy": args.policy,
        "wall_s_new_episodes": time.perf_counter() - start,
        "verdicts": verdicts,
        "episodes": str(cache.relative_to(ROOT) if cache.resolve().is_relative_to(ROOT) else cache),
    }
    (out / "results.json").write_text(json.dumps(result, indent=1))
    (out / "summary.md").write_text(markdown(rows, args.objects, labels, verdicts))
    plot(rows, args.objects, labels, Path(args.img))
    for v in verdicts:
        print(
            json.dumps(
                {
                    k: v[k]
                    for k in (
                        "config",
                        "accepted",
                        "checks",
                        "pooled",
                        "surface_distance_mm",
                        "first_point_shift_mm",
                        "cpu_ratio_ref_over_cand",
                    )
                }
            )
        )
        for obj, p in v["per_object"].items():
            print(
                f"  {obj:12s} ref {p['ref_mean']:7.1f}  cand {p['cand_mean']:7.1f}  diff {p['diff']:+7.1f}  "
                f"3SE {3 * p['se']:6.1f}  {'ok' if p['within_3se'] else 'FAIL'}"
            )


if __name__ == "__main__":
    main()
