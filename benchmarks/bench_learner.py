"""The learner's cost and what two envs and CrossQ buy per training step.

Usage: python benchmarks/bench_learner.py [--json] [--out FILE] [--parts gradient,training,probe]
       [--gradient-steps 60] [--repeats 5] [--learning-starts 500] [--train-steps 1000] [--probe-steps 3000]
With --json the last line printed is one JSON object (``--out`` also writes it to FILE).

Parts (each can be left out with ``--parts``):

* ``gradient``: CPU ms (``time.thread_time``, torch on one thread) per gradient step
  (``model.train``) on a replay buffer of random transitions of the DR observation's
  size, for SB3 SAC (batch 256, [256, 256]), sb3-contrib CrossQ with its defaults
  (batch 256, actor [256, 256], critics [1024, 1024], actor updated every 3rd step) and
  CrossQ with [256, 256] critics; the three alternate ``--repeats`` times in blocks of
  ``--gradient-steps`` steps, and the medians are reported.
* ``training``: wall seconds per 1,000 training steps (env steps after
  ``learning_starts``) of ``train_policy`` on DR (the five training objects, 120-step
  episodes), each configuration first run to ``learning_starts`` random steps, then
  resumed for ``--train-steps`` steps; the wall of that second session (from the run's
  timing.json) is the measure, and env steps/s is its inverse; ``cpu_s`` adds the CPU
  time of this process and of the (finished) SubprocVecEnv workers. The configurations
  take turns, ``--rounds`` times, in one invocation (medians over rounds): SAC on 1 env, SAC on 2 envs (SubprocVecEnv)
  with 1 gradient step per vec-env step (SB3 counts ``gradient_steps`` per step of the
  vec env, so that is 0.5 updates per transition) and with 2 (1 update per transition,
  as on 1 env), SAC on 1 env with 2 gradient steps per env step (update-to-data 2),
  CrossQ on 1 env as ``TrainConfig(algo="crossq")`` builds it ([256, 256] critics, the
  run's learning rate 3e-4) and with sb3-contrib's default [1024, 1024] critics.
* ``probe``: a sample-efficiency probe, not the issue's time-to-policy benchmark: SAC
  and CrossQ (``TrainConfig(algo="crossq")``, [256, 256] critics) each train ``--probe-steps`` env steps on DR (learning_starts 1000, seed 0)
  and report the mean contact points of their last 5 episodes (and of all episodes
  after learning_starts). A few thousand steps say little about where either ends up
  (the committed DR trained 230,000 steps).
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _dr_observation_size() -> int:
    from drake_tactile.rl.env import make_env
    from drake_tactile.rl.train import TrainConfig

    env = make_env(torch_threads=1, **TrainConfig(variant="dr").env_kwargs())
    size = int(env.observation_space.shape[0])
    env.close()
    return size


def _gradient_model(algo: str, observation_size: int, critic: "list[int] | None"):
    """A model of ``algo`` with a replay buffer of 2,000 random transitions."""
    import gymnasium as gym
    from stable_baselines3.common.logger import configure

    class Spaces(gym.Env):
        observation_space = gym.spaces.Box(-np.inf, np.inf, (observation_size,), np.float64)
        action_space = gym.spaces.Box(-1.0, 1.0, (7,), np.float32)

    if algo == "sac":
        from stable_baselines3 import SAC

        model = SAC(
            "MlpPolicy",
            Spaces(),
            batch_size=256,
            policy_kwargs={"net_arch": [256, 256]},
            seed=0,
            device="cpu",
            learning_starts=0,
        )
    else:
        from sb3_contrib import CrossQ

        kwargs = {} if critic is None else {"policy_kwargs": {"net_arch": {"pi": [256, 256], "qf": critic}}}
        model = CrossQ("MlpPolicy", Spaces(), batch_size=256, seed=0, device="cpu", learning_starts=0, **kwargs)
    model.set_logger(configure(folder=None, format_strings=[]))
    rng = np.random.default_rng(0)
    for _ in range(2000):
        model.replay_buffer.add(
            rng.normal(size=(1, observation_size)),
            rng.normal(size=(1, observation_size)),
            rng.uniform(-1, 1, (1, 7)),
            rng.normal(size=1),
            np.zeros(1),
            [{}],
        )
    model.train(gradient_steps=6, batch_size=256)  # warm-up (allocations, first-call costs)
    return model


def gradient_part(observation_size: int, steps: int, repeats: int) -> dict:
    """CPU ms per gradient step of SAC, CrossQ (defaults) and CrossQ with [256, 256] critics."""
    import torch

    torch.set_num_threads(1)
    models = {
        "sac": _gradient_model("sac", observation_size, None),
        "crossq": _gradient_model("crossq", observation_size, None),
        "crossq_qf256": _gradient_model("crossq", observation_size, [256, 256]),
    }
    samples = {name: [] for name in models}
    for _ in range(repeats):
        for name, model in models.items():
            start = time.thread_time()
            model.train(gradient_steps=steps, batch_size=256)
            samples[name].append(1e3 * (time.thread_time() - start) / steps)
    out = {f"{name}_ms": round(statistics.median(v), 2) for name, v in samples.items()}
    out.update({f"{name}_ms_samples": [round(x, 2) for x in v] for name, v in samples.items()})
    out["crossq_over_sac"] = round(out["crossq_ms"] / out["sac_ms"], 2)
    out["crossq_qf256_over_sac"] = round(out["crossq_qf256_ms"] / out["sac_ms"], 2)
    out.update(observation_size=observation_size, steps_per_block=steps, repeats=repeats)
    return out


TRAINING_CONFIGS = {  # name: TrainConfig changes
    "sac_1env": dict(algo="sac", n_envs=1, gradient_steps=1),
    "sac_2env_gs1": dict(algo="sac", n_envs=2, gradient_steps=1),
    "sac_2env_gs2": dict(algo="sac", n_envs=2, gradient_steps=2),
    "sac_1env_gs2": dict(algo="sac", n_envs=1, gradient_steps=2),
    "crossq_1env": dict(algo="crossq", n_envs=1, gradient_steps=1),
    "crossq_qf1024_1env": dict(algo="crossq", n_envs=1, gradient_steps=1, critic_net_arch=[1024, 1024]),
}


def _config(total_steps: int, learning_starts: int, **changes):
    from drake_tactile.rl.train import TrainConfig

    return TrainConfig(
        variant="dr",
        total_steps=total_steps,
        learning_starts=learning_starts,
        episode_steps=120,
        checkpoint_every=10**7,
        buffer_size=20000,
        seed=0,
        **changes,
    )


def _last_session_wall(run_dir: Path) -> float:
    sessions = json.loads((run_dir / "timing.json").read_text())["sessions"]
    return float(max(sessions, key=lambda s: s["start_steps"])["wall_seconds"])


def _updates(run_dir: Path) -> "int | None":
    """SB3's ``train/n_updates`` at the end of the run (progress.csv)."""
    rows = list(csv.DictReader((run_dir / "logs" / "progress.csv").open()))
    values = [r.get("train/n_updates") for r in rows if r.get("train/n_updates") not in (None, "")]
    return int(float(values[-1])) if values else None


