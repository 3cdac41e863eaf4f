"""Dataclass configs, loadable from YAML with ``pydrake.common.yaml``.

Every field has a docstring; ``validate()`` checks ranges and is called by the loaders
and by the builders, so a bad value is reported by name before Drake sees it.
"""

import dataclasses
import functools
import re
import typing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_data, yaml_load_typed
from pydrake.multibody.plant import MultibodyPlantConfig

from drake_tactile import checks
from drake_tactile.errors import InputError
from drake_tactile.objects import LIBRARY_OBJECTS, MAX_OBJECT_SIZE, MESH_SUFFIXES, check_object_name

ARM_JOINTS: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)


EPISODE_STEPS = 120
"""Action steps of an episode: the paper's 120 s episodes of one action a second."""

MESH_SLOT = "mesh"
"""Name of the mesh slot's object (see ``StationConfig.mesh_slot``)."""


class ConfigError(InputError):
    """A config value out of range, named together with what would be valid."""


def _default_plant_config() -> MultibodyPlantConfig:
    # use_sampled_output_ports=False: the contact results are computed only when the
    # sensor reads them (20 Hz) instead of being copied into the Context at every
    # plant step; same physics, and the time-step study (docs/time_step_study.md) found
    # the sensed contacts within trial noise of the sampled ports, while 0.02 s and
    # 0.025 s time steps were not.
    return MultibodyPlantConfig(
        time_step=0.01,
        discrete_contact_approximation="sap",
        contact_model="hydroelastic_with_fallback",
        use_sampled_output_ports=False,
    )


@dataclass
class PadConfig:
    """The compliant-hydroelastic fingertip pads.

    The defaults give a light touch (about 1 N) a contact patch of a few millimetres
    that stays stable at a 10 ms time step: a 10 mm thick pad of modulus 2e5 Pa
    (a soft silicone) penetrates about 0.5 mm per newton, which SAP resolves without
    chatter, and a dissipation of 5 s/m damps the impact of a 0.1 m/s approach.
    """

    hydroelastic_modulus: float = 2.0e5
    """Hydroelastic modulus of the pad (Pa); softer pads give larger patches."""

    hunt_crossley_dissipation: float = 5.0
    """Hunt-Crossley dissipation of the pad (s/m)."""

    mesh_resolution_hint: float = 0.005
    """Edge length of the pad's pressure-field tet mesh (m)."""

    friction: float = 0.5
    """Coulomb friction coefficient of pad contacts (static and dynamic)."""

    def validate(self) -> None:
        """Raises ConfigError naming the first field out of range."""
        _positive("pad.hydroelastic_modulus", self.hydroelastic_modulus)
        _nonnegative("pad.hunt_crossley_dissipation", self.hunt_crossley_dissipation)
        _positive("pad.mesh_resolution_hint", self.mesh_resolution_hint)
        _nonnegative("pad.friction", self.friction)


