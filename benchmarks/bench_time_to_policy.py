"""Time to a trained policy: wall-clock until a training run reaches the committed DR's level.

Usage: python benchmarks/bench_time_to_policy.py --run runs/dr_fast [--run ...]
       [--baseline models/policies/dr] [--window 20] [--json] [--out FILE] [--plot FILE]

The level is the baseline's final training level: the mean ``contact_points`` of the
last ``--window`` episodes of its ``episodes.csv`` (the committed DR: 606.8). A run
reaches it at the first episode whose running mean over the last ``--window`` episodes
is at least the level; the benchmark reports that episode's env steps and cumulative
wall seconds (``wall_seconds`` restarts at every resumed session, so the sessions are
added up), for the baseline from its own history and for each ``--run``.

The baseline's history was recorded under load (its first session ran beside another
training, at about half its speed alone), so its time is also given at the steps/s of its
fastest session (``timing.json``), which is the conservative figure the speed-up is
judged on. The runs are read as they are, finished or not: a run that has not reached
the level yet reports ``null``. The committed run (``runs/dr_fast``, ``configs/train/dr_fast.yaml``):
``benchmarks/results/bench_time_to_policy/dr_fast.json`` and ``dr_fast.png`` (docs/learner.md).
"""

from __future__ import annotations

import argparse
import csv
import json
from pathlib import Path

import numpy as np


def read_curve(run_dir: Path) -> dict:
    """Steps, cumulative wall seconds and contact points per episode of a run or policy folder."""
    path = run_dir / "episodes.csv"
    if not path.is_file():
        raise SystemExit(f"{path} does not exist: --run and --baseline take a training run or policy directory")
    rows = list(csv.DictReader(path.open()))
    if not rows:
        raise SystemExit(f"{path} has no episodes yet")
    steps = np.array([int(r["timesteps"]) for r in rows])
    wall = np.array([float(r["wall_seconds"]) for r in rows])
    points = np.array([float(r["contact_points"]) for r in rows])
    # Each resumed session counts wall_seconds from 0 again: add the sessions up.
    cumulative = wall.copy()
    offset = 0.0
    for i in range(1, len(wall)):
        if wall[i] < wall[i - 1]:
            offset += wall[i - 1]
        cumulative[i] = wall[i] + offset
    return {"steps": steps, "wall": cumulative, "points": points}


def running_mean(points: np.ndarray, window: int) -> np.ndarray:
    """Mean of the last ``window`` episodes at each episode (NaN before ``window`` episodes)."""
    out = np.full(len(points), np.nan)
    if len(points) >= window:
        out[window - 1 :] = np.convolve(points, np.ones(window) / window, "valid")
    return out


def time_to_level(curve: dict, level: float, window: int) -> dict:
    """Steps and wall seconds at the first episode whose running mean reaches ``level``."""
    mean = running_mean(curve["points"], window)
    reached = np.flatnonzero(mean >= level)
    out = {
        "episodes": len(curve["points"]),
        "steps": int(curve["steps"][-1]),
        "wall_s": round(float(curve["wall"][-1]), 1),
        "last_window_mean": round(float(np.nanmean(curve["points"][-window:])), 1),
        "steps_to_level": None,
        "wall_s_to_level": None,
    }
    if len(reached):
        i = int(reached[0])
        out["steps_to_level"] = int(curve["steps"][i])
        out["wall_s_to_level"] = round(float(curve["wall"][i]), 1)
    return out


def fastest_session_rate(run_dir: Path) -> float | None:
    """Env steps per wall second of the run's fastest session (timing.json), if recorded."""
    path = run_dir / "timing.json"
    if not path.is_file():
        return None
    sessions = json.loads(path.read_text())["sessions"]
    rates = [(s["end_steps"] - s["start_steps"]) / s["wall_seconds"] for s in sessions if s["wall_seconds"] > 0]
    return max(rates) if rates else None


def plot(curves: dict, level: float, window: int, path: Path) -> None:
    from drake_tactile.figures import save_figure, subplots

    fig, (ax_wall, ax_steps) = subplots(1, 2, figsize=(11, 4), sharey=True)
    for name, curve in curves.items():
        mean = running_mean(curve["points"], window)
        ax_wall.plot(curve["wall"] / 60, mean, label=name)
        ax_steps.plot(curve["steps"] / 1000, mean, label=name)
    for ax in (ax_wall, ax_steps):
        ax.axhline(level, color="k", ls="--", lw=1, label=f"level {level:.1f}")
        ax.grid(alpha=0.3)
    ax_wall.set_xlabel("wall minutes (as recorded)")
    ax_steps.set_xlabel("env steps (thousands)")
    ax_wall.set_ylabel(f"contact points, mean of last {window} episodes")
    ax_steps.legend()
    fig.suptitle("Time to the committed DR's training level")
    save_figure(fig, path, dpi=110)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", action="append", required=True, help="training run directory (repeatable)")
    parser.add_argument("--baseline", default="models/policies/dr", help="the committed recipe's policy folder")
    parser.add_argument("--window", type=int, default=20, help="episodes in the running mean (default 20)")
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--out", help="also write the JSON to this file")
    parser.add_argument("--plot", help="write the curves to this PNG")
    args = parser.parse_args()
    if args.window < 1:
        raise SystemExit(f"--window {args.window}: must be >= 1")

    baseline_dir = Path(args.baseline)
    baseline = read_curve(baseline_dir)
    level = float(np.mean(baseline["points"][-args.window :]))
    result = {"level": round(level, 1), "window": args.window, "baseline": str(baseline_dir), "runs": {}}
    base = time_to_level(baseline, level, args.window)
    rate = fastest_session_rate(baseline_dir)
    if rate and base["steps_to_level"] is not None:
        base["fastest_session_steps_per_s"] = round(rate, 2)
        base["wall_s_to_level_at_fastest_rate"] = round(base["steps_to_level"] / rate, 1)
    result["baseline_result"] = base
    curves = {f"baseline {baseline_dir.name}": baseline}
    for run in args.run:
        run_dir = Path(run)
        curve = read_curve(run_dir)
        curves[run_dir.name] = curve
        r = time_to_level(curve, level, args.window)
        if r["wall_s_to_level"] is not None:
            r["speedup_vs_recorded"] = round(base["wall_s_to_level"] / r["wall_s_to_level"], 2)
            if "wall_s_to_level_at_fastest_rate" in base:
                r["speedup_vs_fastest_rate"] = round(base["wall_s_to_level_at_fastest_rate"] / r["wall_s_to_level"], 2)
        result["runs"][run] = r

    for name, r in [("baseline", base)] + list(result["runs"].items()):
        print(f"{name}: {r}")
    if args.plot:
        plot(curves, level, args.window, Path(args.plot))
        print(f"wrote {args.plot}")
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    if args.json:
        print(json.dumps(result))


if __name__ == "__main__":
    main()
