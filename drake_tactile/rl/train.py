"""SAC (or CrossQ) training of the exploration policies (stable-baselines3, sb3-contrib).

The paper's policies are variants of one recipe:

* ``sdp``: the five training objects (or ``objects``: a shape corpus, your meshes),
  observation with z and z' (shape-dependent).
* ``dr``: the same objects, robot state only (domain randomisation).
* ``single``: one object (``--object``), robot state only (shape-independent).

A run directory holds ``config.yaml`` (the TrainConfig), ``checkpoints/`` (SB3 model
zips and replay buffers every ``checkpoint_every`` steps, for resuming), ``logs/``
(SB3's CSV and TensorBoard logs), ``episodes.csv`` (one row per episode: object,
information gain, explored cells, simulator failures, wall time, contact points),
``learning_curve.png``, and
``policy/`` (the final actor as safetensors + JSON, which is what gets committed, with
its critics in ``training_state.safetensors`` so that a committed policy can be trained
on without the run: ``init_from``).

``TrainConfig.algo`` picks the learner: "sac" (SB3's SAC, the paper's recipe and the
default) or "crossq" (sb3-contrib's CrossQ: SAC with BatchRenorm in actor and critics and
no target networks, which its authors report to reach SAC's returns in fewer env steps;
see docs/learner.md). Checkpoints keep SB3's ``sac_N_steps.zip`` names for both.
"""

import csv
import dataclasses
import json
import multiprocessing
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from drake_tactile.config import EPISODE_STEPS, ConfigError, StationConfig, dump_config
from drake_tactile.objects import DEFAULT_MESH_SIZE, LIBRARY_OBJECTS, TRAINING_OBJECTS, check_mesh_size
from drake_tactile.perception import PerceptionConfig
from drake_tactile.rl.checkpoint_selection import CheckpointSelection
from drake_tactile.rl.policy_io import ALGOS

VARIANTS: tuple[str, ...] = ("sdp", "dr", "single")

EPISODE_COLUMNS: tuple[str, ...] = (
    "timesteps",
    "object",
    "information_gain",
    "explored_cells",
    "simulator_failures",
    "wall_seconds",
    "contact_points",
)
"""The columns of ``episodes.csv``, one row per training episode. A run whose file has
other columns (fewer, or more) goes on in its own header: a column it lacks is left out,
one it has that these lack is left empty."""


@dataclass
class TrainStage:
    """One stage of a staged run (``TrainConfig.stages``): training goes on from the end
    of the previous stage, its model and its replay buffer, with this stage's settings;
    the fields left out (None) keep the run's."""

    total_steps: int = 0
    """The run's step count at the end of this stage, counting all earlier stages."""

    object_weights: Optional[list[float]] = None
    """Draw weights of the objects in this stage (None: the run's ``object_weights``)."""

    contact_reward: Optional[float] = None
    """Extra reward per new contact point in this stage (None: the run's ``contact_reward``)."""