@dataclass
class StationConfig:
    """The simulated world: a UR5e with the tactile gripper, a table and the objects."""

    object: str = "box"
    """The object at the workspace centre at start: a library name (one of
    ``drake_tactile.objects.LIBRARY_OBJECTS``) or ``"user"`` for ``user_mesh``."""

    objects: list[str] = field(default_factory=lambda: list(LIBRARY_OBJECTS))
    """Library objects loaded into the plant (parked away from the workspace until
    chosen); an episode can switch between them at reset without a rebuild."""

    user_mesh: Optional[str] = None
    """Path of a user mesh (OBJ, STL, PLY or OFF) loaded as the extra object "user"."""

    user_mesh_scale: Optional[float] = None
    """Uniform scale applied to ``user_mesh`` (exclusive with ``user_mesh_size``)."""

    user_mesh_size: Optional[float] = None
    """Scale ``user_mesh`` so that its largest extent is this many metres."""

    mesh_slot: bool = False
    """Add the mesh slot: one more object body, named ``"mesh"``, whose shape each Context
    sets (``station.set_object_mesh``), so that any number of corpus or user meshes
    can be explored at reset without a rebuild and without one body per mesh."""

    object_position: list[float] = field(default_factory=lambda: [0.45, 0.0, 0.0])
    """p_WO: where the object frame (footprint centre, on the table) sits, in m."""

    table: bool = True
    """Model a table whose top is the plane z = 0 (the arm's base stands on it)."""

    plant: MultibodyPlantConfig = field(default_factory=_default_plant_config)
    """The MultibodyPlant's config: discrete time step, contact model and approximation.
    0.01 s with SAP runs well above 30x real time with stable pad contacts; larger steps
    change what the pads feel (docs/time_step_study.md)."""

    action_period: float = 1.0
    """Duration of one action step (s): the joint targets change once per period. The one
    source of the step: the JointDeltaCommander's update, the voxel map's step start
    (``PerceptionConfig.samples_per_step``), ExplorationReward's latch, the PolicySystem's
    update (``POLICY_LEAD`` earlier) and the gym env's ``time_step`` all take it from here."""

    max_joint_step: float = 0.1
    """Joint increment (rad) of a full action (|a_i| = 1) in one action step."""

    q_start: list[float] = field(default_factory=lambda: [-0.3007, -1.6955, 1.9129, -1.7881, -1.5708, 0.0])
    """Start pose of the six arm joints (rad): the hand points down, about 0.12 m
    above the top of the tallest object at ``object_position`` (found by IK:
    the palm at (0.45, 0, 0.40) m, its z axis along -z_W)."""

    joint_range: list[float] = field(default_factory=lambda: [1.2, 1.0, 1.2, 1.5, 1.5, 3.1])
    """Half-width (rad) of each arm joint's allowed range around ``q_start``; the
    targets are clipped to this range intersected with the UR5e's joint limits."""

    arm_kp: list[float] = field(default_factory=lambda: [600.0, 600.0, 400.0, 100.0, 100.0, 50.0])
    """Proportional gains of the arm's joint PD actuators (N m / rad)."""

    arm_kd: list[float] = field(default_factory=lambda: [60.0, 60.0, 40.0, 8.0, 8.0, 4.0])
    """Derivative gains of the arm's joint PD actuators (N m s / rad)."""

    gripper_open_width: float = 0.04
    """Travel of each finger (m) when the gripper is open; 0 is closed."""

    gripper_kp: float = 400.0
    """Proportional gain of the finger actuators (N / m): a pneumatic, stiff stroke."""

    gripper_kd: float = 20.0
    """Derivative gain of the finger actuators (N s / m)."""

    gripper_start_open: bool = False
    """Whether the gripper starts open."""

    pad: PadConfig = field(default_factory=PadConfig)
    """The fingertip pads' contact properties."""

    # Drake's MultibodyPlantConfig compares by identity and does not pickle: compare and
    # pickle (for SubprocVecEnv and Ray) through the YAML instead.
    def __eq__(self, other) -> bool:
        return type(other) is type(self) and dump_config(self) == dump_config(other)

    def __reduce__(self):
        return _station_from_yaml, (dump_config(self),)

    def validate(self) -> "StationConfig":
        """Checks every field; raises ConfigError naming the bad value. Returns self."""
        if self.object == MESH_SLOT:
            if not self.mesh_slot:
                raise ConfigError(f'StationConfig.object is "{MESH_SLOT}" but mesh_slot is false')
        elif self.object != "user":
            try:
                check_object_name(self.object)
            except ValueError as e:
                raise ConfigError(f"StationConfig.object: {e}") from None
            if self.object not in self.objects:
                raise ConfigError(
                    f"StationConfig.object {self.object!r} is not among StationConfig.objects {self.objects}"
                )
        elif self.user_mesh is None:
            raise ConfigError('StationConfig.object is "user" but no user_mesh is given')
        if not self.objects and self.user_mesh is None and not self.mesh_slot:
            raise ConfigError(
                "StationConfig.objects is empty and there is neither a user_mesh nor the mesh_slot: nothing to explore"
            )
        for name in self.objects:
            try:
                check_object_name(name)
            except ValueError as e:
                raise ConfigError(f"StationConfig.objects: {e}") from None
        if len(set(self.objects)) != len(self.objects):
            raise ConfigError(f"StationConfig.objects has duplicates: {self.objects}")
        if self.user_mesh is not None:
            path = Path(self.user_mesh)
            if path.suffix.lower() not in MESH_SUFFIXES:
                raise ConfigError(
                    f"StationConfig.user_mesh {self.user_mesh!r}: suffix must be one of {', '.join(MESH_SUFFIXES)}"
                )
            if not path.is_file():
                raise ConfigError(f"StationConfig.user_mesh {self.user_mesh!r} does not exist")
        if self.user_mesh_scale is not None:
            _positive("user_mesh_scale", self.user_mesh_scale)
        if self.user_mesh_size is not None:
            _positive("user_mesh_size", self.user_mesh_size)
            if self.user_mesh_size > MAX_OBJECT_SIZE:
                raise ConfigError(
                    f"user_mesh_size = {self.user_mesh_size!r} m is larger than the workspace; valid sizes are "
                    f"> 0 and <= {MAX_OBJECT_SIZE} m (drake_tactile.objects.MAX_OBJECT_SIZE)"
                )
        if self.user_mesh_scale is not None and self.user_mesh_size is not None:
            raise ConfigError("give user_mesh_scale or user_mesh_size, not both")
        _vector("object_position", self.object_position, 3)
        _positive("plant.time_step", self.plant.time_step)
        _positive("plant.penetration_allowance", self.plant.penetration_allowance)
        _positive("plant.stiction_tolerance", self.plant.stiction_tolerance)
        for name in ("contact_model", "contact_surface_representation"):
            value, valid = getattr(self.plant, name), drake_plant_choices(name)
            if value not in valid:
                raise ConfigError(f"plant.{name} {value!r}: valid are {', '.join(map(repr, valid))}")
        if self.plant.discrete_contact_approximation not in ("sap", "similar", "lagged"):
            raise ConfigError(
                f"plant.discrete_contact_approximation {self.plant.discrete_contact_approximation!r}: "
                "valid are 'sap', 'similar', 'lagged' (the SAP family, which the PD actuators need)"
            )
        _positive("action_period", self.action_period)
        if self.action_period < self.plant.time_step:
            raise ConfigError(
                f"action_period {self.action_period} is shorter than plant.time_step {self.plant.time_step}"
            )
        _positive("max_joint_step", self.max_joint_step)
        _vector("q_start", self.q_start, 6)
        _vector("joint_range", self.joint_range, 6)
        for i, r in enumerate(self.joint_range):
            _positive(f"joint_range[{i}]", r)
        _vector("arm_kp", self.arm_kp, 6)
        _vector("arm_kd", self.arm_kd, 6)
        for i in range(6):
            _positive(f"arm_kp[{i}]", self.arm_kp[i])
            _nonnegative(f"arm_kd[{i}]", self.arm_kd[i])
        _positive("gripper_open_width", self.gripper_open_width)
        if self.gripper_open_width > 0.04:
            raise ConfigError(f"gripper_open_width {self.gripper_open_width} m exceeds the finger travel 0.04 m")
        _positive("gripper_kp", self.gripper_kp)
        _nonnegative("gripper_kd", self.gripper_kd)
        self.pad.validate()
        return self

    @property
    def object_names(self) -> list[str]:
        """Names of all objects in the plant, in plant order (``"user"``, then the mesh slot, last)."""
        return (
            list(self.objects)
            + (["user"] if self.user_mesh is not None else [])
            + ([MESH_SLOT] if self.mesh_slot else [])
        )


