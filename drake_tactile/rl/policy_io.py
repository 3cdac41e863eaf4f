"""Trained policies as safetensors weights plus a JSON config (nothing unpickled on load).

A policy directory holds ``policy.safetensors`` (the SAC actor's parameters) and
``policy.json`` (observation and action sizes, network architecture, and how it was
trained). ``load_policy`` rebuilds the actor with stable-baselines3's own classes and
loads the weights, so a committed policy never goes through pickle. A CrossQ actor
(``"algo": "crossq"`` in policy.json; none means SAC) is rebuilt with sb3-contrib's
CrossQ actor, its BatchRenorm running statistics included in the weights.

``training_state.safetensors`` (written by ``save_policy``; a policy directory without it
loads and runs but cannot be a warm start) holds what SAC needs besides the actor to go on training:
the two critics, their target copies and the entropy coefficient. With it a policy
directory is a warm start (``TrainConfig.init_from``) that needs neither the run's
checkpoints nor its replay buffer; the optimizer moments are not kept.

``policy.json`` records the SHA-256 of both weight files (``drake_tactile.checksums``),
checked when they are loaded: a damaged file is a WeightsFileError naming it, where
safetensors alone would load damaged data bytes as other weights.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from drake_tactile.checksums import CHECKSUM_KEY, checksums, load_safetensors, read_json, safetensors_shapes, verify
from drake_tactile.errors import WeightsFileError

POLICY_WEIGHTS = "policy.safetensors"
POLICY_CONFIG = "policy.json"
TRAINING_STATE = "training_state.safetensors"


ALGOS: tuple[str, ...] = ("sac", "crossq")
"""The learners of ``TrainConfig.algo``, whose actors a policy directory can hold
(``policy.json``'s ``algo``)."""


def save_policy(model, directory: str | Path, **metadata) -> Path:
    """Writes the actor of SB3 ``model`` (a SAC or an sb3-contrib CrossQ) to ``directory``
    with ``metadata`` (whose ``algo``, default "sac", says which)."""
    from safetensors.torch import save_file

    from drake_tactile.rl.input_scale import fold, input_scale

    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    actor = model.policy.actor
    state = {k: v.detach().cpu().contiguous() for k, v in fold(actor.state_dict(), input_scale(actor)).items()}
    save_file(state, str(directory / POLICY_WEIGHTS))
    save_file(training_state(model), str(directory / TRAINING_STATE))
    config = {
        "observation_size": int(model.observation_space.shape[0]),
        "action_size": int(model.action_space.shape[0]),
        "net_arch": list(actor.net_arch),
        "observation_low": np.asarray(model.observation_space.low, dtype=float).tolist(),
        "observation_high": np.asarray(model.observation_space.high, dtype=float).tolist(),
        **metadata,
        CHECKSUM_KEY: checksums(directory, [POLICY_WEIGHTS, TRAINING_STATE]),
    }
    (directory / POLICY_CONFIG).write_text(json.dumps(config, indent=2))
    return directory


def training_state(model) -> dict:
    """The tensors of SAC ``model`` besides its actor that training goes on from: the
    critics (``critic.*``), their targets (``critic_target.*``; CrossQ has none) and,
    where the entropy coefficient is learned, ``log_ent_coef``. A ScaledInputs factor is
    folded into the first layers, as for the actor."""
    from drake_tactile.rl.input_scale import fold, input_scale

    state = {}
    for name in ("critic", "critic_target"):
        module = getattr(model, name, None)
        if module is not None:
            state.update({f"{name}.{k}": v for k, v in fold(module.state_dict(), input_scale(module)).items()})
    if getattr(model, "log_ent_coef", None) is not None:
        state["log_ent_coef"] = model.log_ent_coef.detach().reshape(1)
    return {k: v.detach().cpu().contiguous() for k, v in state.items()}


def widen_inputs(tensors: dict, like: dict, at: int, extra: int) -> dict:
    """``tensors`` (a state dict) with ``extra`` zero input columns inserted at column
    ``at`` of every weight matrix that has exactly ``extra`` columns fewer than its
    namesake in ``like``: an actor's or critic's first layer, whose input is the
    observation (then the action, for a critic). With zero weights on the new inputs the
    widened network computes what the original did, whatever those inputs hold."""
    import torch

    out = dict(tensors)
    for key, value in tensors.items():
        target = like.get(key)
        if target is not None and value.ndim == 2 and target.shape == (value.shape[0], value.shape[1] + extra):
            zeros = torch.zeros((value.shape[0], extra), dtype=value.dtype)
            out[key] = torch.cat([value[:, :at], zeros, value[:, at:]], dim=1)
    return out


def load_training_state(model, directory: str | Path, extra_inputs: int = 0) -> None:
    """Loads a policy directory's actor and its ``training_state`` into SAC ``model``
    (built with the same sizes). Raises FileNotFoundError for a directory without a
    training state: an actor alone is not enough to train on (``TrainConfig.init_from``).

    ``extra_inputs``: ``model``'s observation is the directory's followed by this many
    more values (SDP's shape codes after DR's robot state); their weights start at zero
    (``widen_inputs``), so the model starts as the saved policy and critics. A model
    with ScaledInputs gets the weights of the unscaled observation divided by its factors."""
    import torch

    from drake_tactile.rl.input_scale import input_scale, unfold

    directory = Path(directory)
    doc = read_json(directory / POLICY_CONFIG, "policy file")
    actor = load_safetensors(directory / POLICY_WEIGHTS)
    verify(doc, directory / POLICY_CONFIG, directory / POLICY_WEIGHTS)
    at = int(doc["observation_size"])

    def fit(tensors: dict, module) -> dict:
        widened = widen_inputs(tensors, module.state_dict(), at, extra_inputs) if extra_inputs else tensors
        return unfold(widened, input_scale(module))

    try:
        model.policy.actor.load_state_dict(fit(actor, model.policy.actor))
    except RuntimeError as e:
        raise ValueError(f"actor weights {str(directory / POLICY_WEIGHTS)!r} do not fit this SAC model: {e}") from None
    path = directory / TRAINING_STATE
    if not path.is_file():
        raise FileNotFoundError(f"{str(path)!r} does not exist: this policy directory holds only the actor")
    state = load_safetensors(path)
    verify(doc, directory / POLICY_CONFIG, path)
    for name, module in (("critic", model.critic), ("critic_target", getattr(model, "critic_target", None))):
        if module is None:  # CrossQ: no target critics
            continue
        part = {k[len(name) + 1 :]: v for k, v in state.items() if k.startswith(name + ".")}
        try:
            module.load_state_dict(fit(part, module))
        except RuntimeError as e:
            raise ValueError(f"{name} weights in {str(path)!r} do not fit this SAC model: {e}") from None
    if "log_ent_coef" in state and getattr(model, "log_ent_coef", None) is not None:
        with torch.no_grad():
            model.log_ent_coef.copy_(state["log_ent_coef"].reshape(model.log_ent_coef.shape))


class SavedPolicy:
    """A SAC (or CrossQ) actor loaded from a policy directory.

    ``policy(observation) -> action`` (numpy in, numpy out, action in [-1, 1]): the
    mean action by default; ``stochastic()`` gives a copy that samples from the actor's
    squashed Gaussian with its own seeded generator.
    """

    def __init__(self, directory: str | Path):
        import gymnasium as gym
        import torch

        directory = Path(directory)
        config_path, weights_path = directory / POLICY_CONFIG, directory / POLICY_WEIGHTS
        for p in (config_path, weights_path):
            if not p.is_file():
                raise FileNotFoundError(
                    f"policy file {str(p)!r} does not exist (a policy directory holds "
                    f"{POLICY_CONFIG} and {POLICY_WEIGHTS})"
                )
        self.config = read_json(config_path, "policy file")
        n_obs, n_act, net_arch, low, high = _checked_sizes(self.config, config_path)
        algo = self.config.get("algo", "sac")
        if algo not in ALGOS:
            raise WeightsFileError(
                f"policy file {str(config_path)!r}: algo = {algo!r:.80} must be one of {', '.join(ALGOS)}"
            )
        sizes = f"(algo={algo}, observation_size={n_obs}, action_size={n_act}, net_arch={net_arch})"
        n_params = sum(int(np.prod(s)) for s in safetensors_shapes(weights_path).values())
        expected = _actor_parameters(n_obs, n_act, net_arch, algo)
        if n_params != expected:  # before building a net of those sizes
            raise WeightsFileError(
                f"weights {str(weights_path)!r} ({n_params} parameters) do not match "
                f"{str(config_path)!r} {sizes}, whose actor has {expected}"
            )
        obs_space = gym.spaces.Box(low, high)
        act_space = gym.spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        policy = _actor_policy(algo, obs_space, act_space, net_arch)
        state = load_safetensors(weights_path)
        try:
            policy.actor.load_state_dict(state)
        except RuntimeError as e:
            raise WeightsFileError(
                f"weights {str(weights_path)!r} do not match {str(config_path)!r} {sizes}: {e}"
            ) from None
        verify(self.config, config_path, weights_path)
        policy.set_training_mode(False)
        self._actor = policy.actor
        self._torch = torch
        self.observation_size = n_obs
        self.action_size = n_act
        self._generator = None

    def stochastic(self, seed: int) -> "SavedPolicy":
        """A view of this policy that samples its actions, seeded with ``seed``."""
        import copy

        other = copy.copy(self)
        other._generator = self._torch.Generator().manual_seed(int(seed))
        return other

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32).reshape(1, -1)
        if obs.shape[1] != self.observation_size:
            raise ValueError(f"observation has {obs.shape[1]} values; this policy takes {self.observation_size}")
        torch = self._torch
        with torch.no_grad():
            if self._generator is None:
                action = self._actor(torch.as_tensor(obs), deterministic=True)
            else:
                mean, log_std, _ = self._actor.get_action_dist_params(torch.as_tensor(obs))
                noise = torch.randn(mean.shape, generator=self._generator)
                action = torch.tanh(mean + log_std.exp() * noise)
        return action.numpy().reshape(-1).astype(float)