@dataclass
class TrainConfig:
    """A SAC (or CrossQ) training run, of one stage or of several (``stages``)."""

    algo: str = "sac"
    """The learner: "sac" (the paper's) or "crossq" (sb3-contrib's CrossQ; it ignores
    ``tau``: it has no target networks)."""

    variant: str = "sdp"
    """"sdp" (shape-dependent, the training objects or ``objects``), "dr" (the same, no
    shape input) or "single" (one object, no shape input)."""

    object: Optional[str] = None
    """The object of a "single" policy."""

    objects: Optional[str] = None
    """"sdp" and "dr": what to draw each episode's object from, a new one at every reset
    through the station's mesh slot: a shape-corpus spec such as ``corpus:train``
    (``drake_tactile.shapes``), or your own meshes, a folder of mesh files (its ``train``
    sub-folder if it has one) or one mesh file, fitted to ``mesh_size``. None: the five
    training objects, as in the paper."""

    mesh_size: float = DEFAULT_MESH_SIZE
    """Largest extent (m) that the mesh files of ``objects`` are fitted to, as
    ``evaluate --size`` (corpus shapes keep their own sizes)."""

    total_steps: int = 20000
    """Environment steps to train for (each is one 1 s action step)."""

    seed: int = 0
    """Seed of SAC, the env's object draws and the sensor noise."""

    episode_steps: int = EPISODE_STEPS
    """Steps per episode (the paper's 120 s episodes of 1 s steps)."""

    station: StationConfig = field(default_factory=StationConfig)
    """The simulated world the env steps: plant and contact, robot, action period
    (``configs/station/``). Its object fields are not used: the env loads the objects it
    draws (``objects`` or ``object``)."""

    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    """The tactile sensing: the fingertip sensors, the point cloud and the voxel map."""

    n_envs: int = 1
    """Parallel envs (SubprocVecEnv when > 1)."""

    learning_rate: float = 3e-4
    """Adam learning rate of actor, critics and entropy coefficient."""

    buffer_size: int = 200000
    """Replay buffer capacity (transitions)."""

    batch_size: int = 256
    """Minibatch size of each gradient step."""

    learning_starts: int = 1000
    """Random-action steps before the first gradient step."""

    gamma: float = 0.98
    """Discount factor."""

    tau: float = 0.005
    """Target network soft-update rate."""

    gradient_steps: int = 1
    """Gradient steps per env step."""

    net_arch: list[int] = field(default_factory=lambda: [256, 256])
    """Hidden layers of the actor, and of each critic unless ``critic_net_arch`` is given."""

    critic_net_arch: Optional[list[int]] = None
    """Hidden layers of each critic (None: ``net_arch``, for CrossQ too). sb3-contrib's
    CrossQ defaults to [1024, 1024] critics, whose gradient step costs about 7x SAC's
    [256, 256] one on one CPU core, against 1.2x with [256, 256] critics
    (``benchmarks/bench_learner.py``)."""

    shape_input_scale: float = 1.0
    """"sdp" with SAC: a factor on the shape codes z, z' inside the actor and critics (1:
    as observed). Below 1 their first-layer weights change the networks' features more
    slowly against the robot state's, as if trained at that fraction of the learning
    rate (``drake_tactile.rl.input_scale``). Exported policies hold it folded into their
    weights and take the observation as it is."""

    reward_scale: float = 0.05
    """The reward (nats per step, up to ~100) is multiplied by this for SAC (the env's
    ``reward_scale``), so SB3's logged episode returns (``rollout/ep_rew_mean``) are in
    these units; ``episodes.csv`` keeps the gain in nats."""

    contact_reward: float = 0.0
    """Extra reward in nats per new contact point (0: the reward is Eq. 7 alone). Eq. 7
    is dominated by swept free space, which is the same for every object; this term
    rewards touching the object (see ``drake_tactile.systems.exploration_reward``)."""

    object_weights: Optional[list[float]] = None
    """Draw weights of the objects at each reset, one per object in the order of
    ``TRAINING_OBJECTS`` for "sdp" and "dr" (None: uniform, as in the paper)."""

    init_from: Optional[str] = None
    """Warm start, e.g. to fine-tune with other ``object_weights``: a run directory
    (this run starts from its newest checkpoint, model and replay buffer) or a policy
    directory with a ``training_state.safetensors`` (its actor, critics and entropy
    coefficient, with an empty replay buffer). Steps are counted on from the start
    point, so ``total_steps`` includes its steps. An "sdp" run may start from a DR policy
    directory: the shape inputs (which follow DR's robot state) get zero weights, so it
    starts as that policy and learns to use them."""

    checkpoint_every: int = 2000
    """Steps between checkpoints (model + replay buffer)."""

    encoder: Optional[str] = None
    """Shape-Belief Encoder weights directory for "sdp" (default: the committed one).
    The run copies it into ``policy/encoder`` so that the policy keeps the exact
    encoder whose codes it was trained on."""

    policy_name: Optional[str] = None
    """The trained policy's name (its ``policy.json`` name, an evaluation column), e.g. a
    recipe's ``sdp_gen_warm``. None: ``name``, the variant or the object."""

    selection: Optional[CheckpointSelection] = None
    """None: the run's policy is its last step (``policy/``). Else the recipe's policy is
    the checkpoint with the most contact points on validation shapes, chosen once the
    run has finished (``drake_tactile.rl.checkpoint_selection``), in ``selection/best``."""

    stages: list[TrainStage] = field(default_factory=list)
    """Empty: one stage of ``total_steps``. Otherwise the run trains stage by stage, each
    in its own folder ``stageN/`` of the run directory, the first from scratch (or from
    ``init_from``), each next one from the end of the one before; the last stage ends at
    ``total_steps``. E.g. the committed SDP: uniform draws to 130,000 steps, then the cone
    drawn 3x as often to 230,000."""

    def validate(self) -> "TrainConfig":
        """Checks every field; raises ConfigError naming the bad value."""
        if self.algo not in ALGOS:
            raise ConfigError(f"algo {self.algo!r}; valid are {', '.join(ALGOS)}")
        if self.variant not in VARIANTS:
            raise ConfigError(f"variant {self.variant!r}; valid are {', '.join(VARIANTS)}")
        if self.variant == "single":
            if self.object not in LIBRARY_OBJECTS:
                raise ConfigError(
                    f"a single-object policy needs object in {', '.join(LIBRARY_OBJECTS)}; got {self.object!r}"
                )
        elif self.object is not None:
            raise ConfigError(f"object {self.object!r} is only for variant 'single' (variant is {self.variant!r})")
        try:
            check_mesh_size(self.mesh_size)
        except ValueError as e:
            raise ConfigError(f"mesh_size: {e}") from None
        from drake_tactile.shapes.corpus import is_objects_spec, load_mesh_objects, parse_objects_spec

        meshes = isinstance(self.objects, str) and not is_objects_spec(self.objects)
        if self.mesh_size != DEFAULT_MESH_SIZE and not meshes:
            raise ConfigError(
                f"mesh_size {self.mesh_size!r} is for mesh files in objects (objects is {self.objects!r}); "
                "library objects and corpus shapes keep their sizes"
            )
        if self.objects is not None:
            if self.variant == "single":
                raise ConfigError(
                    f"objects {self.objects!r} is for variants 'sdp' and 'dr'; a 'single' policy has one object"
                )
            if not isinstance(self.objects, str):
                raise ConfigError(
                    f"objects {self.objects!r} must be a corpus spec such as 'corpus:train', a folder of mesh "
                    "files or a mesh file"
                )
            try:
                if meshes:
                    load_mesh_objects(self.objects, self.mesh_size)
                else:
                    parse_objects_spec(self.objects)
            except (ValueError, FileNotFoundError) as e:
                raise ConfigError(
                    f"objects: {e} (give a corpus spec such as 'corpus:train', a folder of mesh files or a mesh file)"
                ) from None
            if self.object_weights is not None:
                raise ConfigError(
                    f"object_weights weigh the five training objects; they do not apply to objects {self.objects!r}"
                )
        for name in (
            "total_steps",
            "episode_steps",
            "n_envs",
            "buffer_size",
            "batch_size",
            "checkpoint_every",
            "gradient_steps",
        ):
            value = getattr(self, name)
            if int(value) != value or value < 1:
                raise ConfigError(f"{name} = {value!r} must be an integer >= 1")
        if self.learning_starts < 0:
            raise ConfigError(f"learning_starts = {self.learning_starts!r} must be >= 0")
        try:
            self.station.validate()
        except ConfigError as e:
            raise ConfigError(f"station: {e}") from None
        try:
            self.perception.validate(self.station.action_period)
        except ConfigError as e:
            raise ConfigError(f"perception: {e}") from None
        for name in ("learning_rate", "tau", "reward_scale"):
            if not getattr(self, name) > 0:
                raise ConfigError(f"{name} = {getattr(self, name)!r} must be > 0")
        if not (np.isfinite(self.shape_input_scale) and self.shape_input_scale > 0):
            raise ConfigError(f"shape_input_scale = {self.shape_input_scale!r} must be a finite number > 0")
        if self.shape_input_scale != 1.0 and (self.variant != "sdp" or self.algo != "sac"):
            raise ConfigError(
                f"shape_input_scale = {self.shape_input_scale!r} scales SDP's shape codes in SAC's "
                f"networks; variant {self.variant!r} with algo {self.algo!r} must keep 1.0 "
                "(CrossQ's batch renormalisation would undo it)"
            )
        if not self.contact_reward >= 0:
            raise ConfigError(f"contact_reward = {self.contact_reward!r} must be >= 0 (nats per contact point)")
        if not 0 < self.gamma <= 1:
            raise ConfigError(f"gamma = {self.gamma!r} must be in (0, 1]")
        if self.object_weights is not None:
            from drake_tactile.rl.env import object_probabilities

            try:  # the env's own check, here before any env is built
                object_probabilities(self.env_kwargs()["objects"], self.object_weights)
            except ValueError as e:
                raise ConfigError(str(e)) from None
        if not self.net_arch or any(int(n) != n or n < 1 for n in self.net_arch):
            raise ConfigError(f"net_arch = {self.net_arch!r} must be a non-empty list of positive integers")
        if self.critic_net_arch is not None and (
            not self.critic_net_arch or any(int(n) != n or n < 1 for n in self.critic_net_arch)
        ):
            raise ConfigError(
                f"critic_net_arch = {self.critic_net_arch!r} must be a non-empty list of positive integers (or null)"
            )
        if self.policy_name is not None and not (isinstance(self.policy_name, str) and self.policy_name.strip()):
            raise ConfigError(f"policy_name = {self.policy_name!r} must be a non-empty name (or null)")
        if self.selection is not None:
            self.selection.validate()
        if self.stages:
            ends = [stage.total_steps for stage in self.stages]
            if any(b <= a for a, b in zip([0] + ends, ends)):
                raise ConfigError(f"stages end at total_steps {ends}; each must be above the one before (and 0)")
            if ends[-1] != self.total_steps:
                raise ConfigError(
                    f"the last stage ends at {ends[-1]} steps but total_steps = {self.total_steps}; "
                    "they must agree (total_steps is the run's total)"
                )
            for i, stage_cfg in enumerate(self.stage_configs("run")):
                try:
                    stage_cfg.validate()
                except ConfigError as e:
                    raise ConfigError(f"stages[{i}]: {e}") from None
        return self

    def stage_configs(self, run_dir: "str | Path") -> "list[TrainConfig]":
        """The one-stage config of each stage of this run in ``run_dir`` (one, the config
        itself, without ``stages``); stage N trains in ``run_dir/stageN``, from the end of
        stage N-1 (``init_from``)."""
        if not self.stages:
            return [self]
        configs = []
        for i, stage in enumerate(self.stages):
            changes = {"stages": [], "total_steps": stage.total_steps, "selection": None}
            if stage.object_weights is not None:
                changes["object_weights"] = list(stage.object_weights)
            if stage.contact_reward is not None:
                changes["contact_reward"] = stage.contact_reward
            if i > 0:
                changes["init_from"] = str(Path(run_dir) / f"stage{i}")
            configs.append(dataclasses.replace(self, **changes))
        return configs

    def critic_arch(self) -> list[int]:
        """The hidden layers of each critic of this run."""
        return list(self.net_arch if self.critic_net_arch is None else self.critic_net_arch)

    @property
    def name(self) -> str:
        """The policy's name: ``policy_name``, else "sdp", "dr" or the object's name."""
        if self.policy_name is not None:
            return self.policy_name
        return self.object if self.variant == "single" else self.variant

    def init_from_path(self) -> Optional[Path]:
        """``init_from`` as a path: a recipe's ``models/...`` path is found by
        ``resources.committed_path`` outside the checkout too (the recipe keeps the string)."""
        from drake_tactile.resources import committed_path

        return committed_path(self.init_from) if self.init_from else None

    def env_kwargs(self) -> dict:
        """Keyword arguments of TactileExploreEnv for this variant."""
        weights = None if self.object_weights is None else list(self.object_weights)
        from drake_tactile.shapes import is_objects_spec, load_mesh_objects

        drawn = self.objects if self.objects is not None else list(TRAINING_OBJECTS)
        if self.objects is not None and not is_objects_spec(self.objects):
            drawn = load_mesh_objects(self.objects, self.mesh_size)  # lazy: each mesh loaded when drawn
        if self.variant == "sdp":
            return dict(
                objects=drawn,
                observation="shape",
                episode_steps=self.episode_steps,
                encoder=self.encoder,
                contact_reward=self.contact_reward,
                object_weights=weights,
                station_config=self.station,
                perception_config=self.perception,
            )
        objects = drawn if self.variant == "dr" else [self.object]
        return dict(
            objects=objects,
            observation="robot",
            episode_steps=self.episode_steps,
            with_belief=False,
            contact_reward=self.contact_reward,
            object_weights=weights,
            station_config=self.station,
            perception_config=self.perception,
        )


