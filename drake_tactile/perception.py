"""Tactile perception around the station: the sensor, the point cloud, the voxel map.

``PerceptionConfig`` configures the three systems; ``add_perception(builder, station,
config)`` adds them to a DiagramBuilder that holds the station (``make_station``), and
``make_perception_station`` builds the ready Diagram: the station plus perception,
with the station's ports and the perception ports exported by name. Its systems are
found by name (``diagram.GetSubsystemByName(VOXEL_MAP)``); ``point_cloud_points`` and
``scalar`` read its outputs.

Diagram::

    action ─► station ──────── contact_results, query_object ─► FingertipTactileSensor
                                                              │ touch, p_WC, n_W, contact_force, X_WP
                                          ┌───────────────────┴──────────────┐
                                          ▼                                  ▼
                                  ContactPointCloud                   VoxelEntropyMap
                                  point_cloud, num_points             information_gain, cumulative_gain,
                                                                      entropy, explored_cells,
                                                                      observed_cells, voxel_cells
"""

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from pydrake.geometry import Meshcat
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_tactile.config import ConfigError, StationConfig, _finite, _nonnegative, _positive, _vector
from drake_tactile.station import PAD_NAMES, make_station, pad_geometry, pad_geometry_ids
from drake_tactile.systems.contact_point_cloud import ContactPointCloud
from drake_tactile.systems.fingertip_tactile_sensor import CENTROID_WEIGHTINGS, FingertipTactileSensor
from drake_tactile.systems.voxel_entropy_map import VoxelEntropyMap, VoxelGrid


@dataclass
class SensorNoiseConfig:
    """Sensor noise (all off by default). Deterministic given ``seed``."""

    position_std: float = 0.0
    """Standard deviation (m) of Gaussian noise on each axis of a reported contact point."""

    miss_probability: float = 0.0
    """Probability that a sample of a touching pad reports no touch."""

    false_touch_probability: float = 0.0
    """Probability that a sample of a pad without contact reports a touch (at the
    centre of the pad's face)."""

    seed: int = 0
    """Default noise seed (a numeric parameter of the Context; ``station.reset_episode``
    and ``FingertipTactileSensor.set_seed`` change it per episode)."""

    def validate(self) -> None:
        """Raises ConfigError naming the first field out of range."""
        _nonnegative("sensor.noise.position_std", self.position_std)
        for name in ("miss_probability", "false_touch_probability"):
            value = getattr(self, name)
            _nonnegative(f"sensor.noise.{name}", value)
            if value > 1:
                raise ConfigError(f"sensor.noise.{name} = {value!r} must be a probability in [0, 1]")
        if isinstance(self.seed, bool) or int(self.seed) != self.seed or not 0 <= self.seed < 2**53:
            raise ConfigError(f"sensor.noise.seed = {self.seed!r} must be an integer in [0, 2^53)")


@dataclass
class SensorConfig:
    """The fingertip tactile sensors (one force-sensitive pad per finger)."""

    touch_threshold: float = 0.2
    """Normal force (N) above which a pad reports a touch (the paper's FSR threshold).
    A light scripted touch presses with about 1 N."""

    centroid_weighting: str = "area"
    """How the contact point is taken from a hydroelastic contact surface: "area" (the
    area-weighted centroid, computed by Drake) or "pressure" (weighted by area times
    the pressure at each face centroid; a Python loop over faces, slower)."""

    noise: SensorNoiseConfig = field(default_factory=SensorNoiseConfig)
    """Optional sensor noise."""

    def validate(self) -> None:
        """Raises ConfigError naming the first field out of range."""
        _nonnegative("sensor.touch_threshold", self.touch_threshold)
        if self.centroid_weighting not in CENTROID_WEIGHTINGS:
            raise ConfigError(
                f"sensor.centroid_weighting {self.centroid_weighting!r}; valid are {', '.join(CENTROID_WEIGHTINGS)}"
            )
        self.noise.validate()


@dataclass
class PointCloudConfig:
    """The accumulated contact point cloud."""

    capacity: int = 4096
    """Most points the cloud holds; further distinct points are dropped (and counted),
    so the cloud keeps the first ``capacity`` distinct contacts of an episode."""

    merge_spacing: float = 0.002
    """A touch point closer than this (m) to a point already in the cloud merges into
    it (is not added): the cloud's points are non-overlapping at this spacing."""

    def validate(self) -> None:
        """Raises ConfigError naming the first field out of range."""
        if isinstance(self.capacity, bool) or int(self.capacity) != self.capacity or self.capacity < 1:
            raise ConfigError(f"cloud.capacity = {self.capacity!r} must be an integer >= 1")
        _nonnegative("cloud.merge_spacing", self.merge_spacing)


