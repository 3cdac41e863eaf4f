"""A fixed factor per observation value inside SAC's actor and critics (``TrainConfig.shape_input_scale``).

Adam moves every weight by about its learning rate per step, whatever the size of the
weight's gradient, so an input that varies a lot across observations changes the first
layer's features faster than one that varies little. SDP's shape codes z, z' vary
several times more than the robot state (per value, across a replay buffer of
sdp_gen_touch on the shape corpus: standard deviation 0.43 and 0.62 against 0.072), so
from a DR start with zero weights on them they soon outweigh the robot state they were
added to. Multiplying them by ``s`` inside the networks is, for Adam, about the same as
training their weights at ``s`` times the learning rate.

The factor lives in the networks' features extractor (``ScaledInputs``) while training;
``save_policy`` folds it into the first layer's columns, so an exported policy is a
plain SB3 actor that takes the observation as it is (``fold``), and a policy directory
loaded into a scaled model gets it taken out again (``unfold``).
"""

from __future__ import annotations

import gymnasium as gym
import torch
from stable_baselines3.common.preprocessing import get_flattened_obs_dim
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor

ACTOR_FIRST_LAYER = "latent_pi.0.weight"
"""The actor's first Linear layer in an SB3 SAC actor's state dict."""


class ScaledInputs(BaseFeaturesExtractor):
    """The flattened observation times a fixed ``scale`` (one factor per value)."""

    def __init__(self, observation_space: gym.spaces.Box, scale):
        super().__init__(observation_space, get_flattened_obs_dim(observation_space))
        scale = torch.as_tensor(scale, dtype=torch.float32).reshape(-1)
        if scale.numel() != self.features_dim:
            raise ValueError(f"scale has {scale.numel()} factors; the observation has {self.features_dim} values")
        # Not persistent: a checkpoint's policy_kwargs rebuild it, and a policy directory
        # holds it folded into the weights.
        self.register_buffer("scale", scale, persistent=False)
        self.flatten = torch.nn.Flatten()

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.flatten(observations) * self.scale


def input_scale(module) -> torch.Tensor | None:
    """The factors of ``module``'s (an SB3 actor's or critic's) ScaledInputs, or None."""
    extractor = getattr(module, "features_extractor", None)
    return extractor.scale if isinstance(extractor, ScaledInputs) else None


def first_layers(state: dict) -> list[str]:
    """The keys of the first Linear layers (whose inputs are the observation) in an SB3
    SAC actor's or critic's state dict: ``latent_pi.0.weight``, ``qfN.0.weight``."""
    return [k for k in state if k == ACTOR_FIRST_LAYER or (k.startswith("qf") and k.endswith(".0.weight"))]


def fold(state: dict, scale: torch.Tensor | None) -> dict:
    """``state`` with ``scale`` folded into its first layers' observation columns: the
    same function of the unscaled observation. ``scale`` None: ``state`` unchanged."""
    return _columns_times(state, scale)


def unfold(state: dict, scale: torch.Tensor | None) -> dict:
    """The inverse of ``fold``: weights of the unscaled observation for a scaled model."""
    return state if scale is None else _columns_times(state, 1.0 / scale)


def _columns_times(state: dict, factors: torch.Tensor | None) -> dict:
    if factors is None:
        return state
    out = dict(state)
    n = factors.numel()
    for key in first_layers(state):
        weight = state[key]
        out[key] = torch.cat([weight[:, :n] * factors.to(weight.dtype), weight[:, n:]], dim=1)
    return out


def first_layer_spread(run_dir, steps=None) -> dict[int, dict[str, float]]:
    """How much the robot state and the shape codes each move an SDP run's actor features:
    for each checkpoint of ``run_dir`` (or those at ``steps``), the standard deviation over
    the observations of the run's newest replay buffer of the robot-state part and of the
    shape part of the first layer's pre-activations (ScaledInputs' factor included), mean
    over the layer's units. ``python -m drake_tactile.rl.input_scale RUN_DIR`` prints it."""
    from pathlib import Path

    from stable_baselines3.common.save_util import load_from_pkl

    from drake_tactile.rl.train import algo_class, run_checkpoints

    folder, zips = run_checkpoints(run_dir)
    buffers = sorted(Path(folder, "checkpoints").glob("*replay_buffer_*_steps.pkl"))
    if not buffers:
        raise FileNotFoundError(f"{folder / 'checkpoints'} holds no replay buffer")
    # SB3's own replay-buffer format (a run's checkpoint, never a committed file).
    buffer = load_from_pkl(buffers[-1])
    filled = buffer.buffer_size if buffer.full else buffer.pos
    obs = buffer.observations[:filled].reshape(-1, buffer.observations.shape[-1])
    chosen = sorted(zips) if steps is None else list(steps)
    n_shape = _shape_size(folder)
    out = {}
    for step in chosen:
        model = algo_class("sac").load(zips[step], device="cpu")
        actor = model.policy.actor
        weight = fold(actor.state_dict(), input_scale(actor))[ACTOR_FIRST_LAYER].numpy()
        robot, shape = obs[:, :-n_shape] @ weight[:, :-n_shape].T, obs[:, -n_shape:] @ weight[:, -n_shape:].T
        out[step] = {"robot": float(robot.std(0).mean()), "shape": float(shape.std(0).mean())}
    return out


def _shape_size(folder) -> int:
    """2 x the latent size of the encoder an SDP run copied into ``folder/policy/encoder``."""
    import json
    from pathlib import Path

    path = Path(folder, "policy", "encoder", "config.json")
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: {folder} is not an SDP run (it has no encoder copy)")
    return 2 * int(json.loads(path.read_text())["encoder_config"]["latent_dim"])


if __name__ == "__main__":
    import argparse
    import json

    # The package's own module, not this __main__ copy: checkpoints hold its ScaledInputs.
    from drake_tactile.rl import input_scale as module

    parser = argparse.ArgumentParser(description="first_layer_spread of an SDP run, as JSON")
    parser.add_argument("run_dir")
    parser.add_argument("--steps", type=int, nargs="*", help="checkpoints (default: every one)")
    args = parser.parse_args()
    print(json.dumps(module.first_layer_spread(args.run_dir, args.steps), indent=1))