def _make_monitored_env(env_kwargs: dict, reward_scale: float, seed: int):
    from stable_baselines3.common.monitor import Monitor

    from drake_tactile.rl.env import make_env

    if multiprocessing.parent_process() is not None:
        # A SubprocVecEnv worker: leave Ctrl+C (sent to the whole process group) and
        # SIGTERM to the main process, which stops the run with a checkpoint and then
        # closes the workers; a worker that died first would break that last step.
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
    env = make_env(torch_threads=1, reward_scale=reward_scale, **env_kwargs)
    env = Monitor(env, info_keywords=("object", "cumulative_gain", "explored_cells", "contact_points"))
    env.reset(seed=seed)
    return env


def make_vec_env(cfg: TrainConfig):
    """The (Dummy or Subproc) VecEnv of a run, each env seeded from cfg.seed."""
    import functools

    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    fns = [
        functools.partial(_make_monitored_env, cfg.env_kwargs(), cfg.reward_scale, cfg.seed + i)
        for i in range(cfg.n_envs)
    ]
    return SubprocVecEnv(fns, start_method="spawn") if cfg.n_envs > 1 else DummyVecEnv(fns)


def _checkpoint_steps(path: Path) -> int:
    """The step count in an SB3 checkpoint name (``sac_N_steps``, ``sac_replay_buffer_N_steps``)."""
    return int(path.stem.split("_")[-2])


def latest_checkpoint(run_dir: Path) -> "tuple[Path, Path] | None":
    """(model zip, replay buffer) of the newest checkpoint of a run, if any."""
    ckpt = Path(run_dir) / "checkpoints"
    zips = sorted(ckpt.glob("sac_*_steps.zip"), key=_checkpoint_steps)
    if not zips:
        return None
    model = zips[-1]
    buffer = ckpt / f"sac_replay_buffer_{_checkpoint_steps(model)}_steps.pkl"
    return model, buffer


def _is_policy_dir(path: "str | Path") -> bool:
    from drake_tactile.rl.policy_io import POLICY_CONFIG

    return (Path(path) / POLICY_CONFIG).is_file()


def start_steps(cfg: TrainConfig) -> int:
    """The step count a run of ``cfg`` starts from: a warm start's (``init_from``, whose
    steps the run counts on from), else 0."""
    if cfg.init_from is None:
        return 0
    if _is_policy_dir(cfg.init_from_path()):
        from drake_tactile.rl.policy_io import POLICY_CONFIG

        return int(json.loads((cfg.init_from_path() / POLICY_CONFIG).read_text())["total_steps"])
    checkpoint = latest_checkpoint(cfg.init_from_path())
    return 0 if checkpoint is None else _checkpoint_steps(checkpoint[0])


