"""The whole exploration Diagram: station, perception, shape belief and observation.

::

    action ─► station ────────► perception (sensor, point cloud, voxel map) ─► ExplorationReward ─► reward
                   │ state, body_poses          │ point_cloud
                   │                            ▼
                   │                       ShapeBelief ─► z, z_completed, belief
                   ▼                            ▼
              ObservationAssembler ◄────────────┘ ─► observation

``observation="shape"`` is the paper's shape-dependent state (robot configuration, z,
z'); ``observation="robot"`` leaves the codes out (the DR, single-object and random
policies). ``add_exploration`` adds these systems to a builder; ``make_exploration``
is the one builder of an exploration Diagram (in the manner of
``manipulation.station.MakeHardwareStation``). Without a policy it exports the
``action`` input (the gym env steps it so); with one, a PolicySystem closes the loop
for a plain Simulator; it adds Meshcat layers if asked for. As for the station, the
Diagram is the one record of what was built: its systems are found by name
(``station.station_of``, ``shape_belief``, ``diagram.GetSubsystemByName("reward")``,
...), the configs stay with the caller, ``station.reset_episode`` resets it and
``perception.scalar`` reads a one-element output.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_tactile.config import StationConfig
from drake_tactile.perception import PerceptionConfig, add_perception
from drake_tactile.resources import station_encoder_dir
from drake_tactile.station import (
    ARM_MODEL,
    GRIPPER_MODEL,
    PAD_NAMES,
    finger_bodies,
    make_station,
    pad_geometry,
)
from drake_tactile.systems.exploration_reward import ExplorationReward
from drake_tactile.systems.joint_delta_commander import ACTION_SIZE
from drake_tactile.systems.observation_assembler import ObservationAssembler

OBSERVATIONS: tuple[str, ...] = ("shape", "robot")
"""The observation variants: the shape codes with the robot state, or the robot state only."""

SHAPE_BELIEF = "shape_belief"
"""Name of the ShapeBelief that ``add_exploration`` adds (with a shape model)."""
TABLE_BAND = 0.005
"""The table top is the plane z = 0; contact points below this height (m) are table
contacts: not counted as explored area."""


def load_shape_model(encoder: str | Path | None = None):
    """The ShapeBeliefModel from ``encoder`` (a directory; default the committed one)."""
    from drake_tactile.shape.model import ShapeBeliefModel

    return ShapeBeliefModel.from_pretrained(encoder or station_encoder_dir())


class Exploration:
    """The systems of one exploration inside a DiagramBuilder (``add_exploration``):
    station, perception (sensor, cloud, voxel map), the optional ShapeBelief, the
    ObservationAssembler and ExplorationReward, with ``outputs``, the ports a diagram of
    it exports, by name, and ``action_input``, the station's action input.

    It answers ``HasOutputPort`` / ``GetOutputPort`` over ``outputs``, so that
    ``meshcat_layers.add_meshcat_layers`` can connect to it like to a Diagram."""

    def __init__(self, station, config, perception, shape_belief, observation_assembler, reward, outputs):
        self._station = station
        self.config: StationConfig = config
        self.perception = perception
        """The perception systems (sensor, cloud, voxel_map)."""
        self.shape_belief = shape_belief
        self.observation_assembler = observation_assembler
        self.reward = reward
        self.outputs: dict = outputs
        self.action_input = station.GetInputPort("action")

    def station(self) -> Diagram:
        """The station (``make_station``'s Diagram, subsystem "station")."""
        return self._station

    @property
    def reference_names(self) -> list[str]:
        """The objects the belief is over (empty without a shape model)."""
        return [] if self.shape_belief is None else list(self.shape_belief.reference_names)

    def HasOutputPort(self, name: str) -> bool:
        """Whether ``outputs`` has a port ``name``."""
        return name in self.outputs

    def GetOutputPort(self, name: str):
        """The output port ``name`` of ``outputs`` (a port of one of the systems)."""
        return self.outputs[name]


def add_exploration(
    builder: DiagramBuilder,
    station_config: StationConfig | None = None,
    perception_config: PerceptionConfig | None = None,
    observation: str = "shape",
    shape_model=None,
    meshcat: Meshcat | None = None,
    contact_reward: float = 0.0,
    reward_scale: float = 1.0,
) -> Exploration:
    """Adds the station, perception, ShapeBelief (for "shape", or with a ``shape_model``),
    ObservationAssembler and ExplorationReward to ``builder``, connected, named as
    ``make_exploration`` lists; exports nothing. The arguments are ``make_exploration``'s,
    except that ``shape_model=None`` means the default encoder for "shape"."""
    if observation not in OBSERVATIONS:
        raise ValueError(f"observation {observation!r}; valid are {', '.join(OBSERVATIONS)}")
    config = (station_config or StationConfig()).validate()
    station = builder.AddNamedSystem("station", make_station(config, meshcat))
    perception = add_perception(builder, station, perception_config)

    shape_belief = None
    if observation == "shape" or shape_model is not None:
        from drake_tactile.systems.shape_belief import ShapeBelief

        model = shape_model if hasattr(shape_model, "encode") else load_shape_model(shape_model)
        shape_belief = builder.AddNamedSystem(SHAPE_BELIEF, ShapeBelief(model, config.object_position))
        builder.Connect(perception.cloud.GetOutputPort("point_cloud"), shape_belief.GetInputPort("point_cloud"))
    latent = shape_belief.latent_size if observation == "shape" else 0
    plant = station.GetSubsystemByName("plant")
    fingers = finger_bodies(station)
    table_band = TABLE_BAND if config.table else -math.inf
    assembler = builder.AddNamedSystem(
        "observation_assembler",
        ObservationAssembler(
            plant,
            [plant.GetModelInstanceByName(ARM_MODEL), plant.GetModelInstanceByName(GRIPPER_MODEL)],
            [fingers[s] for s in PAD_NAMES],
            np.array(pad_geometry().p_FFace),
            latent,
        ),
    )
    builder.Connect(station.GetOutputPort("state"), assembler.GetInputPort("state"))
    builder.Connect(station.GetOutputPort("body_poses"), assembler.GetInputPort("body_poses"))
    if latent:
        for name in ("z", "z_completed"):
            builder.Connect(shape_belief.GetOutputPort(name), assembler.GetInputPort(name))

    voxels, cloud, sensor = perception.voxel_map, perception.cloud, perception.sensor
    reward = builder.AddNamedSystem(
        "reward", ExplorationReward(config.action_period, contact_reward, table_band, reward_scale)
    )
    builder.Connect(voxels.GetOutputPort("information_gain"), reward.GetInputPort("information_gain"))
    builder.Connect(cloud.GetOutputPort("point_cloud"), reward.GetInputPort("point_cloud"))

    outputs = {"observation": assembler.GetOutputPort("observation")}
    for name in ("reward", "contact_points"):
        outputs[name] = reward.GetOutputPort(name)
    for name in ("information_gain", "cumulative_gain", "entropy", "explored_cells", "voxel_cells"):
        outputs[name] = voxels.GetOutputPort(name)
    for name in ("point_cloud", "num_points"):
        outputs[name] = cloud.GetOutputPort(name)
    for name in ("touch", "p_WC"):
        outputs[name] = sensor.GetOutputPort(name)
    for name in ("state", "body_poses", "contact_results", "joint_targets"):
        outputs[name] = station.GetOutputPort(name)
    if shape_belief is not None:
        for name in ("z", "z_completed", "belief"):
            outputs[name] = shape_belief.GetOutputPort(name)
    return Exploration(station, config, perception, shape_belief, assembler, reward, outputs)


LAYERS: tuple[str, ...] = ("contact_points", "voxels", "shape", "belief")
"""The Meshcat layers of ``drake_tactile.meshcat_layers`` that ``make_exploration`` can add."""


class ExplorationLoop(NamedTuple):
    """What ``make_exploration`` returns: the Diagram, its ``Exploration`` systems and
    the Meshcat layers it added (by name; empty without layers)."""

    diagram: Diagram
    exploration: Exploration
    layers: dict


def make_exploration(
    observation: str = "shape",
    station_config: StationConfig | None = None,
    perception_config: PerceptionConfig | None = None,
    shape_model=None,
    reward_scale: float = 1.0,
    contact_reward: float = 0.0,
    policy=None,
    meshcat: Meshcat | None = None,
    layers=None,
    record: bool = False,
    period: float | None = None,
) -> ExplorationLoop:
    """The one builder of an exploration Diagram that a plain Simulator runs (no gym).

    One flat DiagramBuilder: station, perception, ShapeBelief (with a shape model),
    ObservationAssembler and ExplorationReward (``add_exploration``); then, if ``policy``
    is given, a PolicySystem that closes the loop with ``policy(observation) -> action``
    (else the diagram exports the ``action`` input); then, if ``layers`` is given, the
    Meshcat layers. With an ``action`` input it is the gym env's diagram
    (``rl.env.TactileExploreEnv``).

    .. pydrake_system::

        name: exploration
        input_ports:
        - action (without a policy)
        output_ports:
        - observation
        - reward
        - information_gain
        - contact_points
        - cumulative_gain
        - entropy
        - explored_cells
        - num_points
        - point_cloud
        - touch
        - p_WC
        - voxel_cells
        - state
        - body_poses
        - contact_results
        - joint_targets
        - z (with a shape model)
        - z_completed (with a shape model)
        - belief (with a shape model)

    Input ports:
      action (7; only without ``policy``): six joint increments and the gripper command.
    Output ports:
      observation: 40 values (robot) + 2 x latent size ("shape" variant).
      reward (1): ``reward_scale`` x (the information gain of the last action step
        (Eq. 7) + ``contact_reward`` x the step's new contact points); ExplorationReward.
      information_gain (1): Eq. 7 alone; contact_points (1): the explored area (cloud
        points above the table), the paper's Table III measure.
      cumulative_gain (1), entropy (1), explored_cells (1), num_points (1),
      point_cloud (PointCloud), touch (2), p_WC (6), voxel_cells (abstract),
      state, body_poses, contact_results, joint_targets: as their sources';
      z, z_completed, belief: with a shape model.

    Subsystems (by name): "station" (``station.station_of``), "fingertip_tactile_sensor",
    "contact_point_cloud", "voxel_entropy_map" (``perception.SENSOR``, ``CLOUD``,
    ``VOXEL_MAP``), "shape_belief" (with a shape model; ``shape_belief``),
    "observation_assembler", "reward", "policy" (with ``policy``) and the layers'.

    Args:
      observation: "shape" (robot configuration, z, z') or "robot" (robot state only).
      shape_model: a ShapeBeliefModel, a weights directory, "default" (the committed
        station encoder) or None (the default for "shape"; no belief for "robot"). For
        "robot" a model gives the belief output, reported to callbacks and evaluation.
      reward_scale: the factor on the whole reward (1: nats).
      contact_reward: nats of reward per new contact point (0: the reward is Eq. 7).
      policy: a callable from the observation to 7 actions in [-1, 1], e.g. ``load_policy(dir)``.
      meshcat: draw the robot (and the layers) there.
      layers: None (no layers), "all", or some of ``LAYERS``; needs ``meshcat``.
      record: the layers record frames for a Meshcat replay.
      period: how often the layers redraw (s); one action period by default, which
        keeps a recorded 120 s episode's StaticHtml to a few MB more than the robot's.

    Returns an ``ExplorationLoop`` (diagram, exploration, layers);
    ``station.reset_episode(loop.diagram, context, object_name)`` resets a context of it
    for a new episode.
    """
    if layers is not None:
        layers = LAYERS if isinstance(layers, str) and layers == "all" else tuple(layers)
        unknown = [name for name in layers if name not in LAYERS]
        if unknown:
            raise ValueError(f"layers {unknown!r}; valid are 'all' or some of {', '.join(LAYERS)}")
        if meshcat is None:
            raise ValueError("layers are drawn into a Meshcat: pass meshcat=viz.start_meshcat()")
    if isinstance(shape_model, str) and shape_model == "default":
        shape_model = load_shape_model() if (station_encoder_dir() / "model.safetensors").exists() else None
    elif shape_model is not None and not hasattr(shape_model, "encode"):
        shape_model = load_shape_model(shape_model)
    elif shape_model is None and observation == "shape":
        shape_model = load_shape_model()
    builder = DiagramBuilder()
    exploration = add_exploration(
        builder,
        station_config,
        perception_config,
        observation,
        shape_model,
        meshcat,
        contact_reward,
        reward_scale,
    )
    action_period = exploration.config.action_period
    if policy is not None:
        from drake_tactile.systems.policy_system import PolicySystem

        observation_port = exploration.outputs["observation"]
        controller = builder.AddNamedSystem(
            "policy", PolicySystem(policy, observation_port.size(), ACTION_SIZE, action_period)
        )
        builder.Connect(observation_port, controller.GetInputPort("observation"))
        builder.Connect(controller.GetOutputPort("action"), exploration.action_input)
    else:
        builder.ExportInput(exploration.action_input, "action")
    added = {}
    if layers is not None:
        from drake_tactile.meshcat_layers import add_meshcat_layers

        period = action_period if period is None else period
        added = add_meshcat_layers(
            builder, exploration, meshcat, record=record, period=period, shape_model=shape_model, layers=layers
        )
    for name, port in exploration.outputs.items():
        builder.ExportOutput(port, name)
    diagram = builder.Build()
    diagram.set_name("closed_loop_exploration" if policy is not None else "exploration")
    return ExplorationLoop(diagram, exploration, added)


def shape_belief(diagram: Diagram):
    """The ShapeBelief of a ``make_exploration`` ``diagram`` (subsystem "shape_belief"), or
    None if it was built without a shape model."""
    return diagram.GetSubsystemByName(SHAPE_BELIEF) if diagram.HasSubsystemNamed(SHAPE_BELIEF) else None


def reference_names(diagram: Diagram) -> list[str]:
    """The objects the belief of a ``make_exploration`` ``diagram`` is over (empty
    without a shape model)."""
    belief = shape_belief(diagram)
    return [] if belief is None else list(belief.reference_names)


def observation_variant(diagram: Diagram) -> str:
    """The observation of a ``make_exploration`` ``diagram``: "shape" if it holds the
    codes z, z' (its ObservationAssembler has a latent size), else "robot"."""
    return "shape" if diagram.GetSubsystemByName("observation_assembler").latent_size else "robot"
