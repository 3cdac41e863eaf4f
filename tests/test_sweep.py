"""``drake_tactile.sweep`` on a local Ray of 2 CPUs: a tiny sweep (SDP and DR x 2 seeds x 2
objects) and its seed statistics, a rerun that computes nothing, and a worker killed in the
middle of a training task (Ray retries it, the training resumes from its checkpoint)."""

import csv
import hashlib
import json
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from drake_tactile.cli import main
from drake_tactile.config import ConfigError
from drake_tactile.rl.seed_stats import (
    load_seed_results,
    plot_seed_differences,
    rename_columns,
    seed_statistics,
    seed_table,
)
from drake_tactile.sweep import SweepConfig, SweepVariant, load_sweep_config, run_sweep

ROOT = Path(__file__).resolve().parent.parent

# 200 steps on from the committed policy (a policy trained 200 steps from scratch does not
# reach the object in a 20-step episode), so the tables hold numbers that differ by seed.
TINY_RECIPE = """\
variant: {variant}
init_from: {root}/models/policies/{variant}
contact_reward: 10.0
total_steps: 230200
episode_steps: 20
learning_starts: 50
checkpoint_every: 50
buffer_size: 1000
batch_size: 32
"""

SWEEP = """\
variants:
  - {name: sdp, recipe: sdp.yaml}
  - {name: dr, recipe: dr.yaml}
seeds: [0, 1]
objects: [box, cone]
trials: 2
episode_steps: 20
"""


