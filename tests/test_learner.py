"""The learner choice (TrainConfig.algo): CrossQ trains, resumes, exports and its exported
actor acts as the SB3 model does; bad algos are errors naming the valid ones."""

import subprocess
import sys

import numpy as np
import pytest
from tiny_sac import tiny_config

from drake_tactile.config import ConfigError
from drake_tactile.rl.policy_io import load_policy
from drake_tactile.rl.train import TrainConfig, algo_class, export_checkpoint, latest_checkpoint, train_policy


def _tiny(**changes) -> TrainConfig:
    base = dict(variant="single", object="ball", total_steps=30, critic_net_arch=[16, 16], checkpoint_every=20)
    return tiny_config(**{**base, **changes})


def test_crossq_trains_resumes_exports_and_acts_like_the_model(tmp_path):
    run = tmp_path / "run"
    train_policy(_tiny(algo="crossq"), run)
    model_zip, _ = latest_checkpoint(run)
    assert model_zip.name == "sac_30_steps.zip"
    # Resumed from its checkpoint with more steps: goes on from step 30, not from scratch.
    policy_dir = train_policy(_tiny(algo="crossq", total_steps=40), run)
    model = algo_class("crossq").load(latest_checkpoint(run)[0], device="cpu")
    assert model.num_timesteps == 40 and type(model).__mro__[1].__name__ == "CrossQ"
    policy = load_policy(policy_dir)
    assert policy.config["algo"] == "crossq"
    # The BatchRenorm statistics moved in training, so an actor rebuilt without them would differ.
    assert any(int(v) > 0 for k, v in model.actor.state_dict().items() if k.endswith("steps"))
    rng = np.random.default_rng(0)
    observations = rng.uniform(-1, 1, (5, policy.observation_size)).astype(np.float32)
    for obs in observations:
        expected, _ = model.predict(obs, deterministic=True)
        np.testing.assert_allclose(policy(obs), expected, atol=1e-6)
    assert np.all(np.abs(policy.stochastic(1)(observations[0])) <= 1)
    # export-checkpoint of a CrossQ run: the same actor.
    exported = load_policy(export_checkpoint(run, tmp_path / "at40"))
    assert np.array_equal(exported(observations[0]), policy(observations[0]))
    # A warm start from the CrossQ policy directory (actor, critics, BatchRenorm statistics).
    warm = train_policy(_tiny(algo="crossq", total_steps=45, init_from=str(policy_dir)), tmp_path / "warm")
    assert load_policy(warm).config["total_steps"] == 45
    with pytest.raises(ConfigError, match="algo 'crossq'; this run has algo 'sac'"):
        train_policy(_tiny(total_steps=45, init_from=str(policy_dir)), tmp_path / "warm_sac")


def test_sac_policy_records_its_algo(tmp_path):
    policy = load_policy(train_policy(_tiny(total_steps=12, learning_starts=5, critic_net_arch=None), tmp_path / "r"))
    assert policy.config["algo"] == "sac"
    assert policy(np.zeros(policy.observation_size)).shape == (7,)


def test_bad_algo_names_the_valid_ones(tmp_path):
    with pytest.raises(ConfigError, match=r"algo 'bogus'; valid are sac, crossq"):
        _tiny(algo="bogus").validate()
    with pytest.raises(ConfigError, match=r"critic_net_arch"):
        _tiny(critic_net_arch=[]).validate()
    # A CrossQ run does not resume a SAC run's directory.
    train_policy(_tiny(total_steps=12, learning_starts=5), tmp_path / "r")
    with pytest.raises(ConfigError, match="different config"):
        train_policy(_tiny(algo="crossq", total_steps=12, learning_starts=5), tmp_path / "r")


def _cli(*args) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "drake_tactile.cli", "train-policy", *args], capture_output=True, text=True, timeout=120
    )


def test_cli_algo_flag():
    out = _cli("--config", "configs/train/dr.yaml", "--algo", "crossq", "--print-config")
    assert out.returncode == 0, out.stderr
    assert "algo: crossq" in out.stdout.splitlines() and "variant: dr" in out.stdout.splitlines()
    # Without the flag, the config's (SAC: the paper's recipe).
    assert "algo: sac" in _cli("--config", "configs/train/dr.yaml", "--print-config").stdout.splitlines()
    bad = _cli("--algo", "bogus", "--print-config")
    assert bad.returncode != 0 and "algo 'bogus'; valid are sac, crossq" in bad.stderr
    assert "gradient_steps: 3" in _cli("--gradient-steps", "3", "--print-config").stdout.splitlines()
