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
restores the slot's placeholder, so a mesh is set after every reset (``reset(context,
shape)`` does both); it costs a few milliseconds (``benchmarks/bench_station.py``).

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
from pydrake.multibody.tree import PdControllerGains, PrismaticJoint, SpatialInertia
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_tactile.config import ARM_JOINTS, MESH_SLOT, StationConfig
from drake_tactile.errors import MeshError
from drake_tactile.objects import (
    MAX_OBJECT_SIZE,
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


class TactileStation(Diagram):
    """The station Diagram built from a StationConfig (optionally with Meshcat).

    Input ports:
      action (7): six arm joint increments and a gripper command, each in [-1, 1].
    Output ports:
      state: the plant's full state [q, v].
      contact_results: ContactResults (hydroelastic surfaces for the pads).
      body_poses: X_WB of every body, indexed by BodyIndex.
      query_object: SceneGraph's QueryObject (for geometry queries by sensors).
      joint_targets (7): the commander's [theta, gripper_open].

    Use ``reset(context, object_name)`` on a context before simulating: it sets the
    start pose and places and locks the objects (joint locks live in the Context's
    parameters, which ``SetDefaultContext`` clears).
    """

    def __init__(self, config: StationConfig | None = None, meshcat: Meshcat | None = None):
        Diagram.__init__(self)
        self.config = config = (config or StationConfig()).validate()
        builder = DiagramBuilder()
        plant, scene_graph = AddMultibodyPlant(config.plant, builder)
        self._plant, self._scene_graph = plant, scene_graph
        parser = Parser(plant)

        # The arm, on the table at the world origin.
        (self._arm,) = parser.AddModels(airo_models.get_urdf_path("ur5e"))
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName("base_link", self._arm))
        (self._gripper,) = parser.AddModels(str(models_dir("gripper", "tactile_gripper.sdf")))
        plant.WeldFrames(plant.GetFrameByName("tool0", self._arm), plant.GetFrameByName("palm", self._gripper))
        if config.table:
            self._add_table()

        # The objects, each on a locked prismatic joint (see the module docstring).
        self._object_joints: dict[str, PrismaticJoint] = {}
        self._object_bodies = {}
        X_WCentre = RigidTransform(np.asarray(config.object_position, dtype=float))
        for name in config.object_names:
            if name == "user":
                model = self._add_user_object(parser, config)
            elif name == MESH_SLOT:
                model = self._add_mesh_slot()
            else:
                (model,) = parser.AddModels(str(models_dir("objects", f"{name}.sdf")))
            body = plant.GetBodyByName(name, model)
            joint = plant.AddJoint(
                PrismaticJoint(
                    f"{name}_placement",
                    plant.AddFrame(_fixed_frame(f"{name}_centre", plant.world_frame(), X_WCentre)),
                    body.body_frame(),
                    [0.0, 0.0, 1.0],
                    -1e3,
                    1e3,
                )
            )
            plant.set_gravity_enabled(model, False)
            self._object_joints[name] = joint
            self._object_bodies[name] = body

        # The real arm's controller compensates gravity; here the arm and gripper are
        # simply weightless, so the PD actuators track without steady-state error.
        plant.set_gravity_enabled(self._arm, False)
        plant.set_gravity_enabled(self._gripper, False)
        for i, joint_name in enumerate(ARM_JOINTS):
            actuator = plant.GetJointActuatorByName(joint_name.replace("_joint", "_motor"), self._arm)
            actuator.set_controller_gains(PdControllerGains(p=config.arm_kp[i], d=config.arm_kd[i]))
        for joint_name in ("left_finger_slide", "right_finger_slide"):
            actuator = plant.GetJointActuatorByName(joint_name, self._gripper)
            actuator.set_controller_gains(PdControllerGains(p=config.gripper_kp, d=config.gripper_kd))
        plant.Finalize()

        self._arm_joints = [plant.GetJointByName(n, self._arm) for n in ARM_JOINTS]
        q_lower_urdf = np.array([j.position_lower_limits()[0] for j in self._arm_joints])
        q_upper_urdf = np.array([j.position_upper_limits()[0] for j in self._arm_joints])
        q_start = np.asarray(config.q_start, dtype=float)
        half = np.asarray(config.joint_range, dtype=float)
        q_lower = np.maximum(q_lower_urdf, q_start - half)
        q_upper = np.minimum(q_upper_urdf, q_start + half)
        plant.SetDefaultPositions(self._arm, np.clip(q_start, q_lower, q_upper))
        self._park_default_objects(config.object)

        self._finger_bodies = {side: plant.GetBodyByName(f"{side}_finger", self._gripper) for side in PAD_NAMES}
        self._pad_ids = _gripper_pads(plant, scene_graph, self._gripper)
        self._set_pad_properties()
        self._filter_collisions()

        commander = builder.AddNamedSystem(
            "joint_delta_commander",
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
        self._commander = commander
        builder.Connect(commander.GetOutputPort("arm_desired_state"), plant.get_desired_state_input_port(self._arm))
        builder.Connect(
            commander.GetOutputPort("gripper_desired_state"), plant.get_desired_state_input_port(self._gripper)
        )
        builder.ExportInput(commander.GetInputPort("action"), "action")
        builder.ExportOutput(plant.get_state_output_port(), "state")
        builder.ExportOutput(plant.get_contact_results_output_port(), "contact_results")
        builder.ExportOutput(plant.get_body_poses_output_port(), "body_poses")
        builder.ExportOutput(scene_graph.get_query_output_port(), "query_object")
        builder.ExportOutput(commander.GetOutputPort("joint_targets"), "joint_targets")

        self.meshcat = meshcat
        self.visualizer = None
        if meshcat is not None:
            self.visualizer = MeshcatVisualizer.AddToBuilder(
                builder, scene_graph, meshcat, MeshcatVisualizerParams(role=Role.kIllustration, prefix="station")
            )
        self._builder_systems = builder.GetSystems()
        builder.BuildInto(self)
        self.set_name("tactile_station")

    # ---- construction helpers -------------------------------------------------------

    def _add_table(self) -> None:
        plant = self._plant
        X_WT = RigidTransform([0.25, 0.0, -0.025])
        table = Box(1.3, 1.2, 0.05)
        props = ProximityProperties()
        AddRigidHydroelasticProperties(0.05, props)
        AddContactMaterial(friction=CoulombFriction(0.5, 0.5), properties=props)
        plant.RegisterCollisionGeometry(plant.world_body(), X_WT, table, "table_collision", props)
        plant.RegisterVisualGeometry(plant.world_body(), X_WT, table, "table_visual", [0.55, 0.42, 0.3, 1.0])

    def _add_user_object(self, parser: Parser, config: StationConfig):
        mesh = fit_user_mesh(load_mesh_file(config.user_mesh), scale=config.user_mesh_scale,
                             target_size=config.user_mesh_size, max_size=MAX_OBJECT_SIZE)  # fmt: skip
        # Drake's rigid hydroelastic meshes are OBJ files: convert whatever we were given.
        cache = Path(tempfile.mkdtemp(prefix="drake_tactile_user_mesh_"))
        obj = cache / "user.obj"
        mesh.export(obj, include_normals=False)
        self.user_mesh = mesh
        (model,) = parser.AddModelsFromString(
            object_sdf("user", mesh, obj.resolve().as_uri(), USER_OBJECT_COLOR), "sdf"
        )
        return model

    def _add_mesh_slot(self):
        plant = self._plant
        model = plant.AddModelInstance(MESH_SLOT)
        # The body is locked and weightless: its inertia only has to be valid.
        body = plant.AddRigidBody(MESH_SLOT, model, SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
        props = ProximityProperties()
        AddRigidHydroelasticProperties(props)  # as the library SDFs: rigid, the pads are the compliant side
        AddContactMaterial(friction=CoulombFriction(0.6, 0.5), properties=props)
        placeholder = Box(0.01, 0.01, 0.01)  # parked below the floor until a Context sets a mesh
        rgba = [float(c) for c in USER_OBJECT_COLOR.split()]
        self._slot_geometry_ids = (
            plant.RegisterCollisionGeometry(body, RigidTransform(), placeholder, f"{MESH_SLOT}_collision", props),
            plant.RegisterVisualGeometry(body, RigidTransform(), placeholder, f"{MESH_SLOT}_visual", rgba),
        )
        return model

    def _set_pad_properties(self) -> None:
        pad = self.config.pad
        inspector = self._scene_graph.model_inspector()
        for gid in self._pad_ids.values():
            props = ProximityProperties()
            AddCompliantHydroelasticProperties(pad.mesh_resolution_hint, pad.hydroelastic_modulus, props)
            AddContactMaterial(
                dissipation=pad.hunt_crossley_dissipation,
                friction=CoulombFriction(pad.friction, pad.friction),
                properties=props,
            )
            assert inspector.GetProximityProperties(gid) is not None
            self._scene_graph.AssignRole(self._plant.get_source_id(), gid, props, RoleAssign.kReplace)

    def _filter_collisions(self) -> None:
        plant = self._plant
        robot = plant.CollectRegisteredGeometries(
            [plant.get_body(b) for m in (self._arm, self._gripper) for b in plant.GetBodyIndices(m)]
        )
        objects = plant.CollectRegisteredGeometries(list(self._object_bodies.values()))
        world = plant.CollectRegisteredGeometries([plant.world_body()])
        base = plant.CollectRegisteredGeometries(
            [plant.GetBodyByName(n, self._arm) for n in ("base_link_inertia", "shoulder_link")]
        )
        manager = self._scene_graph.collision_filter_manager()
        decl = CollisionFilterDeclaration()
        decl.ExcludeWithin(robot)  # no self-collision inside the arm and gripper
        decl.ExcludeWithin(objects)  # parked objects never touch each other
        decl.ExcludeBetween(objects, world)  # objects rest on the table without contact cost
        decl.ExcludeBetween(base, world)  # the base stands on the table
        manager.Apply(decl)
        if MESH_SLOT in self._object_bodies:
            # ChangeShape on a Context drops the changed geometry's collision filters (Drake
            # 1.51): set_object_mesh applies the slot's again, or the mesh would touch the table.
            slot = GeometrySet(self._slot_geometry_ids[0])
            others = plant.CollectRegisteredGeometries(
                [b for n, b in self._object_bodies.items() if n != MESH_SLOT] + [plant.world_body()]
            )
            self._slot_filter = CollisionFilterDeclaration().ExcludeBetween(slot, others)

    def _park_default_objects(self, chosen: str) -> None:
        for i, (name, joint) in enumerate(self._object_joints.items()):
            # The mesh slot's placeholder stays parked: only set_object_mesh brings the slot up.
            at_centre = name == chosen and name != MESH_SLOT
            joint.set_default_translation(0.0 if at_centre else -(PARK_DEPTH + i))

    # ---- accessors ------------------------------------------------------------------

    def plant(self):
        """The MultibodyPlant."""
        return self._plant

    def scene_graph(self):
        """The SceneGraph."""
        return self._scene_graph

    def commander(self) -> JointDeltaCommander:
        """The JointDeltaCommander that holds the joint targets."""
        return self._commander

    @property
    def arm(self):
        """ModelInstanceIndex of the UR5e."""
        return self._arm

    @property
    def gripper(self):
        """ModelInstanceIndex of the gripper."""
        return self._gripper

    @property
    def object_names(self) -> list[str]:
        """Names of the objects in the plant ("user" for a user mesh)."""
        return list(self._object_joints)

    def object_body(self, name: str):
        """The body of object ``name``."""
        return self._object_bodies[self._check_object(name)]

    def pad_geometry_ids(self) -> dict:
        """GeometryId of each fingertip pad, keyed "left" and "right"."""
        return dict(self._pad_ids)

    def finger_bodies(self) -> dict:
        """The finger body carrying each pad, keyed "left" and "right"."""
        return dict(self._finger_bodies)

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(q_lower, q_upper) the joint targets are clipped to."""
        return self._commander.q_lower, self._commander.q_upper

    # ---- context helpers ------------------------------------------------------------

    def _check_object(self, name: str) -> str:
        if name not in self._object_joints:
            raise ValueError(f"unknown object {name!r}; this station holds {', '.join(self._object_joints)}")
        return name

    def set_object(self, context, name) -> None:
        """Moves object ``name`` to the workspace centre, parks the others, locks all.

        ``name`` may also be a mesh (anything ``set_object_mesh`` takes), which then goes
        into the mesh slot."""
        if not isinstance(name, str):
            self.set_object_mesh(context, name)
            return
        self._check_object(name)
        plant_context = self._plant.GetMyMutableContextFromRoot(context)
        for i, (other, joint) in enumerate(self._object_joints.items()):
            joint.Unlock(plant_context)
            joint.set_translation(plant_context, 0.0 if other == name else -(PARK_DEPTH + i))
            joint.set_translation_rate(plant_context, 0.0)
            joint.Lock(plant_context)

    def set_object_mesh(self, context, mesh, name: str | None = None) -> None:
        """Puts ``mesh`` into the mesh slot of ``context`` and the slot at the workspace
        centre (the other objects parked, all locked). No rebuild and no file written.

        Args:
          mesh: a ``trimesh.Trimesh`` in frame O (footprint centred on the origin, base
            on z = 0, metres), an object with such a ``.mesh`` (a ``CorpusShape``), or a
            Drake ``Mesh`` already made by ``mesh_shape``.
          name: for error messages (default: the shape's ``name`` if it has one).

        The shape lasts until the next ``SetDefaultContext`` (so: set it after every
        reset; ``reset(context, shape)`` does). Raises ValueError if the station has no
        mesh slot or the mesh is not a valid object in frame O."""
        if MESH_SLOT not in self._object_joints:
            raise ValueError("this station has no mesh slot; build it with StationConfig(mesh_slot=True)")
        name = name or getattr(mesh, "name", None) or "mesh"
        shape = mesh if isinstance(mesh, Mesh) else mesh_shape(getattr(mesh, "mesh", mesh), name)
        sg_context = self._scene_graph.GetMyMutableContextFromRoot(context)
        for gid in self._slot_geometry_ids:
            self._scene_graph.ChangeShape(sg_context, self._plant.get_source_id(), gid, shape)
        self._scene_graph.collision_filter_manager(sg_context).Apply(self._slot_filter)
        self.set_object(context, MESH_SLOT)

    def current_object(self, context) -> str:
        """Name of the object at the workspace centre."""
        plant_context = self._plant.GetMyContextFromRoot(context)
        for name, joint in self._object_joints.items():
            if abs(joint.get_translation(plant_context)) < 1e-9:
                return name
        raise RuntimeError("no object is at the workspace centre")

    def set_arm_positions(self, context, q: np.ndarray, gripper_open: bool | None = None) -> None:
        """Puts the arm at ``q`` at rest, with the joint targets there too."""
        q = np.asarray(q, dtype=float)
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            raise ValueError(f"arm positions {q!r} must be 6 finite values (rad)")
        plant_context = self._plant.GetMyMutableContextFromRoot(context)
        self._plant.SetPositions(plant_context, self._arm, q)
        self._plant.SetVelocities(plant_context, self._arm, np.zeros(6))
        self._commander.set_targets(self._commander.GetMyMutableContextFromRoot(context), q, gripper_open)
        if gripper_open is not None:
            w = self.config.gripper_open_width if gripper_open else 0.0
            self._plant.SetPositions(plant_context, self._gripper, [w, w])

    def reset(self, context, object_name=None) -> None:
        """Time 0, start pose, targets at the start pose, ``object_name`` (default: the
        configured one) at the centre and every object locked (``reset_episode``).
        ``object_name`` may be a library name, ``"user"``, or a mesh / ``CorpusShape``
        for the mesh slot."""
        reset_episode(self, context, self, object_name)

    def set_action(self, context, action) -> None:
        """Fixes the ``action`` input to a checked action (see ``check_action``)."""
        self.GetInputPort("action").FixValue(context, check_action(action))

    def arm_positions(self, context) -> np.ndarray:
        """The arm's joint angles (rad)."""
        return self._plant.GetPositions(self._plant.GetMyContextFromRoot(context), self._arm)

    def X_WPad(self, context, side: str) -> RigidTransform:
        """Pose of pad ``side``'s geometry frame in the world."""
        plant_context = self._plant.GetMyContextFromRoot(context)
        return self._plant.EvalBodyPoseInWorld(plant_context, self._finger_bodies[side]) @ pad_geometry().X_FP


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
        raise MeshError(f"object mesh {name!r} has largest extent {extent:.3f} m; valid is (0, {MAX_OBJECT_SIZE}] m "
                         "(fit it with drake_tactile.objects.fit_user_mesh)")  # fmt: skip
    # Frame O, loosely (a footprint centred by area rather than by bounds passes): base on
    # the table, the object over the origin.
    if abs(lo[2]) > 1e-3 + 0.01 * extent or np.any(np.abs(lo[:2] + hi[:2]) / 2 > 0.25 * extent):
        raise MeshError(f"object mesh {name!r} is not in frame O (bounds {np.round(mesh.bounds, 4).tolist()} m): "
                         "its footprint must be centred on the origin and its base on z = 0; "
                         "fit it with drake_tactile.objects.fit_user_mesh")  # fmt: skip
    text = trimesh.exchange.obj.export_obj(mesh, include_normals=False, include_texture=False)
    return Mesh(InMemoryMesh(mesh_file=MemoryFile(text, ".obj", f"{name}.obj")))


def _fixed_frame(name, parent, X_PF):
    from pydrake.multibody.tree import FixedOffsetFrame

    return FixedOffsetFrame(name, parent, X_PF)


def reset_episode(diagram, context, station: TactileStation, object_name=None, sensor=None, seed=None) -> None:
    """The one reset of every diagram that holds the station (the station itself, a
    PerceptionStation, an ExplorationDiagram, a ``make_exploration`` loop, the gym env).

    On the root ``context`` of ``diagram``: time 0, ``diagram``'s default state (start
    pose, empty point cloud, fresh voxel map, ...), ``object_name`` (default: the
    configured one; a library name, ``"user"``, or a mesh / ``CorpusShape`` for the mesh
    slot) at the centre with every object locked, and, if ``seed`` is given, the
    sensor-noise seed of ``sensor`` (the FingertipTactileSensor). Make a new Simulator, or
    call its Initialize(), after a reset."""
    context.SetTime(0.0)
    diagram.SetDefaultContext(context)
    if object_name is None and station.config.object == MESH_SLOT:
        raise ValueError("the configured object is the mesh slot: give reset() a mesh or a CorpusShape")
    station.set_object(context, station.config.object if object_name is None else object_name)
    if seed is not None:
        if sensor is None:
            raise ValueError(f"seed = {seed!r} needs the tactile sensor: this diagram has none")
        sensor.set_seed(context, seed)


def build_station(config: StationConfig | None = None, meshcat: Meshcat | None = None) -> TactileStation:
    """Builds the station Diagram from ``config`` (defaults if None)."""
    return TactileStation(config, meshcat)
