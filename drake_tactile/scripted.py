"""Scripted motions: inverse kinematics for the fingertip pads, and touch trajectories.

These drive the station without a policy: for tests, benchmarks, notebooks and the
``view`` and ``demo --scripted`` replays. Each function takes the station's Diagram
(``make_station``) or any Diagram that holds it as subsystem "station" (the
perception station, the exploration diagrams). A motion is a list of joint waypoints; ``track``
feeds them to the commander's targets one control period at a time, so the PD
actuators follow a dense path instead of jumping.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from pydrake.multibody.inverse_kinematics import InverseKinematics
from pydrake.solvers import Solve
from pydrake.systems.framework import Diagram

from drake_tactile.config import ARM_JOINTS
from drake_tactile.station import (
    ARM_MODEL,
    GRIPPER_MODEL,
    PAD_NAMES,
    finger_bodies,
    pad_geometry,
    set_action,
    station_of,
)
from drake_tactile.systems.joint_delta_commander import ACTION_SIZE


class IKError(RuntimeError):
    """Inverse kinematics found no solution for a requested fingertip position."""


def solve_pad_ik(
    station: Diagram, side: str, p_W: np.ndarray, q_guess: np.ndarray, down_tol: float = 0.01
) -> np.ndarray:
    """Arm joint angles that put pad ``side``'s face centre at ``p_W`` with the hand
    pointing down (within ``down_tol`` rad), closest to ``q_guess``. Gripper closed."""
    if side not in PAD_NAMES:
        raise ValueError(f"pad side {side!r}; valid are {PAD_NAMES}")
    plant = station_of(station).GetSubsystemByName("plant")
    context = plant.CreateDefaultContext()
    ik = InverseKinematics(plant, context)
    finger = finger_bodies(station)[side].body_frame()
    p_W = np.asarray(p_W, dtype=float)
    p_FPadFace = np.array(pad_geometry().p_FFace)  # the point that touches
    ik.AddPositionConstraint(finger, p_FPadFace, plant.world_frame(), p_W - 1e-4, p_W + 1e-4)
    ik.AddAngleBetweenVectorsConstraint(
        plant.GetFrameByName("palm", plant.GetModelInstanceByName(GRIPPER_MODEL)),
        [0, 0, 1],
        plant.world_frame(),
        [0, 0, -1],
        0.0,
        down_tol,
    )
    q_full = plant.GetPositions(context).copy()
    arm_slice = _arm_position_slice(plant)
    q_full[arm_slice] = q_guess
    prog = ik.prog()
    W = np.zeros((len(q_full), len(q_full)))
    W[arm_slice, arm_slice] = np.eye(6)
    prog.AddQuadraticErrorCost(W, q_full, ik.q())
    # Fingers closed and objects where they are: fix every non-arm coordinate.
    others = np.setdiff1d(np.arange(len(q_full)), np.arange(len(q_full))[arm_slice])
    prog.AddBoundingBoxConstraint(q_full[others], q_full[others], ik.q()[others])
    prog.SetInitialGuess(ik.q(), q_full)
    result = Solve(prog)
    if not result.is_success():
        raise IKError(f"no IK solution puts the {side} pad at {p_W.round(4).tolist()} (m) with the hand down")
    return result.GetSolution(ik.q())[arm_slice]


def _arm_position_slice(plant) -> slice:
    arm = plant.GetModelInstanceByName(ARM_MODEL)
    starts = [plant.GetJointByName(n, arm).position_start() for n in (ARM_JOINTS[0], ARM_JOINTS[-1])]
    return slice(starts[0], starts[1] + 1)


def interpolate(q_from: np.ndarray, q_to: np.ndarray, max_step: float) -> list[np.ndarray]:
    """Joint waypoints from q_from (exclusive) to q_to (inclusive), no joint moving more
    than ``max_step`` rad between two waypoints."""
    q_from, q_to = np.asarray(q_from, float), np.asarray(q_to, float)
    n = max(1, int(np.ceil(np.max(np.abs(q_to - q_from)) / max_step)))
    return [q_from + (q_to - q_from) * (k / n) for k in range(1, n + 1)]


@dataclass
class Touch:
    """One poke: approach above a surface point, press into it, retreat."""

    side: str
    p_W_surface: np.ndarray
    approach: float = 0.03
    """Height (m) above the surface point from which the pad descends."""
    press: float = 0.004
    """How far (m) the pad's target goes below the surface (the PD actuators lag, and
    the contact stops the pad about 1 mm in)."""
    dwell: int = 10
    """Waypoints to hold while pressed."""


def surface_heights(mesh: trimesh.Trimesh, xy_O: np.ndarray) -> np.ndarray:
    """Top surface height (z in frame O) of ``mesh`` under each (x, y); NaN where a
    vertical ray misses the mesh."""
    xy_O = np.atleast_2d(xy_O)
    origins = np.column_stack([xy_O, np.full(len(xy_O), mesh.bounds[1, 2] + 1.0)])
    directions = np.tile([0.0, 0.0, -1.0], (len(xy_O), 1))
    locations, index_ray, _ = mesh.ray.intersects_location(origins, directions, multiple_hits=False)
    z = np.full(len(xy_O), np.nan)
    if len(index_ray):
        z[index_ray] = np.asarray(locations).reshape(-1, 3)[:, 2]
    return z


def poke_grid(mesh: trimesh.Trimesh, p_WO: np.ndarray, n: int = 3, margin: float = 0.015) -> list[Touch]:
    """About n x n touches spread over the top of ``mesh`` (placed at p_WO), alternating
    pads: a denser grid over the footprint is cast down onto the mesh, and n * n of the
    hits are taken evenly (footprints that are not rectangles lose their corners)."""
    if n < 1:
        raise ValueError(f"poke grid size n = {n!r} must be >= 1")
    lo, hi = mesh.bounds
    m = 2 * n + 1
    xs = np.linspace(lo[0] + margin, hi[0] - margin, m)
    ys = np.linspace(lo[1] + margin, hi[1] - margin, m)
    xy = np.array([(x, y) for x in xs for y in ys])
    z = surface_heights(mesh, xy)
    hit = np.flatnonzero(np.isfinite(z))
    chosen = hit[np.unique(np.linspace(0, len(hit) - 1, min(n * n, len(hit))).round().astype(int))] if len(hit) else []
    return [
        Touch(PAD_NAMES[k % 2], np.asarray(p_WO, dtype=float) + [xy[i, 0], xy[i, 1], z[i]])
        for k, i in enumerate(chosen)
    ]


def touch_waypoints(
    station: Diagram, touches: list[Touch], q_start: np.ndarray, max_step: float = 0.01
) -> list[np.ndarray]:
    """Dense joint waypoints that perform ``touches`` in order, starting at q_start."""
    path, q = [], np.asarray(q_start, float)
    for touch in touches:
        above = touch.p_W_surface + [0.0, 0.0, touch.approach]
        into = touch.p_W_surface - [0.0, 0.0, touch.press]
        q_above = solve_pad_ik(station, touch.side, above, q)
        q_into = solve_pad_ik(station, touch.side, into, q_above)
        path += interpolate(q, q_above, max_step)
        path += interpolate(q_above, q_into, max_step) + [q_into] * touch.dwell
        path += interpolate(q_into, q_above, max_step)
        q = q_above
    return path


def track(simulator, station: Diagram, waypoints: list[np.ndarray], dt: float, callback=None) -> None:
    """Sets the joint targets to each waypoint in turn and simulates ``dt`` seconds for
    each (the action input is held at zero so the commander keeps the targets).
    ``station`` is the simulated root Diagram. ``callback(context)`` is called after
    each waypoint."""
    context = simulator.get_mutable_context()
    set_action(station, context, np.zeros(ACTION_SIZE))
    commander = station_of(station).GetSubsystemByName("commander")
    commander_context = commander.GetMyMutableContextFromRoot(context)
    t0 = context.get_time()
    for k, q in enumerate(waypoints, start=1):
        commander.set_targets(commander_context, q)
        simulator.AdvanceTo(t0 + k * dt)  # not get_time() + dt, which drifts off the sample grid
        if callback is not None:
            callback(context)


def sweep_waypoints(
    station: Diagram,
    side: str,
    p_W_from: np.ndarray,
    p_W_to: np.ndarray,
    q_start: np.ndarray,
    press: float = 0.004,
    n_points: int = 20,
    max_step: float = 0.005,
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """A sweep of pad ``side`` along a surface line from p_W_from to p_W_to, pressed
    ``press`` m in. Returns (approach waypoints, in-contact sweep waypoints)."""
    p_from, p_to = np.asarray(p_W_from, float), np.asarray(p_W_to, float)
    approach = touch_waypoints(station, [Touch(side, p_from, press=press, dwell=10)], q_start)
    # Drop the retreat of the approach touch: the sweep starts pressed in.
    q = solve_pad_ik(station, side, p_from - [0, 0, press], np.asarray(q_start, float))
    n_keep = len(approach) - len(interpolate(q, solve_pad_ik(station, side, p_from + [0, 0, 0.03], q), max_step=0.01))
    approach = approach[:n_keep]
    sweep = []
    for s in np.linspace(0.0, 1.0, n_points)[1:]:
        goal = solve_pad_ik(station, side, (1 - s) * p_from + s * p_to - [0, 0, press], q)
        sweep += interpolate(q, goal, max_step)
        q = goal
    return approach, sweep
