"""The MultibodyPlant scene and the station Diagram.

The station is a UR5e (from airo-models) standing on a table at the world origin, our
pneumatic tactile gripper welded to its ``tool0``, and the object library. Every
library object (and a user mesh, if configured) is in the plant at once, each on a
prismatic joint along world z that is locked: the chosen object sits at
``object_position`` (joint value 0) and the others are parked below the floor. So an
episode switches objects at reset by setting and re-locking joints, without a rebuild.

Any other mesh (a shape corpus of thousands, a folder of user meshes) goes through the
*mesh slot* (``StationConfig.mesh_slot``): one more such body whose collision and visual
geometry each Context replaces with ``SceneGraph.ChangeShape`` on that Context
(``set_object_mesh``). The mesh travels in memory (``InMemoryMesh``: no file per reset),
keeps the slot's rigid-hydroelastic proximity properties, and MeshcatVisualizer redraws
it because the change bumps the Context's illustration version. ``SetDefaultContext``
restores the slot's placeholder, so a mesh is set after every reset
(``reset_episode(diagram, context, shape)`` does both); it costs a few milliseconds
(``benchmarks/bench_station.py``).

``make_station(config, meshcat)`` builds the station as a plain Diagram (in the manner
of ``manipulation.station.MakeHardwareStation``): subsystems "plant", "scene_graph",
"commander" (and "meshcat_visualizer"), ports exported by name. The operations on it
are functions of the Diagram and a root Context (``reset_episode``, ``set_object``,
``set_object_mesh``, ``set_action``, ``arm_positions``, ``X_WPad``, ...); each takes
the station's Diagram or any Diagram that holds it as subsystem "station" (the
perception station, the exploration diagrams), so one set of functions serves them
all. They find what they need in the plant by name: the model instances
``ARM_MODEL`` and ``GRIPPER_MODEL``, the bodies ``left_finger`` / ``right_finger``,
each object's joint ``<name>_placement``. No handle object travels beside the
Diagram: the Diagram is the one record of what was built, it can be nested in other
builders as it is, and a look-up by name costs microseconds, far below a reset. The
``StationConfig`` stays with the caller (``user_mesh(config)`` recomputes the fitted
user mesh from it); what the operations need of it is in the Diagram (the commander's
limits and gripper width, the configured object as the one placed by default).

Diagram::

    action ─► JointDeltaCommander ─► arm / gripper desired_state ─► MultibodyPlant ◄─► SceneGraph
              (joint_targets)                                        │ state, contact_results, body_poses
"""

from __future__ import annotations

import functools
import tempfile
from dataclasses import dataclass
from pathlib import Path

import airo_models
import numpy as np
from pydrake.common import MemoryFile
from pydrake.geometry import (
    AddCompliantHydroelasticProperties,
    AddContactMaterial,
    AddRigidHydroelasticProperties,
    Box,
    CollisionFilterDeclaration,
    GeometrySet,
    InMemoryMesh,
    Mesh,
    Meshcat,
    MeshcatVisualizer,
    MeshcatVisualizerParams,
    ProximityProperties,
    Role,
    RoleAssign,
)
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, AddMultibodyPlantSceneGraph, CoulombFriction
from pydrake.multibody.tree import FixedOffsetFrame, PdControllerGains, PrismaticJoint, SpatialInertia
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_tactile.config import ARM_JOINTS, MESH_SLOT, StationConfig
from drake_tactile.errors import MeshError
from drake_tactile.objects import (
    MAX_OBJECT_SIZE,
    OBJECT_FRICTION,
    USER_OBJECT_COLOR,
    fit_user_mesh,
    load_mesh_file,
    object_sdf,
)
from drake_tactile.resources import models_dir
from drake_tactile.systems.joint_delta_commander import JointDeltaCommander, check_action

PAD_NAMES: tuple[str, ...] = ("left", "right")


@dataclass(frozen=True)
class PadGeometry:
    """A fingertip pad as the gripper SDF defines it (the two pads are alike)."""

    size: tuple[float, float, float]
    """The pad box's size (m) along the axes of its frame P."""
    X_FP: RigidTransform
    """Pose of the pad's geometry frame P in its finger body frame F."""
    p_FFace: tuple[float, float, float]
    """Centre of the pad's outer (+z) face in F: the point that touches."""


