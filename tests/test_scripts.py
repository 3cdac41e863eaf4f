"""The scripts in ``scripts/`` that the seed replicate's table (``results/seeds/``) is made with."""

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
