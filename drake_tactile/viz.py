"""Meshcat: live viewing of the station and standalone HTML replays."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import StationConfig
from drake_tactile.objects import DEFAULT_MESH_SIZE, MESH_SUFFIXES, check_object_name, load_object_mesh
from drake_tactile.replay_page import slim_replay
from drake_tactile.station import make_station, meshcat_visualizer, object_names, reset_episode, user_mesh


def start_meshcat(port: int | None = None) -> Meshcat:
    """Drake's Meshcat server, bound to localhost only."""
    return Meshcat(MeshcatParams(host="localhost", port=port))


def hide_parked_objects(meshcat: Meshcat, station, chosen: str) -> None:
    """Hides the illustration of every object but ``chosen`` (the others are parked
    below the floor, where they show through Meshcat's grid), live and in replays.
    ``station``: the station's Diagram or one that holds it."""
    for name in object_names(station):
        if name != chosen:
            meshcat.SetProperty(f"/drake/station/{name}", "visible", False)


def station_config_for(
    object_arg: str, base: StationConfig | None = None, size: float | None = None, scale: float | None = None
) -> StationConfig:
    """A StationConfig whose start object is ``object_arg``: a library name, or a mesh
    path (OBJ, STL, PLY, OFF) that becomes the "user" object (fitted by size or scale)."""
    import dataclasses

    base = base or StationConfig()
    if Path(object_arg).suffix.lower() in MESH_SUFFIXES:
        if size is None and scale is None:
            size = DEFAULT_MESH_SIZE
        cfg = dataclasses.replace(
            base, object="user", user_mesh=str(object_arg), user_mesh_size=size, user_mesh_scale=scale
        )
    else:
        check_object_name(object_arg)
        cfg = dataclasses.replace(base, object=object_arg)
    return cfg.validate()


def object_mesh(config: StationConfig, name: str):
    """The trimesh of object ``name`` in its frame O (library or ``config``'s user mesh)."""
    return user_mesh(config) if name == "user" else load_object_mesh(name)


def scripted_touch_waypoints(station, config: StationConfig, name: str, n: int = 3) -> list[np.ndarray]:
    """Joint waypoints of an n x n poke grid over the top of object ``name``, for the
    station (or a Diagram that holds it) built from ``config``."""
    touches = scripted.poke_grid(object_mesh(config, name), config.object_position, n=n)
    return scripted.touch_waypoints(station, touches, np.asarray(config.q_start))


def record_scripted_exploration(
    config: StationConfig, html_path: str | Path, n: int = 3, dt: float = 0.05, progress: bool = True
) -> Path:
    """Runs the scripted poke grid over ``config.object`` with Meshcat recording and
    writes a standalone HTML replay (``Meshcat.StaticHtml()``, slimmed by
    ``replay_page.slim_replay``) to ``html_path``."""
    from tqdm import tqdm

    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    meshcat = start_meshcat()
    station = make_station(config, meshcat)
    context = station.CreateDefaultContext()
    reset_episode(station, context, config.object)
    waypoints = scripted_touch_waypoints(station, config, config.object, n=n)
    simulator = Simulator(station, context)
    visualizer = meshcat_visualizer(station)
    visualizer.StartRecording(False)
    simulator.Initialize()
    bar = tqdm(total=len(waypoints), desc=f"exploring {config.object}", unit="wp", disable=not progress)
    scripted.track(simulator, station, waypoints, dt, callback=lambda _c: bar.update())
    bar.close()
    visualizer.StopRecording()
    visualizer.PublishRecording()
    hide_parked_objects(meshcat, station, config.object)
    html_path.write_text(slim_replay(meshcat.StaticHtml()))
    return html_path


# ---- the systems diagram as a picture ------------------------------------------------


def graphviz_renderer() -> list[str] | None:
    """A command that turns Graphviz text into SVG (``dot`` from Debian's graphviz, or
    the ``graphviz-pure`` wheel's binary), or None when neither is installed."""
    import shutil
    import sys

    for name in ("dot", "graphviz-pure"):
        found = shutil.which(name) or shutil.which(name, path=str(Path(sys.executable).parent))
        if found:
            return [found, "-Tsvg"]
    return None


def diagram_graphviz(system, max_depth: int = 1, split_plant: bool = True) -> str:
    """The Graphviz text of a Drake system (``GetGraphvizString``); with ``split_plant``
    the MultibodyPlant's inputs and outputs are drawn as separate nodes (shorter)."""
    options = {"plant/split": "I/O"} if split_plant else {}
    return system.GetGraphvizString(max_depth=max_depth, options=options)


def diagram_svg(system, max_depth: int = 1, split_plant: bool = True) -> str | None:
    """The system's diagram as SVG text, or None if no Graphviz renderer is installed
    (then show ``diagram_graphviz(system)`` instead)."""
    import subprocess

    command = graphviz_renderer()
    if command is None:
        return None
    text = diagram_graphviz(system, max_depth, split_plant)
    result = subprocess.run(command, input=text.encode(), capture_output=True, timeout=60)
    if result.returncode != 0:
        raise RuntimeError(f"{command[0]} failed: {result.stderr.decode(errors='replace')[-2000:]}")
    return result.stdout.decode()


def frame_station(meshcat: Meshcat, config: StationConfig | None = None, distance: float = 1.0) -> None:
    """Points Meshcat's camera at the workspace (the object and the gripper above it)
    from the front right, ``distance`` m away."""
    config = config or StationConfig()
    target = np.asarray(config.object_position, float) + [0.0, 0.0, 0.08 + 0.06 * distance]
    direction = np.array([0.75, -0.95, 0.55])
    meshcat.SetCameraPose(target + distance * direction / np.linalg.norm(direction), target)


# ---- an exploration with the perception and belief layers ------------------------------


def record_layered_exploration(
    config: StationConfig,
    html_path: str | Path,
    n: int = 3,
    dt: float = 0.05,
    period: float = 0.25,
    shape_model="default",
    progress: bool = True,
    meshcat: Meshcat | None = None,
    camera_distance: float = 0.6,
) -> Path:
    """Runs the scripted n x n poke grid over ``config.object`` with the Meshcat layers
    (contact points by finger, voxel map by p_c, predicted shape and belief when the
    encoder is there), records it, and writes a standalone replay (``StaticHtml``) to
    ``html_path``: the layers change over time in the replay too."""
    from tqdm import tqdm

    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    meshcat = meshcat or start_meshcat()
    from drake_tactile.exploration import make_exploration

    loop = make_exploration(
        "robot", config, shape_model=shape_model, meshcat=meshcat, layers="all", record=True, period=period
    )
    diagram, station = loop.diagram, loop.exploration.station()
    context = diagram.CreateDefaultContext()
    reset_episode(diagram, context, config.object)
    waypoints = scripted_touch_waypoints(station, config, config.object, n=n)
    frame_station(meshcat, config, distance=camera_distance)
    simulator = Simulator(diagram, context)
    visualizer = meshcat_visualizer(station)
    visualizer.StartRecording(False)
    simulator.Initialize()
    bar = tqdm(total=len(waypoints), desc=f"exploring {config.object}", unit="wp", disable=not progress)
    scripted.track(simulator, diagram, waypoints, dt, callback=lambda _c: bar.update())
    bar.close()
    visualizer.StopRecording()
    visualizer.PublishRecording()
    hide_parked_objects(meshcat, station, config.object)
    html_path.write_text(slim_replay(meshcat.StaticHtml()))
    return html_path