@dataclass
class VoxelGridConfig:
    """The voxel grid of the entropy reward (Section IV-C)."""

    centre: list[float] = field(default_factory=lambda: [0.45, 0.0, 0.09])
    """World position (m) of the grid's centre: by default above the object position
    (0.45, 0, 0), half way up the tallest library object plus margin."""

    extent: list[float] = field(default_factory=lambda: [0.24, 0.24, 0.24])
    """Edge lengths (m) of the gridded region along world x, y, z: by default a cube
    holding every library object (at most 0.13 x 0.16 x 0.145 m) with a margin of
    several centimetres, spanning z from -0.03 to 0.21 m."""

    resolution: float = 0.0075
    """Cell edge length (m). The default 7.5 mm gives a 32^3 grid over the default
    extent (about 36 cells under a pad of 20 x 15 x 10 mm); each axis gets
    ceil(extent / resolution) cells."""

    def validate(self) -> None:
        """Raises ConfigError naming the first field out of range."""
        _vector("voxels.centre", self.centre, 3)
        _vector("voxels.extent", self.extent, 3)
        for i, e in enumerate(self.extent):
            _positive(f"voxels.extent[{i}]", e)
        _positive("voxels.resolution", self.resolution)
        cells = [math.ceil(e / self.resolution - 1e-9) for e in self.extent]
        if math.prod(cells) > 2**28:
            raise ConfigError(
                f"voxels: {cells} cells (extent {self.extent} m at resolution {self.resolution} m) is too many; "
                "use at most 2^28 cells"
            )

    def grid(self) -> VoxelGrid:
        """The VoxelGrid this config describes."""
        self.validate()
        return VoxelGrid(self.centre, self.extent, self.resolution)


@dataclass
class PerceptionConfig:
    """Tactile perception: the sensors, the point cloud and the voxel-entropy map."""

    sample_rate: float = 20.0
    """Rate (Hz) at which the point cloud and the voxel map sample the sensors. The
    station's action period must hold a whole number of samples."""

    sensor: SensorConfig = field(default_factory=SensorConfig)
    """The fingertip tactile sensors."""

    cloud: PointCloudConfig = field(default_factory=PointCloudConfig)
    """The accumulated contact point cloud."""

    voxels: VoxelGridConfig = field(default_factory=VoxelGridConfig)
    """The voxel grid of the information-gain reward."""

    def validate(self, action_period: float | None = None) -> "PerceptionConfig":
        """Checks every field; raises ConfigError naming the bad value. Returns self.

        With ``action_period`` (s), also checks that it is a whole number of samples.
        """
        _positive("sample_rate", self.sample_rate)
        self.sensor.validate()
        self.cloud.validate()
        self.voxels.validate()
        if action_period is not None:
            self.samples_per_step(action_period)
        return self

    @property
    def sample_period(self) -> float:
        """1 / sample_rate (s)."""
        return 1.0 / self.sample_rate

    def samples_per_step(self, action_period: float) -> int:
        """Samples in one action step; ConfigError unless a whole number >= 1."""
        n = _finite("action_period", action_period) * self.sample_rate
        if n < 1 - 1e-9 or abs(n - round(n)) > 1e-6:
            raise ConfigError(
                f"action_period {action_period} s holds {n:g} samples at sample_rate {self.sample_rate} Hz; "
                "it must hold a whole number >= 1 (e.g. sample_rate 20 Hz with action_period 1 s)"
            )
        return int(round(n))


SENSOR = "fingertip_tactile_sensor"
"""Name of the FingertipTactileSensor that ``add_perception`` adds."""

CLOUD = "contact_point_cloud"
"""Name of the ContactPointCloud that ``add_perception`` adds."""

VOXEL_MAP = "voxel_entropy_map"
"""Name of the VoxelEntropyMap that ``add_perception`` adds."""


class PerceptionSystems(NamedTuple):
    """The three perception systems that ``add_perception`` added."""

    sensor: FingertipTactileSensor
    cloud: ContactPointCloud
    voxel_map: VoxelEntropyMap


