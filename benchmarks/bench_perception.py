"""Speed of the tactile perception stack.

Measures, on one core:

* ``voxel_cost_ratio_64_16``: the wall time of one sensor sample of a standalone
  VoxelEntropyMap (a Drake periodic discrete update: reading the inputs, marking the
  cells under both pads, the entropy bookkeeping) on a 64^3 grid over that on a 16^3
  grid of the same extent (0.24 m), over the same sequence of pad poses and touches
  (three free samples to one touch); each sample's time is its best over interleaved
  repeats. Target <= 1.5.
* ``stack_overhead_ratio``: the wall time of a 120 s episode of the perception station
  (station + sensor + point cloud + voxel map at 20 Hz) over that of the bare
  station, the same scripted joint targets in both (poke touches on the box top,
  repeated to fill 120 s; contact-rich, the sensor's costly case), measured in this one
  run. The two episodes run in lockstep (alternating which simulates each 1 s action
  step first), so that both see the same load on a shared machine; the ratio is the
  median over ``--repeats`` such runs. Target <= 1.25. Also reported: the ratio of the
  best wall times and of the best CPU times.
* ``stack_overhead_ratio_random_actions``: the same for 120 gym-style action steps of
  1 s with random actions (mostly free space).

Usage: ``python benchmarks/bench_perception.py [--json] [--repeats N] [--episode S]``;
with ``--json`` the last line printed is one JSON object with all results.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import StationConfig
from drake_tactile.objects import load_object_mesh
from drake_tactile.perception import PerceptionConfig, make_perception_station, point_cloud_points, scalar
from drake_tactile.station import arm_positions, make_station, pad_geometry, reset_episode, set_action, station_of
from drake_tactile.systems.voxel_entropy_map import VoxelEntropyMap, VoxelGrid

SAMPLE_PERIOD = 0.05


def voxel_sample_times(cells_per_axis: int, poses, touches, points) -> np.ndarray:
    """Wall time (s) of each sample of a standalone map with ``cells_per_axis``^3
    cells over a 0.24 m cube, inputs set (untimed) before each sample."""
    grid = VoxelGrid([0.45, 0.0, 0.09], [0.24] * 3, 0.24 / cells_per_axis)
    vmap = VoxelEntropyMap(grid, SAMPLE_PERIOD, 20, pad_geometry().size)
    context = vmap.CreateDefaultContext()
    simulator = Simulator(vmap, context)
    simulator.Initialize()
    touch_port, p_port, X_port = (vmap.GetInputPort(n) for n in ("touch", "p_WC", "X_WP"))
    times = np.empty(len(poses))
    for i, (X, touch, p) in enumerate(zip(poses, touches, points)):
        touch_port.FixValue(context, touch)
        p_port.FixValue(context, p)
        X_port.FixValue(context, X)
        t0 = time.perf_counter()
        simulator.AdvanceTo((i + 1) * SAMPLE_PERIOD - 1e-9)  # exactly the sample at i dt
        times[i] = time.perf_counter() - t0
    assert int(vmap.GetOutputPort("observed_cells").Eval(context)[0]) > 0
    return times


def voxel_inputs(n: int, seed: int = 0):
    """Pad poses in the grid (hand roughly down, random yaw) and every fourth sample a
    touch of the left pad at its face."""
    rng = np.random.default_rng(seed)
    poses, touches, points = [], [], []
    for i in range(n):
        X = []
        for _ in range(2):
            rpy = RollPitchYaw(np.pi + rng.normal(0, 0.1), rng.normal(0, 0.1), rng.uniform(-np.pi, np.pi))
            X.append(RigidTransform(rpy, [0.45, 0.0, 0.09] + rng.uniform(-0.1, 0.1, 3)))
        poses.append(X)
        touch = np.array([1.0 if i % 4 == 3 else 0.0, 0.0])
        touches.append(touch)
        points.append(np.r_[X[0] @ [0, 0, 0.005], X[1] @ [0, 0, 0.005]])
    return poses, touches, points


def scripted_episode(station_config: StationConfig, episode: float):
    """Joint waypoints (one per 0.05 s) of poke touches on the box top, repeated to
    fill ``episode`` seconds."""
    station = make_station(station_config)
    context = station.CreateDefaultContext()
    reset_episode(station, context, "box")
    touches = scripted.poke_grid(load_object_mesh("box"), station_config.object_position, n=3)
    one = scripted.touch_waypoints(station, touches, arm_positions(station, context))
    n = int(round(episode / SAMPLE_PERIOD))
    waypoints = (one * (n // len(one) + 1))[:n]
    return waypoints


class Episode:
    """One system's episode, advanced one action period at a time: scripted joint
    targets (one waypoint per sample period) or one action per period."""

    def __init__(self, system, waypoints=None, actions=None):
        self.system = system
        self.context = system.CreateDefaultContext()
        reset_episode(system, self.context, "box")
        self.simulator = Simulator(system, self.context)
        self.simulator.Initialize()
        self.commander = station_of(system).GetSubsystemByName("commander")
        self.commander_context = self.commander.GetMyMutableContextFromRoot(self.context)
        set_action(system, self.context, np.zeros(7))
        self.waypoints, self.actions = waypoints, actions
        self.period = self.commander.action_period
        self.per_step = int(round(self.period / SAMPLE_PERIOD))
        self.wall = self.cpu = 0.0

    @property
    def steps(self) -> int:
        return len(self.actions) if self.actions is not None else len(self.waypoints) // self.per_step

    def step(self, k: int) -> None:
        """Simulates action step k (from (k - 1) T to k T), timed."""
        t0, c0 = time.perf_counter(), time.process_time()
        if self.actions is not None:
            set_action(self.system, self.context, self.actions[k - 1])
            self.simulator.AdvanceTo(k * self.period)
        else:
            for j in range((k - 1) * self.per_step, k * self.per_step):
                self.commander.set_targets(self.commander_context, self.waypoints[j])
                self.simulator.AdvanceTo((j + 1) * SAMPLE_PERIOD)
        self.wall += time.perf_counter() - t0
        self.cpu += time.process_time() - c0


def lockstep(bare, stack, **workload):
    """Runs the same episode on both systems in lockstep, alternating which goes first
    at each action step, so that both see the same machine load. Returns the two
    Episodes with their accumulated wall and CPU times."""
    a, b = Episode(bare, **workload), Episode(stack, **workload)
    for k in range(1, a.steps + 1):
        for episode in (a, b) if k % 2 else (b, a):
            episode.step(k)
    return a, b


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print a JSON object as the last line")
    parser.add_argument("--repeats", type=int, default=2, help="runs of each episode (best is kept)")
    parser.add_argument("--episode", type=float, default=120.0, help="episode length (s)")
    parser.add_argument("--voxel-samples", type=int, default=400, help="samples per grid size")
    args = parser.parse_args(argv)
    if args.repeats < 1 or args.episode <= 0 or args.voxel_samples < 4:
        parser.error("--repeats >= 1, --episode > 0 and --voxel-samples >= 4 are required")

    results: dict = {
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "load_average_start": [round(v, 2) for v in os.getloadavg()],
        "episode_s": args.episode,
        "repeats": args.repeats,
    }

    # ---- voxel sample cost vs grid size ---------------------------------------------
    # Interleaved repeats; each sample's time is its best over the repeats (robust to
    # preemption on a shared machine), and a grid's cost is the mean over samples.
    inputs = voxel_inputs(args.voxel_samples)
    voxel_sample_times(16, *[x[:20] for x in inputs])  # warm up numpy and pydrake
    sizes = (16, 32, 64)
    best = {n: np.full(args.voxel_samples, np.inf) for n in sizes}
    for _ in range(max(args.repeats, 3)):
        for n in sizes:
            best[n] = np.minimum(best[n], voxel_sample_times(n, *inputs))
    for n in sizes:
        results[f"voxel_sample_us_{n}"] = round(float(best[n].mean()) * 1e6, 1)
        print(f"voxel map {n}^3: {best[n].mean() * 1e6:.1f} us per sample", flush=True)
    results["voxel_cost_ratio_64_16"] = round(float(best[64].mean() / best[16].mean()), 3)

    # ---- stack overhead over the bare station ---------------------------------------
    station_config = StationConfig()
    waypoints = scripted_episode(station_config, args.episode)
    bare = make_station(station_config)
    stack = make_perception_station(station_config, PerceptionConfig())

    def compare(label, **workload):
        """Best-of-repeats lockstep runs: (bare wall, stack wall, CPU ratio, stack context)."""
        walls, cpus, context = {"bare": [], "stack": []}, {"bare": [], "stack": []}, None
        for _ in range(args.repeats):
            a, b = lockstep(bare, stack, **workload)
            walls["bare"].append(a.wall)
            walls["stack"].append(b.wall)
            cpus["bare"].append(a.cpu)
            cpus["stack"].append(b.cpu)
            context = b.context
            print(
                f"{label}: bare {a.wall:.2f} s, with perception {b.wall:.2f} s (wall), ratio {b.wall / a.wall:.3f}",
                flush=True,
            )
        ratios = np.array(walls["stack"]) / np.array(walls["bare"])
        return (
            min(walls["bare"]),
            min(walls["stack"]),
            float(np.median(ratios)),
            min(cpus["stack"]) / min(cpus["bare"]),
            context,
        )

    bare_wall, stack_wall, median_ratio, cpu_ratio, context = compare("scripted episode", waypoints=waypoints)
    results["bare_episode_wall_s"] = round(bare_wall, 3)
    results["stack_episode_wall_s"] = round(stack_wall, 3)
    results["stack_overhead_ratio"] = round(median_ratio, 3)
    results["stack_overhead_ratio_best_walls"] = round(stack_wall / bare_wall, 3)
    results["stack_overhead_ratio_cpu"] = round(cpu_ratio, 3)
    results["episode_samples"] = samples = int(round(args.episode / SAMPLE_PERIOD))
    results["stack_overhead_us_per_sample"] = round((stack_wall - bare_wall) / samples * 1e6, 1)
    results["episode_points"] = int(scalar(stack, context, "num_points"))
    points = point_cloud_points(stack, context) - np.asarray(station_config.object_position)
    _, distance, _ = load_object_mesh("box").nearest.on_surface(points)
    results["episode_points_max_distance_to_box_mm"] = round(float(distance.max()) * 1e3, 2)
    results["episode_explored_cells"] = int(scalar(stack, context, "explored_cells"))
    results["episode_observed_cells"] = int(scalar(stack, context, "observed_cells"))
    results["episode_cumulative_gain"] = round(scalar(stack, context, "cumulative_gain"), 3)

    rng = np.random.default_rng(1)
    actions = rng.uniform(-1, 1, (int(round(args.episode / station_config.action_period)), 7))
    bare_wall, stack_wall, median_ratio, cpu_ratio, context = compare("random-action episode", actions=actions)
    results["stack_overhead_ratio_random_actions"] = round(median_ratio, 3)
    results["stack_overhead_ratio_random_actions_cpu"] = round(cpu_ratio, 3)
    results["random_actions_cumulative_gain"] = round(scalar(stack, context, "cumulative_gain"), 3)
    results["load_average_end"] = [round(v, 2) for v in os.getloadavg()]
    results["targets"] = {"voxel_cost_ratio_64_16": 1.5, "stack_overhead_ratio": 1.25}

    if args.json:
        print(json.dumps(results))
    else:
        for key, value in results.items():
            print(f"{key}: {value}")
    return results


if __name__ == "__main__":
    main(sys.argv[1:])
