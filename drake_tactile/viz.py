"""Meshcat: live viewing of the station and standalone HTML replays."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import StationConfig
from drake_tactile.objects import MESH_SUFFIXES, check_object_name, load_object_mesh
from drake_tactile.station import TactileStation


def start_meshcat(port: int | None = None) -> Meshcat:
    """Drake's Meshcat server, bound to localhost only."""
    return Meshcat(MeshcatParams(host="localhost", port=port))


def station_config_for(object_arg: str, base: StationConfig | None = None, size: float | None = None,
                       scale: float | None = None) -> StationConfig:  # fmt: skip
    """A StationConfig whose start object is ``object_arg``: a library name, or a mesh
    path (OBJ, STL, PLY, OFF) that becomes the "user" object (fitted by size or scale)."""
    import dataclasses

    base = base or StationConfig()
    if Path(object_arg).suffix.lower() in MESH_SUFFIXES:
        if size is None and scale is None:
            size = 0.12  # fits between the fingertips and inside the default voxel grid
        cfg = dataclasses.replace(
            base, object="user", user_mesh=str(object_arg), user_mesh_size=size, user_mesh_scale=scale
        )
    else:
        check_object_name(object_arg)
        cfg = dataclasses.replace(base, object=object_arg)
    return cfg.validate()


def object_mesh(station: TactileStation, name: str):
    """The trimesh of object ``name`` in its frame O (library or user mesh)."""
    return station.user_mesh if name == "user" else load_object_mesh(name)


def scripted_touch_waypoints(station: TactileStation, name: str, n: int = 3) -> list[np.ndarray]:
    """Joint waypoints of an n x n poke grid over the top of object ``name``."""
    touches = scripted.poke_grid(object_mesh(station, name), station.config.object_position, n=n)
    return scripted.touch_waypoints(station, touches, np.asarray(station.config.q_start))


def record_scripted_exploration(
    config: StationConfig, html_path: str | Path, n: int = 3, dt: float = 0.05, progress: bool = True
) -> Path:
    """Runs the scripted poke grid over ``config.object`` with Meshcat recording and
    writes a standalone HTML replay (``Meshcat.StaticHtml()``) to ``html_path``."""
    from tqdm import tqdm

    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    meshcat = start_meshcat()
    station = TactileStation(config, meshcat)
    context = station.CreateDefaultContext()
    station.reset(context, config.object)
    waypoints = scripted_touch_waypoints(station, config.object, n=n)
    simulator = Simulator(station, context)
    station.visualizer.StartRecording(False)
    simulator.Initialize()
    bar = tqdm(total=len(waypoints), desc=f"exploring {config.object}", unit="wp", disable=not progress)
    scripted.track(simulator, station, waypoints, dt, callback=lambda _c: bar.update())
    bar.close()
    station.visualizer.StopRecording()
    station.visualizer.PublishRecording()
    html_path.write_text(meshcat.StaticHtml())
    return html_path
