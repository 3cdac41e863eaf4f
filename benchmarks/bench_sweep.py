"""The overhead of a sweep on Ray against running the same trainings by hand.

Usage: python benchmarks/bench_sweep.py [--steps 300] [--repeats 2] [--workers 2]
       [--out benchmarks/results/bench_sweep/bench_sweep.json]

Four short DR trainings (seeds 0-3, ``--steps`` env steps each, from scratch) run

* by hand: ``drake-tactile train-policy --config RECIPE --seed S --out DIR`` as
  subprocesses, ``--workers`` at a time (the next starts as soon as one ends);
* as a sweep: ``drake-tactile sweep SWEEP.yaml --num-cpus WORKERS`` (a local Ray started
  by the command, one task per training, training only: no objects),

each end to end as a command (Python start-up, imports, Ray's start, the trainings, the
shutdown). The two are run alternately ``--repeats`` times, so that a change of the
machine's load hits both; the result is the ratio sweep / by hand of each pair and of the
sums (target: at most 1.15). The load average before and after each run is recorded.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

RECIPE = """\
variant: dr
total_steps: {steps}
episode_steps: 20
learning_starts: {learning_starts}
checkpoint_every: {steps}
buffer_size: {steps}
"""

SWEEP = """\
variants:
  - {{name: dr, recipe: {recipe}}}
seeds: [0, 1, 2, 3]
objects: []
"""

CLI = [sys.executable, "-m", "drake_tactile.cli"]


def by_hand(recipe: Path, out: Path, workers: int) -> float:
    """Wall seconds of the four trainings as subprocesses, ``workers`` at a time."""
    todo = [(seed, out / f"seed{seed}") for seed in range(4)]
    running: list[subprocess.Popen] = []
    t0 = time.monotonic()
    while todo or running:
        while todo and len(running) < workers:
            seed, run_dir = todo.pop(0)
            command = CLI + ["train-policy", "--config", str(recipe), "--seed", str(seed), "--out", str(run_dir)]
            running.append(subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        time.sleep(0.05)
        for p in [p for p in running if p.poll() is not None]:
            if p.returncode != 0:
                raise SystemExit(f"{' '.join(p.args)} failed ({p.returncode})")
            running.remove(p)
    return time.monotonic() - t0


def sweep(config: Path, out: Path, workers: int) -> float:
    """Wall seconds of ``drake-tactile sweep`` of the same four trainings."""
    command = CLI + ["sweep", str(config), "--out", str(out), "--num-cpus", str(workers), "--no-progress"]
    t0 = time.monotonic()
    done = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if done.returncode != 0:
        raise SystemExit(f"{' '.join(command)} failed:\n{done.stderr[-2000:]}")
    return time.monotonic() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=300, help="env steps of each training (default 300)")
    parser.add_argument("--repeats", type=int, default=2, help="pairs of runs (by hand, sweep), alternating")
    parser.add_argument("--workers", type=int, default=2, help="trainings at a time / Ray CPUs (default 2)")
    parser.add_argument("--out", default="benchmarks/results/bench_sweep/bench_sweep.json", help="JSON of the results")
    args = parser.parse_args()
    root = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    recipe = root / "dr_short.yaml"
    recipe.write_text(RECIPE.format(steps=args.steps, learning_starts=max(1, args.steps // 3)))
    config = root / "sweep.yaml"
    config.write_text(SWEEP.format(recipe=recipe))
    runs = []
    try:
        for k in range(args.repeats):
            for kind, fn, target in (("by_hand", by_hand, recipe), ("sweep", sweep, config)):
                load_before = os.getloadavg()[0]
                wall = fn(target, root / f"{kind}{k}", args.workers)
                runs.append(
                    {
                        "kind": kind,
                        "repeat": k,
                        "wall_seconds": round(wall, 2),
                        "load_before": round(load_before, 2),
                        "load_after": round(os.getloadavg()[0], 2),
                    }
                )
                print(json.dumps(runs[-1]), flush=True)
    finally:
        shutil.rmtree(root, ignore_errors=True)
    pairs = [(h["wall_seconds"], s["wall_seconds"]) for h, s in zip(runs[::2], runs[1::2])]
    result = {
        "command": "python " + " ".join(sys.argv),
        "steps": args.steps,
        "trainings": 4,
        "workers": args.workers,
        "cpu_count": os.cpu_count(),
        "runs": runs,
        "ratio_per_pair": [round(s / h, 3) for h, s in pairs],
        "ratio_of_sums": round(sum(s for _, s in pairs) / sum(h for h, _ in pairs), 3),
        "target": 1.15,
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("ratio_per_pair", "ratio_of_sums", "target")}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