def _gripper_pads(plant, scene_graph, gripper) -> dict:
    """The GeometryId of each pad's collision box, keyed by PAD_NAMES."""
    inspector = scene_graph.model_inspector()
    pads = {}
    for side in PAD_NAMES:
        body = plant.GetBodyByName(f"{side}_finger", gripper)
        (pads[side],) = [
            g for g in plant.GetCollisionGeometriesForBody(body) if inspector.GetName(g).endswith(f"{side}_pad")
        ]
    return pads


@functools.cache
def pad_geometry() -> PadGeometry:
    """The pads' size and pose, read once from the gripper SDF through SceneGraph (the one
    place these numbers come from)."""
    plant, scene_graph = AddMultibodyPlantSceneGraph(DiagramBuilder(), 0.0)
    (gripper,) = Parser(plant).AddModels(str(models_dir("gripper", "tactile_gripper.sdf")))
    inspector = scene_graph.model_inspector()
    pads = []
    for gid in _gripper_pads(plant, scene_graph, gripper).values():
        box = inspector.GetShape(gid)
        if not isinstance(box, Box):
            raise ValueError(f"the gripper SDF's pad {inspector.GetName(gid)!r} is a {type(box).__name__}, not a box")
        X_FP = inspector.GetPoseInFrame(gid)
        pads.append(((box.width(), box.depth(), box.height()), X_FP))
    (size, X_FP), (other_size, other_X) = pads
    if size != other_size or not X_FP.IsExactlyEqualTo(other_X):
        raise ValueError(f"the gripper SDF's pads differ: {size} at {X_FP} and {other_size} at {other_X}")
    # Rounded to 1 nm so that the face centre is the decimal the SDF's numbers sum to
    # (0.085 + 0.005 = 0.09, not 0.09 + 1 ulp).
    p_FFace = np.round(X_FP @ np.array([0.0, 0.0, 0.5 * size[2]]), 9)
    return PadGeometry(tuple(float(s) for s in size), X_FP, tuple(float(p) for p in p_FFace))


PARK_DEPTH = 2.0
"""Parked objects sit this far (m) below the floor, each one further down."""


ARM_MODEL = "ur5e"
"""Name of the UR5e's model instance (the URDF's robot name)."""

GRIPPER_MODEL = "tactile_gripper"
"""Name of the gripper's model instance (the SDF's model name)."""

PLACEMENT = "_placement"
"""Suffix of each object's prismatic joint: object ``name`` slides on ``name + PLACEMENT``."""