# The shared checks, raising ConfigError (also for drake_tactile.perception's configs).
_finite = functools.partial(checks.finite, error=ConfigError)
_positive = functools.partial(checks.positive, error=ConfigError)
_nonnegative = functools.partial(checks.nonnegative, error=ConfigError)
_vector = functools.partial(checks.vector, error=ConfigError)


@functools.lru_cache(maxsize=None)
def drake_plant_choices(field_name: str) -> tuple[str, ...]:
    """The strings Drake accepts for ``MultibodyPlantConfig.<field_name>``
    (``contact_model`` or ``contact_surface_representation``): the snake-case names of
    the Drake enum behind it, each one kept only if Drake's ``AddMultibodyPlant`` takes it."""
    from pydrake.geometry import HydroelasticContactRepresentation
    from pydrake.multibody.plant import AddMultibodyPlant, ContactModel
    from pydrake.systems.framework import DiagramBuilder

    enum = {"contact_model": ContactModel, "contact_surface_representation": HydroelasticContactRepresentation}
    valid = []
    for member in enum[field_name].__members__:
        name = re.sub(r"(?<!^)(?=[A-Z])", "_", member[1:]).lower()  # kPointContact -> point_contact
        try:
            AddMultibodyPlant(MultibodyPlantConfig(time_step=0.01, **{field_name: name}), DiagramBuilder())
        except RuntimeError:  # an alias whose snake-case name Drake does not parse
            continue
        valid.append(name)
    return tuple(valid)


def _schema_fields(schema) -> "dict[str, typing.Any] | None":
    """Field name -> type of a config dataclass or of a Drake struct (``__fields__``)."""
    if dataclasses.is_dataclass(schema):
        return typing.get_type_hints(schema)
    if hasattr(schema, "__fields__"):
        return {f.name: f.type for f in schema.__fields__}
    return None


