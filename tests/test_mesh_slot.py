"""The station's mesh slot (any mesh at reset in one Context, without a rebuild), and the
env and the evaluation on corpus shapes and user meshes through it."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest
import trimesh
from pydrake.geometry import Meshcat
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import MESH_SLOT, ConfigError, StationConfig
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.station import (
    arm_positions,
    current_object,
    make_station,
    mesh_shape,
    object_body,
    pad_geometry_ids,
    reset_episode,
    set_action,
    set_object_mesh,
    station_of,
)


@dataclasses.dataclass
class Shape:
    """The attributes of a corpus shape that the station and the env use."""

    name: str
    family: str
    mesh: trimesh.Trimesh


def tall_box() -> Shape:
    mesh = trimesh.creation.box(extents=(0.06, 0.06, 0.14))
    mesh.apply_translation((0, 0, 0.07))
    return Shape("tall_box", "box", mesh)


def flat_cylinder() -> Shape:
    mesh = trimesh.creation.cylinder(radius=0.05, height=0.06, sections=32)
    mesh.apply_translation((0, 0, 0.03))
    return Shape("flat_cylinder", "cylinder", mesh)


@pytest.fixture(scope="module")
def station():
    return make_station(dataclasses.replace(StationConfig(), objects=["box"], mesh_slot=True))


def slot_contact_heights(station, context) -> list[float]:
    """z of every hydroelastic contact between a pad and the mesh slot's geometry."""
    pads = set(pad_geometry_ids(station).values())
    slot = set(station.GetSubsystemByName("plant").GetCollisionGeometriesForBody(object_body(station, MESH_SLOT)))
    results = station.GetOutputPort("contact_results").Eval(context)
    heights = []
    for i in range(results.num_hydroelastic_contacts()):
        s = results.hydroelastic_contact_info(i).contact_surface()
        if {s.id_M(), s.id_N()} & pads and {s.id_M(), s.id_N()} & slot:
            heights.append(float(s.centroid()[2]))
    return heights


def touch_top(station, context, simulator, top: float) -> list[float]:
    p_W = np.asarray(StationConfig().object_position) + [0.0, 0.0, top]
    waypoints = scripted.touch_waypoints(
        station, [scripted.Touch("left", p_W, dwell=8)], arm_positions(station, context)
    )
    seen: list[float] = []
    scripted.track(simulator, station, waypoints, 0.05, lambda c: seen.extend(slot_contact_heights(station, c)))
    return seen


def test_two_meshes_in_one_context_are_each_felt_by_the_pads(station):
    context = station.CreateDefaultContext()
    simulator = Simulator(station, context)
    for shape in (tall_box(), flat_cylinder()):
        reset_episode(station, context, shape)
        simulator.Initialize()
        assert current_object(station, context) == MESH_SLOT
        top = float(shape.mesh.bounds[1, 2])
        heights = touch_top(station, context, simulator, top)
        assert len(heights) >= 3, f"the pad never touched {shape.name}"
        # On this shape's top face: the other shape's top is 8 cm away.
        np.testing.assert_allclose(heights, top, atol=3e-3)


def test_library_objects_still_switch_in_a_context_that_held_a_mesh(station):
    context = station.CreateDefaultContext()
    reset_episode(station, context, tall_box())
    reset_episode(station, context, "box")
    assert current_object(station, context) == "box"
    plant = station.GetSubsystemByName("plant")
    X_WS = plant.EvalBodyPoseInWorld(plant.GetMyContextFromRoot(context), object_body(station, MESH_SLOT))
    assert X_WS.translation()[2] < -1.0  # the slot is parked again
    # SetDefaultContext restored the placeholder shape.
    inspector = station.GetOutputPort("query_object").Eval(context).inspector()
    (gid,) = plant.GetCollisionGeometriesForBody(object_body(station, MESH_SLOT))
    assert type(inspector.GetShape(gid)).__name__ == "Box"


def test_the_slot_keeps_its_rigid_hydroelastic_properties(station):
    context = station.CreateDefaultContext()
    reset_episode(station, context, flat_cylinder())
    inspector = station.GetOutputPort("query_object").Eval(context).inspector()
    (gid,) = station.GetSubsystemByName("plant").GetCollisionGeometriesForBody(object_body(station, MESH_SLOT))
    assert type(inspector.GetShape(gid)).__name__ == "Mesh"
    props = inspector.GetProximityProperties(gid)
    assert props.HasProperty("hydroelastic", "compliance_type")
    friction = props.GetProperty("material", "coulomb_friction")
    assert (friction.static_friction(), friction.dynamic_friction()) == (0.6, 0.5)


