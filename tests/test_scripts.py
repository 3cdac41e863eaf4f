"""The analysis scripts in ``scripts/`` that the results folders were made with."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPTS = Path(__file__).resolve().parent.parent / "scripts"


def results(columns: dict[str, list[float]], objects=("box", "cone")) -> dict:
    """An evaluate results.json with these contact-point columns (the same on each object)."""
    table = {o: {p: list(v) for p, v in columns.items()} for o in objects}
    return {"contact_points": table, "information_gain": table, "explored_cells": table,
            "simulator_failures": {o: {p: [0] * len(v) for p, v in columns.items()} for o in objects},
            "belief_top1": {o: {} for o in objects}}  # fmt: skip


def run(script: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPTS / script), *map(str, args)], capture_output=True, text=True)


def test_merge_columns_renames_and_keeps_the_trials(tmp_path):
    committed, run_dir = tmp_path / "committed.json", tmp_path / "run.json"
    committed.write_text(json.dumps(results({"dr": [1, 2, 3], "sdp": [4, 5, 6]})))
    run_dir.write_text(json.dumps(results({"sdp": [7, 8, 9]})))
    done = run("merge_columns.py", tmp_path / "out", f"{committed}:dr", f"sdp (old)={committed}:sdp",
               f"sdp (new)={run_dir}:sdp")  # fmt: skip
    assert done.returncode == 0, done.stderr
    merged = json.loads((tmp_path / "out" / "results.json").read_text())
    assert merged["contact_points"]["cone"] == {"dr": [1, 2, 3], "sdp (old)": [4, 5, 6], "sdp (new)": [7, 8, 9]}
    assert "| sdp (new) |" in (tmp_path / "out" / "table3.md").read_text().replace("| dr | sdp (old) ", "")

    # The Welch comparison of two of its columns, as the results READMEs quote it.
    table = run("seed_table.py", f"new={tmp_path / 'out' / 'results.json'}", "--a", "sdp (new)", "--b", "dr")
    assert table.returncode == 0, table.stderr
    assert "| cone | +6 (" in table.stdout


@pytest.mark.parametrize(
    "columns, message",
    [
        (["{c}:ppo"], "has no policy 'ppo'; it has dr"),
        (["{c}:dr", "b={other}:dr"], "holds objects ['ball'], not ['box', 'cone']"),
        (["{c}:dr", "b={short}:dr"], "different trial counts ([1, 2])"),
        (["{c}:dr", "{c}:dr"], "column names repeat"),
        (["{c}"], "is not [NEW NAME=]results.json:POLICY"),
        (["{tmp}/nowhere.json:dr"], "is not an evaluate results.json"),
    ],
)
def test_merge_columns_refuses_columns_that_do_not_fit(tmp_path, columns, message):
    paths = {"c": tmp_path / "c.json", "other": tmp_path / "other.json", "short": tmp_path / "short.json"}
    paths["c"].write_text(json.dumps(results({"dr": [1, 2]})))
    paths["other"].write_text(json.dumps(results({"dr": [1, 2]}, objects=("ball",))))
    paths["short"].write_text(json.dumps(results({"dr": [1]})))
    done = run("merge_columns.py", tmp_path / "out", *(c.format(tmp=tmp_path, **paths) for c in columns))
    assert done.returncode == 2 and message in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()  # nothing written


def test_training_windows_tells_false_completion_episodes_apart(tmp_path):
    from drake_tactile.rl.train import EPISODE_COLUMNS

    new, old = tmp_path / "new", tmp_path / "old"
    new.mkdir(), old.mkdir()
    (new / "episodes.csv").write_text(",".join(EPISODE_COLUMNS) + "\n10,box,1,1,0,1,100,\n20,box,1,1,0,1,300,ball\n")
    (old / "episodes.csv").write_text(",".join(EPISODE_COLUMNS[:-1]) + "\n10,box,1,1,0,1,100\n")
    (old / "config.yaml").write_text("variant: sdp\nfalse_completion_probability: 0.3\n")
    table = {c: run("training_windows.py", new, "--windows", "0:20", "--completion", c).stdout
             for c in ("all", "true", "false")}  # fmt: skip
    assert "| new | 0-20 | 200 (2) |" in table["all"]
    assert "| new | 0-20 | 100 (1) |" in table["true"] and "| new | 0-20 | 300 (1) |" in table["false"]
    # An old false-completion run cannot be split; without false completion it has only true episodes.
    refused = run("training_windows.py", old, "--windows", "0:20", "--completion", "true")
    assert refused.returncode == 2 and "has no false_completion column" in refused.stderr
    (old / "config.yaml").write_text("variant: sdp\nfalse_completion_probability: 0.0\n")
    assert "| old | 0-20 | 100 (1) |" in run("training_windows.py", old, "--windows", "0:20", "--completion", "true").stdout


def test_opening_swap_reproduces_both_policies_at_its_ends(tmp_path):
    from drake_tactile.rl.evaluate import evaluate

    # Switch at 0 points: SDP alone; at more points than an episode gets: DR alone.
    alone = evaluate(["dr", "sdp"], ["box"], trials=2, episode_steps=15, stochastic=True, progress=False)
    done = run("opening_swap.py", "dr", "sdp", "--objects", "box", "--switch-points", "0", "20", "100000",
               "--trials", "2", "--episode-steps", "15", "--json", tmp_path / "swap.json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    episodes = json.loads((tmp_path / "swap.json").read_text())["episodes"]
    points = {n: [e["contact_points"] for e in episodes if e["switch_points"] == n] for n in (0, 20, 100000)}
    assert points[0] == alone["contact_points"]["box"]["sdp"]
    assert points[100000] == alone["contact_points"]["box"]["dr"] and min(points[100000]) > 20
    # At 20 points the switch comes after the first touches, and is recorded.
    assert all(e["switched_at_step"] > 0 for e in episodes if e["switch_points"] == 20)
    assert "| box | " in done.stdout


def test_opening_swap_hold_shape_is_sdp_without_its_first_codes(tmp_path):
    import importlib.util

    from drake_tactile.rl.env import TactileExploreEnv
    from drake_tactile.rl.evaluate import evaluate, resolve_policy, run_episode

    alone = evaluate(["sdp"], ["box"], trials=2, episode_steps=15, stochastic=True, progress=False)
    done = run("opening_swap.py", "sdp", "sdp", "--hold-shape", "--objects", "box", "--switch-points", "0", "100000",
               "--trials", "2", "--episode-steps", "15", "--json", tmp_path / "held.json")  # fmt: skip
    assert done.returncode == 0, done.stderr
    episodes = json.loads((tmp_path / "held.json").read_text())["episodes"]
    points = {n: [e["contact_points"] for e in episodes if e["switch_points"] == n] for n in (0, 100000)}
    assert points[0] == alone["contact_points"]["box"]["sdp"]
    # Never switched: z and z' held at reset all episode, which is sdp_shape_ablation.py's "frozen".
    spec_file = importlib.util.spec_from_file_location("ablation", SCRIPTS / "sdp_shape_ablation.py")
    ablation = importlib.util.module_from_spec(spec_file)
    spec_file.loader.exec_module(ablation)
    sdp = resolve_policy("sdp", stochastic=True)
    env = TactileExploreEnv(["box"], sdp.observation, 15, encoder=sdp.encoder)
    robot_size = env.exploration.observation_assembler.robot_size
    frozen = [run_episode(env, ablation.frozen_shape(sdp.make_act(k), robot_size), "box", k)["contact_points"]
              for k in range(2)]  # fmt: skip
    env.close()
    assert points[100000] == frozen
    refused = run("opening_swap.py", "dr", "sdp", "--hold-shape", "--trials", "1")
    assert refused.returncode == 2 and "takes the robot state only" in refused.stderr


def test_stall_trace_labels_checkpoints_of_one_run(tmp_path):
    """Two copies of one policy share their policy.json name: unlabelled they are refused
    (their traces would share one key), labelled they trace the same seeded episodes."""
    from drake_tactile.rl.evaluate import MODELS_POLICIES

    dr = MODELS_POLICIES / "dr"
    refused = run("stall_trace.py", dr, dr, "--objects", "box", "--seeds", "1", "--out", tmp_path / "x")
    assert refused.returncode == 2 and "LABEL=DIRECTORY" in refused.stderr
    unlabelled = run("stall_trace.py", f"={dr}", "--objects", "box", "--out", tmp_path / "x")
    assert unlabelled.returncode == 2 and "needs a label before '='" in unlabelled.stderr
    done = run("stall_trace.py", f"early={dr}", f"late={dr}", "--objects", "box", "--seeds", "1",
               "--episode-steps", "8", "--out", tmp_path / "trace")  # fmt: skip
    assert done.returncode == 0, done.stderr
    traces = json.loads((tmp_path / "trace.json").read_text())["traces"]
    assert list(traces) == ["early", "late"]
    assert len(traces["early"][0]["points_per_step"]) == 8
    assert traces["early"][0]["points_per_step"] == traces["late"][0]["points_per_step"]
    assert (tmp_path / "trace.png").is_file()
    assert "early box opening: first contact at step" in done.stdout
    (tmp_path / "trace.png").unlink()
    replot = run("stall_trace.py", "--replot", "--mean", "--out", tmp_path / "trace")
    assert replot.returncode == 0, replot.stderr
    assert (tmp_path / "trace.png").is_file()
    missing = run("stall_trace.py", "--replot", "--out", tmp_path / "nothing")
    assert missing.returncode == 2 and "nothing.json does not exist" in missing.stderr


def test_stall_trace_opening_summary():
    import importlib.util

    spec = importlib.util.spec_from_file_location("stall_trace", SCRIPTS / "stall_trace.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    episodes = [{"points_per_step": [0, 0, 5] + [9] * 37, "first_contact_step": 3},
                {"points_per_step": [0] * 12, "first_contact_step": None}]  # touched nothing, ended early
    assert module.opening(episodes) == {"first_contact_step": 8.0, "points_at_10": 4.5, "points_at_20": 4.5,
                                        "points_at_40": 4.5, "points_at_end": 4.5}  # fmt: skip


def test_belief_by_points_per_episode_counts_touched_steps(tmp_path):
    # Two episodes: steps before the first touch (uniform belief) are not counted.
    uniform, on_box, on_cone = [0.2] * 5, [0.9, 0.1, 0, 0, 0], [0, 0, 0.1, 0, 0.9]
    traces = {"belief_names": ["box", "ball", "cylinder", "bell", "cone"], "objects": ["diamond"],
              "traces": {"sdp": [
                  {"object": "diamond", "seed": 0, "contact_points": 7, "points_per_step": [0, 3, 7],
                   "belief_per_step": [uniform, on_box, on_cone]},
                  {"object": "diamond", "seed": 1, "contact_points": 2, "points_per_step": [0, 0, 2],
                   "belief_per_step": [uniform, uniform, on_cone]}]}}  # fmt: skip
    path = tmp_path / "stalls.json"
    path.write_text(json.dumps(traces))
    done = run("belief_by_points.py", path, "--per-episode")
    assert done.returncode == 0, done.stderr
    assert "| sdp | 0 | 7 | 1 | 0 | 0 | 0 | 1 |" in done.stdout
    assert "| sdp | 1 | 2 | 0 | 0 | 0 | 0 | 1 |" in done.stdout


@pytest.mark.parametrize("args", [("--read-as", "ball"), ("--ablation", "read-as")])
def test_sdp_shape_ablation_read_as_needs_its_object(args):
    done = run("sdp_shape_ablation.py", *args)
    assert done.returncode == 2
    assert "--read-as OBJECT goes with --ablation read-as" in done.stderr
