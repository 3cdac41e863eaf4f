"""The whole exploration Diagram: station, perception, shape belief and observation.

::

    action ─► TactileStation ─► perception (sensor, point cloud, voxel map) ─► ExplorationReward ─► reward
                   │ state, body_poses          │ point_cloud
                   │                            ▼
                   │                       ShapeBelief ─► z, z_completed, belief
                   ▼                            ▼
              ObservationAssembler ◄────────────┘ ─► observation

``observation="shape"`` is the paper's shape-dependent state (robot configuration, z,
z'); ``observation="robot"`` leaves the codes out (the DR, single-object and random
policies). The same Diagram runs under the gym env, under a plain Simulator with a
PolicySystem (``build_closed_loop``), and in notebooks with Meshcat.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_tactile.config import StationConfig
from drake_tactile.perception import PerceptionConfig, add_perception
from drake_tactile.resources import models_dir
from drake_tactile.station import PAD_NAMES, TactileStation, pad_geometry
from drake_tactile.systems.exploration_reward import ExplorationReward
from drake_tactile.systems.observation_assembler import ObservationAssembler

OBSERVATIONS: tuple[str, ...] = ("shape", "robot")


def __getattr__(name: str):
    # DEFAULT_ENCODER: the committed Shape-Belief Encoder for the station objects (memory:
    # the 5 training objects), resolved on use by drake_tactile.resources.
    if name == "DEFAULT_ENCODER":
        return models_dir("encoder", "station")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def load_shape_model(encoder: str | Path | None = None):
    """The ShapeBeliefModel from ``encoder`` (a directory; default the committed one)."""
    from drake_tactile.shape.model import ShapeBeliefModel

    return ShapeBeliefModel.from_pretrained(encoder or models_dir("encoder", "station"))


class ExplorationDiagram(Diagram):
    """Station + perception + (optional) ShapeBelief + ObservationAssembler.

    Input ports:
      action (7).
    Output ports:
      observation: 40 values (robot) + 2 x latent size ("shape" variant).
      reward (1): ``reward_scale`` x (the information gain of the last action step
        (Eq. 7) + ``contact_reward`` x the step's new contact points); ExplorationReward.
      information_gain (1): Eq. 7 alone; contact_points (1): the explored area (cloud
        points above the table), the paper's Table III measure.
      cumulative_gain (1), entropy (1), explored_cells (1), num_points (1),
      point_cloud (PointCloud), touch (2), p_WC (6), voxel_cells (abstract),
      state, body_poses, contact_results, joint_targets: as their sources';
      z, z_completed, belief: when a shape model is present.

    Args:
      observation: "shape" or "robot".
      shape_model: a ShapeBeliefModel, a weights directory, or None for the default
        (loaded for "shape"; for "robot" only if given, so that the belief can still be
        reported to callbacks and evaluation).
      contact_reward: nats of reward per new contact point (0: the reward is Eq. 7).
      reward_scale: the factor on the whole reward (1: nats).
    """

    def __init__(
        self,
        station_config: StationConfig | None = None,
        perception_config: PerceptionConfig | None = None,
        observation: str = "shape",
        shape_model=None,
        meshcat: Meshcat | None = None,
        with_belief: bool = True,
        contact_reward: float = 0.0,
        reward_scale: float = 1.0,
    ):
        Diagram.__init__(self)
        if observation not in OBSERVATIONS:
            raise ValueError(f"observation {observation!r}; valid are {', '.join(OBSERVATIONS)}")
        self.observation_variant = observation
        builder = DiagramBuilder()
        station = builder.AddNamedSystem("station", TactileStation(station_config, meshcat))
        self.config = station.config
        self._station = station
        self._perception = add_perception(builder, station, perception_config)
        self.perception_config = perception_config or PerceptionConfig()

        self.shape_belief = None
        if observation == "shape" or (with_belief and shape_model is not None):
            from drake_tactile.systems.shape_belief import ShapeBelief

            model = shape_model if hasattr(shape_model, "encode") else load_shape_model(shape_model)
            self.shape_belief = builder.AddNamedSystem(
                "shape_belief", ShapeBelief(model, station.config.object_position)
            )
            builder.Connect(
                self._perception.cloud.GetOutputPort("point_cloud"), self.shape_belief.GetInputPort("point_cloud")
            )
        latent = self.shape_belief.latent_size if observation == "shape" else 0
        plant = station.plant()
        fingers = station.finger_bodies()
        assembler = builder.AddNamedSystem(
            "observation_assembler",
            ObservationAssembler(
                plant,
                [station.arm, station.gripper],
                [fingers[s] for s in PAD_NAMES],
                np.array(pad_geometry().p_FFace),
                latent,
            ),
        )
        builder.Connect(station.GetOutputPort("state"), assembler.GetInputPort("state"))
        builder.Connect(station.GetOutputPort("body_poses"), assembler.GetInputPort("body_poses"))
        if latent:
            for name in ("z", "z_completed"):
                builder.Connect(self.shape_belief.GetOutputPort(name), assembler.GetInputPort(name))
        self.observation_assembler = assembler

        builder.ExportInput(station.GetInputPort("action"), "action")
        builder.ExportOutput(assembler.GetOutputPort("observation"), "observation")
        voxels, cloud, sensor = self._perception.voxel_map, self._perception.cloud, self._perception.sensor
        # The table top is the plane z = 0; points within 5 mm of it are table contacts.
        self.reward = builder.AddNamedSystem(
            "reward",
            ExplorationReward(
                self.config.action_period, contact_reward, 0.005 if self.config.table else -math.inf, reward_scale
            ),
        )
        builder.Connect(voxels.GetOutputPort("information_gain"), self.reward.GetInputPort("information_gain"))
        builder.Connect(cloud.GetOutputPort("point_cloud"), self.reward.GetInputPort("point_cloud"))
        builder.ExportOutput(self.reward.GetOutputPort("reward"), "reward")
        builder.ExportOutput(self.reward.GetOutputPort("contact_points"), "contact_points")
        for name in ("information_gain", "cumulative_gain", "entropy", "explored_cells", "voxel_cells"):
            builder.ExportOutput(voxels.GetOutputPort(name), name)
        for name in ("point_cloud", "num_points"):
            builder.ExportOutput(cloud.GetOutputPort(name), name)
        for name in ("touch", "p_WC"):
            builder.ExportOutput(sensor.GetOutputPort(name), name)
        for name in ("state", "body_poses", "contact_results", "joint_targets"):
            builder.ExportOutput(station.GetOutputPort(name), name)
        if self.shape_belief is not None:
            for name in ("z", "z_completed", "belief"):
                builder.ExportOutput(self.shape_belief.GetOutputPort(name), name)
        builder.BuildInto(self)
        self.set_name("tactile_exploration")
        self.meshcat = meshcat

    def station(self) -> TactileStation:
        """The TactileStation inside."""
        return self._station

    @property
    def perception(self):
        """The perception systems (sensor, cloud, voxel_map)."""
        return self._perception

    @property
    def reference_names(self) -> list[str]:
        """The objects the belief is over (empty without a shape model)."""
        return [] if self.shape_belief is None else list(self.shape_belief.reference_names)

    def reset(self, context, object_name: str | None = None, seed: int | None = None) -> None:
        """Time 0, default state (start pose, empty cloud, fresh voxel map), object
        ``object_name`` placed and locked, and the sensor-noise seed if given, on this
        diagram's root ``context`` (inside a closed loop: ``reset_closed_loop``).
        ``object_name`` may also be a mesh or a shape for the station's mesh slot
        (``TactileStation.set_object``)."""
        context.SetTime(0.0)
        self.SetDefaultContext(context)
        self._station.set_object(context, object_name or self.config.object)
        if seed is not None:
            self._perception.sensor.set_seed(context, int(seed))

    def scalar(self, context, port: str) -> float:
        """The value of a one-element output port."""
        return float(self.GetOutputPort(port).Eval(context)[0])


def export_outputs(builder, system) -> None:
    """Exports every output port of ``system`` (added to ``builder``) under its own name."""
    for i in range(system.num_output_ports()):
        port = system.get_output_port(i)
        builder.ExportOutput(port, port.get_name())


def build_closed_loop(policy, observation: str, station_config=None, perception_config=None, shape_model=None,
                      meshcat=None):  # fmt: skip
    """An ExplorationDiagram whose action comes from ``policy(observation) -> action``
    through a PolicySystem: a plain Simulator runs it, no gym. Returns (diagram,
    exploration) where ``exploration`` is the ExplorationDiagram inside."""
    from drake_tactile.systems.policy_system import PolicySystem

    builder = DiagramBuilder()
    exploration = builder.AddNamedSystem(
        "exploration", ExplorationDiagram(station_config, perception_config, observation, shape_model, meshcat)
    )
    n_obs = exploration.GetOutputPort("observation").size()
    controller = builder.AddNamedSystem("policy", PolicySystem(policy, n_obs, 7, exploration.config.action_period))
    builder.Connect(exploration.GetOutputPort("observation"), controller.GetInputPort("observation"))
    builder.Connect(controller.GetOutputPort("action"), exploration.GetInputPort("action"))
    export_outputs(builder, exploration)
    diagram = builder.Build()
    diagram.set_name("closed_loop_exploration")
    return diagram, exploration


def reset_closed_loop(diagram, exploration: ExplorationDiagram, context, object_name: str | None = None,
                      seed: int | None = None) -> None:  # fmt: skip
    """Resets the root ``context`` of a ``build_closed_loop`` diagram for a new episode."""
    context.SetTime(0.0)
    diagram.SetDefaultContext(context)
    exploration.station().set_object(context, object_name or exploration.config.object)
    if seed is not None:
        exploration.perception.sensor.set_seed(context, int(seed))


def observation_size(observation: str, latent_size: int) -> int:
    """Size of the observation vector of a variant."""
    return 40 + (2 * latent_size if observation == "shape" else 0)