def make_station(config: StationConfig | None = None, meshcat: Meshcat | None = None) -> Diagram:
    """The station Diagram built from ``config`` (defaults if None), drawn into
    ``meshcat`` if given.

    .. pydrake_system::

        name: tactile_station
        input_ports:
        - action
        output_ports:
        - state
        - contact_results
        - body_poses
        - query_object
        - joint_targets

    Input ports:
      action (7): six arm joint increments and a gripper command, each in [-1, 1].
    Output ports:
      state: the plant's full state [q, v].
      contact_results: ContactResults (hydroelastic surfaces for the pads).
      body_poses: X_WB of every body, indexed by BodyIndex.
      query_object: SceneGraph's QueryObject (for geometry queries by sensors).
      joint_targets (7): the commander's [theta, gripper_open].

    Subsystems: "plant" (MultibodyPlant), "scene_graph", "commander"
    (JointDeltaCommander) and, with ``meshcat``, "meshcat_visualizer". The operations
    of this module (``reset_episode``, ``set_object``, ``set_action``, ...) take this
    Diagram or one that holds it as subsystem "station".

    Call ``reset_episode(diagram, context, object_name)`` on a context before
    simulating: it sets the start pose and places and locks the objects (joint locks
    live in the Context's parameters, which ``SetDefaultContext`` clears).
    """
    config = (config or StationConfig()).validate()
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(config.plant, builder)
    parser = Parser(plant)

    # The arm, on the table at the world origin.
    (arm,) = parser.AddModels(airo_models.get_urdf_path("ur5e"))
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", arm))
    (gripper,) = parser.AddModels(str(models_dir("gripper", "tactile_gripper.sdf")))
    plant.WeldFrames(plant.GetFrameByName("tool0", arm), plant.GetFrameByName("palm", gripper))
    for model, expected in ((arm, ARM_MODEL), (gripper, GRIPPER_MODEL)):
        if plant.GetModelInstanceName(model) != expected:  # the operations find the robot by these names
            raise ValueError(f"model instance {plant.GetModelInstanceName(model)!r} should be named {expected!r}")
    if config.table:
        _add_table(plant)

    # The objects, each on a locked prismatic joint (see the module docstring).
    object_joints: dict[str, PrismaticJoint] = {}
    X_WCentre = RigidTransform(np.asarray(config.object_position, dtype=float))
    for name in config.object_names:
        if name == "user":
            model = _add_user_object(parser, config)
        elif name == MESH_SLOT:
            model = _add_mesh_slot(plant)
        else:
            (model,) = parser.AddModels(str(models_dir("objects", f"{name}.sdf")))
        body = plant.GetBodyByName(name, model)
        joint = plant.AddJoint(
            PrismaticJoint(
                f"{name}{PLACEMENT}",
                plant.AddFrame(FixedOffsetFrame(f"{name}_centre", plant.world_frame(), X_WCentre)),
                body.body_frame(),
                [0.0, 0.0, 1.0],
                -1e3,
                1e3,
            )
        )
        plant.set_gravity_enabled(model, False)
        object_joints[name] = joint

    # The real arm's controller compensates gravity; here the arm and gripper are
    # simply weightless, so the PD actuators track without steady-state error.
    plant.set_gravity_enabled(arm, False)
    plant.set_gravity_enabled(gripper, False)
    for i, joint_name in enumerate(ARM_JOINTS):
        actuator = plant.GetJointActuatorByName(joint_name.replace("_joint", "_motor"), arm)
        actuator.set_controller_gains(PdControllerGains(p=config.arm_kp[i], d=config.arm_kd[i]))
    for joint_name in ("left_finger_slide", "right_finger_slide"):
        actuator = plant.GetJointActuatorByName(joint_name, gripper)
        actuator.set_controller_gains(PdControllerGains(p=config.gripper_kp, d=config.gripper_kd))
    plant.Finalize()

    arm_joints = [plant.GetJointByName(n, arm) for n in ARM_JOINTS]
    q_lower_urdf = np.array([j.position_lower_limits()[0] for j in arm_joints])
    q_upper_urdf = np.array([j.position_upper_limits()[0] for j in arm_joints])
    q_start = np.asarray(config.q_start, dtype=float)
    half = np.asarray(config.joint_range, dtype=float)
    q_lower = np.maximum(q_lower_urdf, q_start - half)
    q_upper = np.minimum(q_upper_urdf, q_start + half)
    plant.SetDefaultPositions(arm, np.clip(q_start, q_lower, q_upper))
    for i, (name, joint) in enumerate(object_joints.items()):
        # The mesh slot's placeholder stays parked: only set_object_mesh brings the slot up.
        at_centre = name == config.object and name != MESH_SLOT
        joint.set_default_translation(0.0 if at_centre else -(PARK_DEPTH + i))

    _set_pad_properties(plant, scene_graph, _gripper_pads(plant, scene_graph, gripper), config.pad)
    _filter_collisions(plant, scene_graph, arm, gripper, [j.child_body() for j in object_joints.values()])

    commander = builder.AddNamedSystem(
        "commander",
        JointDeltaCommander(
            q_start,
            q_lower,
            q_upper,
            config.max_joint_step,
            config.action_period,
            config.gripper_open_width,
            config.gripper_start_open,
        ),
    )
    builder.Connect(commander.GetOutputPort("arm_desired_state"), plant.get_desired_state_input_port(arm))
    builder.Connect(commander.GetOutputPort("gripper_desired_state"), plant.get_desired_state_input_port(gripper))
    builder.ExportInput(commander.GetInputPort("action"), "action")
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
    builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
    builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
    builder.ExportOutput(commander.GetOutputPort("joint_targets"), "joint_targets")
    if meshcat is not None:
        visualizer = MeshcatVisualizer.AddToBuilder(
            builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration, prefix="station")
        )
        visualizer.set_name("meshcat_visualizer")
    diagram = builder.Build()
    diagram.set_name("tactile_station")
    return diagram