def _checked_sizes(config: dict, path: Path):
    """(observation_size, action_size, net_arch, observation_low, observation_high) of a
    policy.json, each checked; WeightsFileError naming the file and the field."""

    def bad(field: str, want: str):
        return WeightsFileError(f"policy file {str(path)!r}: {field} = {config.get(field)!r:.80} must be {want}")

    def count(field: str) -> int:
        value = config.get(field)
        if not isinstance(value, int) or isinstance(value, bool) or value < 1:
            raise bad(field, "an integer >= 1")
        return value

    n_obs, n_act = count("observation_size"), count("action_size")
    net_arch = config.get("net_arch")
    if (
        not isinstance(net_arch, list)
        or not net_arch
        or not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in net_arch)
    ):
        raise bad("net_arch", "a non-empty list of integers >= 1")
    bounds = []
    for field in ("observation_low", "observation_high"):
        value = config.get(field)
        if (
            not isinstance(value, list)
            or len(value) != n_obs
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and not np.isnan(v) for v in value)
        ):
            raise bad(field, f"a list of observation_size = {n_obs} numbers (or +-Infinity)")
        bounds.append(np.asarray(value, np.float32))
    if not np.all(bounds[0] <= bounds[1]):
        raise WeightsFileError(f"policy file {str(path)!r}: observation_low exceeds observation_high")
    return n_obs, n_act, list(net_arch), bounds[0], bounds[1]