def _cpu_seconds() -> float:
    """CPU seconds of this process and of its finished children (the SubprocVecEnv workers)."""
    import resource

    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


def training_part(work: Path, learning_starts: int, train_steps: int, names: "list[str]", rounds: int) -> dict:
    """Wall seconds per 1,000 training steps of each configuration (see the module
    docstring), the configurations taking turns ``rounds`` times; medians over rounds."""
    from drake_tactile.rl.train import train_policy

    samples = {name: [] for name in names}
    for r in range(rounds):
        for name in names:
            run = work / f"{name}_round{r}"
            changes = TRAINING_CONFIGS[name]
            train_policy(_config(learning_starts, learning_starts, **changes), run)
            updates_before = _updates(run) or 0
            cpu = _cpu_seconds()
            train_policy(_config(learning_starts + train_steps, learning_starts, **changes), run)
            cpu = _cpu_seconds() - cpu
            updates = _updates(run)
            sample = {
                "wall_s": round(_last_session_wall(run), 1),
                "cpu_s": round(cpu, 1),
                "gradient_steps_logged": None if updates is None else updates - updates_before,
                "load_average_after": round(os.getloadavg()[0], 2),
            }
            samples[name].append(sample)
            print(f"round {r} {name}: {sample}", file=sys.stderr, flush=True)
    out = {}
    for name, rows in samples.items():
        wall = statistics.median(row["wall_s"] for row in rows)
        out[name] = {
            **TRAINING_CONFIGS[name],
            "train_steps": train_steps,
            "wall_s": round(wall, 1),
            "wall_s_per_1000_steps": round(1000 * wall / train_steps, 1),
            "env_steps_per_s": round(train_steps / wall, 2),
            "cpu_s_per_1000_steps": round(1000 * statistics.median(row["cpu_s"] for row in rows) / train_steps, 1),
            "rounds": rows,
        }
    base = out.get("sac_1env", {}).get("wall_s")
    if base:
        for row in out.values():
            row["speedup_vs_sac_1env"] = round(base / row["wall_s"], 3)
    return out