# ---- construction helpers -----------------------------------------------------------


def _add_table(plant) -> None:
    X_WT = RigidTransform([0.25, 0.0, -0.025])
    table = Box(1.3, 1.2, 0.05)
    props = ProximityProperties()
    AddRigidHydroelasticProperties(0.05, props)
    AddContactMaterial(friction=CoulombFriction(0.5, 0.5), properties=props)
    plant.RegisterCollisionGeometry(plant.world_body(), X_WT, table, "table_collision", props)
    plant.RegisterVisualGeometry(plant.world_body(), X_WT, table, "table_visual", [0.55, 0.42, 0.3, 1.0])


def user_mesh(config: StationConfig):
    """The user object's trimesh in its frame O, as the station built from ``config``
    holds it (``config.user_mesh`` fitted by ``user_mesh_scale`` / ``user_mesh_size``)."""
    if config.user_mesh is None:
        raise ValueError("this StationConfig has no user_mesh (set StationConfig.user_mesh to a mesh file)")
    return fit_user_mesh(
        load_mesh_file(config.user_mesh),
        scale=config.user_mesh_scale,
        target_size=config.user_mesh_size,
        max_size=MAX_OBJECT_SIZE,
    )


def _add_user_object(parser: Parser, config: StationConfig):
    mesh = user_mesh(config)
    # Drake's rigid hydroelastic meshes are OBJ files: convert whatever we were given.
    cache = Path(tempfile.mkdtemp(prefix="drake_tactile_user_mesh_"))
    obj = cache / "user.obj"
    mesh.export(obj, include_normals=False)
    (model,) = parser.AddModelsFromString(object_sdf("user", mesh, obj.resolve().as_uri(), USER_OBJECT_COLOR), "sdf")
    return model