def _warm_start_policy(cfg: TrainConfig) -> dict:
    """policy.json of ``cfg.init_from`` when it is a policy directory that this run can
    start from; raises ConfigError naming what does not match."""
    from drake_tactile.checksums import read_json
    from drake_tactile.rl.policy_io import POLICY_CONFIG, POLICY_WEIGHTS, TRAINING_STATE

    directory = cfg.init_from_path()
    if not (directory / POLICY_WEIGHTS).is_file():
        raise ConfigError(f"init_from = {cfg.init_from!r} has {POLICY_CONFIG} but no {POLICY_WEIGHTS}")
    if not (directory / TRAINING_STATE).is_file():
        # New critics, even after 10,000 steps with the actor held, drove the SDP and DR
        # actors to ~10 contact points within 1,000 updates.
        raise ConfigError(
            f"init_from = {cfg.init_from!r} has no {TRAINING_STATE} (the critics), and SAC started from an "
            "actor with new critics collapses; start from a run directory, or a policy directory written by "
            "train-policy or export-checkpoint (they hold the critics)"
        )
    config = read_json(directory / POLICY_CONFIG, "policy file")  # WeightsFileError naming it when damaged
    ours = cfg.env_kwargs()
    theirs = {
        "variant": config.get("variant"),
        "observation": config.get("observation"),
        "net_arch": config.get("net_arch"),
    }
    theirs["algo"] = config.get("algo", "sac")  # no "algo": a SAC policy
    wanted = {
        "variant": cfg.variant,
        "observation": ours["observation"],
        "net_arch": list(cfg.net_arch),
        "algo": cfg.algo,
    }
    if (theirs["variant"], theirs["observation"], cfg.variant) == ("dr", "robot", "sdp"):
        # SDP's observation is DR's robot state followed by the shape codes: SDP starts as
        # the DR policy, its shape inputs weighted zero (``_load_start_policy``).
        wanted.update(variant="dr", observation="robot")
    for key, value in wanted.items():
        if theirs[key] != value:
            raise ConfigError(
                f"init_from = {cfg.init_from!r} is a policy with {key} {theirs[key]!r}; this run has {key} {value!r}"
            )
    if not isinstance(config.get("total_steps"), int):
        raise ConfigError(f"init_from = {cfg.init_from!r}: its policy.json has no total_steps to count on from")
    return config


def algo_class(algo: str = "sac"):
    """The SB3 class of learner ``algo`` (SAC or CrossQ) that, warm-started from a policy
    directory (no replay buffer), makes no gradient step before the step count
    ``updates_from``, so that its first minibatches come from ``learning_starts`` steps of
    its own actor rather than from a handful of transitions. 0 (the plain algorithm)
    unless set; saved in its checkpoints."""
    if algo == "crossq":
        from sb3_contrib import CrossQ as base
    elif algo == "sac":
        from stable_baselines3 import SAC as base
    else:
        raise ConfigError(f"algo {algo!r}; valid are {', '.join(ALGOS)}")

    class WarmStart(base):
        updates_from = 0

        def train(self, gradient_steps: int, batch_size: int = 64) -> None:
            if self.num_timesteps >= self.updates_from:
                super().train(gradient_steps, batch_size)

    WarmStart.__name__ = WarmStart.__qualname__ = f"WarmStart{base.__name__}"
    return WarmStart


def new_model(cfg: TrainConfig, env):
    """A new (untrained) SAC or CrossQ model of run ``cfg`` on ``env``."""
    kwargs = dict(
        learning_rate=cfg.learning_rate,
        buffer_size=cfg.buffer_size,
        batch_size=cfg.batch_size,
        learning_starts=cfg.learning_starts,
        gamma=cfg.gamma,
        gradient_steps=cfg.gradient_steps,
        seed=cfg.seed,
        device="cpu",
    )
    if cfg.algo == "crossq":
        kwargs["policy_kwargs"] = dict(net_arch=dict(pi=list(cfg.net_arch), qf=cfg.critic_arch()))
    else:
        kwargs["tau"] = cfg.tau
        same = cfg.critic_net_arch is None  # a plain list, as the committed SAC checkpoints were saved with
        kwargs["policy_kwargs"] = dict(
            net_arch=list(cfg.net_arch) if same else dict(pi=list(cfg.net_arch), qf=cfg.critic_arch())
        )
        if cfg.shape_input_scale != 1.0:
            from drake_tactile.rl.input_scale import ScaledInputs

            layout = env.get_attr("observation_layout")[0]
            scale = np.ones(env.observation_space.shape[0])
            for part in ("z", "z_completed"):
                scale[layout[part]] = float(cfg.shape_input_scale)
            kwargs["policy_kwargs"].update(
                features_extractor_class=ScaledInputs, features_extractor_kwargs=dict(scale=scale.tolist())
            )
    return algo_class(cfg.algo)("MlpPolicy", env, **kwargs)


class TrainingInterrupted(Exception):
    """``train_policy`` was asked to stop (SIGINT or SIGTERM) and did, after saving a
    checkpoint at ``steps``: running it again with the same config resumes from there."""

    def __init__(self, run_dir: Path, steps: int, signal_name: str):
        self.run_dir, self.steps, self.signal_name = Path(run_dir), int(steps), signal_name
        super().__init__(
            f"{signal_name}: stopped at step {steps:,} with a checkpoint in {run_dir / 'checkpoints'}; "
            "run the same command again to resume"
        )


class StopRequest:
    """A context manager under which the first SIGINT (Ctrl+C) or SIGTERM asks training to
    stop at the end of the env step it is in, after a checkpoint of that step (so an
    interrupted run loses nothing); a second SIGINT interrupts at once. The previous
    handlers are put back on exit. Signals reach only the main thread: elsewhere this
    installs nothing and training is stopped the hard way, from its last checkpoint."""

    def __init__(self):
        self.received: Optional[str] = None
        """The name of the signal that asked to stop, or None."""
        self._previous: dict = {}

    def __enter__(self) -> "StopRequest":
        if threading.current_thread() is threading.main_thread():
            for signum in (signal.SIGINT, signal.SIGTERM):
                self._previous[signum] = signal.signal(signum, self._request)
        return self

    def __exit__(self, *exc) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)
        self._previous.clear()

    def _request(self, signum, frame) -> None:
        if self.received is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.received = signal.Signals(signum).name
        print(
            f"\n{self.received}: stopping after this step, with a checkpoint (Ctrl+C again: stop at once)",
            file=sys.stderr,
            flush=True,
        )