def test_a_mesh_on_the_table_is_filtered_against_it_as_the_library_objects_are(station):
    """ChangeShape on a Context drops the geometry's collision filters; the slot re-applies
    them, or a mesh resting on the table makes a rigid-rigid point contact with it."""
    from drake_tactile.shapes import load_objects_spec

    plant = station.GetSubsystemByName("plant")
    (table,) = plant.GetCollisionGeometriesForBody(plant.world_body())
    (slot,) = plant.GetCollisionGeometriesForBody(object_body(station, MESH_SLOT))
    pad = pad_geometry_ids(station)["left"]
    context = station.CreateDefaultContext()
    reset_episode(station, context, load_objects_spec("corpus:test:1")[0])  # a box whose base lies on z = 0
    query = station.GetOutputPort("query_object").Eval(context)
    assert query.inspector().CollisionFiltered(slot, table) and not query.inspector().CollisionFiltered(slot, pad)
    assert query.ComputePointPairPenetration() == []
    simulator = Simulator(station, context)
    simulator.Initialize()
    set_action(station, context, np.zeros(7))
    simulator.AdvanceTo(0.5)


def test_meshcat_redraws_the_new_shape():
    meshcat = Meshcat()
    station = make_station(dataclasses.replace(StationConfig(), objects=["box"], mesh_slot=True), meshcat)
    context = station.CreateDefaultContext()
    reset_episode(station, context, "box")
    station.ForcedPublish(context)
    path = f"/drake/station/{MESH_SLOT}/{MESH_SLOT}/{MESH_SLOT}/{MESH_SLOT}_visual"
    placeholder = meshcat._GetPackedObject(path)
    reset_episode(station, context, flat_cylinder())
    station.ForcedPublish(context)
    cylinder = meshcat._GetPackedObject(path)
    assert placeholder and cylinder and cylinder != placeholder
    assert len(cylinder) > 2 * len(placeholder)  # a 128-face mesh, not the 12-face box


def test_bad_meshes_and_a_station_without_slot_are_named():
    with pytest.raises(ValueError, match=re.escape("largest extent 0.500 m; valid is (0, 0.2] m")):
        mesh_shape(trimesh.creation.box(extents=(0.5, 0.1, 0.1)), "big")
    off_origin = trimesh.creation.box(extents=(0.1, 0.1, 0.1))  # centred on the origin: base at z = -0.05
    with pytest.raises(ValueError, match="'cube' is not in frame O"):
        mesh_shape(off_origin, "cube")
    with pytest.raises(TypeError, match="not a trimesh.Trimesh"):
        mesh_shape("box.obj")
    plain = make_station(dataclasses.replace(StationConfig(), objects=["box"]))
    with pytest.raises(ValueError, match="no mesh slot; build it with StationConfig"):
        set_object_mesh(plain, plain.CreateDefaultContext(), tall_box())
    with pytest.raises(ConfigError, match="mesh_slot is false"):
        dataclasses.replace(StationConfig(), object=MESH_SLOT).validate()


# ---- the env ---------------------------------------------------------------------------

LOWER = np.array([0, 1, 0, 0, 0, 0, 0])  # shoulder lift: the hand descends


@pytest.fixture(scope="module")
def mesh_env():
    env = TactileExploreEnv([tall_box(), flat_cylinder(), "box"], "robot", episode_steps=3, with_belief=False)
    yield env
    env.close()


def test_the_env_draws_from_a_list_of_meshes(mesh_env):
    assert mesh_env.station_config.mesh_slot and mesh_env.station_config.objects == ["box"]
    station = station_of(mesh_env.exploration)
    drawn = set()
    for seed in range(12):
        _, info = mesh_env.reset(seed=seed)
        drawn.add(info["object"])
        expected = MESH_SLOT if info["object"] != "box" else "box"
        assert current_object(station, mesh_env.simulator.get_context()) == expected
    assert drawn == {"tall_box", "flat_cylinder", "box"}
    for pick in ("flat_cylinder", tall_box()):  # by name, or any shape itself
        _, info = mesh_env.reset(seed=0, options={"object": pick})
        name = pick if isinstance(pick, str) else pick.name
        assert info["object"] == name == mesh_env.current_object
        assert mesh_env.current_mesh.bounds[1, 2] == pytest.approx(0.06 if name == "flat_cylinder" else 0.14)
        for _ in range(3):
            *_, truncated, info = mesh_env.step(LOWER)
        assert truncated and info["simulator_failures"] == 0
    with pytest.raises(ValueError, match="options\\['object'\\] = 'teapot'; this env draws from tall_box"):
        mesh_env.reset(options={"object": "teapot"})


def test_a_corpus_spec_stays_lazy_and_is_drawn_from():
    env = TactileExploreEnv("corpus:test:4", "robot", episode_steps=2, with_belief=False)
    assert type(env.objects).__name__ == "CorpusSplit" and len(env.objects) == 4
    _, info = env.reset(seed=3)
    assert info["object"].startswith("test_") and env.current_mesh is env.objects[int(info["object"][5:9])].mesh
    env.close()
    with pytest.raises(ValueError, match="no mesh slot"):
        TactileExploreEnv(["box"], "robot", episode_steps=2, with_belief=False).reset(options={"object": tall_box()})
    with pytest.raises(ValueError, match="duplicate names \\['tall_box'\\]"):
        TactileExploreEnv([tall_box(), tall_box()], "robot", with_belief=False)


