"""Warm starts from a policy directory (``TrainConfig.init_from``), without the run that
made it: the actor and critics from safetensors, an empty replay buffer."""

import json

import numpy as np
import pytest
from safetensors.torch import load_file
from tiny_sac import tiny_config

from drake_tactile.config import ConfigError
from drake_tactile.rl.policy_io import TRAINING_STATE, load_policy
from drake_tactile.rl.train import train_policy


@pytest.fixture(scope="module")
def base_policy(tmp_path_factory):
    """A 20-step DR policy directory with its training state."""
    run = tmp_path_factory.mktemp("base")
    return train_policy(tiny_config(total_steps=20), run)


def _tensors(path):
    return {k: v.numpy() for k, v in load_file(str(path)).items()}


def _same_tensors(a, b):
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_policy_directory_keeps_its_critics(base_policy):
    state = _tensors(base_policy / TRAINING_STATE)
    assert any(k.startswith("critic.qf0.") for k in state) and any(k.startswith("critic.qf1.") for k in state)
    assert any(k.startswith("critic_target.") for k in state) and state["log_ent_coef"].shape == (1,)
    # The critics learned in 10 gradient steps; the targets trail them (tau 0.005).
    assert not _same_tensors(
        {k: v for k, v in state.items() if k.startswith("critic.")},
        {k.replace("critic_target.", "critic."): v for k, v in state.items() if k.startswith("critic_target.")},
    )


def test_warm_start_with_critics_fills_the_buffer_before_updating(base_policy, tmp_path):
    observation = np.linspace(-1, 1, 40)
    # Steps count on from 20; the first 10 (learning_starts) only fill the empty buffer.
    cfg = tiny_config(total_steps=29, init_from=str(base_policy))
    tuned = train_policy(cfg, tmp_path / "tuned")
    assert load_policy(tuned).config["total_steps"] == 29
    assert np.array_equal(load_policy(tuned)(observation), load_policy(base_policy)(observation))
    assert _same_tensors(_tensors(tuned / TRAINING_STATE), _tensors(base_policy / TRAINING_STATE))
    # Its history starts with the base run's episodes (at 10 and 20 steps).
    rows = (tmp_path / "tuned" / "episodes.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [10, 20]
    timing = json.loads((tmp_path / "tuned" / "timing.json").read_text())
    assert [(s["start_steps"], "from" in s) for s in timing["sessions"]] == [(0, True), (20, False)]


def test_warm_start_without_critics_is_refused(base_policy, tmp_path):
    import shutil

    old = tmp_path / "old_policy"  # a policy exported before training_state existed
    shutil.copytree(base_policy, old)
    (old / TRAINING_STATE).unlink()
    with pytest.raises(ConfigError, match=r"old_policy' has no training_state.safetensors \(the critics\)"):
        train_policy(tiny_config(total_steps=40, init_from=str(old)), tmp_path / "tuned")
    assert not (tmp_path / "tuned").exists()


def test_warm_start_with_critics_trains_on(base_policy, tmp_path):
    observation = np.linspace(-1, 1, 40)
    tuned = load_policy(train_policy(tiny_config(total_steps=40, init_from=str(base_policy)), tmp_path / "tuned"))
    assert tuned.config["total_steps"] == 40
    assert not np.allclose(tuned(observation), load_policy(base_policy)(observation), atol=1e-6)


def test_sdp_starts_as_the_dr_policy_it_is_warm_started_from(base_policy, tmp_path):
    """DR -> SDP: the shape inputs after DR's robot state get zero weights in the actor and
    in the critics (between the observation and the action columns), so before its first
    update SDP acts, and values, as the DR policy whatever the shape codes say."""
    cfg = tiny_config(variant="sdp", total_steps=29, init_from=str(base_policy))
    sdp, dr = load_policy(train_policy(cfg, tmp_path / "sdp")), load_policy(base_policy)
    n_shape = sdp.config["observation_size"] - 40
    assert n_shape > 0 and sdp.config["variant"] == "sdp"
    robot = np.linspace(-1, 1, 40)
    for codes in (np.zeros(n_shape), np.random.default_rng(0).normal(size=n_shape)):
        assert np.array_equal(sdp(np.r_[robot, codes]), dr(robot))
    ours, theirs = _tensors(tmp_path / "sdp" / "policy" / TRAINING_STATE), _tensors(base_policy / TRAINING_STATE)
    for key in ("critic.qf0.0.weight", "critic_target.qf1.0.weight"):
        w, w0 = ours[key], theirs[key]
        assert w.shape == (w0.shape[0], w0.shape[1] + n_shape)
        assert np.array_equal(w[:, :40], w0[:, :40]) and np.array_equal(w[:, 40 + n_shape :], w0[:, 40:])
        assert not w[:, 40 : 40 + n_shape].any()


def test_warm_start_from_an_unfit_policy_is_refused(base_policy, tmp_path):
    with pytest.raises(ConfigError, match=r"is a policy with net_arch \[16, 16\]; this run has net_arch \[8, 8\]"):
        train_policy(tiny_config(net_arch=[8, 8], init_from=str(base_policy)), tmp_path / "a")
    with pytest.raises(ConfigError, match="is a policy with variant 'dr'; this run has variant 'single'"):
        train_policy(tiny_config(variant="single", object="box", init_from=str(base_policy)), tmp_path / "b")
    assert not any((tmp_path / name).exists() for name in "ab")  # refused before anything was written


def test_inherited_history_from_before_a_column_takes_the_runs_header(tmp_path):
    from drake_tactile.rl.train import EPISODE_COLUMNS, inherit_history

    old = ",".join(EPISODE_COLUMNS[:-1])  # a base run from before the contact_points column
    (tmp_path / "base").mkdir()
    (tmp_path / "base" / "episodes.csv").write_text(
        f"{old}\n10,box,1.0,3,0,5.0\n20,ball,2.0,4,0,9.0\n30,box,3,5,0,13\n"
    )
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / "episodes.csv").write_text(",".join(EPISODE_COLUMNS) + "\n30,cone,4.0,6,0,4.0,70\n")
    inherit_history(tmp_path / "base", tmp_path / "run", start_steps=20)
    assert (tmp_path / "run" / "episodes.csv").read_text().splitlines() == [
        ",".join(EPISODE_COLUMNS),
        "10,box,1.0,3,0,5.0,",
        "20,ball,2.0,4,0,9.0,",
        "30,cone,4.0,6,0,4.0,70",
    ]
    # A base with a column the run lacks (one since removed): the run's header, without it.
    (tmp_path / "base" / "episodes.csv").write_text(f"{','.join(EPISODE_COLUMNS)},gone\n10,box,1.0,3,0,5.0,40,x\n")
    inherit_history(tmp_path / "base", tmp_path / "run", start_steps=20)
    assert (tmp_path / "run" / "episodes.csv").read_text().splitlines() == [
        ",".join(EPISODE_COLUMNS),
        "10,box,1.0,3,0,5.0,40",
        "30,cone,4.0,6,0,4.0,70",
    ]
