"""FalseCompletion: the training-time wrong-z' augmentation, on the real env."""

from __future__ import annotations

import numpy as np
import pytest

from drake_tactile.config import ConfigError
from drake_tactile.objects import TRAINING_OBJECTS
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.rl.false_completion import FalseCompletion
from drake_tactile.rl.train import TrainConfig, _make_monitored_env


@pytest.fixture(scope="module")
def env():
    env = TactileExploreEnv(["box", "ball"], "shape", episode_steps=3)
    yield env
    env.close()


def _slices(env):
    robot = env.exploration.observation_assembler.robot_size
    latent = env.exploration.shape_belief.latent_size
    return slice(robot, robot + latent), slice(robot + latent, robot + 2 * latent)


def test_false_z_completed_is_another_objects_code_between_first_touch_and_the_limit(env):
    z, z_completed = _slices(env)
    wrapped = FalseCompletion(env, probability=1.0, until_points=30, seed=0)
    assert set(wrapped.codes) == {"box", "ball", "cylinder", "bell", "cone"}
    observation, info = wrapped.reset(seed=4)
    false = wrapped.false_object
    assert false not in (None, info["object"]) and info["false_completion"] == false
    # Before the first contact point the observation is the env's own.
    np.testing.assert_array_equal(observation, env.exploration.GetOutputPort("observation").Eval(
        env.simulator.get_context()))  # fmt: skip
    true = np.linspace(-1.0, 1.0, observation.size)
    for points, shown in ((0, False), (1, True), (29, True), (30, False)):
        out = wrapped._observe(true, {"contact_points": float(points)})
        np.testing.assert_array_equal(out[: z_completed.start], true[: z_completed.start])  # robot state and z kept
        expected = wrapped.codes[false] if shown else true[z_completed]
        np.testing.assert_array_equal(out[z_completed], expected)
    # The stored codes differ, so a false z' is a different input, not a relabelling.
    codes = np.array(list(wrapped.codes.values()))
    assert np.linalg.matrix_rank(codes) == len(codes)
    assert z.stop == z_completed.start


def test_the_wrapper_draws_apart_from_the_env(env):
    wrapped = FalseCompletion(env, probability=0.5, until_points=30, seed=0)
    draws = []
    for seed in range(8):
        observation, info = wrapped.reset(seed=seed)
        plain, plain_info = env.reset(seed=seed)
        # The env's object draw and start are what they are without the wrapper.
        assert info["object"] == plain_info["object"]
        np.testing.assert_array_equal(observation, plain)
        draws.append(wrapped.false_object)
    again = []
    for seed in range(8):
        wrapped.reset(seed=seed)
        again.append(wrapped.false_object)
    assert draws == again  # same seed, same augmentation
    assert None in draws and any(d is not None for d in draws)
    off = FalseCompletion(env, probability=0.0, until_points=30, seed=0)
    assert {off.reset(seed=s)[1]["false_completion"] for s in range(5)} == {None}


def test_bad_arguments_are_clear_errors(env):
    with pytest.raises(ValueError, match=r"probability = 1.5 must be in \[0, 1\]"):
        FalseCompletion(env, probability=1.5, until_points=30)
    with pytest.raises(ValueError, match="until_points = 1 must be an integer >= 2"):
        FalseCompletion(env, probability=0.5, until_points=1)
    robot = TactileExploreEnv(["box"], "robot", episode_steps=2)
    try:
        with pytest.raises(ValueError, match="needs the 'shape' observation"):
            FalseCompletion(robot, probability=0.5, until_points=30)
    finally:
        robot.close()
    with pytest.raises(ConfigError, match="false_completion_probability is for variant 'sdp'.*'dr'"):
        TrainConfig(variant="dr", false_completion_probability=0.3).validate()
    with pytest.raises(ConfigError, match=r"false_completion_probability = -0.1 must be in \[0, 1\]"):
        TrainConfig(false_completion_probability=-0.1).validate()
    with pytest.raises(ConfigError, match="false_completion_points = 0 must be an integer >= 2"):
        TrainConfig(false_completion_points=0).validate()


def test_training_env_wraps_only_when_asked():
    kwargs = dict(objects=["box"], observation="shape", episode_steps=2)
    plain = _make_monitored_env(kwargs, 0.05, seed=0)
    wrapped = _make_monitored_env(kwargs, 0.05, seed=0, false_completion=(1.0, 30))
    try:
        assert not isinstance(plain.env.env, FalseCompletion)
        assert isinstance(wrapped.env.env, FalseCompletion)
        _, info = wrapped.reset(seed=1)
        assert info["false_completion"] in {"ball", "cylinder", "bell", "cone"}
        *_, info = wrapped.step(np.zeros(7, dtype=np.float32))
        assert "false_completion" in info
    finally:
        plain.close()
        wrapped.close()


def test_training_logs_which_episodes_saw_a_false_completion(tmp_path):
    import csv

    from drake_tactile.rl.train import EPISODE_COLUMNS, train_policy

    cfg = TrainConfig(variant="sdp", total_steps=20, episode_steps=10, learning_starts=10, batch_size=8,
                      net_arch=[16, 16], checkpoint_every=20, buffer_size=1000,
                      false_completion_probability=1.0, false_completion_points=30)  # fmt: skip
    train_policy(cfg, tmp_path / "fc")
    with (tmp_path / "fc" / "episodes.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == EPISODE_COLUMNS
    # Every episode showed the z' of another training object than its own.
    assert len(rows) == 2 and all(r["false_completion"] in set(TRAINING_OBJECTS) - {r["object"]} for r in rows)
    # A run killed before its file had a line goes on with a header (not a crash or a headless CSV).
    (tmp_path / "fc" / "episodes.csv").write_text("")
    cfg.total_steps = 30
    train_policy(cfg, tmp_path / "fc")
    with (tmp_path / "fc" / "episodes.csv").open(newline="") as f:
        assert [r["timesteps"] for r in csv.DictReader(f)] == ["30"]