def _add_mesh_slot(plant):
    model = plant.AddModelInstance(MESH_SLOT)
    # The body is locked and weightless: its inertia only has to be valid.
    body = plant.AddRigidBody(MESH_SLOT, model, SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
    props = ProximityProperties()
    AddRigidHydroelasticProperties(props)  # as the library SDFs: rigid, the pads are the compliant side
    AddContactMaterial(friction=CoulombFriction(*OBJECT_FRICTION), properties=props)
    placeholder = Box(0.01, 0.01, 0.01)  # parked below the floor until a Context sets a mesh
    rgba = [float(c) for c in USER_OBJECT_COLOR.split()]
    plant.RegisterCollisionGeometry(body, RigidTransform(), placeholder, f"{MESH_SLOT}_collision", props)
    plant.RegisterVisualGeometry(body, RigidTransform(), placeholder, f"{MESH_SLOT}_visual", rgba)
    return model


def _set_pad_properties(plant, scene_graph, pad_ids: dict, pad) -> None:
    inspector = scene_graph.model_inspector()
    for gid in pad_ids.values():
        props = ProximityProperties()
        AddCompliantHydroelasticProperties(pad.mesh_resolution_hint, pad.hydroelastic_modulus, props)
        AddContactMaterial(
            dissipation=pad.hunt_crossley_dissipation,
            friction=CoulombFriction(pad.friction, pad.friction),
            properties=props,
        )
        assert inspector.GetProximityProperties(gid) is not None
        scene_graph.AssignRole(plant.get_source_id(), gid, props, RoleAssign.kReplace)


def _filter_collisions(plant, scene_graph, arm, gripper, object_bodies: list) -> None:
    robot = plant.CollectRegisteredGeometries(
        [plant.get_body(b) for m in (arm, gripper) for b in plant.GetBodyIndices(m)]
    )
    objects = plant.CollectRegisteredGeometries(object_bodies)
    world = plant.CollectRegisteredGeometries([plant.world_body()])
    base = plant.CollectRegisteredGeometries(
        [plant.GetBodyByName(n, arm) for n in ("base_link_inertia", "shoulder_link")]
    )
    decl = CollisionFilterDeclaration()
    decl.ExcludeWithin(robot)  # no self-collision inside the arm and gripper
    decl.ExcludeWithin(objects)  # parked objects never touch each other
    decl.ExcludeBetween(objects, world)  # objects rest on the table without contact cost
    decl.ExcludeBetween(base, world)  # the base stands on the table
    scene_graph.collision_filter_manager().Apply(decl)


# ---- what the diagram holds, by name --------------------------------------------------


def station_of(diagram: Diagram) -> Diagram:
    """The station Diagram: ``diagram`` itself (a ``make_station`` Diagram) or its
    subsystem "station" (a ``make_perception_station`` or ``make_exploration`` Diagram,
    the gym env's). Its subsystems are "plant", "scene_graph" and
    "commander"."""
    if diagram.HasSubsystemNamed("plant"):
        return diagram
    if diagram.HasSubsystemNamed("station"):
        return diagram.GetSubsystemByName("station")
    raise ValueError(
        f"diagram {diagram.get_name()!r} holds no station: give the make_station Diagram or one that holds it "
        "as subsystem 'station'"
    )


def _plant(diagram):
    return station_of(diagram).GetSubsystemByName("plant")


def _commander(diagram) -> JointDeltaCommander:
    return station_of(diagram).GetSubsystemByName("commander")


def _object_joints(plant) -> dict:
    """Object name -> its placement joint, in the order the station added them (that
    order sets each parked object's depth)."""
    joints = {}
    for index in plant.GetJointIndices():
        joint = plant.get_joint(index)
        name = joint.child_body().name()
        if isinstance(joint, PrismaticJoint) and joint.name() == name + PLACEMENT:
            joints[name] = joint
    return joints


def _check_object(joints: dict, name: str) -> str:
    if name not in joints:
        raise ValueError(f"unknown object {name!r}; this station holds {', '.join(joints)}")
    return name


def object_names(diagram: Diagram) -> list[str]:
    """Names of the objects in the plant ("user" for a user mesh, "mesh" for the mesh slot)."""
    return list(_object_joints(_plant(diagram)))


def object_body(diagram: Diagram, name: str):
    """The body of object ``name``."""
    joints = _object_joints(_plant(diagram))
    return joints[_check_object(joints, name)].child_body()


def pad_geometry_ids(diagram: Diagram) -> dict:
    """GeometryId of each fingertip pad, keyed "left" and "right"."""
    station = station_of(diagram)
    plant = station.GetSubsystemByName("plant")
    return _gripper_pads(plant, station.GetSubsystemByName("scene_graph"), plant.GetModelInstanceByName(GRIPPER_MODEL))


def finger_bodies(diagram: Diagram) -> dict:
    """The finger body carrying each pad, keyed "left" and "right"."""
    plant = _plant(diagram)
    gripper = plant.GetModelInstanceByName(GRIPPER_MODEL)
    return {side: plant.GetBodyByName(f"{side}_finger", gripper) for side in PAD_NAMES}


def joint_limits(diagram: Diagram) -> tuple[np.ndarray, np.ndarray]:
    """(q_lower, q_upper) the commander clips the arm's joint targets to (rad)."""
    commander = _commander(diagram)
    return commander.q_lower, commander.q_upper


def meshcat_visualizer(diagram: Diagram) -> MeshcatVisualizer | None:
    """The station's MeshcatVisualizer (None if it was built without Meshcat)."""
    station = station_of(diagram)
    return station.GetSubsystemByName("meshcat_visualizer") if station.HasSubsystemNamed("meshcat_visualizer") else None


# ---- operations on a Context ------------------------------------------------------------


def set_object(diagram: Diagram, context, name) -> None:
    """Moves object ``name`` to the workspace centre, parks the others, locks all (on
    the root ``context`` of ``diagram``).

    ``name`` may also be a mesh (anything ``set_object_mesh`` takes), which then goes
    into the mesh slot."""
    if not isinstance(name, str):
        set_object_mesh(diagram, context, name)
        return
    plant = _plant(diagram)
    joints = _object_joints(plant)
    _check_object(joints, name)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    for i, (other, joint) in enumerate(joints.items()):
        joint.Unlock(plant_context)
        joint.set_translation(plant_context, 0.0 if other == name else -(PARK_DEPTH + i))
        joint.set_translation_rate(plant_context, 0.0)
        joint.Lock(plant_context)


def set_object_mesh(diagram: Diagram, context, mesh, name: str | None = None) -> None:
    """Puts ``mesh`` into the mesh slot of the root ``context`` and the slot at the
    workspace centre (the other objects parked, all locked). No rebuild and no file written.

    Args:
      mesh: a ``trimesh.Trimesh`` in frame O (footprint centred on the origin, base
        on z = 0, metres), an object with such a ``.mesh`` (a ``CorpusShape``), or a
        Drake ``Mesh`` already made by ``mesh_shape``.
      name: for error messages (default: the shape's ``name`` if it has one).

    The shape lasts until the next ``SetDefaultContext`` (so: set it after every
    reset; ``reset_episode(diagram, context, shape)`` does). Raises ValueError if the
    station has no mesh slot or the mesh is not a valid object in frame O."""
    station = station_of(diagram)
    plant, scene_graph = station.GetSubsystemByName("plant"), station.GetSubsystemByName("scene_graph")
    joints = _object_joints(plant)
    if MESH_SLOT not in joints:
        raise ValueError("this station has no mesh slot; build it with StationConfig(mesh_slot=True)")
    name = name or getattr(mesh, "name", None) or "mesh"
    shape = mesh if isinstance(mesh, Mesh) else mesh_shape(getattr(mesh, "mesh", mesh), name)
    slot = joints[MESH_SLOT].child_body()
    sg_context = scene_graph.GetMyMutableContextFromRoot(context)
    for gid in (*plant.GetCollisionGeometriesForBody(slot), *plant.GetVisualGeometriesForBody(slot)):
        scene_graph.ChangeShape(sg_context, plant.get_source_id(), gid, shape)
    # ChangeShape on a Context drops the changed geometry's collision filters (Drake
    # 1.51): apply the slot's again, or the mesh would touch the table.
    others = [j.child_body() for n, j in joints.items() if n != MESH_SLOT] + [plant.world_body()]
    slot_filter = CollisionFilterDeclaration().ExcludeBetween(
        GeometrySet(plant.GetCollisionGeometriesForBody(slot)), plant.CollectRegisteredGeometries(others)
    )
    scene_graph.collision_filter_manager(sg_context).Apply(slot_filter)
    set_object(diagram, context, MESH_SLOT)


def current_object(diagram: Diagram, context) -> str:
    """Name of the object at the workspace centre (root ``context``)."""
    plant = _plant(diagram)
    plant_context = plant.GetMyContextFromRoot(context)
    for name, joint in _object_joints(plant).items():
        if abs(joint.get_translation(plant_context)) < 1e-9:
            return name
    raise RuntimeError("no object is at the workspace centre")


def set_arm_positions(diagram: Diagram, context, q: np.ndarray, gripper_open: bool | None = None) -> None:
    """Puts the arm at ``q`` at rest, with the joint targets there too (root ``context``)."""
    q = np.asarray(q, dtype=float)
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise ValueError(f"arm positions {q!r} must be 6 finite values (rad)")
    plant, commander = _plant(diagram), _commander(diagram)
    plant_context = plant.GetMyMutableContextFromRoot(context)
    plant.SetPositions(plant_context, plant.GetModelInstanceByName(ARM_MODEL), q)
    plant.SetVelocities(plant_context, plant.GetModelInstanceByName(ARM_MODEL), np.zeros(6))
    commander.set_targets(commander.GetMyMutableContextFromRoot(context), q, gripper_open)
    if gripper_open is not None:
        w = commander.gripper_open_width if gripper_open else 0.0
        plant.SetPositions(plant_context, plant.GetModelInstanceByName(GRIPPER_MODEL), [w, w])


def set_action(diagram: Diagram, context, action) -> None:
    """Fixes ``diagram``'s ``action`` input on its root ``context`` to a checked action
    (see ``check_action``)."""
    diagram.GetInputPort("action").FixValue(context, check_action(action))


def arm_positions(diagram: Diagram, context) -> np.ndarray:
    """The arm's joint angles (rad), from the root ``context``."""
    plant = _plant(diagram)
    return plant.GetPositions(plant.GetMyContextFromRoot(context), plant.GetModelInstanceByName(ARM_MODEL))


def X_WPad(diagram: Diagram, context, side: str) -> RigidTransform:
    """Pose of pad ``side``'s geometry frame in the world, from the root ``context``."""
    plant = _plant(diagram)
    plant_context = plant.GetMyContextFromRoot(context)
    return plant.EvalBodyPoseInWorld(plant_context, finger_bodies(diagram)[side]) @ pad_geometry().X_FP


def mesh_shape(mesh, name: str = "mesh") -> Mesh:
    """A Drake ``Mesh`` held in memory (an OBJ in an ``InMemoryMesh``) from a
    ``trimesh.Trimesh`` in frame O, checked to be an object the station can hold.
    Converting costs about a millisecond per thousand faces: reuse the result for a
    shape that comes back often."""
    import trimesh

    if not isinstance(mesh, trimesh.Trimesh):
        raise TypeError(f"object mesh {name!r} is a {type(mesh).__name__}, not a trimesh.Trimesh")
    if len(mesh.faces) == 0 or not np.all(np.isfinite(mesh.vertices)):
        raise MeshError(f"object mesh {name!r} has no triangles or non-finite vertices")
    lo, hi = mesh.bounds
    extent = float(np.max(hi - lo))
    if not 0 < extent <= MAX_OBJECT_SIZE:
        raise MeshError(
            f"object mesh {name!r} has largest extent {extent:.3f} m; valid is (0, {MAX_OBJECT_SIZE}] m "
            "(fit it with drake_tactile.objects.fit_user_mesh)"
        )
    # Frame O, loosely (a footprint centred by area rather than by bounds passes): base on
    # the table, the object over the origin.
    if abs(lo[2]) > 1e-3 + 0.01 * extent or np.any(np.abs(lo[:2] + hi[:2]) / 2 > 0.25 * extent):
        raise MeshError(
            f"object mesh {name!r} is not in frame O (bounds {np.round(mesh.bounds, 4).tolist()} m): "
            "its footprint must be centred on the origin and its base on z = 0; "
            "fit it with drake_tactile.objects.fit_user_mesh"
        )
    text = trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False)
    return Mesh(InMemoryMesh(mesh_file=MemoryFile(text, ".obj", f"{name}.obj")))