_SCALAR_NAMES = {
    float: ("a number", "numbers"),
    int: ("an integer", "integers"),
    bool: ("true or false", "booleans"),
    str: ("a string", "strings"),
}


def _type_name(t, plural: bool = False) -> str:
    args = typing.get_args(t)
    if typing.get_origin(t) is typing.Union:
        inner = [a for a in args if a is not type(None)]
        return f"{_type_name(inner[0], plural)} or null" if len(inner) == 1 else " or ".join(map(_type_name, inner))
    if typing.get_origin(t) in (list, tuple):
        return ("lists" if plural else "a list") + f" of {_type_name(args[0], True) if args else 'values'}"
    if _schema_fields(t) is not None:
        return ("mappings" if plural else "a mapping") + f" of {t.__name__} fields"
    return _SCALAR_NAMES.get(t, (getattr(t, "__name__", str(t)),) * 2)[plural]


def _check_yaml_value(value, t, name: str) -> None:
    """Raises ConfigError naming field ``name`` when YAML ``value`` cannot be of type ``t``
    (before pydrake's loader, whose TypeErrors and ValueErrors name no field)."""
    origin, args = typing.get_origin(t), typing.get_args(t)
    if origin is typing.Union:
        if value is None and type(None) in args:
            return
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _check_yaml_value(value, inner[0], name)
        return
    fields = _schema_fields(t)
    ok = True
    if origin in (list, tuple):
        ok = isinstance(value, list)
        if ok and args:
            for i, v in enumerate(value):
                _check_yaml_value(v, args[0], f"{name}[{i}]")
    elif fields is not None:
        ok = isinstance(value, dict)
        if ok:
            _check_yaml_mapping(value, t, f"{name}.")
    elif t is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if isinstance(value, str):  # pydrake converts strings such as "1e-3"
            try:
                float(value)
                ok = True
            except ValueError:
                pass
    elif t is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    elif t is bool:
        ok = isinstance(value, bool)
    elif t is str:
        ok = isinstance(value, str)
    if not ok:
        raise ConfigError(f"{name} = {value!r} must be {_type_name(t)}")


def _check_yaml_mapping(data: dict, schema, prefix: str = "") -> None:
    fields = _schema_fields(schema)
    for key, value in data.items():
        if key not in fields:
            raise ConfigError(
                f"unknown field {prefix + str(key)!r}; the fields of {schema.__name__} are {', '.join(fields)}"
            )
        _check_yaml_value(value, fields[key], f"{prefix}{key}")


def load_config(path_or_text: str | Path, schema=StationConfig, *, from_string: bool = False):
    """Loads a config dataclass from a YAML file (or a YAML string) and validates it.

    Every problem is a ConfigError naming the file and the field: YAML syntax (with its
    line), unknown fields (with the valid ones), values of the wrong type (with the type
    wanted) and, from ``validate()``, values out of range.
    """
    if from_string:
        source, text = "config", str(path_or_text)
    else:
        path = Path(path_or_text)
        source = f"config file {str(path)!r}"
        if not path.is_file():
            raise ConfigError(f"{source} does not exist")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as e:
            raise ConfigError(f"{source} could not be read as text: {e}") from None
    try:
        data = yaml_load_data(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"{source} is not valid YAML{where}: {problem}") from None
    if not isinstance(data, dict):
        got = "nothing" if data is None else f"{data!r:.60}"
        raise ConfigError(f"{source} must hold a mapping of {schema.__name__} fields; it holds {got}")
    try:
        _check_yaml_mapping(data, schema)
        cfg = yaml_load_typed(schema=schema, data=text)
        if hasattr(cfg, "validate"):
            cfg.validate()
    except ConfigError as e:
        raise ConfigError(f"{source}: {e}") from None
    except (RuntimeError, TypeError, ValueError, AssertionError, AttributeError) as e:  # what pydrake raises
        raise ConfigError(f"{source}: invalid {schema.__name__}: {e}") from None
    return cfg


def _station_from_yaml(text: str) -> StationConfig:
    return yaml_load_typed(schema=StationConfig, data=text)


def dump_config(cfg) -> str:
    """The YAML text of a config dataclass (what a run records next to its outputs)."""
    return yaml_dump_typed(cfg)


def replace(cfg, **changes):
    """``dataclasses.replace`` that validates the result."""
    new = dataclasses.replace(cfg, **changes)
    if hasattr(new, "validate"):
        new.validate()
    return new
