"""``select-checkpoint``: a run's policy chosen among its checkpoints on validation shapes."""

import csv

import numpy as np
import pytest
from tiny_sac import tiny_config

from drake_tactile.cli import main
from drake_tactile.rl.checkpoint_selection import select_checkpoint
from drake_tactile.rl.policy_io import load_policy
from drake_tactile.rl.train import TrainConfig, train_policy


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A 30-step DR run with checkpoints at 10, 20 and 30 steps."""
    run = tmp_path_factory.mktemp("run")
    train_policy(tiny_config(total_steps=30), run)
    return run


def test_the_checkpoint_with_most_contact_points_is_chosen(run, tmp_path, capsys):
    out = tmp_path / "sel"
    args = ["select-checkpoint", str(run), "--objects", "corpus:val:1", "--every", "20", "--episode-steps", "5"]
    assert main([*args, "--out", str(out), "--name", "dr_x"]) == 0
    rows = list(csv.DictReader((out / "validation.csv").open()))
    assert [int(r["steps"]) for r in rows] == [20, 30]  # multiples of 20, and the last
    (chosen,) = [r for r in rows if r["chosen"] == "True"]
    points = [float(r["contact_points"]) for r in rows]
    assert float(chosen["contact_points"]) == max(points)
    if points[0] == points[1]:
        assert chosen["steps"] == "30"  # a tie goes to the later checkpoint
    best = load_policy(out / "best")
    assert best.config["name"] == "dr_x" and best.config["total_steps"] == int(chosen["steps"])
    candidate = load_policy(out / "candidates" / chosen["steps"])
    observation = np.linspace(-1, 1, 40)
    assert np.array_equal(best(observation), candidate(observation))
    assert (out / "best" / "episodes.csv").is_file() and (out / "validation.png").stat().st_size > 0
    assert (out / "best" / "checkpoint_validation.csv").read_text() == (out / "validation.csv").read_text()
    assert (out / "best" / "checkpoint_validation.png").stat().st_size > 0
    assert "chose " in capsys.readouterr().out


def test_a_multiple_without_its_checkpoint_takes_the_first_after_it(run, tmp_path):
    """A run resumed from a stop between checkpoints saved off the multiples: for 20 steps,
    its checkpoint at 23 stands in (here a copy of the run with 20 renamed)."""
    import shutil

    offset = tmp_path / "run"
    shutil.copytree(run, offset)
    (offset / "checkpoints" / "sac_20_steps.zip").rename(offset / "checkpoints" / "sac_23_steps.zip")
    out = tmp_path / "sel"
    select_checkpoint(offset, "corpus:val:1", every=20, episode_steps=5, out=out, progress=False)
    assert [int(r["steps"]) for r in csv.DictReader((out / "validation.csv").open())] == [23, 30]
    # The first checkpoint may itself stand in for a multiple (here 20, with 10 gone too).
    (offset / "checkpoints" / "sac_10_steps.zip").unlink()
    select_checkpoint(offset, "corpus:val:1", every=20, episode_steps=5, out=tmp_path / "sel2", progress=False)
    assert [int(r["steps"]) for r in csv.DictReader((tmp_path / "sel2" / "validation.csv").open())] == [23, 30]


def test_a_warm_start_on_a_multiple_is_not_a_candidate(run, tmp_path):
    """A run warm-started at 20 steps (checkpoints every 10) has its first checkpoint at 30:
    that is 30's own, not a stand-in for 20 (here a copy with 10 gone, 20 and 30 renamed
    30 and 40)."""
    import shutil

    warm = tmp_path / "run"
    shutil.copytree(run, warm)
    checkpoints = warm / "checkpoints"
    (checkpoints / "sac_10_steps.zip").unlink()
    (checkpoints / "sac_30_steps.zip").rename(checkpoints / "sac_40_steps.zip")
    (checkpoints / "sac_20_steps.zip").rename(checkpoints / "sac_30_steps.zip")
    out = tmp_path / "sel"
    select_checkpoint(warm, "corpus:val:1", every=20, episode_steps=5, out=out, progress=False)
    assert [int(r["steps"]) for r in csv.DictReader((out / "validation.csv").open())] == [40]


def test_bad_selection_arguments_are_named(run, tmp_path, capsys):
    with pytest.raises(ValueError, match="every = 0 must be an integer >= 1"):
        select_checkpoint(run, every=0)
    with pytest.raises(ValueError, match="the test split judges the policy"):
        select_checkpoint(run, objects="corpus:test:5")
    assert main(["select-checkpoint", str(run), "--objects", "corpus:test:5"]) == 2
    assert "choose its checkpoint on 'corpus:val:N'" in capsys.readouterr().err
    assert main(["select-checkpoint", str(tmp_path), "--objects", "corpus:val:1"]) == 2
    assert f"{tmp_path} is not a run directory (it has no config.yaml)" in capsys.readouterr().err


def test_a_recipe_with_a_selection_trains_then_chooses(tmp_path):
    """``TrainConfig.selection``: train_policy returns the chosen checkpoint, named by
    ``policy_name``; the run resumes (and chooses again) under another selection."""
    from drake_tactile.rl.checkpoint_selection import CheckpointSelection

    cfg = tiny_config(total_steps=30, policy_name="dr_sel", selection=CheckpointSelection("corpus:val:1", every=10))
    best = train_policy(cfg, tmp_path / "run")
    assert best == tmp_path / "run" / "selection" / "best"
    rows = list(csv.DictReader((best.parent / "validation.csv").open()))
    assert [int(r["steps"]) for r in rows] == [10, 20, 30]
    assert load_policy(best).config["name"] == "dr_sel"
    assert load_policy(tmp_path / "run" / "policy").config["name"] == "dr_sel"
    again = tiny_config(total_steps=30, selection=CheckpointSelection("corpus:val:1", every=30))
    assert train_policy(again, tmp_path / "run") == best
    assert [r["steps"] for r in csv.DictReader((best.parent / "validation.csv").open())] == ["30"]


@pytest.mark.parametrize(
    "selection, message",
    [
        (dict(objects="corpus:test:5"), "the test split judges the policy"),
        (dict(objects="box"), "must be a corpus spec"),
        (dict(objects="corpus:valid:20"), "unknown corpus split 'valid'"),  # caught before hours of training
        (dict(every=0), "selection.every = 0 must be an integer >= 1"),
    ],
)
def test_a_bad_selection_is_named(selection, message):
    from drake_tactile.config import ConfigError, load_config

    lines = "".join(f"  {k}: {v}\n" for k, v in selection.items())
    with pytest.raises(ConfigError, match=message):
        load_config(f"variant: dr\nselection:\n{lines}", TrainConfig, from_string=True)
