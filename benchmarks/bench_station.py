"""Real-time factor of the station (simulated seconds per wall second, one core).

  rtf_free:    a 120 s episode of uniformly random actions (1 s action steps).
  rtf_contact: a fingertip pad pressed onto the box's top face and swept across it.
  reset_ms_*:  wall time of one ``reset_episode`` (median of many, one station holding the
               8 library objects and the mesh slot): ``library`` switches between the parked
               library objects (the Table III path); ``slot_library`` puts the same 8 meshes
               into the mesh slot; ``slot_corpus`` puts corpus test shapes there, converting
               each trimesh at every reset; ``slot_corpus_cached`` reuses the converted shape
               (as the env does); ``default_context`` is SetDefaultContext alone, which
               every reset does. ``build_s`` is one station build: what a rebuild per shape
               would cost instead.

Usage: python benchmarks/bench_station.py [--json] [--resets-only]
With --json the last line printed is one JSON object.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time

import numpy as np
from pydrake.systems.analysis import Simulator

from drake_tactile import scripted
from drake_tactile.config import StationConfig
from drake_tactile.station import arm_positions, make_station, pad_geometry_ids, reset_episode, set_action

CONFIG = StationConfig()
"""The benchmarked station's config (the defaults)."""


def pad_in_contact(station, context) -> bool:
    ids = set(pad_geometry_ids(station).values())
    results = station.GetOutputPort("contact_results").Eval(context)
    for i in range(results.num_hydroelastic_contacts()):
        s = results.hydroelastic_contact_info(i).contact_surface()
        if s.id_M() in ids or s.id_N() in ids:
            return True
    return False


def bench_free(station, seconds: float = 120.0, seed: int = 0) -> float:
    context = station.CreateDefaultContext()
    reset_episode(station, context, "box")
    simulator = Simulator(station, context)
    simulator.Initialize()
    rng = np.random.default_rng(seed)
    start = time.perf_counter()
    while context.get_time() < seconds - 1e-9:
        set_action(station, context, rng.uniform(-1, 1, 7))
        simulator.AdvanceTo(context.get_time() + CONFIG.action_period)
    return seconds / (time.perf_counter() - start)


def bench_contact(station, object_name: str = "box") -> tuple[float, float, float]:
    """Returns (rtf, simulated seconds, fraction of sweep samples with a pad contact)."""
    context = station.CreateDefaultContext()
    reset_episode(station, context, object_name)
    simulator = Simulator(station, context)
    simulator.Initialize()
    top = 0.10  # the box's top face
    x0 = np.asarray(CONFIG.object_position)
    approach, sweep = scripted.sweep_waypoints(
        station, "left", x0 + [-0.04, 0.0, top], x0 + [0.04, 0.0, top], arm_positions(station, context)
    )
    sweep = (sweep + sweep[::-1]) * 2  # there and back, twice: about 10 s in contact
    dt = 0.05
    scripted.track(simulator, station, approach, dt)
    touching = []
    start = time.perf_counter()
    scripted.track(simulator, station, sweep, dt, lambda c: touching.append(pad_in_contact(station, c)))
    wall = time.perf_counter() - start
    sim_seconds = len(sweep) * dt
    return sim_seconds / wall, sim_seconds, float(np.mean(touching))


def bench_resets(n_corpus: int = 20, repeats: int = 7) -> dict:
    """Median ms per reset for each way of changing the object (see the module docstring).
    The variants take turns within each repeat, so that the machine's load falls on all alike."""
    from drake_tactile.objects import LIBRARY_OBJECTS, load_object_mesh
    from drake_tactile.shapes import load_objects_spec
    from drake_tactile.station import mesh_shape

    start = time.perf_counter()
    station = make_station(StationConfig(mesh_slot=True))
    build_s = time.perf_counter() - start
    context = station.CreateDefaultContext()
    corpus = load_objects_spec(f"corpus:test:{n_corpus}")
    variants = {
        "library": (lambda obj: reset_episode(station, context, obj), list(LIBRARY_OBJECTS)),
        "slot_library": (
            lambda obj: reset_episode(station, context, obj),
            [load_object_mesh(n) for n in LIBRARY_OBJECTS],
        ),
        "slot_corpus": (lambda obj: reset_episode(station, context, obj), corpus),
        "slot_corpus_cached": (
            lambda obj: reset_episode(station, context, obj),
            [mesh_shape(s.mesh, s.name) for s in corpus],
        ),
        "default_context": (lambda _: station.SetDefaultContext(context), [None] * 8),
    }
    times: dict[str, list[float]] = {k: [] for k in variants}
    for _ in range(repeats):
        for key, (fn, items) in variants.items():
            reset_episode(station, context, "box")  # every variant starts from the same state
            for item in items:
                start = time.perf_counter()
                fn(item)
                times[key].append(time.perf_counter() - start)
    result = {f"reset_ms_{k}": round(1e3 * float(np.median(v)), 2) for k, v in times.items()}
    result["slot_corpus_cached_over_library"] = round(
        result["reset_ms_slot_corpus_cached"] / result["reset_ms_library"], 2
    )
    result["corpus_faces_median"] = int(np.median([len(s.mesh.faces) for s in corpus]))
    result["build_s"] = round(build_s, 2)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--resets-only", action="store_true", help="only the reset timings (seconds, not minutes)")
    args = parser.parse_args()
    result = {}
    if not args.resets_only:
        station = make_station(CONFIG)
        rtf_free = bench_free(station)
        rtf_contact, contact_seconds, contact_fraction = bench_contact(station)
        result = {
            "rtf_free": round(rtf_free, 1),
            "rtf_contact": round(rtf_contact, 1),
            "contact_sweep_sim_seconds": round(contact_seconds, 2),
            "contact_fraction": round(contact_fraction, 3),
            "time_step": CONFIG.plant.time_step,
        }
    result.update(bench_resets())
    result["machine"] = (
        f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, {platform.python_version()}"
    )
    if args.json:
        print(json.dumps(result))
    else:
        for k, v in result.items():
            print(f"{k:>28}: {v}")


if __name__ == "__main__":
    main()