def reset_episode(diagram: Diagram, context, object_name=None, seed: int | None = None) -> None:
    """The one reset of every diagram that holds the station (``make_station``,
    ``make_perception_station``, ``make_exploration``, the gym env's ``exploration``).

    On the root ``context`` of ``diagram``: time 0, ``diagram``'s default state (start
    pose, empty point cloud, fresh voxel map, ...), ``object_name`` (default: the
    configured one; a library name, ``"user"``, or a mesh / ``CorpusShape`` for the mesh
    slot) at the centre with every object locked, and, if ``seed`` is given, the
    sensor-noise seed of the diagram's "fingertip_tactile_sensor". Make a new Simulator,
    or call its Initialize(), after a reset."""
    from drake_tactile.perception import SENSOR

    context.SetTime(0.0)
    diagram.SetDefaultContext(context)
    if object_name is None:
        object_name = _configured_object(diagram)
    set_object(diagram, context, object_name)
    if seed is not None:
        if not diagram.HasSubsystemNamed(SENSOR):
            raise ValueError(f"seed = {seed!r} needs the tactile sensor: diagram {diagram.get_name()!r} has none")
        diagram.GetSubsystemByName(SENSOR).set_seed(context, seed)


def _configured_object(diagram: Diagram) -> str:
    """``StationConfig.object``: the object the plant's default state puts at the centre."""
    for name, joint in _object_joints(_plant(diagram)).items():
        if joint.get_default_translation() == 0.0:
            return name
    raise ValueError("the configured object is the mesh slot: give reset_episode() a mesh or a CorpusShape")