def _actor_policy(algo: str, obs_space, act_space, net_arch: list[int]):
    """An SB3 policy of ``algo`` whose ``actor`` has hidden layers ``net_arch`` (its critics,
    which a policy directory does not use, as small as the library allows)."""
    if algo == "crossq":
        from sb3_contrib.crossq.policies import CrossQPolicy

        return CrossQPolicy(obs_space, act_space, lambda _: 0.0, net_arch=dict(pi=net_arch, qf=[1]))
    from stable_baselines3.sac.policies import SACPolicy

    return SACPolicy(obs_space, act_space, lambda _: 0.0, net_arch=dict(pi=net_arch, qf=[1]))


def _actor_parameters(n_obs: int, n_act: int, net_arch: list[int], algo: str = "sac") -> int:
    """Values in the state dict of SB3's SAC actor: an MLP over ``net_arch``, then the mean
    and log-std layers. CrossQ's actor adds a BatchRenorm before each linear layer and
    after the last hidden one: scale, bias, running mean and variance, and a step count."""
    widths = [n_obs] + net_arch
    count = sum((a + 1) * b for a, b in zip(widths, widths[1:])) + 2 * (widths[-1] + 1) * n_act
    if algo == "crossq":
        count += sum(4 * w + 1 for w in widths)
    return count


class RandomPolicy:
    """The paper's random baseline: uniform actions in joint space, seeded."""

    def __init__(self, action_size: int = 7, seed: int | None = None):
        self._rng = np.random.default_rng(seed)
        self.action_size = action_size

    def __call__(self, observation: np.ndarray) -> np.ndarray:
        return self._rng.uniform(-1.0, 1.0, self.action_size)


def load_policy(directory: str | Path) -> SavedPolicy:
    """Loads a policy directory written by ``save_policy``."""
    return SavedPolicy(directory)