def test_coverage_of_an_episode_that_touches_a_mesh():
    from drake_tactile.rl import evaluate as ev

    env = TactileExploreEnv([tall_box()], "robot", episode_steps=6, with_belief=False)
    ep = ev.run_episode(env, lambda observation: LOWER, "tall_box", seed=0)
    env.close()
    assert ep["contact_points"] > 0
    assert 0 < ep["coverage"] < 0.5  # a few touches on the top: some of the surface, far from all


def test_a_library_mesh_through_the_slot_gives_the_library_episode():
    """The slot is the parked-object switch's equal: the box's own mesh in the slot gives the
    library box's episode, observation for observation."""
    from drake_tactile.objects import load_object_mesh

    runs = []
    for objects in (["box"], [Shape("slot_box", "box", load_object_mesh("box"))]):
        env = TactileExploreEnv(objects, "robot", episode_steps=8, with_belief=False)
        observations = [env.reset(seed=0)[0]]
        for _ in range(8):
            observation, _, _, _, info = env.step(LOWER)
            observations.append(observation)
        runs.append((np.array(observations), info["contact_points"]))
        env.close()
    assert runs[0][1] > 0  # the hand reached the box
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    assert runs[0][1] == runs[1][1]


# ---- evaluate ----------------------------------------------------------------------------


def test_evaluate_a_folder_with_a_box_obj_beside_the_library_box(tmp_path):
    from drake_tactile.rl import evaluate as ev

    folder = tmp_path / "meshes"
    folder.mkdir()
    trimesh.creation.box(extents=(0.3, 0.2, 0.25)).export(folder / "box.obj")  # not the library box
    trimesh.creation.cylinder(radius=1.0, height=1.5).export(folder / "can.stl")  # in mm, say
    objects = ["box", str(folder), str(folder / "box.obj")]
    rows = ev.resolve_objects(objects, size=0.1)
    assert [o.row for o in rows] == ["box", "mesh:box", "mesh:can", "mesh:box_2"]
    assert [o.label for o in rows] == ["box", None, None, None]
    for o in rows[1:]:
        assert max(o.entry.mesh.extents) == pytest.approx(0.1) and o.entry.mesh.bounds[0, 2] == pytest.approx(0)

    results = ev.evaluate(["random", "sdp"], objects, trials=1, episode_steps=3, progress=False, size=0.1)
    assert list(results["contact_points"]) == ["box", "mesh:box", "mesh:can", "mesh:box_2"]
    for row in results["coverage"].values():
        assert set(row) == {"random", "sdp"} and all(0 <= v <= 1 for v in row["random"] + row["sdp"])
    # The belief of SDP on every row; its top-1 only on the row that is a library object.
    assert set(results["final_belief"]["mesh:can"]) == {"sdp"}
    assert set(results["final_belief"]["mesh:can"]["sdp"][0]) == {"box", "ball", "cylinder", "bell", "cone"}
    assert set(results["belief_top1"]["box"]) == {"sdp"} and results["belief_top1"]["mesh:box"] == {}
    paths = ev.write_table3(results, tmp_path / "eval")
    md = paths["md"].read_text()
    assert "Surface coverage" in md and "| mesh:box_2 |" in md and "highest mean final belief" in md
    assert "coverage,mesh:can," in paths["csv"].read_text()
    assert (
        json.loads(paths["json"].read_text())["coverage"]["mesh:box"]["sdp"] == results["coverage"]["mesh:box"]["sdp"]
    )


def test_results_from_before_coverage_still_load_and_tabulate(tmp_path):
    from pathlib import Path

    from drake_tactile.rl import evaluate as ev

    committed = Path(ev.__file__).resolve().parents[2] / "docs" / "results" / "table3" / "results.json"
    # The committed Table III as results written before coverage and final beliefs were measured.
    old = {k: v for k, v in json.loads(committed.read_text()).items() if k not in ("coverage", "final_belief")}
    (tmp_path / "before").mkdir()
    (tmp_path / "before" / "results.json").write_text(json.dumps(old))
    md = ev.write_table3(old, tmp_path / "table").get("md").read_text()
    assert "Explored area" in md and "Surface coverage" not in md
    assert ev.load_results_for_update(tmp_path / "before", list(old["contact_points"]), 10)["contact_points"]


@pytest.mark.parametrize("size", ["0", "-0.1", "0.5"])
def test_evaluate_refuses_a_bad_size_naming_it_and_the_valid_range(size, capsys):
    from drake_tactile.cli import main
    from drake_tactile.objects import MAX_OBJECT_SIZE

    assert main(["evaluate", "--policies", "random", "--objects", "box", "--size", size, "--no-belief-plot"]) == 2
    err = capsys.readouterr().err
    assert f"--size: mesh size {float(size)!r} m is out of range" in err
    assert f"valid sizes are > 0 and <= {MAX_OBJECT_SIZE} m" in err


def test_evaluate_names_bad_objects():
    from drake_tactile.rl import evaluate as ev

    with pytest.raises(ValueError, match="unknown object 'teapot'; valid are box, ball.*corpus spec"):
        ev.resolve_objects(["teapot"])
    with pytest.raises(ValueError, match="unknown corpus split .nope.; valid splits are train"):
        ev.resolve_objects(["corpus:nope:3"])
