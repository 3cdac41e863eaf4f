"""The Gymnasium env over ``pydrake.gym.DrakeGymEnv``: ``TactileExploreEnv``.

## Description
A UR5e arm with a tactile parallel gripper explores one object per episode by touch.
Each ``step()`` advances ``exploration.make_exploration``'s Diagram (its ``action``
input open; ``env.exploration``) by one action period (``StationConfig.action_period``,
1 s), in which the fingertip sensors, the contact point cloud and the voxel entropy map
sample at 20 Hz.

## Action Space
``Box(-1, 1, (7,), float32)``: six arm joint increments, each times
``StationConfig.max_joint_step`` rad, added to the joint targets once per step; the
seventh opens the gripper when > 0 and closes it otherwise. Values outside [-1, 1] are
clipped (``systems.joint_delta_commander``).

## Observation Space
``Box(-inf, inf, (n,), float64)``, the parts named by ``env.observation_layout``
(``ObservationAssembler.layout``): q (8) and v (8) of the arm and fingers, p_WL of the
six arm links (18), p_WPadFace of the two pads (6); with ``observation="shape"`` also
the shape code z and its completion z' (``latent_size`` each, 32 for the committed
encoders): n = 40 or 40 + 2 latent_size.

## Rewards
The information gain of the step (Eq. 7, nats), plus ``contact_reward`` per new contact
point if that is set, times ``reward_scale`` (1 by default; training scales it,
``TrainConfig.reward_scale``); assembled by one system, ``systems.exploration_reward``.

## Starting State
At every reset an object is drawn from ``objects`` (uniformly, or by ``object_weights``)
and placed at the centre, and the robot returns to its start pose
(``StationConfig.q_start``, gripper closed); the paper re-spawns the object. ``objects``
may hold corpus shapes (a spec such as ``"corpus:train"``, a ``CorpusSplit``, or a list of
``CorpusShape``-like objects with ``name`` and ``mesh``): they go through the station's
mesh slot, so an env trains on thousands of shapes with one plant
(see docs/own_objects.md).

## Episode End
Never ``terminated``; ``truncated`` after ``episode_steps`` steps (120 by default), or
at once after a simulator failure (a RuntimeError inside AdvanceTo, which DrakeGymEnv
turns into a truncated step with zero reward): it is counted in
``info["simulator_failures"]`` and never raises into the training loop.

## Info
Drake 1.51's DrakeGymEnv ignores its ``info_handler`` argument, so this class fills
``info`` itself: ``reward``, ``information_gain``, ``cumulative_gain``,
``explored_cells``, ``num_points``, ``contact_points``, ``object``, ``belief`` (with a
shape model) and ``simulator_failures``.

## Registration
Registered as ``drake_tactile/TactileExplore-v0``::

    import gymnasium as gym
    env = gym.make("drake_tactile.rl:drake_tactile/TactileExplore-v0", objects=["box"], observation="robot")
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Sequence

import gymnasium as gym
import numpy as np
from pydrake.gym import DrakeGymEnv
from pydrake.systems.analysis import Simulator

from drake_tactile.config import EPISODE_STEPS, MESH_SLOT, StationConfig
from drake_tactile.exploration import OBSERVATIONS, load_shape_model, make_exploration, shape_belief
from drake_tactile.objects import LIBRARY_OBJECTS, TRAINING_OBJECTS
from drake_tactile.perception import PerceptionConfig, scalar
from drake_tactile.station import reset_episode
from drake_tactile.systems.joint_delta_commander import ACTION_SIZE, check_action

ENV_ID = "drake_tactile/TactileExplore-v0"


class TactileExploreEnv(DrakeGymEnv):
    """Active tactile exploration of one object per episode.

    Args:
      objects: what to draw from at each reset (uniformly, or by ``object_weights``):
        library names (or "user" with ``station_config.user_mesh``), corpus shapes
        (objects with ``name`` and a ``mesh`` in frame O, e.g. ``CorpusShape``), corpus
        specs (``"corpus:train"``, ``"corpus:test:50"``), or one spec or ``CorpusSplit``
        alone, which stays lazy: a shape is generated when it is drawn.
      observation: "shape" (robot state + z + z') or "robot" (robot state only).
      episode_steps: steps per episode (each ``station_config.action_period`` long).
      station_config, perception_config: the physical world and the sensing.
      encoder: directory of Shape-Belief Encoder weights (default: the committed one).
      with_belief: also compute the belief for the "robot" variant (for info/evaluation).
      meshcat: show the episode in Meshcat.
      render_mode: None, "human" (``render()`` publishes to Meshcat) or "ansi".
      contact_reward: reward in nats per new contact point on top of Eq. 7's gain
        (0: the reward is Eq. 7 exactly; see ``systems.exploration_reward``).
      object_weights: one non-negative weight per object, normalised into the draw
        probabilities (None: uniform). A training curriculum, e.g. more cone episodes.
      reward_scale: the factor on the whole reward, > 0 (1: the reward is in nats).
    """

    metadata = {"render_modes": ["human", "ansi"], "render_fps": 1}

    def __init__(
        self,
        objects: Sequence | str = TRAINING_OBJECTS,
        observation: str = "shape",
        episode_steps: int = EPISODE_STEPS,
        station_config: StationConfig | None = None,
        perception_config: PerceptionConfig | None = None,
        encoder=None,
        with_belief: bool = True,
        meshcat=None,
        render_mode: str | None = None,
        contact_reward: float = 0.0,
        object_weights: Sequence[float] | None = None,
        reward_scale: float = 1.0,
    ):
        if render_mode not in (None, "human", "ansi"):
            raise ValueError(f"render_mode {render_mode!r}; valid are None, 'human' (Meshcat) and 'ansi'")
        objects = object_pool(objects)
        if not len(objects):
            raise ValueError(
                "objects is empty; give at least one of " + ", ".join(LIBRARY_OBJECTS) + " or corpus shapes"
            )
        self.object_probabilities = object_probabilities(objects, object_weights)
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation {observation!r}; valid are {', '.join(OBSERVATIONS)}")
        if int(episode_steps) != episode_steps or episode_steps < 1:
            raise ValueError(f"episode_steps = {episode_steps!r} must be an integer >= 1")
        station_config = station_config or StationConfig()
        import dataclasses

        # Only the objects this env can draw are loaded into the plant: fewer bodies, faster
        # steps. Every shape shares the one mesh slot.
        listed = objects if isinstance(objects, list) else []
        library = [o for o in listed if isinstance(o, str) and o != "user"]
        has_shapes = not isinstance(objects, list) or any(not isinstance(o, str) for o in objects)
        first = objects[0]
        station_config = dataclasses.replace(
            station_config,
            objects=library,
            object=first if isinstance(first, str) else MESH_SLOT,
            mesh_slot=has_shapes,
        ).validate()
        shape_model = None
        if observation == "shape" or with_belief:
            shape_model = load_shape_model(encoder)
        self.station_config: StationConfig = station_config
        """The station's config as built: ``objects`` narrowed to the library objects drawn."""
        self.perception_config: PerceptionConfig = perception_config or PerceptionConfig()
        self.exploration = make_exploration(
            observation,
            station_config,
            self.perception_config,
            shape_model,
            reward_scale,
            contact_reward,
            meshcat=meshcat,
        ).diagram
        """The Diagram the env steps (``make_exploration``'s, its ``action`` input open)."""
        self.objects = objects
        """What the env draws from: a list of library names and shapes, or a lazy sequence."""
        self._by_name = {_name(o): o for o in listed}
        self._meshes: OrderedDict = OrderedDict()  # shape name -> Drake Mesh, the most recent few
        self.episode_steps = int(episode_steps)
        self.simulator_failures = 0
        self._steps = 0
        self._entry = first
        self._object = _name(first)
        self._forced_object = None  # set by reset(options={"object": ...}) for its handler
        simulator = Simulator(self.exploration)
        # DrakeGymEnv writes into self.metadata: give it an instance copy, not the class's.
        self.metadata = dict(type(self).metadata)
        n_obs = self.exploration.GetOutputPort("observation").size()
        self.observation_layout: dict[str, slice] = self.exploration.GetSubsystemByName("observation_assembler").layout
        """The observation's parts by name (``ObservationAssembler.layout``)."""
        super().__init__(
            simulator=simulator,
            time_step=station_config.action_period,
            action_space=gym.spaces.Box(-1.0, 1.0, (ACTION_SIZE,), np.float32),
            observation_space=gym.spaces.Box(-np.inf, np.inf, (n_obs,), np.float64),
            reward="reward",
            action_port_id="action",
            observation_port_id="observation",
            reset_handler=self._reset_handler,
            render_mode=render_mode or "human",
        )
        self.render_mode = render_mode
        # DrakeGymEnv lists "ascii" but renders "ansi"; keep the one that works.
        self.metadata = dict(type(self).metadata)

    # DrakeGymEnv calls reset_handler(simulator, context, seed) after SetDefaultContext.
    def _reset_handler(self, simulator, context, seed) -> None:
        if self._forced_object is not None:  # reset(options={"object": ...}); draws no random number
            entry = self._forced_object
        elif self.object_probabilities is None:
            entry = self.objects[int(self.np_random.integers(len(self.objects)))]
        else:
            entry = self.objects[int(self.np_random.choice(len(self.objects), p=self.object_probabilities))]
        self._entry, self._object = entry, _name(entry)
        noise_seed = int(self.np_random.integers(2**31 - 1))
        reset_episode(self.exploration, context, entry if isinstance(entry, str) else self._mesh(entry), noise_seed)
        simulator.Initialize()

    def _mesh(self, shape):
        """The Drake Mesh of ``shape``, converted once while it is among the most recent few."""
        from drake_tactile.station import mesh_shape

        key = (shape.name, id(shape.mesh))
        mesh = self._meshes.pop(key, None)
        if mesh is None:
            mesh = mesh_shape(shape.mesh, shape.name)
        self._meshes[key] = mesh
        if len(self._meshes) > 64:
            self._meshes.popitem(last=False)
        return mesh

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """Gymnasium reset; ``options={"object": X}`` picks the object instead of drawing it:
        the name of one of ``objects``, or a shape (``name`` and ``mesh``; an env with the
        mesh slot, i.e. built with shapes, takes any shape)."""
        forced = (options or {}).get("object")
        if isinstance(forced, str):
            if forced not in self._by_name:
                listed = ", ".join(self._by_name) if len(self._by_name) <= 20 else f"{len(self._by_name)} names"
                raise ValueError(
                    f"options['object'] = {forced!r}; this env draws from {listed or 'a lazy corpus'}"
                    " (pass a shape itself to pick one of a lazy corpus)"
                )
            forced = self._by_name[forced]
        elif forced is not None:
            if not (hasattr(forced, "mesh") and hasattr(forced, "name")):
                raise ValueError(f"options['object'] = {forced!r}: give an object name or a shape with name and mesh")
            if not self.station_config.mesh_slot:
                raise ValueError(
                    f"options['object'] = shape {forced.name!r}, but this env holds no mesh slot: "
                    "build it with at least one shape among its objects"
                )
        self._steps = 0
        self._forced_object = forced
        try:
            observation, _ = super().reset(seed=seed)
        finally:
            self._forced_object = None
        return observation, self._info(failed=False)

    def step(self, action):
        """One action step. ``action``: 7 values in [-1, 1] (ValueError for NaN or a wrong length)."""
        action = check_action(action)
        observation, reward, terminated, truncated, _ = super().step(action)
        failed = bool(truncated)  # DrakeGymEnv truncates only on a simulator failure
        if failed:
            self.simulator_failures += 1
        self._steps += 1
        truncated = failed or self._steps >= self.episode_steps
        return observation, float(reward), bool(terminated), truncated, self._info(failed)

    def render(self):
        """ "human": publish to Meshcat (if the env has one); "ansi": the Context as text."""
        if self.render_mode == "ansi":
            return repr(self.simulator.get_context())
        if self.render_mode == "human":
            self.exploration.ForcedPublish(self.simulator.get_context())
        return None

    def _info(self, failed: bool) -> dict:
        context = self.simulator.get_context()
        e = self.exploration
        info = {
            "object": self._object,
            "reward": scalar(e, context, "reward"),
            "information_gain": scalar(e, context, "information_gain"),
            "cumulative_gain": scalar(e, context, "cumulative_gain"),
            "explored_cells": scalar(e, context, "explored_cells"),
            "num_points": scalar(e, context, "num_points"),
            "contact_points": scalar(e, context, "contact_points"),
            "simulator_failure": failed,
            "simulator_failures": self.simulator_failures,
        }
        if shape_belief(e) is not None:
            info["belief"] = np.asarray(e.GetOutputPort("belief").Eval(context)).copy()
        return info

    @property
    def current_object(self) -> str:
        """The object of the current episode (a library name or the shape's name)."""
        return self._object

    @property
    def current_mesh(self):
        """The current object's surface (trimesh) in its frame O."""
        from drake_tactile.objects import load_object_mesh

        if not isinstance(self._entry, str):
            return self._entry.mesh
        if self._entry == "user":
            from drake_tactile.station import user_mesh

            return user_mesh(self.station_config)
        return load_object_mesh(self._entry)


def _name(entry) -> str:
    return entry if isinstance(entry, str) else entry.name


def object_pool(objects) -> list | Sequence:
    """The env's objects: a spec string or a lazy ``Sequence`` of shapes (not a list or
    tuple) stays lazy; a list is expanded (specs in it become their shapes) and checked
    (library names, ``"user"``, shapes with ``name`` and ``mesh``; unique names)."""
    from drake_tactile.objects import check_object_name
    from drake_tactile.shapes import is_objects_spec, load_objects_spec

    if isinstance(objects, str):
        if is_objects_spec(objects):
            return load_objects_spec(objects, lazy=True)
        objects = [objects]
    elif not isinstance(objects, (list, tuple)):
        return objects  # e.g. a CorpusSplit: shapes made when drawn
    pool = []
    for item in objects:
        if isinstance(item, str) and is_objects_spec(item):
            pool.extend(load_objects_spec(item))
        elif isinstance(item, str):
            pool.append(item if item == "user" else check_object_name(item))
        elif hasattr(item, "name") and hasattr(item, "mesh"):
            pool.append(item)
        else:
            raise ValueError(
                f"object {item!r}: give a library name, 'user', a corpus spec or a shape with name and mesh"
            )
    names = [_name(o) for o in pool]
    if len(set(names)) != len(names):
        dup = sorted({n for n in names if names.count(n) > 1})
        raise ValueError(f"objects have duplicate names {dup}; every object needs its own name")
    return pool


def object_probabilities(objects: Sequence[str], weights: Sequence[float] | None) -> np.ndarray | None:
    """Normalised draw probabilities from ``object_weights`` (None: uniform)."""
    if weights is None:
        return None
    weights = np.asarray(list(weights), dtype=float)
    if weights.shape != (len(objects),):
        listed = ", ".join(map(_name, objects)) if len(objects) <= 20 else f"{len(objects)} objects"
        raise ValueError(f"object_weights has {weights.size} values; give one per object ({listed})")
    if not np.all(np.isfinite(weights)) or np.any(weights < 0) or weights.sum() <= 0:
        raise ValueError(f"object_weights = {weights.tolist()} must be finite, >= 0 and not all 0")
    return weights / weights.sum()


def make_env(torch_threads: int | None = None, **kwargs) -> TactileExploreEnv:
    """The env factory (keyword arguments as TactileExploreEnv's).

    ``torch_threads``: if given, ``torch.set_num_threads`` for this process first. Give 1
    in SubprocVecEnv workers: each worker's encoder otherwise starts one torch thread per
    core, and the workers then fight over the cores.
    """
    if torch_threads is not None:
        import torch

        torch.set_num_threads(int(torch_threads))
    return TactileExploreEnv(**kwargs)


def register() -> None:
    """Registers ENV_ID with Gymnasium (idempotent)."""
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="drake_tactile.rl.env:TactileExploreEnv")