def _write_sweep(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    for variant in ("sdp", "dr"):
        (folder / f"{variant}.yaml").write_text(TINY_RECIPE.format(variant=variant, root=ROOT))
    (folder / "sweep.yaml").write_text(SWEEP)
    # The same DR runs alone (the fault test's sweep: half the work, the same DR tasks).
    (folder / "dr.sweep.yaml").write_text(SWEEP.replace("  - {name: sdp, recipe: sdp.yaml}\n", ""))
    return folder / "sweep.yaml"


def _episodes(run_dir: Path) -> list[dict]:
    """episodes.csv without its wall-time column (the only one that depends on the machine's load)."""
    rows = list(csv.DictReader((run_dir / "episodes.csv").open()))
    return [{k: v for k, v in r.items() if k != "wall_seconds"} for r in rows]


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The tiny sweep run once, uninterrupted."""
    root = tmp_path_factory.mktemp("sweep")
    config = _write_sweep(root / "config")
    t0 = time.monotonic()
    result = run_sweep(load_sweep_config(config), root / "out", num_cpus=2, progress=False, log=lambda s: None)
    return root, config, result, time.monotonic() - t0


def test_tiny_sweep_table(reference):
    root, config, result, wall = reference
    out = root / "out"
    print(f"tiny sweep: {wall:.0f} s")
    assert len(result.tasks) == 4 + 8
    assert all(t["status"] == "done" and t["attempts"] == 1 and t["computed"] for t in result.tasks.values())
    for seed in (0, 1):
        for variant in ("sdp", "dr"):
            policy = json.loads((out / "runs" / f"seed{seed}" / variant / "policy" / "policy.json").read_text())
            assert policy["total_steps"] == 230200 and policy["seed"] == seed
    # The aggregated table, recomputed from each seed's Table III written by the sweep.
    by_seed = load_seed_results([f"seed {s}={out / f'seed{s}'}" for s in (0, 1)])
    saved = json.loads((out / "seed_stats.json").read_text())
    assert saved["objects"] == ["box", "cone"] and saved["policies"] == ["sdp", "dr"]
    assert saved["seeds"] == ["seed 0", "seed 1"]
    for obj in ("box", "cone"):
        per_seed = {p: [np.mean(by_seed[s]["contact_points"][obj][p]) for s in by_seed] for p in ("sdp", "dr")}
        for p in ("sdp", "dr"):
            assert all(len(by_seed[s]["contact_points"][obj][p]) == 2 for s in by_seed)  # trials
            m = saved["means"][obj][p]
            assert m["per_seed"] == pytest.approx(per_seed[p])
            assert m["mean"] == pytest.approx(np.mean(per_seed[p]))
            sem = np.std(per_seed[p], ddof=1) / np.sqrt(2)
            half = stats.t.ppf(0.975, 1) * sem
            assert m["ci95"] == pytest.approx([np.mean(per_seed[p]) - half, np.mean(per_seed[p]) + half])
        d = saved["difference"][obj]
        assert d["per_seed"] == pytest.approx(np.subtract(per_seed["sdp"], per_seed["dr"]))
        assert d["p_paired"] == pytest.approx(stats.ttest_rel(per_seed["sdp"], per_seed["dr"]).pvalue)
    md = (out / "seed_stats.md").read_text()
    assert "| box |" in md and "paired t-test, 2 seeds" in md
    assert (out / "per_seed.png").stat().st_size > 0
    # Run again: every training and cell is found done, nothing is submitted.
    again = run_sweep(load_sweep_config(config), out, num_cpus=2, progress=False, log=lambda s: None)
    assert {t["status"] for t in again.tasks.values()} == {"skipped"}
    assert json.loads((out / "seed_stats.json").read_text()) == saved


def _kill_when_checkpointed(run_dir: Path, title: str, killed: list, stop: threading.Event) -> None:
    """SIGKILLs the Ray worker whose process title is ``title`` once ``run_dir`` has its
    checkpoint 100 steps on from its start (it ends 200 steps on)."""
    while not stop.is_set():
        if (run_dir / "checkpoints" / "sac_230100_steps.zip").exists():
            for pid in filter(str.isdigit, os.listdir("/proc")):
                try:
                    cmdline = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
                except OSError:
                    continue
                if cmdline == title:
                    steps = max(int(p.stem.split("_")[-2]) for p in (run_dir / "checkpoints").glob("sac_*_steps.zip"))
                    os.kill(int(pid), signal.SIGKILL)
                    killed.append(steps)
                    return
        time.sleep(0.1)


def test_killed_worker_is_retried_and_resumes(reference, tmp_path):
    root, config, ref, _ = reference
    run = tmp_path / "out" / "runs" / "seed1" / "dr"
    killed, stop = [], threading.Event()
    watcher = threading.Thread(target=_kill_when_checkpointed, args=(run, "ray::train seed1 dr", killed, stop))
    watcher.start()
    try:
        sweep = load_sweep_config(config.parent / "dr.sweep.yaml")
        result = run_sweep(sweep, tmp_path / "out", num_cpus=2, progress=False, log=lambda s: None)
    finally:
        stop.set()
        watcher.join()
    assert killed, "the training of seed 1's DR ended before it could be killed"
    tasks = result.tasks
    assert tasks["train seed1 dr"]["status"] == "done" and tasks["train seed1 dr"]["attempts"] == 2
    others = [t for k, t in tasks.items() if k != "train seed1 dr"]
    assert all(t["status"] == "done" and t["attempts"] == 1 for t in others)
    # Every evaluation cell computed once: one part file each, nothing duplicated or lost.
    assert all(t["computed"] for t in tasks.values() if t["kind"] == "evaluate")
    assert len(tasks) == 2 + 4 and len(list((tmp_path / "out" / "parts").rglob("*.json"))) == 4
    # The killed run: resumed from its newest checkpoint, finished 200 steps on, each
    # episode logged once; up to that checkpoint it is the uninterrupted run, step for step.
    sessions = [s for s in json.loads((run / "timing.json").read_text())["sessions"] if "from" not in s]
    resumed_at = sessions[-1]["start_steps"]
    assert len(sessions) == 2 and resumed_at in (230100, 230150, 230200) and resumed_at >= killed[0]
    assert json.loads((run / "policy" / "policy.json").read_text())["total_steps"] == 230200
    rows = _episodes(run)
    steps = [int(r["timesteps"]) for r in rows if int(r["timesteps"]) > 230000]
    assert steps == sorted(set(steps)) and steps[-1] == 230200
    reference_run = root / "out" / "runs" / "seed1" / "dr"
    assert [r for r in rows if int(r["timesteps"]) <= resumed_at] == [
        r for r in _episodes(reference_run) if int(r["timesteps"]) <= resumed_at
    ]
    assert not list((run / "checkpoints").glob("*.partial.*"))
    # What the kill did not touch equals the uninterrupted sweep: seed 0's policy and its cells.
    ours, theirs = (
        r / "runs" / "seed0" / "dr" / "policy" / "policy.safetensors" for r in (tmp_path / "out", root / "out")
    )
    assert _sha(ours) == _sha(theirs)
    for metric in ("information_gain", "contact_points", "explored_cells"):
        for obj in ("box", "cone"):
            assert result.results["seed 0"][metric][obj]["dr"] == ref.results["seed 0"][metric][obj]["dr"]
    assert set(result.results["seed 1"]["contact_points"]["box"]) == {"dr"}
    assert (tmp_path / "out" / "seed_stats.md").is_file()  # one variant: the means, no pair


def test_bad_sweep_configs_name_the_value(tmp_path):
    config = _write_sweep(tmp_path)
    with pytest.raises(ConfigError, match="seeds"):
        SweepConfig(variants=[SweepVariant("a", str(tmp_path / "dr.yaml"))], seeds=[0, 0]).validate()
    with pytest.raises(ConfigError, match="compare"):
        SweepConfig(variants=[SweepVariant("a", "dr")], compare=["a", "b"]).validate()
    with pytest.raises(ConfigError, match="unique"):
        SweepConfig(variants=[SweepVariant("a", "dr"), SweepVariant("a", "sdp")]).validate()
    (tmp_path / "bad.yaml").write_text(SWEEP.replace("sdp.yaml", "nowhere"))
    with pytest.raises(ConfigError, match="nowhere"):  # before Ray starts
        run_sweep(load_sweep_config(tmp_path / "bad.yaml"), tmp_path / "out", progress=False, log=lambda s: None)
    (tmp_path / "bad.yaml").write_text(SWEEP.replace("[box, cone]", "[box, teapot]"))
    with pytest.raises(ConfigError, match="teapot"):
        run_sweep(load_sweep_config(tmp_path / "bad.yaml"), tmp_path / "out", progress=False, log=lambda s: None)
    assert main(["sweep", str(tmp_path / "bad.yaml"), "--out", str(tmp_path / "out")]) == 2
    assert config.is_file()


def test_seed_stats_on_the_committed_seeds(tmp_path, capsys):
    """The committed seed 0 and seed 1 Table III results: what two seeds say."""
    results = ROOT / "docs" / "results"
    seed0, seed1 = results / "table3", results / "seeds" / "seed1"
    assert main(["seed-stats", f"seed 0={seed0}", f"seed 1={seed1}", "--out", str(tmp_path)]) == 0
    saved = json.loads((tmp_path / "seed_stats.json").read_text())
    box = saved["difference"]["box"]
    assert box["welch"][0]["difference"] == pytest.approx(174, abs=1)  # results/seeds/seeds.md's table
    assert box["welch"][1]["difference"] == pytest.approx(100, abs=1)
    assert box["mean"] == pytest.approx((box["per_seed"][0] + box["per_seed"][1]) / 2)
    assert 0 < box["p_paired"] < 1
    # The tetrahedron is the one object where DR is above SDP beyond seed noise (paired p 0.034).
    md = (tmp_path / "seed_stats.md").read_text()
    assert (
        "on 5 of 8 objects on the mean over 2 seeds; beyond seed noise (paired p < 0.05) above on 0 and below on 1"
        in md
    )
    with pytest.raises(ValueError, match="policy 'xdp'"):
        seed_statistics(load_seed_results([f"s={seed0}"]), a="xdp")


def test_per_seed_table_of_the_committed_seeds(tmp_path):
    """``seed_table`` / ``plot_seed_differences`` (``reproduce seeds``' view) on the
    committed seeds, the seed-1 columns renamed to the seed-0 names."""
    results = ROOT / "docs" / "results"
    seed0 = json.loads((results / "table3" / "results.json").read_text())
    seed1 = rename_columns(
        json.loads((results / "seeds" / "seed1" / "results.json").read_text()), {"sdp": "sdp_seed1", "dr": "dr_seed1"}
    )
    renamed = rename_columns(seed1, {"sdp_seed1": "sdp", "dr_seed1": "dr"})
    assert renamed["contact_points"]["box"]["sdp"] == seed1["contact_points"]["box"]["sdp_seed1"]
    table = seed_table({"seed 0": seed0, "seed 1": renamed})
    (box,) = [line for line in table.splitlines() if line.startswith("| box |")]
    assert box.split(" | ")[1].startswith("+174 (") and box.split(" | ")[2].startswith("+100 (")
    assert plot_seed_differences({"seed 0": seed0, "seed 1": renamed}, tmp_path / "d.png").stat().st_size > 0
    with pytest.raises(ValueError, match="no column dr, sdp; the results hold dr_seed1, sdp_seed1"):
        seed_table({"seed 1": seed1})


def test_reproduce_table3_seeds_on_ray(tmp_path):
    """``reproduce table3 --seeds 2``: the committed seed 0 and seed 1 pairs, evaluated as Ray
    tasks (nothing trained), with the seed statistics and the reproduce record."""
    from drake_tactile import reproduce as rp

    budget = rp.Budget(rp.PolicyBudget(objects=("box",), trials=2, episode_steps=6, deterministic=False))
    written = rp.reproduce("table3", tmp_path, budget=budget, seeds=2, num_cpus=2, log=lambda s: None)["table3"]
    stats = json.loads(written["json"].read_text())
    assert stats["seeds"] == ["seed 0", "seed 1"] and stats["policies"] == ["sdp", "dr"]
    assert set(stats["difference"]) == {"box"}
    tasks = json.loads((tmp_path / "tasks.json").read_text())
    trainings = {k: t for k, t in tasks.items() if t["kind"] == "train"}
    assert len(trainings) == 4 and all(t["status"] == "skipped" for t in trainings.values())  # the committed pairs
    assert trainings["train seed1 sdp"]["policy"].endswith("seed1/sdp")
    assert sum(t["kind"] == "evaluate" and t["status"] == "done" for t in tasks.values()) == 4
    record = json.loads(written["record"].read_text())
    assert record["command"].endswith("--seeds 2") and record["seeds"] == 2
    with pytest.raises(ValueError, match="--seeds is for table3"):
        rp.reproduce("fig11", tmp_path, seeds=2)
    with pytest.raises(ValueError, match="give --seeds"):
        rp.reproduce("table3", tmp_path, num_cpus=2)
    with pytest.raises(ValueError, match="--seeds 1 must be >= 2"):
        rp.reproduce("table3", tmp_path, seeds=1)