def _callbacks(cfg: TrainConfig, run_dir: Path, start_steps: int, stop: "StopRequest"):
    from stable_baselines3.common.callbacks import BaseCallback, CheckpointCallback
    from tqdm import tqdm

    class ProgressAndEpisodes(BaseCallback):
        """A tqdm bar over env steps; one row in episodes.csv per finished episode."""

        def _on_training_start(self) -> None:
            self.bar = tqdm(
                total=cfg.total_steps, initial=start_steps, desc=f"{cfg.algo.upper()} {cfg.name}", unit="step"
            )
            path = run_dir / "episodes.csv"
            # An empty file (a run killed before its first episode ended) starts afresh.
            new = not path.exists() or path.stat().st_size == 0
            if not new:
                # Episodes logged after the step this session starts from (by a session
                # killed after its last checkpoint, or before its first: start_steps 0)
                # are run again now: dropped, so that none is logged twice.
                _write_episode_rows(path, *_episode_rows(path, up_to=start_steps))
            # A file with other columns than EPISODE_COLUMNS goes on in its own header.
            header = list(EPISODE_COLUMNS) if new else _episode_rows(path)[0]
            self.file = path.open("a", newline="")
            self.writer = csv.DictWriter(self.file, fieldnames=header, extrasaction="ignore")
            if new:
                self.writer.writeheader()
                self.file.flush()
            self.t0 = time.monotonic()

        def _on_step(self) -> bool:
            self.bar.update(self.training_env.num_envs)
            for done, info in zip(self.locals["dones"], self.locals["infos"]):
                if done:
                    self.writer.writerow(
                        {
                            "timesteps": self.num_timesteps,
                            "object": info.get("object"),
                            "information_gain": info.get("cumulative_gain"),
                            "explored_cells": info.get("explored_cells"),
                            "simulator_failures": info.get("simulator_failures"),
                            "wall_seconds": round(time.monotonic() - self.t0, 1),
                            "contact_points": info.get("contact_points"),
                        }
                    )
                    self.file.flush()
                    self.logger.record("episode/information_gain", info.get("cumulative_gain"))
                    self.logger.record("episode/explored_cells", info.get("explored_cells"))
                    self.logger.record("episode/contact_points", info.get("contact_points"))
                    self.logger.record("episode/simulator_failures", info.get("simulator_failures"))
            return True

        def _on_training_end(self) -> None:
            self.bar.close()
            self.file.close()

    class LatestBufferCheckpoint(CheckpointCallback):
        """SB3's CheckpointCallback (same file names), keeping only the newest replay
        buffer: resuming needs only that one, and each is large (SDP's, 200,000
        transitions, is 340 MB). Each file is written under a ``.partial`` name and
        renamed when whole, the buffer before the model, so a run killed while saving
        leaves its previous checkpoint intact and the newest ``sac_N_steps.zip`` always
        has its buffer. A run that reaches its total steps also checkpoints its last step.
        Periodic checkpoints fall at the first step at or after each multiple of
        ``checkpoint_every`` env steps of the whole run (the multiple itself where the
        step count reaches it exactly), also after a resume from a stop between them, so that
        a checkpoint selection finds the steps its recipe names."""

        def _on_step(self) -> bool:
            if self.num_timesteps >= self.next_save:
                self.save()
                self.next_save = self._next_multiple()
            if stop.received is not None:  # asked to stop: save where we are and end learn()
                if self.last_saved != self.num_timesteps:
                    self.save()
                return False
            return True

        def save(self) -> None:
            buffer = Path(self._checkpoint_path("replay_buffer_", extension="pkl"))
            partial = buffer.with_suffix(".partial.pkl")
            try:
                self.model.save_replay_buffer(partial)
                os.replace(partial, buffer)
                model = Path(self._checkpoint_path(extension="zip"))
                partial = model.with_suffix(".partial.zip")
                self.model.save(partial)
                os.replace(partial, model)
            except BaseException:  # e.g. a second Ctrl+C: the half-written file is of no use
                partial.unlink(missing_ok=True)
                raise
            self.last_saved = self.num_timesteps
            record_session(run_dir, start_steps, self.num_timesteps, time.monotonic() - self.t0, complete=False)
            buffers = sorted(Path(self.save_path).glob("sac_replay_buffer_*_steps.pkl"), key=_checkpoint_steps)
            for old in buffers[:-1]:
                old.unlink()

        def _on_training_start(self) -> None:
            super()._on_training_start()
            self.t0 = time.monotonic()
            self.last_saved = None
            self.next_save = self._next_multiple()

        def _next_multiple(self) -> int:
            return (self.num_timesteps // cfg.checkpoint_every + 1) * cfg.checkpoint_every

        def _on_training_end(self) -> None:
            # The run's final state, after its last gradient step, so that resuming with
            # more steps or --init-from this run goes on from exactly where it ended (a
            # periodic checkpoint can be up to checkpoint_every steps before it).
            if stop.received is None:
                self.save()

    checkpoints = LatestBufferCheckpoint(
        save_freq=max(1, cfg.checkpoint_every // cfg.n_envs),  # SB3 needs it; _on_step uses next_save
        save_path=str(run_dir / "checkpoints"),
        name_prefix="sac",
        save_replay_buffer=True,
    )
    return [ProgressAndEpisodes(), checkpoints]


def _train_stages(cfg: TrainConfig, run_dir: Path, resume: bool) -> Path:
    """``train_policy`` of a staged config: each stage in ``run_dir/stageN`` (resumed
    from its own checkpoints, or started from the end of the stage before); returns the
    last stage's ``policy/``. ``run_dir/config.yaml`` records the whole staged config."""
    from drake_tactile.config import load_config

    run_dir.mkdir(parents=True, exist_ok=True)
    config_path = run_dir / "config.yaml"
    if resume and config_path.exists():
        previous = load_config(config_path, TrainConfig)

        def comparable(c: TrainConfig) -> TrainConfig:  # the last stage may be extended
            last = dataclasses.replace(c.stages[-1], total_steps=0) if c.stages else None
            return dataclasses.replace(c, total_steps=0, stages=c.stages[:-1] + [last] if last else [])

        if comparable(_training_part(previous)) != comparable(_training_part(cfg)):
            raise ConfigError(
                f"{run_dir} holds a run with a different config ({config_path}); "
                "use another --out directory or --no-resume"
            )
    config_path.write_text(dump_config(cfg))
    policy = None
    for i, stage_cfg in enumerate(cfg.stage_configs(run_dir)):
        stage_dir = run_dir / f"stage{i + 1}"
        finished = _finished_policy(stage_dir, stage_cfg.total_steps)
        if resume and finished is not None and load_config(stage_dir / "config.yaml", TrainConfig) == stage_cfg:
            policy = finished  # done: no need to load its replay buffer again
            continue
        policy = train_policy(stage_cfg, stage_dir, resume=resume)
    return _select(cfg, stage_dir) if cfg.selection is not None else policy


def _finished_policy(run_dir: Path, total_steps: int) -> "Path | None":
    """The run's ``policy/`` if its training has reached ``total_steps``, else None."""
    from drake_tactile.rl.policy_io import POLICY_CONFIG

    path = run_dir / "policy" / POLICY_CONFIG
    if path.is_file() and json.loads(path.read_text()).get("total_steps", 0) >= total_steps:
        return path.parent
    return None


def _training_part(cfg: TrainConfig) -> TrainConfig:
    """``cfg`` without the fields that leave the training itself unchanged (what the
    policy is called, how its checkpoint is chosen): a resumed run may change them."""
    return dataclasses.replace(cfg, policy_name=None, selection=None)


def _select(cfg: TrainConfig, run_dir: Path) -> Path:
    """The recipe's policy of a finished run: its checkpoint chosen by ``cfg.selection``."""
    from drake_tactile.rl.checkpoint_selection import select_checkpoint

    s = cfg.selection
    print(f"choosing {cfg.name}'s checkpoint every {s.every} steps on {s.objects} ({run_dir / 'selection'})")
    return select_checkpoint(run_dir, s.objects, s.every, s.trials, cfg.episode_steps, cfg.n_envs, name=cfg.name)


def _check_meshes(cfg: TrainConfig) -> None:
    """Loads every mesh file of ``cfg.objects`` once, so that a broken one is named before
    training rather than when an episode first draws it (in a worker, hours in)."""
    from drake_tactile.errors import MeshError
    from drake_tactile.shapes.corpus import is_objects_spec, load_mesh_objects

    if cfg.objects is None or is_objects_spec(cfg.objects):
        return
    shapes = load_mesh_objects(cfg.objects, cfg.mesh_size)
    for i in range(len(shapes)):
        try:
            shapes[i]
        except (MeshError, ValueError) as e:
            raise ConfigError(f"objects {cfg.objects!r}: mesh {i + 1} of {len(shapes)} cannot be used: {e}") from None


def train_policy(cfg: TrainConfig, run_dir: "str | Path", resume: bool = True):
    """Trains (or resumes) a SAC policy; returns the path of the saved ``policy/`` (with
    ``cfg.selection``, of the chosen checkpoint's ``selection/best``).

    A staged config (``cfg.stages``) trains its stages one after the other, in
    ``run_dir/stage1``, ``run_dir/stage2``, ...; the path returned is the last stage's.
    Ctrl+C (SIGINT) or SIGTERM stops it at the end of the current env step with a
    checkpoint of that step and raises TrainingInterrupted; calling it again resumes."""
    import torch

    cfg.validate()
    _check_meshes(cfg)
    if cfg.stages:
        return _train_stages(cfg, Path(run_dir), resume)
    start_policy = None
    if cfg.init_from is not None:
        if _is_policy_dir(cfg.init_from_path()):
            start_policy = _warm_start_policy(cfg)
        elif latest_checkpoint(cfg.init_from_path()) is None:
            raise ConfigError(
                f"init_from = {cfg.init_from!r} is neither a run directory with "
                "checkpoints/sac_*_steps.zip nor a policy directory with policy.json"
            )
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    remove_partial_checkpoints(run_dir)
    config_path = run_dir / "config.yaml"
    if resume and config_path.exists():
        from drake_tactile.config import load_config

        previous = dataclasses.replace(
            _training_part(load_config(config_path, TrainConfig)), total_steps=cfg.total_steps
        )
        ours = _training_part(cfg)
        if previous != ours:
            differ = [f.name for f in dataclasses.fields(ours) if getattr(previous, f.name) != getattr(ours, f.name)]
            raise ConfigError(
                f"{run_dir} holds a run with a different config ({config_path}; it differs in "
                f"{', '.join(differ)}); use another --out directory or --no-resume"
            )
    config_path.write_text(dump_config(cfg))
    torch.set_num_threads(1)
    if cfg.variant == "sdp":
        import shutil

        from drake_tactile.resources import committed_path, station_encoder_dir

        frozen = run_dir / "policy" / "encoder"
        if not frozen.exists():
            # A warm start keeps the encoder its start checkpoint was trained on.
            inherited = None
            if start_policy is not None and start_policy.get("encoder"):
                inherited = cfg.init_from_path() / start_policy["encoder"]
            elif cfg.init_from:
                inherited = cfg.init_from_path() / "policy" / "encoder"
            if cfg.encoder:
                source = committed_path(cfg.encoder)
            elif inherited is not None and inherited.exists():
                source = inherited
            else:
                source = station_encoder_dir()
            shutil.copytree(source, frozen)
        cfg = dataclasses.replace(cfg, encoder=str(frozen))
    finished = _finished_policy(run_dir, cfg.total_steps)
    if resume and finished is not None:  # done: no env to build, no replay buffer to load
        return _select(cfg, run_dir) if cfg.selection is not None else finished
    checkpoint = latest_checkpoint(run_dir) if resume else None
    if checkpoint is None and cfg.init_from is not None and start_policy is None:
        checkpoint = latest_checkpoint(cfg.init_from_path())
        inherit_history(cfg.init_from_path(), run_dir, _checkpoint_steps(checkpoint[0]))
    env = make_vec_env(cfg)
    if checkpoint is not None:
        model = algo_class(cfg.algo).load(checkpoint[0], env=env)
        if checkpoint[1].exists():
            model.load_replay_buffer(checkpoint[1])
        start = model.num_timesteps
    else:
        model = new_model(cfg, env)
        start = 0
        if start_policy is not None:
            start = _load_start_policy(model, cfg, start_policy)
            inherit_history(history_dir(cfg.init_from_path()), run_dir, start)
    model.set_logger(_logger(run_dir / "logs", start))
    t0 = time.monotonic()
    stop = StopRequest()
    if start < cfg.total_steps:
        with stop:
            model.learn(
                total_timesteps=cfg.total_steps - start,
                callback=_callbacks(cfg, run_dir, start, stop),
                reset_num_timesteps=start == 0,
                log_interval=1,
            )
    wall = time.monotonic() - t0
    env.close()
    if stop.received is not None and model.num_timesteps < cfg.total_steps:
        raise TrainingInterrupted(run_dir, model.num_timesteps, stop.received)
    policy_dir = _save_actor(model, cfg, run_dir / "policy", cfg.name)
    record_session(run_dir, start, int(model.num_timesteps), wall, complete=True)
    plot_learning_curve(run_dir)
    return _select(cfg, run_dir) if cfg.selection is not None else policy_dir


def remove_partial_checkpoints(run_dir: "str | Path") -> "list[Path]":
    """Deletes the ``*.partial.*`` files in a run's ``checkpoints/``: saves cut short (a
    kill, or a second Ctrl+C, while a checkpoint was written). A checkpoint file is
    renamed from its partial name only when whole, so none of them holds anything that
    a finished checkpoint does not. Returns the files removed."""
    removed = sorted((Path(run_dir) / "checkpoints").glob("*.partial.*"))
    for path in removed:
        path.unlink()
        print(f"removed {path}: a checkpoint save that was cut short", file=sys.stderr)
    return removed


def _logger(log_dir: Path, start_steps: int):
    """SB3's logger of a run (``progress.csv`` and TensorBoard in ``log_dir``), whose
    ``progress.csv`` keeps the rows of earlier sessions up to ``start_steps``: SB3's own
    CSV writer opens the file with "w+", so a resumed run would erase its history, and a
    row logged after the checkpoint this session resumes from would be logged twice."""
    from stable_baselines3.common.logger import CSVOutputFormat, Logger, make_output_format

    log_dir.mkdir(parents=True, exist_ok=True)
    path = log_dir / "progress.csv"
    lines = path.read_text().splitlines() if path.exists() and start_steps > 0 else []
    header = next(csv.reader(lines[:1]), [])
    kept = []
    for line in lines[1:]:
        row = next(csv.reader([line]), [])
        try:
            steps = float(row[header.index("time/total_timesteps")])
        except (ValueError, IndexError):  # no step count to place it by: kept
            steps = None
        if steps is None or steps <= start_steps:
            kept.append(line)
    writer = CSVOutputFormat(str(path))
    if header:
        writer.keys = header  # SB3 widens the header (and pads these rows) when new keys come
        writer.file.write("".join(line + "\n" for line in [",".join(header)] + kept))
        writer.file.flush()
    return Logger(folder=str(log_dir), output_formats=[writer, make_output_format("tensorboard", str(log_dir))])


def _load_start_policy(model, cfg: TrainConfig, start_policy: dict) -> int:
    """Puts the policy directory ``cfg.init_from`` (actor and training state) into the
    new SAC ``model`` and sets its ``updates_from``; returns the step count it starts at."""
    from drake_tactile.rl.policy_io import load_training_state

    extra = model.observation_space.shape[0] - int(start_policy["observation_size"])  # > 0: DR into SDP
    try:
        load_training_state(model, cfg.init_from_path(), extra_inputs=extra)
    except ValueError as e:
        raise ConfigError(f"init_from = {cfg.init_from!r}: {e}") from None
    start = int(start_policy["total_steps"])
    model.num_timesteps = start
    model.updates_from = start + cfg.learning_starts  # fill the empty buffer with the actor's own steps first
    return start


def record_session(
    run_dir: "str | Path", start_steps: int, end_steps: int, wall_seconds: float, complete: bool
) -> None:
    """Writes one training session into the run's ``timing.json``, replacing the entry
    of the same session (own sessions are keyed by ``start_steps``). Checkpoints record
    their session as ``"complete": false``, so a session that is killed still leaves its
    time up to its last checkpoint, which is where the next session resumes."""
    path = Path(run_dir) / "timing.json"
    timing = json.loads(path.read_text()) if path.exists() else {"sessions": []}
    sessions = [s for s in timing["sessions"] if "from" in s or s["start_steps"] != start_steps]
    entry = {"start_steps": start_steps, "end_steps": end_steps, "wall_seconds": wall_seconds}
    if not complete:
        entry["complete"] = False
    sessions.append(entry)
    sessions.sort(key=lambda s: ("from" not in s, s["start_steps"]))
    _write_timing(path, sessions)


def _write_timing(path: Path, sessions: list) -> None:
    """``timing.json``: the sessions and their summed wall time."""
    record = {"sessions": sessions, "wall_seconds_total": sum(s["wall_seconds"] for s in sessions)}
    path.write_text(json.dumps(record, indent=2))


def _episode_rows(
    path: Path, up_to: Optional[int] = None, after: Optional[int] = None
) -> "tuple[list[str], list[list[str]]]":
    """The header of an ``episodes.csv`` and its rows, those logged at up to ``up_to``
    and after ``after`` steps where given (the first column is the step count)."""
    with path.open(newline="") as f:
        header, *rows = list(csv.reader(f))
    return header, [
        r for r in rows if (up_to is None or float(r[0]) <= up_to) and (after is None or float(r[0]) > after)
    ]


def _in_header(header: "list[str]", old_header: "list[str]", rows: "list[list[str]]") -> "list[list[str]]":
    """Rows written under ``old_header`` as rows of ``header``: columns it lacks are empty."""
    index = [old_header.index(c) if c in old_header else None for c in header]
    return [["" if i is None else r[i] for i in index] for r in rows]


def _write_episode_rows(path: Path, header: "list[str]", rows: "list[list[str]]") -> None:
    with path.open("w", newline="") as f:
        csv.writer(f).writerows([header] + rows)


def inherit_history(base_dir: "str | Path", run_dir: "str | Path", start_steps: int) -> None:
    """Puts a warm start's history first in its run: the base run's ``episodes.csv`` rows
    up to ``start_steps`` before the run's own, and the base's ``timing.json`` sessions
    (marked ``"from"``) before its own, so the learning curve and the wall time of a
    fine-tuned policy cover its whole training. Rows already inherited are not repeated."""
    base_dir, run_dir = Path(base_dir), Path(run_dir)
    episodes, base_episodes = run_dir / "episodes.csv", base_dir / "episodes.csv"
    if base_episodes.exists():
        base_header, inherited = _episode_rows(base_episodes, up_to=start_steps)
        header, own = _episode_rows(episodes, after=start_steps) if episodes.exists() else (base_header, [])
        # In the run's own header (a column the base's header lacks is left empty).
        _write_episode_rows(episodes, header, _in_header(header, base_header, inherited) + own)
    timing, base_timing = run_dir / "timing.json", base_dir / "timing.json"
    if base_timing.exists():
        sessions = [
            dict(s, **{"from": str(base_dir)})
            for s in json.loads(base_timing.read_text())["sessions"]
            if s["end_steps"] <= start_steps
        ]
        own = json.loads(timing.read_text())["sessions"] if timing.exists() else []
        _write_timing(timing, sessions + [s for s in own if "from" not in s])


def config_record(cfg: TrainConfig) -> dict:
    """``cfg`` as plain JSON values: what a policy's ``policy.json`` records as ``train_config``."""
    import yaml

    record = json.loads(json.dumps(dataclasses.asdict(dataclasses.replace(cfg, station=None))))
    record["station"] = yaml.safe_load(dump_config(cfg.station))  # Drake's MultibodyPlantConfig: via its YAML
    return record


def _save_actor(model, cfg: TrainConfig, directory: Path, name: str) -> Path:
    """The actor of ``model`` as a policy directory, with the metadata of run ``cfg``."""
    from drake_tactile.rl.policy_io import save_policy

    kwargs = cfg.env_kwargs()
    return save_policy(
        model,
        directory,
        name=name,
        algo=cfg.algo,
        variant=cfg.variant,
        observation=kwargs["observation"],
        objects=cfg.objects if cfg.objects is not None else kwargs["objects"],
        total_steps=int(model.num_timesteps),
        seed=cfg.seed,
        train_config=config_record(cfg),
        encoder="encoder" if cfg.variant == "sdp" else None,
    )


def run_checkpoints(run_dir: "str | Path") -> "tuple[Path, dict[int, Path]]":
    """The folder a run's checkpoints are in (its last stage's, for a staged run) and its
    model zips by step count. Raises FileNotFoundError for a folder without config.yaml."""
    from drake_tactile.config import load_config

    run_dir = Path(run_dir)
    if not (run_dir / "config.yaml").is_file():
        raise FileNotFoundError(f"{run_dir} is not a run directory (it has no config.yaml)")
    cfg = load_config(run_dir / "config.yaml", TrainConfig)
    if cfg.stages:  # a staged run: its last stage's checkpoints
        run_dir = run_dir / f"stage{len(cfg.stages)}"
    return run_dir, {_checkpoint_steps(p): p for p in (run_dir / "checkpoints").glob("sac_*_steps.zip")}


def export_checkpoint(
    run_dir: "str | Path",
    out_dir: "str | Path",
    steps: Optional[int] = None,
    name: Optional[str] = None,
    with_history: bool = False,
) -> Path:
    """Writes one checkpoint of a run (the newest, or the one at ``steps``) as a policy
    directory: its actor, and its critics in ``training_state.safetensors``; e.g. to
    evaluate a run while it is still training, or to keep a run that cannot be finished
    (``init_from`` goes on from the directory, with an empty replay buffer).

    ``name`` is the policy's column name in evaluations (default: the run's name and
    the step count, e.g. "sdp@150000"). SDP's frozen encoder is copied along.
    ``with_history`` also copies the run's ``config.yaml``, ``timing.json`` and its
    ``episodes.csv`` up to the checkpoint (and its ``learning_curve.png``), so that a run
    continued from the directory has the whole learning curve and wall time. ``run_dir`` may be a staged run (its last
    stage is exported) or one of its stages; either is recorded by the staged config.
    """
    import shutil

    from drake_tactile.config import load_config

    out_dir = Path(out_dir)
    run_dir, zips = run_checkpoints(run_dir)
    cfg = load_config(run_dir / "config.yaml", TrainConfig)
    if not zips:
        raise FileNotFoundError(f"{run_dir / 'checkpoints'} holds no sac_*_steps.zip")
    steps = max(zips) if steps is None else steps
    if steps not in zips:
        raise ValueError(f"{run_dir} has no checkpoint at {steps} steps; it has {', '.join(map(str, sorted(zips)))}")
    model = algo_class(cfg.algo).load(zips[steps], device="cpu")
    if cfg.variant == "sdp":
        cfg = dataclasses.replace(cfg, encoder=str(run_dir / "policy" / "encoder"))
        shutil.copytree(run_dir / "policy" / "encoder", out_dir / "encoder", dirs_exist_ok=True)
    policy_dir = _save_actor(model, cfg, out_dir, name or f"{cfg.name}@{steps}")
    if with_history:
        # A stage of a staged run is recorded by the run's staged config (its recipe), not
        # by the stage's own, whose init_from names the run's previous stage folder.
        staged = run_dir.parent / "config.yaml"
        if run_dir.name.startswith("stage") and staged.is_file() and load_config(staged, TrainConfig).stages:
            shutil.copyfile(staged, out_dir / "config.yaml")
        else:
            shutil.copyfile(run_dir / "config.yaml", out_dir / "config.yaml")
        if (run_dir / "timing.json").exists():
            shutil.copyfile(run_dir / "timing.json", out_dir / "timing.json")
        if (run_dir / "episodes.csv").exists():
            _write_episode_rows(out_dir / "episodes.csv", *_episode_rows(run_dir / "episodes.csv", up_to=steps))
            plot_learning_curve(out_dir)
    return policy_dir


def plot_learning_curve(run_dir: "str | Path") -> "Path | None":
    """learning_curve.png from episodes.csv: information gain and contact points per
    episode and their running means, against env steps."""
    from drake_tactile.figures import save_figure, subplots

    run_dir = Path(run_dir)
    path = run_dir / "episodes.csv"
    if not path.exists():
        return None
    rows = list(csv.DictReader(path.open()))
    if not rows:
        return None
    steps = np.array([float(r["timesteps"]) for r in rows])
    # An episodes.csv without the contact_points column gets only the gain panel.
    metrics = [("information_gain", "information gain (nats)")]
    if all(r.get("contact_points") not in (None, "") for r in rows):
        metrics.append(("contact_points", "contact points"))
    fig, axes = subplots(1, len(metrics), figsize=(6 * len(metrics), 3.5), squeeze=False)
    for ax, (key, label) in zip(axes[0], metrics):
        value = np.array([float(r[key]) for r in rows])
        k = min(10, len(value))
        running = np.convolve(value, np.ones(k) / k, mode="valid")
        ax.plot(steps, value, ".", alpha=0.4, label="episode")
        ax.plot(steps[k - 1 :], running, "-", label=f"mean of {k}")
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"{label} per episode")
        ax.legend()
    fig.suptitle(f"SAC learning curve: {run_dir.name}")
    return save_figure(fig, run_dir / "learning_curve.png", dpi=100)


def history_dir(policy_dir: "str | Path") -> Path:
    """The folder holding a policy's training history (``episodes.csv``): a committed
    policy directory has it beside the weights, a run's ``policy/`` has it in the run."""
    policy_dir = Path(policy_dir)
    if not (policy_dir / "episodes.csv").exists() and (policy_dir.parent / "config.yaml").exists():
        return policy_dir.parent
    return policy_dir


def plot_learning_curves(
    run_dirs: "Sequence[str | Path]",
    out: "str | Path",
    window: int = 20,
    labels: "Sequence[str] | None" = None,
    by_object: bool = False,
) -> Path:
    """One figure of several runs' learning curves (running means over ``window``
    episodes of the information gain and of the contact points; a run or policy directory
    each, ``history_dir``), named by ``labels``
    (default: each run's folder name). ``by_object``: one panel per object instead, of
    the contact points of that object's episodes (running mean over ``window`` of them),
    which shows where runs that look alike on the mean differ. Raises FileNotFoundError
    for a directory without a history."""
    from drake_tactile.figures import save_figure, subplots

    run_dirs = [Path(d) for d in run_dirs]
    labels = [d.name for d in run_dirs] if labels is None else list(labels)
    if len(labels) != len(run_dirs):
        raise ValueError(f"{len(labels)} labels for {len(run_dirs)} runs; give one label per run")
    runs = []
    for run_dir, label in zip(run_dirs, labels):
        path = history_dir(run_dir) / "episodes.csv"
        if not path.is_file():  # a figure that leaves a run out would be read as complete
            raise FileNotFoundError(f"{run_dir} ({label}) has no training history: {path} does not exist")
        rows = list(csv.DictReader(path.open()))
        if rows:
            runs.append((label, rows))
    if by_object:
        seen = {r["object"] for _, rows in runs for r in rows}
        objects = [o for o in LIBRARY_OBJECTS if o in seen] + sorted(seen - set(LIBRARY_OBJECTS))
        panels = [(name, "contact_points", "contact points") for name in objects]
    else:
        panels = [(None, "information_gain", "information gain (nats)"), (None, "contact_points", "contact points")]
    width = 4 * len(panels) if by_object else 12
    fig, axes = subplots(1, len(panels), figsize=(width, 4), squeeze=False)
    for ax, (name, key, quantity) in zip(axes[0], panels):
        for label, rows in runs:
            rows = [r for r in rows if name is None or r["object"] == name]
            if not rows or any(r.get(key) in (None, "") for r in rows):
                continue
            steps = np.array([float(r["timesteps"]) for r in rows])
            value = np.array([float(r[key]) for r in rows])
            k = min(window, len(value))
            ax.plot(steps[k - 1 :], np.convolve(value, np.ones(k) / k, mode="valid"), label=label)
        ax.set_xlabel("env steps")
        ax.set_ylabel(f"{quantity} per episode, mean of {window}")
        if name is not None:
            ax.set_title(name)
        ax.legend(fontsize=8)
    fig.suptitle("SAC learning curves" + (" by object" if by_object else ""))
    return save_figure(fig, out, dpi=100)
