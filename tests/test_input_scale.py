"""TrainConfig.shape_input_scale: SDP's shape codes scaled inside SAC's networks while it
trains, folded into the first layers of the exported policy (drake_tactile.rl.input_scale)."""

import gymnasium as gym
import numpy as np
import pytest
import torch
from stable_baselines3 import SAC
from tiny_sac import tiny_config

from drake_tactile.config import ConfigError
from drake_tactile.rl.input_scale import ScaledInputs, first_layer_spread, input_scale
from drake_tactile.rl.policy_io import SavedPolicy, load_policy, load_training_state, save_policy
from drake_tactile.rl.train import TrainConfig, algo_class, run_checkpoints, train_policy

SCALE = [1.0, 0.1, 0.01]


def _sac(scale=None, seed=0):
    kwargs = dict(net_arch=[16, 16])
    if scale is not None:
        kwargs.update(features_extractor_class=ScaledInputs, features_extractor_kwargs=dict(scale=scale))
    return SAC("MlpPolicy", gym.make("Pendulum-v1"), policy_kwargs=kwargs, seed=seed, device="cpu")


def _q(model, obs, act):
    with torch.no_grad():
        return torch.cat(model.critic(torch.as_tensor(obs), torch.as_tensor(act)), dim=1).numpy()


def test_exported_policy_takes_the_unscaled_observation(tmp_path):
    model = _sac(SCALE)
    assert torch.equal(input_scale(model.policy.actor), torch.tensor(SCALE))
    assert input_scale(model.critic) is not None and input_scale(_sac().policy.actor) is None
    obs = np.random.default_rng(0).normal(size=(8, 3)).astype(np.float32) * 5
    with torch.no_grad():
        expected = model.policy.actor(torch.as_tensor(obs), deterministic=True).numpy()
    policy = SavedPolicy(save_policy(model, tmp_path / "p"))  # a plain actor, the factors in its weights
    np.testing.assert_allclose(np.stack([policy(o) for o in obs]), expected, atol=1e-6)
    # The scale changes what the same weights compute, so the folding is not a no-op.
    unscaled = _sac()
    unscaled.policy.actor.load_state_dict(model.policy.actor.state_dict())
    with torch.no_grad():
        assert not np.allclose(unscaled.policy.actor(torch.as_tensor(obs), deterministic=True).numpy(), expected)


def test_training_state_round_trips_through_a_scaled_model(tmp_path):
    model = _sac(SCALE, seed=1)
    directory = save_policy(model, tmp_path / "p", total_steps=0)
    again = _sac(SCALE, seed=2)
    obs = np.random.default_rng(1).normal(size=(8, 3)).astype(np.float32)
    act = np.random.default_rng(2).uniform(-1, 1, size=(8, 1)).astype(np.float32)
    assert not np.allclose(_q(again, obs, act), _q(model, obs, act))
    load_training_state(again, directory)
    np.testing.assert_allclose(_q(again, obs, act), _q(model, obs, act), atol=1e-5)
    with torch.no_grad():
        np.testing.assert_allclose(
            again.policy.actor(torch.as_tensor(obs), deterministic=True).numpy(),
            model.policy.actor(torch.as_tensor(obs), deterministic=True).numpy(),
            atol=1e-6,
        )


def test_scale_of_the_wrong_size_is_refused():
    with pytest.raises(ValueError, match="scale has 2 factors; the observation has 3 values"):
        _sac([1.0, 0.5])


@pytest.mark.parametrize(
    "changes, message",
    [
        (dict(shape_input_scale=0.0), "shape_input_scale = 0.0 must be a finite number > 0"),
        (dict(shape_input_scale=float("nan")), "shape_input_scale = nan must be a finite number > 0"),
        (dict(variant="dr", shape_input_scale=0.1), "variant 'dr' with algo 'sac' must keep 1.0"),
        (dict(algo="crossq", shape_input_scale=0.1), "variant 'sdp' with algo 'crossq' must keep 1.0"),
    ],
)
def test_bad_shape_input_scale_names_the_value(changes, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        TrainConfig(**changes).validate()


def test_scaled_sdp_from_dr_exports_what_it_learned(tmp_path):
    """In the real env: a DR policy warm-started into a scaled SDP trains, resumes from its
    checkpoints' policy_kwargs, and its exported policy acts on the unscaled observation
    as the trained model does."""
    dr_dir = train_policy(tiny_config(total_steps=20), tmp_path / "dr")
    cfg = tiny_config(variant="sdp", total_steps=50, init_from=str(dr_dir), shape_input_scale=0.1)
    sdp_dir = train_policy(cfg, tmp_path / "sdp")
    sdp, dr = load_policy(sdp_dir), load_policy(dr_dir)
    assert sdp.config["train_config"]["shape_input_scale"] == 0.1
    n_obs = sdp.config["observation_size"]
    rng = np.random.default_rng(0)
    obs = np.c_[np.tile(np.linspace(-1, 1, 40), (4, 1)), rng.normal(size=(4, n_obs - 40))].astype(np.float32)
    assert not np.allclose(np.stack([sdp(o) for o in obs]), np.stack([dr(o[:40]) for o in obs]))  # it learned
    folder, zips = run_checkpoints(tmp_path / "sdp")
    model = algo_class("sac").load(zips[50], device="cpu")
    scale = input_scale(model.policy.actor)
    assert scale is not None and scale[:40].eq(1).all() and torch.allclose(scale[40:], torch.tensor(0.1))
    with torch.no_grad():
        expected = model.policy.actor(torch.as_tensor(obs), deterministic=True).numpy()
    np.testing.assert_allclose(np.stack([sdp(o) for o in obs]), expected, atol=1e-5)
    # The shape columns start at zero: before the first update they move no feature.
    spread = first_layer_spread(tmp_path / "sdp")
    assert sorted(spread) == sorted(zips) and all(s["robot"] > 0 for s in spread.values())
    assert spread[min(spread)]["shape"] <= spread[50]["shape"] and spread[50]["shape"] > 0