def probe_part(work: Path, steps: int, last: int = 5) -> dict:
    """Mean contact points of the last ``last`` episodes after ``steps`` env steps, SAC and CrossQ."""
    from drake_tactile.rl.train import train_policy

    out = {}
    for algo in ("sac", "crossq"):
        run = work / f"probe_{algo}"
        t0 = time.monotonic()
        train_policy(_config(steps, 1000, algo=algo), run)
        rows = list(csv.DictReader((run / "episodes.csv").open()))
        points = [float(r["contact_points"]) for r in rows]
        learned = [float(r["contact_points"]) for r in rows if float(r["timesteps"]) > 1000]
        out[algo] = {
            "env_steps": steps,
            "episodes": len(rows),
            f"mean_contact_points_last_{last}": round(float(np.mean(points[-last:])), 1),
            "mean_contact_points_after_learning_starts": round(float(np.mean(learned)), 1) if learned else None,
            "contact_points_per_episode": points,
            "wall_s": round(time.monotonic() - t0, 1),
        }
        print(f"probe {algo}: {out[algo]}", file=sys.stderr, flush=True)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    parser.add_argument("--out", default=None, help="also write the JSON to this file")
    parser.add_argument("--parts", default="gradient,training,probe", help="comma-separated: gradient,training,probe")
    parser.add_argument("--gradient-steps", type=int, default=60, help="gradient steps per timed block")
    parser.add_argument("--repeats", type=int, default=5, help="alternating blocks per learner")
    parser.add_argument("--learning-starts", type=int, default=500)
    parser.add_argument("--train-steps", type=int, default=1000, help="timed training steps per configuration")
    parser.add_argument("--configs", default=",".join(TRAINING_CONFIGS), help="training configurations to run")
    parser.add_argument("--rounds", type=int, default=1, help="times the training configurations take turns")
    parser.add_argument("--probe-steps", type=int, default=3000)
    parser.add_argument("--workdir", default=None, help="where the runs go (default: a temporary directory)")
    args = parser.parse_args(argv)
    parts = [p for p in args.parts.split(",") if p]
    bad = [p for p in parts if p not in ("gradient", "training", "probe")]
    names = [c for c in args.configs.split(",") if c]
    bad += [c for c in names if c not in TRAINING_CONFIGS]
    if bad:
        parser.error(
            f"unknown part or config {', '.join(bad)}; valid are gradient, training, probe and "
            f"{', '.join(TRAINING_CONFIGS)}"
        )
    import sb3_contrib
    import stable_baselines3
    import torch

    result = {
        "machine": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_average_start": [round(x, 2) for x in os.getloadavg()],
        "started_utc": time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime()),
        "stable_baselines3": stable_baselines3.__version__,
        "sb3_contrib": sb3_contrib.__version__,
        "torch": torch.__version__,
    }
    with tempfile.TemporaryDirectory(prefix="bench_learner_") as tmp:
        work = Path(args.workdir or tmp)
        if "gradient" in parts:
            result["gradient_ms"] = gradient_part(_dr_observation_size(), args.gradient_steps, args.repeats)
            print(f"gradient: {result['gradient_ms']}", file=sys.stderr, flush=True)
        if "training" in parts:
            result["training"] = training_part(work, args.learning_starts, args.train_steps, names, args.rounds)
        if "probe" in parts:
            result["probe"] = probe_part(work, args.probe_steps)
    result["finished_utc"] = time.strftime("%Y-%m-%d %H:%M:%S", time.gmtime())
    result["load_average_end"] = [round(x, 2) for x in os.getloadavg()]
    text = json.dumps(result)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps(result, indent=2) + "\n")
    if args.json:
        print(text)
    else:
        print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
