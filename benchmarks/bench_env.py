"""Speed of the gym env step, split by component, and of SAC's gradient step.

Usage: python benchmarks/bench_env.py [--json] [--steps 120] [--baseline configs/station/main_56b974d.yaml]
       [--old-tree DIR] [--repeats 3] [--policies] [--subproc] [--sac]
With --json the last line printed is one JSON object.

What is measured (CPU time of the calling thread, ``time.thread_time``; torch runs with
one thread, so the whole step is on this thread):

* One 120-step episode of random actions (uniform in [-1, 1], seed 0) on the training
  objects (object drawn by the env's seed 0), for the DR observation ("robot", no
  belief, as DR trains) and the SDP observation ("shape": the encoder runs every step).
* ``env_ms``: CPU ms per ``env.step``.
* ``plant_ms``: the bare station (``make_station``: MultibodyPlant + SceneGraph + SAP +
  the joint commander) stepped in lockstep with the env on the same actions and the same object.
  Perception never feeds back into the physics, so it follows the same trajectory (the
  final arm positions are compared: ``plant_trajectory_max_diff``), and its CPU time is
  the env's plant cost.
* ``perception_ms`` and ``encoder_ms``: the LeafSystem callbacks themselves, timed by
  wrapping them before the diagram is built: the sensor's reading (which evaluates the
  contact results and the pad poses), the cloud's and the voxel map's samples, and
  ShapeBelief's encoding; ``sensor_readings_per_sample`` counts the sensor's readings.
  (A cache entry the plant and the sensor share, such as the pad poses, is charged to
  whichever evaluates it first in the env, and to the plant in the bare station, so
  perception is an upper bound and framework a lower bound.) Nested
  calls are counted once (exclusive time).
* ``framework_ms``: the rest of ``env.step``: DrakeGymEnv and Simulator overhead, event
  dispatch, the observation assembler, the reward, info.
* Steps are "in contact" when any 20 Hz sample of the step had a pad in contact, else
  "free"; ``steps_per_s_free`` / ``steps_per_s_contact`` are 1000 / mean env_ms of each.
* ``learner_ms``: one SB3 SAC gradient step (``SAC.train(gradient_steps=1)``, batch
  256, [256, 256], on a replay buffer of random transitions of the DR and SDP sizes),
  measured apart from the env (the training loop adds it to every env step).
* ``--baseline FILE``: the same DR episode with that StationConfig (today's: the
  configuration of main at 56b974d), stepped in lockstep with the default; the ratio
  of the CPU times is ``speedup_vs_baseline_config`` (same code, different config).
* ``--old-tree DIR``: a checkout of an older commit (``git worktree add DIR 56b974d``);
  this script runs the DR episode in a subprocess with that tree's ``drake_tactile``
  and in one with this tree's, alternating, ``--repeats`` times; the ratio of the CPU
  times is ``speedup_vs_old_tree`` (code and config together).
* ``--policies``: one episode each of the committed SDP and DR policies (mean actions)
  on the cone, split as above: why SDP's evaluation episodes take longer than DR's.
* ``--subproc``: env steps/s (total) of two SubprocVecEnv workers ("shape" observation);
  ``--sac``: steps/s of ``SAC.learn`` on one env (env step + one gradient step).
* ``cloud_cost``: the encoder and one cloud sample (two touching pads) at 100 and 1000
  points in the cloud: what growing clouds cost per step.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
BASELINE = ROOT / "configs" / "station" / "main_56b974d.yaml"


class Timer:
    """Exclusive CPU time per component of wrapped callbacks (nested calls counted once)."""

    def __init__(self):
        self.total = {}
        self._stack = []
        self.contact = False  # set when a sensor reading had a pad in contact
        self.readings = 0

    def wrap(self, fn, component: str):
        timer = self

        def wrapped(*args, **kwargs):
            start = time.thread_time()
            timer._stack.append(0.0)
            try:
                return fn(*args, **kwargs)
            finally:
                child = timer._stack.pop()
                elapsed = time.thread_time() - start
                timer.total[component] = timer.total.get(component, 0.0) + elapsed - child
                if timer._stack:
                    timer._stack[-1] += elapsed

        return wrapped

    def reset(self):
        self.total = {}
        self.contact = False
        self.readings = 0  # sensor readings (each evaluates contact results and pad poses once)


TIMER = Timer()


def instrument() -> None:
    """Wraps the perception and encoder callbacks (before any diagram is built)."""
    import drake_tactile.systems.contact_point_cloud as cloud
    import drake_tactile.systems.fingertip_tactile_sensor as sensor
    import drake_tactile.systems.shape_belief as belief
    import drake_tactile.systems.voxel_entropy_map as voxels

    calc = sensor.FingertipTactileSensor._calc_reading

    def calc_and_flag(self, context, value):
        TIMER.readings += 1
        calc(self, context, value)
        if value.get_value().in_contact.any():
            TIMER.contact = True

    sensor.FingertipTactileSensor._calc_reading = TIMER.wrap(calc_and_flag, "perception.sensor")
    cloud.ContactPointCloud._sample = TIMER.wrap(cloud.ContactPointCloud._sample, "perception.cloud")
    voxels.VoxelEntropyMap._sample = TIMER.wrap(voxels.VoxelEntropyMap._sample, "perception.voxel_map")
    belief.ShapeBelief._encode = TIMER.wrap(belief.ShapeBelief._encode, "encoder")


def _station_config(path=None):
    from drake_tactile.config import StationConfig, load_config

    return load_config(path) if path else StationConfig()


def _bare_station(env):
    """A bare station with the env's config, on the env's current object."""
    from pydrake.systems.analysis import Simulator

    from drake_tactile.station import make_station, reset_episode

    station = make_station(env.station_config)
    simulator = Simulator(station)
    context = simulator.get_mutable_context()
    reset_episode(station, context, env.current_object)
    simulator.Initialize()
    return station, simulator, context


def split_episode(
    observation: str, steps: int, act=None, object_name: str | None = None, config=None, seed: int = 0
) -> dict:
    """One episode split by component (see the module docstring). ``act(obs)``: the
    policy (None: random actions seeded with ``seed``)."""
    from drake_tactile.objects import TRAINING_OBJECTS
    from drake_tactile.rl.env import TactileExploreEnv
    from drake_tactile.station import arm_positions, set_action

    objects = [object_name] if object_name else list(TRAINING_OBJECTS)
    env = TactileExploreEnv(
        objects=objects,
        observation=observation,
        with_belief=False,
        episode_steps=steps,
        station_config=_station_config(config),
    )
    observation_vec, _ = env.reset(seed=seed)
    station, simulator, context = _bare_station(env)
    rng = np.random.default_rng(seed)
    env_t, plant_t, contact_flags, readings = [], [], [], 0
    parts = {"perception.sensor": 0.0, "perception.cloud": 0.0, "perception.voxel_map": 0.0, "encoder": 0.0}
    for k in range(steps):
        a = rng.uniform(-1, 1, 7) if act is None else act(observation_vec)
        TIMER.reset()
        start = time.thread_time()
        observation_vec, *_ = env.step(a)
        env_t.append(time.thread_time() - start)
        for name in parts:
            parts[name] += TIMER.total.get(name, 0.0)
        contact_flags.append(TIMER.contact)
        readings += TIMER.readings
        set_action(station, context, a)
        start = time.thread_time()
        simulator.AdvanceTo((k + 1) * env.station_config.action_period)
        plant_t.append(time.thread_time() - start)
    q_env = arm_positions(env.exploration, env.simulator.get_context())
    diff = float(np.abs(arm_positions(station, context) - q_env).max())
    info = env._info(False)
    env.close()
    env_t, plant_t, contact_flags = np.array(env_t), np.array(plant_t), np.array(contact_flags)
    n = len(env_t)
    perception = sum(v for name, v in parts.items() if name.startswith("perception."))

    def ms(x):
        return round(1e3 * float(x), 3)

    out = {
        "object": env.current_object,
        "env_ms": ms(env_t.mean()),
        "plant_ms": ms(plant_t.mean()),
        "perception_ms": ms(perception / n),
        **{f"{name.split('.')[1]}_ms": ms(parts[name] / n) for name in parts if name.startswith("perception.")},
        "encoder_ms": ms(parts["encoder"] / n),
        "framework_ms": ms((env_t.sum() - plant_t.sum() - perception - parts["encoder"]) / n),
        "steps_per_s": round(n / env_t.sum(), 2),
        "contact_steps": int(contact_flags.sum()),
        "contact_points": int(info["contact_points"]),
        "plant_trajectory_max_diff": diff,
        "sensor_readings_per_sample": round(
            readings / (n * round(env.station_config.action_period * env.perception_config.sample_rate)),
            3,
        ),
    }
    for label, mask in (("free", ~contact_flags), ("contact", contact_flags)):
        if mask.any():
            out[f"steps_per_s_{label}"] = round(1.0 / float(env_t[mask].mean()), 2)
            out[f"plant_ms_{label}"] = ms(plant_t[mask].mean())
    return out


def lockstep_ratio(steps: int, baseline: Path, seed: int = 0) -> dict:
    """DR episodes with the default and the ``baseline`` StationConfig, stepped in
    lockstep on the same actions: env steps/s of each and the ratio."""
    from drake_tactile.objects import TRAINING_OBJECTS
    from drake_tactile.rl.env import TactileExploreEnv

    envs = {
        "default": TactileExploreEnv(
            objects=list(TRAINING_OBJECTS), observation="robot", with_belief=False, episode_steps=steps
        ),
        "baseline": TactileExploreEnv(
            objects=list(TRAINING_OBJECTS),
            observation="robot",
            with_belief=False,
            episode_steps=steps,
            station_config=_station_config(baseline),
        ),
    }
    for env in envs.values():
        env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    cpu = dict.fromkeys(envs, 0.0)
    for k in range(steps):
        a = rng.uniform(-1, 1, 7)
        for name in list(envs) if k % 2 == 0 else list(envs)[::-1]:
            start = time.thread_time()
            envs[name].step(a)
            cpu[name] += time.thread_time() - start
    points = {name: int(env._info(False)["contact_points"]) for name, env in envs.items()}
    return {
        "baseline_config": str(baseline.relative_to(ROOT) if baseline.is_relative_to(ROOT) else baseline),
        "steps_per_s_default": round(steps / cpu["default"], 2),
        "steps_per_s_baseline": round(steps / cpu["baseline"], 2),
        "speedup_vs_baseline_config": round(cpu["baseline"] / cpu["default"], 3),
        "contact_points_default": points["default"],
        "contact_points_baseline": points["baseline"],
    }


def episode_cpu(steps: int, config: str | None, seed: int = 0) -> float:
    """CPU seconds of one DR random-action episode (the subprocess side of --old-tree)."""
    from drake_tactile.objects import TRAINING_OBJECTS
    from drake_tactile.rl.env import TactileExploreEnv

    kwargs = {"station_config": _station_config(config)} if config else {}
    env = TactileExploreEnv(
        objects=list(TRAINING_OBJECTS), observation="robot", with_belief=False, episode_steps=steps, **kwargs
    )
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    actions = rng.uniform(-1, 1, (steps, 7))
    start = time.thread_time()
    for a in actions:
        env.step(a)
    return time.thread_time() - start


def old_tree_ratio(steps: int, old_tree: Path, repeats: int) -> dict:
    """Alternating subprocess episodes with the old tree's and this tree's code."""
    cpu = {"old": [], "new": []}
    for r in range(repeats):
        for name in ("old", "new") if r % 2 == 0 else ("new", "old"):
            tree = old_tree if name == "old" else ROOT
            env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
            out = subprocess.run(
                [sys.executable, __file__, "--episode-cpu", "--steps", str(steps)],
                cwd=tree,
                env=env,
                capture_output=True,
                text=True,
                check=True,
            )
            line = json.loads(out.stdout.strip().splitlines()[-1])
            if not Path(line["module"]).resolve().is_relative_to(tree.resolve()):
                raise RuntimeError(f"the {name} episode imported {line['module']}, not the code under {tree}")
            cpu[name].append(line["cpu_s"])
    old, new = float(np.median(cpu["old"])), float(np.median(cpu["new"]))
    return {
        "old_tree": str(old_tree),
        "steps_per_s_old_tree": round(steps / old, 2),
        "steps_per_s_new_tree": round(steps / new, 2),
        "speedup_vs_old_tree": round(old / new, 3),
        "old_tree_cpu_s": [round(v, 3) for v in cpu["old"]],
        "new_tree_cpu_s": [round(v, 3) for v in cpu["new"]],
    }


def learner_ms(observation_size: int, repeats: int = 50) -> float:
    """CPU ms of one SB3 SAC gradient step (batch 256, [256, 256]) on random transitions."""
    import gymnasium as gym
    from stable_baselines3 import SAC
    from stable_baselines3.common.logger import configure

    class Spaces(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (observation_size,), np.float64)
        action_space = gym.spaces.Box(-1.0, 1.0, (7,), np.float32)

    model = SAC(
        "MlpPolicy",
        Spaces(),
        batch_size=256,
        policy_kwargs={"net_arch": [256, 256]},
        seed=0,
        device="cpu",
        learning_starts=0,
    )
    model.set_logger(configure(folder=None, format_strings=[]))
    rng = np.random.default_rng(0)
    for _ in range(1000):
        model.replay_buffer.add(
            rng.normal(size=(1, observation_size)),
            rng.normal(size=(1, observation_size)),
            rng.uniform(-1, 1, (1, 7)),
            rng.normal(size=1),
            np.zeros(1),
            [{}],
        )
    model.train(gradient_steps=5, batch_size=256)
    start = time.thread_time()
    model.train(gradient_steps=repeats, batch_size=256)
    return round(1e3 * (time.thread_time() - start) / repeats, 3)


def cloud_cost() -> dict:
    """Encoder and cloud-sample cost at 100 and 1000 cloud points (ms)."""
    import trimesh
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_tactile.exploration import load_shape_model
    from drake_tactile.objects import load_object_mesh
    from drake_tactile.systems.contact_point_cloud import ContactPointCloud

    model = load_shape_model()
    surface = trimesh.sample.sample_surface(load_object_mesh("box"), 1200, seed=0)[0]
    out = {}
    for n in (100, 1000):
        pts = np.asarray(surface[:n])
        model.encode(pts)
        start = time.thread_time()
        for _ in range(20):
            model.encode(pts)
        out[f"encoder_ms_{n}"] = round(1e3 * (time.thread_time() - start) / 20, 3)
        # One cloud sample with both pads touching (both merge), against a cloud of n points.
        builder = DiagramBuilder()
        cloud = builder.AddSystem(ContactPointCloud(0.05, 4096, 0.002, 2))
        touch = builder.AddSystem(ConstantVectorSource([1.0, 1.0]))
        p = builder.AddSystem(ConstantVectorSource(np.r_[pts[0], pts[1]] + 1e-4))
        builder.Connect(touch.get_output_port(), cloud.GetInputPort("touch"))
        builder.Connect(p.get_output_port(), cloud.GetInputPort("p_WC"))
        diagram = builder.Build()
        context = diagram.CreateDefaultContext()
        mine = cloud.GetMyMutableContextFromRoot(context)
        storage = mine.get_abstract_parameter(0).get_value()
        storage.points[:n] = pts
        storage.count = n
        state = mine.get_discrete_state().Clone()
        reps = 200
        start = time.thread_time()
        for _ in range(reps):
            storage.samples = 0
            mine.get_mutable_discrete_state(0).set_value([0, n, 0, 0])
            cloud._sample(mine, state)
        out[f"cloud_sample_ms_{n}"] = round(1e3 * (time.thread_time() - start) / reps, 4)
    return out


def bench_subproc(steps: int) -> float:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    from drake_tactile.rl.env import make_env

    venv = SubprocVecEnv([functools.partial(make_env, torch_threads=1, observation="shape")] * 2, start_method="spawn")
    venv.reset()
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for _ in range(steps // 2):
        venv.step(rng.uniform(-1, 1, (2, 7)))
    rate = 2 * (steps // 2) / (time.perf_counter() - start)
    venv.close()
    return rate


def bench_sac(steps: int) -> float:
    import torch
    from stable_baselines3 import SAC

    from drake_tactile.rl.env import TactileExploreEnv

    torch.set_num_threads(1)
    env = TactileExploreEnv(observation="shape")
    model = SAC(
        "MlpPolicy",
        env,
        learning_starts=256,
        batch_size=256,
        policy_kwargs={"net_arch": [256, 256]},
        seed=0,
        device="cpu",
    )
    model.learn(300)  # fill past learning_starts
    start = time.perf_counter()
    model.learn(steps, reset_num_timesteps=False)
    rate = steps / (time.perf_counter() - start)
    env.close()
    return rate


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--steps", type=int, default=120, help="steps per episode")
    parser.add_argument("--baseline", default=str(BASELINE), help="StationConfig YAML of the baseline ('' for none)")
    parser.add_argument("--old-tree", default=None, help="checkout of an older commit to compare against")
    parser.add_argument("--repeats", type=int, default=3, help="episodes per side for --old-tree")
    parser.add_argument("--policies", action="store_true", help="also split committed SDP and DR policy episodes")
    parser.add_argument("--subproc", action="store_true", help="also env steps/s of two SubprocVecEnv workers")
    parser.add_argument("--sac", action="store_true", help="also SAC.learn steps/s on one env (env + gradient step)")
    parser.add_argument("--episode-cpu", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.steps < 1:
        parser.error(f"--steps {args.steps}: must be >= 1")
    import torch

    torch.set_num_threads(1)
    if args.episode_cpu:  # the subprocess side of --old-tree
        import drake_tactile

        print(json.dumps({"cpu_s": episode_cpu(args.steps, None), "module": drake_tactile.__file__}))
        return
    instrument()
    result = {"steps": args.steps}
    for variant, observation in (("dr", "robot"), ("sdp", "shape")):
        result[variant] = split_episode(observation, args.steps)
    result["dr"]["learner_ms"] = learner_ms(40)
    from drake_tactile.exploration import load_shape_model

    result["sdp"]["learner_ms"] = learner_ms(40 + 2 * load_shape_model().latent_dim)
    if args.baseline:
        result["baseline"] = lockstep_ratio(args.steps, Path(args.baseline).resolve())
    if args.old_tree:
        result["old_tree"] = old_tree_ratio(args.steps, Path(args.old_tree).resolve(), args.repeats)
    result["cloud_cost"] = cloud_cost()
    if args.policies:
        from drake_tactile.rl.policy_io import load_policy

        for name, observation in (("sdp", "shape"), ("dr", "robot")):
            act = load_policy(ROOT / "models" / "policies" / name)
            result[f"policy_{name}_cone"] = split_episode(observation, args.steps, act=act, object_name="cone")
    if args.subproc:
        result["env_steps_per_second_subproc2"] = round(bench_subproc(2 * args.steps), 2)
    if args.sac:
        result["sac_steps_per_second"] = round(bench_sac(args.steps), 2)
    result["machine"] = (
        f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"load average {os.getloadavg()[0]:.1f}"
    )
    if args.json:
        print(json.dumps(result))
    else:
        print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