def add_perception(
    builder: DiagramBuilder, station: Diagram, config: PerceptionConfig | None = None
) -> PerceptionSystems:
    """Adds the sensor, the point cloud and the voxel map to ``builder`` (which holds
    ``station``, a ``make_station`` Diagram), connected to the station's
    ``contact_results`` and ``query_object``.

    The systems are named ``SENSOR``, ``CLOUD`` and ``VOXEL_MAP``; nothing is exported
    (``make_perception_station`` does that).
    """
    action_period = station.GetSubsystemByName("commander").action_period
    config = (config or PerceptionConfig()).validate(action_period)
    noise = config.sensor.noise
    pad_size = np.array(pad_geometry().size)
    sensor = builder.AddNamedSystem(
        SENSOR,
        FingertipTactileSensor(
            pad_geometry_ids(station),
            pad_size,
            touch_threshold=config.sensor.touch_threshold,
            centroid_weighting=config.sensor.centroid_weighting,
            position_noise=noise.position_std,
            miss_probability=noise.miss_probability,
            false_touch_probability=noise.false_touch_probability,
            seed=noise.seed,
            sample_period=config.sample_period,
            pad_names=PAD_NAMES,
        ),
    )
    builder.Connect(station.GetOutputPort("contact_results"), sensor.GetInputPort("contact_results"))
    builder.Connect(station.GetOutputPort("query_object"), sensor.GetInputPort("query_object"))
    cloud = builder.AddNamedSystem(
        CLOUD,
        ContactPointCloud(config.sample_period, config.cloud.capacity, config.cloud.merge_spacing, len(PAD_NAMES)),
    )
    voxel_map = builder.AddNamedSystem(
        VOXEL_MAP,
        VoxelEntropyMap(
            config.voxels.grid(),
            config.sample_period,
            config.samples_per_step(action_period),
            pad_size,
            len(PAD_NAMES),
        ),
    )
    for name in ("touch", "p_WC"):
        builder.Connect(sensor.GetOutputPort(name), cloud.GetInputPort(name))
        builder.Connect(sensor.GetOutputPort(name), voxel_map.GetInputPort(name))
    builder.Connect(sensor.GetOutputPort("X_WP"), voxel_map.GetInputPort("X_WP"))
    return PerceptionSystems(sensor, cloud, voxel_map)


STATION_PORTS = ("state", "contact_results", "body_poses", "query_object", "joint_targets")
SENSOR_PORTS = ("touch", "p_WC", "n_W", "contact_force", "X_WP")
CLOUD_PORTS = ("point_cloud", "num_points")
VOXEL_PORTS = ("information_gain", "cumulative_gain", "entropy", "explored_cells", "observed_cells", "voxel_cells")


def make_perception_station(
    station_config: StationConfig | None = None,
    perception_config: PerceptionConfig | None = None,
    meshcat: Meshcat | None = None,
) -> Diagram:
    """The station with tactile perception, as one Diagram (defaults where None).

    .. pydrake_system::

        name: perception_station
        input_ports:
        - action
        output_ports:
        - state
        - contact_results
        - body_poses
        - query_object
        - joint_targets
        - touch
        - p_WC
        - n_W
        - contact_force
        - X_WP
        - point_cloud
        - num_points
        - information_gain
        - cumulative_gain
        - entropy
        - explored_cells
        - observed_cells
        - voxel_cells

    Input ports:
      action (7): as the station's.
    Output ports:
      state, contact_results, body_poses, query_object, joint_targets: the station's.
      touch (2), p_WC (6), n_W (6), contact_force (2), X_WP (abstract, 2 poses): the
        sensor's, pads left then right.
      point_cloud (abstract PointCloud), num_points (1): the contact point cloud.
      information_gain (1; the reward of the last action step), cumulative_gain (1),
        entropy (1), explored_cells (1), observed_cells (1), voxel_cells (abstract
        VoxelSnapshot): the voxel map's.

    Subsystems: "station" (``make_station``'s Diagram), ``SENSOR``, ``CLOUD`` and
    ``VOXEL_MAP``. The station's operations (``drake_tactile.station``) and the scripted
    motions (``drake_tactile.scripted``) take this Diagram as they take the station.
    Call ``reset_episode(diagram, context, object_name, seed)`` on a context before
    simulating.
    """
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", make_station(station_config, meshcat))
    systems = add_perception(builder, station, perception_config)
    builder.ExportInput(station.GetInputPort("action"), "action")
    for name in STATION_PORTS:
        builder.ExportOutput(station.GetOutputPort(name), name)
    for system, names in (
        (systems.sensor, SENSOR_PORTS),
        (systems.cloud, CLOUD_PORTS),
        (systems.voxel_map, VOXEL_PORTS),
    ):
        for name in names:
            builder.ExportOutput(system.GetOutputPort(name), name)
    diagram = builder.Build()
    diagram.set_name("perception_station")
    return diagram


def point_cloud_points(diagram: Diagram, context) -> np.ndarray:
    """The contact point cloud's points as an (N, 3) array (m, world frame), from
    ``diagram``'s ``point_cloud`` output on its root ``context``."""
    return diagram.GetOutputPort("point_cloud").Eval(context).xyzs().T.copy()


def scalar(diagram: Diagram, context, port: str) -> float:
    """The value of ``diagram``'s one-element output port ``port`` (e.g. "information_gain")."""
    return float(diagram.GetOutputPort(port).Eval(context)[0])
