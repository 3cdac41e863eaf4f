"""The Gymnasium env, the closed loop, SAC training/resume and the evaluation table."""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from tiny_sac import tiny_config

import drake_tactile.rl  # noqa: F401  (registers the env)
from drake_tactile.exploration import make_exploration
from drake_tactile.rl.env import ENV_ID, TactileExploreEnv
from drake_tactile.rl.policy_io import RandomPolicy, load_policy
from drake_tactile.station import reset_episode


@pytest.fixture(scope="module")
def shape_env():
    env = TactileExploreEnv(["box", "ball"], "shape", episode_steps=4)
    yield env
    env.close()


def test_gymnasium_and_sb3_env_checkers_pass(shape_env):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    check_env(shape_env, skip_render_check=True)
    sb3_check_env(shape_env, warn=False)


def test_registered_env_has_the_documented_spaces(shape_env):
    env = gym.make(ENV_ID, objects=["cone"], observation="robot", episode_steps=2, with_belief=False)
    assert env.action_space.shape == (7,)
    assert env.observation_space.shape == (40,)
    sizes = {"q": 8, "v": 8, "p_WL": 18, "p_WPadFace": 6}
    layout = env.unwrapped.observation_layout
    assert {k: s.stop - s.start for k, s in layout.items()} == sizes and layout["p_WPadFace"].stop == 40
    env.close()
    # The shape variant: the same robot parts, then z and z' of the encoder's latent size.
    layout = shape_env.observation_layout
    latent = shape_env.exploration.GetSubsystemByName("shape_belief").latent_size
    assert list(layout) == [*sizes, "z", "z_completed"]
    assert layout["z"] == slice(40, 40 + latent) and layout["z_completed"].stop == shape_env.observation_space.shape[0]
    obs, _ = shape_env.reset(seed=0)
    obs, *_ = shape_env.step(np.array([0, 1, 0, 0, 0, 0, 0]))
    context = shape_env.simulator.get_context()
    z = shape_env.exploration.GetOutputPort("z").Eval(context)
    np.testing.assert_allclose(obs[layout["z"]], z)


def test_episode_truncates_at_the_time_limit_and_reports_info(shape_env):
    obs, info = shape_env.reset(seed=1)
    assert obs.shape == shape_env.observation_space.shape
    assert info["cumulative_gain"] == 0.0 and info["num_points"] == 0
    np.testing.assert_allclose(info["belief"], np.full(5, 0.2))  # no touch yet: uniform (Fig. 11, t = 0)
    total = 0.0
    lower = np.array([0, 1, 0, 0, 0, 0, 0])  # shoulder lift: the hand descends into the voxel grid
    for k in range(4):
        obs, reward, terminated, truncated, info = shape_env.step(lower)
        total += reward
        assert not terminated
        assert truncated == (k == 3)
    assert info["object"] in ("box", "ball")
    assert info["cumulative_gain"] == pytest.approx(total)
    assert total > 0  # the pads sweep the grid's free space (and may touch the object)
    assert info["simulator_failures"] == 0


def test_contact_reward_adds_the_episode_contact_points_to_eq7():
    """Summed over an episode, the rewards are Eq. 7's gain plus contact_reward per contact
    point; the hand lowered onto the box touches it."""
    env = TactileExploreEnv(["box"], "robot", episode_steps=6, with_belief=False, contact_reward=3.0)
    _, info = env.reset(seed=0)
    assert info["contact_points"] == 0
    total, gains = 0.0, 0.0
    for _ in range(6):
        _, reward, _, _, info = env.step(np.array([0, 1, 0, 0, 0, 0, 0]))
        total += reward
        gains += info["information_gain"]
        assert info["reward"] == pytest.approx(reward)
    env.close()
    assert gains == pytest.approx(info["cumulative_gain"])
    assert 0 < info["contact_points"] <= info["num_points"]
    assert total == pytest.approx(info["cumulative_gain"] + 3.0 * info["contact_points"])


def test_the_training_env_returns_the_reward_scaled_by_the_run():
    """What SAC learns from: reward_scale x (Eq. 7's gain + contact_reward x the step's new points)."""
    from drake_tactile.rl.train import _make_monitored_env

    kwargs = dict(objects=["box"], observation="robot", episode_steps=4, with_belief=False, contact_reward=3.0)
    env = _make_monitored_env(kwargs, 0.05, seed=0)
    try:
        points = 0.0
        for _ in range(4):
            _, reward, _, _, info = env.step(np.array([0, 1, 0, 0, 0, 0, 0]))
            assert reward == 0.05 * (info["information_gain"] + 3.0 * (info["contact_points"] - points))
            points = info["contact_points"]
        assert points > 0  # the contact term was exercised
    finally:
        env.close()


def test_same_seed_same_episode(shape_env):
    def episode(seed):
        obs, info = shape_env.reset(seed=seed)
        rng = np.random.default_rng(seed)
        rewards = []
        for _ in range(4):
            obs, r, *_ = shape_env.step(rng.uniform(-1, 1, 7))
            rewards.append(r)
        return info["object"], obs, rewards

    a, b = episode(5), episode(5)
    assert a[0] == b[0]
    np.testing.assert_array_equal(a[1], b[1])
    assert a[2] == b[2]


def test_reset_option_picks_the_object(shape_env):
    _, info = shape_env.reset(seed=0, options={"object": "ball"})
    assert info["object"] == "ball" and shape_env.current_object == "ball"
    with pytest.raises(ValueError, match="'cone'.*box, ball"):
        shape_env.reset(options={"object": "cone"})


def test_bad_actions_are_clear_errors(shape_env):
    shape_env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action\[0\] = nan is not finite"):
        shape_env.step(np.array([np.nan, 0, 0, 0, 0, 0, 0]))
    with pytest.raises(ValueError, match="action has 3 values; it needs 7"):
        shape_env.step(np.zeros(3))


def test_object_weights_set_the_draw_probabilities():
    env = TactileExploreEnv(["box", "ball"], "robot", episode_steps=2, with_belief=False, object_weights=[0.0, 2.0])
    try:
        assert env.object_probabilities.tolist() == [0.0, 1.0]
        assert {env.reset(seed=s)[1]["object"] for s in range(5)} == {"ball"}
        # A forced object overrides the weights (even a weight of 0), and the next
        # reset draws by the weights again.
        assert env.reset(seed=0, options={"object": "box"})[1]["object"] == "box"
        assert env.reset(seed=1)[1]["object"] == "ball"
    finally:
        env.close()
    with pytest.raises(ValueError, match="object_weights has 1 values; give one per object"):
        TactileExploreEnv(["box", "ball"], "robot", object_weights=[1.0])
    with pytest.raises(ValueError, match=r"object_weights = \[-1.0, 1.0\] must be finite"):
        TactileExploreEnv(["box", "ball"], "robot", object_weights=[-1.0, 1.0])


def test_bad_env_arguments():
    with pytest.raises(ValueError, match="'sphere'"):
        TactileExploreEnv(["sphere"], "robot")
    with pytest.raises(ValueError, match="observation 'pixels'; valid are shape, robot"):
        TactileExploreEnv(["box"], "pixels")


class FailingSimulator:
    """Forwards to a real Simulator but fails one AdvanceTo, as a solver failure would."""

    def __init__(self, simulator, fail_at_call):
        self._simulator, self._fail_at, self._calls = simulator, fail_at_call, 0

    def AdvanceTo(self, t):
        self._calls += 1
        if self._calls == self._fail_at:
            raise RuntimeError("SAP solver failed to converge (injected)")
        return self._simulator.AdvanceTo(t)

    def __getattr__(self, name):
        return getattr(self._simulator, name)


def test_simulator_failure_ends_the_episode_and_is_counted():
    env = TactileExploreEnv(["box"], "robot", episode_steps=10, with_belief=False)
    env.reset(seed=0)
    env.simulator = FailingSimulator(env.simulator, fail_at_call=2)
    env.step(np.zeros(7))
    with pytest.warns(UserWarning):
        _, reward, terminated, truncated, info = env.step(np.zeros(7))
    assert truncated and not terminated and reward == 0.0
    assert info["simulator_failure"] and info["simulator_failures"] == 1
    env.close()


def test_subproc_vec_env_with_two_workers():
    import functools

    from stable_baselines3.common.vec_env import SubprocVecEnv

    from drake_tactile.rl.env import make_env

    fn = functools.partial(make_env, objects=["box"], observation="robot", episode_steps=3, with_belief=False)
    venv = SubprocVecEnv([fn, fn], start_method="spawn")
    obs = venv.reset()
    assert obs.shape == (2, 40)
    for _ in range(4):  # crosses an episode end: auto-reset
        obs, rewards, dones, infos = venv.step(np.zeros((2, 7)))
    assert all("cumulative_gain" in i for i in infos)
    venv.close()


def test_closed_loop_policy_system_matches_the_gym_env():
    """A PolicySystem in a plain Simulator reproduces the gym env's episode."""

    def policy(obs):  # deterministic and state-dependent
        return np.tanh(np.r_[obs[:6] - np.array([-0.3, -1.7, 1.9, -1.8, -1.57, 0.0]), 1.0] * -3.0)

    env = TactileExploreEnv(["box"], "robot", episode_steps=3, with_belief=False)
    obs, _ = env.reset(seed=0)
    for _ in range(3):
        obs, *_ = env.step(policy(obs))
    env.close()

    loop = make_exploration("robot", policy=policy)
    diagram = loop.diagram
    context = diagram.CreateDefaultContext()
    reset_episode(diagram, context, "box")
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(3.0)
    np.testing.assert_allclose(diagram.GetOutputPort("observation").Eval(context), obs, atol=1e-9)


def test_train_resume_save_load_and_evaluate(tmp_path, capsys):
    from drake_tactile.rl import evaluate as ev
    from drake_tactile.rl.train import train_policy

    cfg = tiny_config(variant="single", object="ball", total_steps=30, checkpoint_every=20)
    run = tmp_path / "run"
    policy_dir = train_policy(cfg, run)
    assert (policy_dir / "policy.safetensors").is_file()
    # The periodic checkpoint at 20 steps and the final one at 30, after the last gradient step.
    assert sorted(p.name for p in (run / "checkpoints").glob("sac_*_steps.zip")) == [
        "sac_20_steps.zip",
        "sac_30_steps.zip",
    ]
    from drake_tactile.rl.train import export_checkpoint

    final = load_policy(export_checkpoint(run, tmp_path / "at30", steps=30))
    observation = np.linspace(-1, 1, 40)
    assert np.array_equal(final(observation), load_policy(policy_dir)(observation))
    assert (run / "logs" / "progress.csv").is_file() and (run / "learning_curve.png").is_file()
    assert "contact_points" in (run / "episodes.csv").read_text().splitlines()[0]
    from drake_tactile.rl.train import plot_learning_curves

    assert plot_learning_curves([run], tmp_path / "curves.png").stat().st_size > 1000
    from PIL import Image

    # Two panels (gain, points); by object, one per object the runs saw: the ball here.
    assert Image.open(tmp_path / "curves.png").size == (1200, 400)
    assert Image.open(plot_learning_curves([run], tmp_path / "ball.png", by_object=True)).size == (400, 400)
    # A run's policy/ has no episodes.csv of its own: its curves are the run's.
    assert Image.open(plot_learning_curves([policy_dir], tmp_path / "p.png", by_object=True)).size == (400, 400)
    with pytest.raises(ValueError, match="2 labels for 1 runs"):
        plot_learning_curves([run], tmp_path / "curves.png", labels=["seed 0", "seed 1"])
    with pytest.raises(FileNotFoundError, match=r"\(seed 1\) has no training history"):
        plot_learning_curves([run, tmp_path / "at30"], tmp_path / "curves.png", labels=["seed 0", "seed 1"])
    # A run whose file has a column that EPISODE_COLUMNS lacks (e.g. one written before a
    # column was removed) goes on in its own header, the column left empty.
    episodes = run / "episodes.csv"
    old_header = episodes.read_text().splitlines()[0] + ",false_completion"
    episodes.write_text("\n".join([old_header] + [r + "," for r in episodes.read_text().splitlines()[1:]]) + "\n")
    cfg.total_steps = 40
    train_policy(cfg, run)  # resumes from the final 30-step checkpoint
    assert {len(r.split(",")) for r in episodes.read_text().splitlines()} == {8}
    assert episodes.read_text().splitlines()[0] == old_header
    # Checkpoints at 20, 30 and 40 steps; only the newest replay buffer is kept.
    assert len(list((run / "checkpoints").glob("sac_*_steps.zip"))) == 3
    logged = [int(line.split(",")[0]) for line in (run / "episodes.csv").read_text().splitlines()[1:]]
    assert logged == [10, 20, 30, 40]
    assert [p.name for p in (run / "checkpoints").glob("sac_replay_buffer_*.pkl")] == ["sac_replay_buffer_40_steps.pkl"]
    policy = load_policy(policy_dir)
    assert policy.config["total_steps"] == 40
    timing = json.loads((run / "timing.json").read_text())
    assert [s["start_steps"] for s in timing["sessions"]] == [0, 30]
    action = policy(np.zeros(40))
    assert action.shape == (7,) and np.all(np.abs(action) <= 1)

    results = ev.evaluate(
        [str(policy_dir), "random", "sdp"], ["ball", "diamond"], trials=2, episode_steps=3, progress=False
    )
    assert set(results["information_gain"]) == {"ball", "diamond"}
    assert set(results["information_gain"]["ball"]) == {"ball", "random", "sdp"}
    assert len(results["information_gain"]["ball"]["random"]) == 2
    assert set(results["contact_points"]["diamond"]) == {"ball", "random", "sdp"}
    # Only SDP has a belief, and only over the training objects (diamond is novel).
    assert set(results["belief_top1"]["ball"]) == {"sdp"} and results["belief_top1"]["diamond"] == {}
    assert all(v in (0.0, 1.0) for v in results["belief_top1"]["ball"]["sdp"])
    paths = ev.write_table3(results, tmp_path / "eval")
    md = paths["md"].read_text()
    assert "| ball |" in md and "non-overlapping contact points" in md and "final belief" in md
    assert paths["png"].stat().st_size > 1000
    png = ev.belief_plot("sdp", "ball", seed=2, out=tmp_path / "belief.png", episode_steps=3, stochastic=True)
    record = json.loads(png.with_suffix(".json").read_text())
    assert png.stat().st_size > 1000 and record["stochastic"] and len(record["belief"]) == 4  # t = 0 .. 3

    # evaluate --update replaces the re-evaluated policies' columns and keeps the others.
    from drake_tactile.cli import main

    saved = json.loads(paths["json"].read_text())
    saved["contact_points"]["ball"]["random"] = [-1.0, -1.0]  # stale column, to be replaced
    paths["json"].write_text(json.dumps(saved))
    base = [
        "evaluate",
        "--policies",
        "random",
        "--objects",
        "ball",
        "diamond",
        "--episode-steps",
        "3",
        "--out",
        str(tmp_path / "eval"),
        "--update",
        "--no-belief-plot",
        "--json",
    ]
    assert main(base + ["--trials", "1"]) == 2  # 2 trials per cell there: refused before simulating
    assert main(base[:5] + base[6:] + ["--trials", "2"]) == 2  # objects differ
    assert json.loads(paths["json"].read_text()) == saved  # nothing lost
    assert main(base + ["--trials", "2"]) == 0
    assert not (tmp_path / "eval" / "parts").exists()  # the finished cells go once the table is written
    merged = json.loads(paths["json"].read_text())
    assert merged["contact_points"]["ball"]["random"] == results["contact_points"]["ball"]["random"]
    assert merged["contact_points"]["ball"]["sdp"] == results["contact_points"]["ball"]["sdp"]
    assert set(merged["belief_top1"]["ball"]) == {"sdp"}
    # Columns run with other settings than the folder's settings.json are refused, naming the setting.
    assert not (tmp_path / "eval" / "settings.json").exists()  # written by the Python API: none recorded
    ev.write_settings(tmp_path / "eval", ev.evaluation_settings(2, 0, 3, False, None))
    steps_at = base.index("--episode-steps") + 1
    assert main(base[:steps_at] + ["4"] + base[steps_at + 1 :] + ["--trials", "2"]) == 2
    assert "episode_steps 4 (its columns: 3)" in capsys.readouterr().err
    assert json.loads(paths["json"].read_text()) == merged  # nothing lost

    # A run killed before its file had a line goes on with a header (not a crash or a headless CSV).
    from drake_tactile.rl.train import EPISODE_COLUMNS

    episodes.write_text("")
    cfg.total_steps = 50
    train_policy(cfg, run)
    assert episodes.read_text().splitlines()[0] == ",".join(EPISODE_COLUMNS)
    assert [r.split(",")[0] for r in episodes.read_text().splitlines()[1:]] == ["50"]


def test_a_killed_session_keeps_its_time_up_to_its_last_checkpoint(tmp_path, monkeypatch):
    from stable_baselines3.common.callbacks import BaseCallback

    from drake_tactile.rl import train

    class KillAt35(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 35:
                raise KeyboardInterrupt
            return True

    callbacks = train._callbacks
    monkeypatch.setattr(train, "_callbacks", lambda *a: callbacks(*a) + [KillAt35()])
    cfg = tiny_config(variant="single", object="box", total_steps=40, checkpoint_every=20)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train.train_policy(cfg, run)
    sessions = json.loads((run / "timing.json").read_text())["sessions"]
    assert [(s["start_steps"], s["end_steps"], s.get("complete")) for s in sessions] == [(0, 20, False)]
    monkeypatch.setattr(train, "_callbacks", callbacks)
    train.train_policy(cfg, run)  # resumes from the 20-step checkpoint
    # The episode logged at 30 steps, after that checkpoint, was run again: logged once.
    logged = [int(line.split(",")[0]) for line in (run / "episodes.csv").read_text().splitlines()[1:]]
    assert logged == [10, 20, 30, 40]
    timing = json.loads((run / "timing.json").read_text())
    assert [(s["start_steps"], s["end_steps"], s.get("complete")) for s in timing["sessions"]] == [
        (0, 20, False),
        (20, 40, None),
    ]
    assert timing["wall_seconds_total"] == pytest.approx(sum(s["wall_seconds"] for s in timing["sessions"]))
    assert all(s["wall_seconds"] > 0 for s in timing["sessions"])


@pytest.mark.parametrize("signum", ["SIGINT", "SIGTERM"])
def test_ctrl_c_or_sigterm_stops_training_with_a_checkpoint_of_that_step(tmp_path, monkeypatch, signum):
    import os
    import signal

    from stable_baselines3.common.callbacks import BaseCallback

    from drake_tactile.rl import train

    class SignalAt25(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 25:
                os.kill(os.getpid(), getattr(signal, signum))
            return True

    callbacks = train._callbacks
    monkeypatch.setattr(train, "_callbacks", lambda *a: [SignalAt25()] + callbacks(*a))
    cfg = tiny_config(variant="single", object="box", total_steps=40)
    run = tmp_path / "run"
    handlers = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(train.TrainingInterrupted, match=f"{signum}: stopped at step 25") as stopped:
        train.train_policy(cfg, run)
    assert stopped.value.steps == 25
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == handlers  # put back
    ckpt = run / "checkpoints"
    assert train.latest_checkpoint(run) == (ckpt / "sac_25_steps.zip", ckpt / "sac_replay_buffer_25_steps.pkl")
    sessions = json.loads((run / "timing.json").read_text())["sessions"]
    assert [(s["start_steps"], s["end_steps"], s.get("complete")) for s in sessions] == [(0, 25, False)]
    assert not (run / "policy" / "policy.json").exists()  # no final policy from a stopped run
    # A checkpoint before the stop, kept as a policy directory with its part of the history.
    train.export_checkpoint(run, tmp_path / "at10", steps=10, with_history=True)
    assert [r.split(",")[0] for r in (run / "episodes.csv").read_text().splitlines()[1:]] == ["10", "20"]
    assert [r.split(",")[0] for r in (tmp_path / "at10" / "episodes.csv").read_text().splitlines()[1:]] == ["10"]
    monkeypatch.setattr(train, "_callbacks", callbacks)
    train.train_policy(cfg, run)  # resumes at step 25 with its 25 transitions
    sessions = json.loads((run / "timing.json").read_text())["sessions"]
    assert [(s["start_steps"], s["end_steps"]) for s in sessions] == [(0, 25), (25, 40)]
    # The periodic checkpoints stay on multiples of checkpoint_every after the resume.
    assert sorted(train._checkpoint_steps(m) for m in ckpt.glob("sac_*_steps.zip")) == [10, 20, 25, 30, 40]


def test_ctrl_c_on_train_policy_with_two_workers_stops_with_a_checkpoint_and_says_how_to_resume(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    from drake_tactile.rl.train import _checkpoint_steps, latest_checkpoint

    config = tmp_path / "tiny.yaml"
    config.write_text(
        "total_steps: 100000\nepisode_steps: 10\nlearning_starts: 10\nbatch_size: 8\n"
        "net_arch: [16, 16]\ncheckpoint_every: 1000\nbuffer_size: 1000\n"
    )
    run = tmp_path / "run"
    command = [
        sys.executable,
        "-m",
        "drake_tactile.cli",
        "train-policy",
        "--variant",
        "single",
        "--object",
        "box",
        "--n-envs",
        "2",
        "--config",
        str(config),
        "--out",
        str(run),
    ]
    # Its own process group, as a terminal's job: Ctrl+C reaches the SubprocVecEnv workers too.
    process = subprocess.Popen(command, stderr=subprocess.PIPE, text=True, start_new_session=True)
    episodes = run / "episodes.csv"
    deadline = time.monotonic() + 300
    while not (episodes.exists() and len(episodes.read_text().splitlines()) > 5):  # a header and 5 episodes
        assert process.poll() is None and time.monotonic() < deadline, process.stderr.read()
        time.sleep(0.5)
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 128 + signal.SIGINT, err
    assert "SIGINT: stopped at step" in err and "run the same command again to resume" in err
    model, buffer = latest_checkpoint(run)
    assert buffer.exists() and 50 <= _checkpoint_steps(model) < 1000  # saved where it stopped, not at a multiple


def test_a_run_killed_while_saving_a_checkpoint_resumes_from_the_one_before(tmp_path, monkeypatch):
    from stable_baselines3 import SAC

    from drake_tactile.rl import train

    save_buffer = SAC.save_replay_buffer

    def killed_while_saving(self, path):
        if self.num_timesteps == 30:
            with open(path, "wb") as f:
                f.write(b"half a pickle")
            raise KeyboardInterrupt
        save_buffer(self, path)

    monkeypatch.setattr(SAC, "save_replay_buffer", killed_while_saving)
    cfg = tiny_config(variant="single", object="box", total_steps=40)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train.train_policy(cfg, run)
    ckpt = run / "checkpoints"
    assert not (ckpt / "sac_30_steps.zip").exists() and not (ckpt / "sac_replay_buffer_30_steps.pkl").exists()
    assert train.latest_checkpoint(run) == (ckpt / "sac_20_steps.zip", ckpt / "sac_replay_buffer_20_steps.pkl")
    monkeypatch.setattr(SAC, "save_replay_buffer", save_buffer)
    train.train_policy(cfg, run)  # resumes from 20 with its buffer, past the broken save
    sessions = json.loads((run / "timing.json").read_text())["sessions"]
    assert [(s["start_steps"], s["end_steps"]) for s in sessions] == [(0, 20), (20, 40)]
    assert sorted(p.name for p in ckpt.glob("*.pkl")) == ["sac_replay_buffer_40_steps.pkl"]


def test_warm_start_from_another_run(tmp_path):
    from drake_tactile.config import ConfigError
    from drake_tactile.rl.train import TrainConfig, train_policy

    cfg = tiny_config(total_steps=20, checkpoint_every=20)
    train_policy(cfg, tmp_path / "base")
    with pytest.raises(ConfigError, match=r"object_weights has 2 values; give one per object \(box, ball, cyl"):
        TrainConfig(variant="dr", object_weights=[1.0, 2.0]).validate()
    with pytest.raises(ConfigError, match="is neither a run directory with checkpoints"):
        train_policy(TrainConfig(variant="dr", init_from=str(tmp_path / "none")), tmp_path / "bad")
    assert not (tmp_path / "bad").exists()  # refused before anything was written
    weights = [0.0, 0.0, 0.0, 0.0, 1.0]  # cone only
    tuned = TrainConfig(
        **{**cfg.__dict__, "total_steps": 40, "object_weights": weights, "init_from": str(tmp_path / "base")}
    )
    policy = load_policy(train_policy(tuned, tmp_path / "tuned"))
    # Steps count on from the base run's 20-step checkpoint; every new episode drew the cone.
    assert policy.config["total_steps"] == 40
    # The tuned run's logs start with the base run's history (its episodes and session).
    timing = json.loads((tmp_path / "tuned" / "timing.json").read_text())
    assert [(s["start_steps"], "from" in s) for s in timing["sessions"]] == [(0, True), (20, False)]
    rows = [r.split(",") for r in (tmp_path / "tuned" / "episodes.csv").read_text().splitlines()[1:]]
    assert [int(r[0]) for r in rows] == [10, 20, 30, 40]
    assert [r[1] for r in rows[2:]] == ["cone", "cone"]

    from drake_tactile.rl.train import export_checkpoint

    observation = np.linspace(-1, 1, 40)
    newest = load_policy(export_checkpoint(tmp_path / "tuned", tmp_path / "newest"))
    assert newest.config["name"] == "dr@40" and newest.config["total_steps"] == 40
    exported = load_policy(export_checkpoint(tmp_path / "base", tmp_path / "at20", steps=20, name="base20"))
    assert exported.config["name"] == "base20" and exported.config["total_steps"] == 20
    # The final checkpoint is saved after the last gradient step: it is the final policy.
    base = load_policy(tmp_path / "base" / "policy")
    assert np.array_equal(exported(observation), base(observation))
    assert not np.allclose(exported(observation), newest(observation), atol=1e-4)
    with pytest.raises(ValueError, match="no checkpoint at 30 steps; it has 40"):
        export_checkpoint(tmp_path / "tuned", tmp_path / "at30", steps=30)

    from drake_tactile.cli import main
    from drake_tactile.rl.policy_io import TRAINING_STATE

    # The command line, with the history a later run continues from: episodes up to the checkpoint.
    assert main(["export-checkpoint", str(tmp_path / "tuned"), str(tmp_path / "kept"), "--with-history"]) == 0
    kept = tmp_path / "kept"
    assert (kept / TRAINING_STATE).exists() and (kept / "config.yaml").read_text() == (
        tmp_path / "tuned" / "config.yaml"
    ).read_text()
    assert (kept / "episodes.csv").read_text() == (tmp_path / "tuned" / "episodes.csv").read_text()
    assert json.loads((kept / "timing.json").read_text()) == json.loads(
        (tmp_path / "tuned" / "timing.json").read_text()
    )
    assert main(["export-checkpoint", str(tmp_path / "tuned"), str(tmp_path / "x"), "--steps", "30"]) == 2


def test_policy_weights_that_do_not_match_their_config(tmp_path):
    import torch
    from safetensors.torch import save_file

    (tmp_path / "policy.json").write_text(
        json.dumps(
            {
                "observation_size": 40,
                "action_size": 7,
                "net_arch": [16, 16],
                "observation_low": [-1e9] * 40,
                "observation_high": [1e9] * 40,
            }
        )
    )
    save_file({"latent_pi.0.weight": torch.zeros(3, 3)}, str(tmp_path / "policy.safetensors"))
    with pytest.raises(ValueError, match="do not match"):
        load_policy(tmp_path)
    with pytest.raises(FileNotFoundError, match="policy.json"):
        load_policy(tmp_path / "nowhere")


def test_evaluate_spreads_policy_object_pairs_over_workers_with_the_same_results():
    from drake_tactile.rl import evaluate as ev

    kwargs = dict(trials=2, episode_steps=3, progress=False)
    one = ev.evaluate(["random", "sdp"], ["ball", "diamond"], **kwargs)
    two = ev.evaluate(["random", "sdp"], ["ball", "diamond"], workers=2, **kwargs)
    assert two == one and list(two["contact_points"]) == ["ball", "diamond"]
    assert list(two["contact_points"]["ball"]) == ["random", "sdp"]
    # One policy on two objects uses both workers; the same episodes again.
    assert ev.evaluate(["sdp"], ["ball", "diamond"], workers=2, **kwargs)["contact_points"] == {
        o: {"sdp": row["sdp"]} for o, row in one["contact_points"].items()
    }
    with pytest.raises(ValueError, match="trials = 0 must be >= 1"):
        ev.evaluate(["random"], ["ball", "box"], trials=0, workers=2, progress=False)
    with pytest.raises(ValueError, match="unknown object 'teapot'; valid are box, ball"):
        ev.evaluate(["random"], ["ball", "teapot"], workers=2, progress=False)
    with pytest.raises(FileNotFoundError, match="object mesh 'nowhere.obj' does not exist"):
        ev.evaluate(["random"], ["nowhere.obj"], progress=False)
    with pytest.raises(ValueError, match="policies 'sdp' and '.*/sdp' are both named 'sdp'"):
        ev.evaluate(["sdp", str(ev.MODELS_POLICIES / "sdp")], ["ball"], workers=2, progress=False)


def test_a_stopped_evaluation_goes_on_from_its_finished_cells(tmp_path, monkeypatch):
    import shutil

    from drake_tactile.rl import evaluate as ev

    kwargs = dict(trials=2, episode_steps=3, progress=False)
    policy = tmp_path / "dr"
    shutil.copytree(ev.MODELS_POLICIES / "dr", policy)
    policies, objects = ["random", str(policy)], ["ball", "diamond"]
    episodes = []
    run_episode = ev.run_episode

    def counted(*args, **kw):
        episodes.append(args[2])
        if len(episodes) == 5:  # stop in the first trial of the third cell
            raise KeyboardInterrupt
        return run_episode(*args, **kw)

    monkeypatch.setattr(ev, "run_episode", counted)
    parts = tmp_path / "parts"
    with pytest.raises(KeyboardInterrupt):
        ev.evaluate(policies, objects, parts_dir=parts, **kwargs)
    assert len(list(parts.glob("*.json"))) == 2  # random on ball and on diamond
    episodes.clear()
    resumed = ev.evaluate(policies, objects, parts_dir=parts, **kwargs)
    assert len(episodes) == 4  # only dr's two cells ran again
    monkeypatch.setattr(ev, "run_episode", run_episode)
    assert resumed == ev.evaluate(policies, objects, **kwargs)
    assert list(resumed["contact_points"]["ball"]) == ["random", "dr"]

    # Other settings, or other weights under the same name, are not taken from the parts.
    monkeypatch.setattr(ev, "run_episode", counted)
    episodes.clear()
    ev.evaluate(["random"], ["ball"], parts_dir=parts, trials=1, episode_steps=3, progress=False)
    assert len(episodes) == 1
    (policy / "policy.json").write_text((policy / "policy.json").read_text() + "\n")
    episodes.clear()
    ev.evaluate([str(policy)], ["ball"], parts_dir=parts, **kwargs)
    assert len(episodes) == 2
    # A part cut short by a kill is run again, not trusted.
    for part in parts.glob("*.json"):
        part.write_text(part.read_text()[:10])
    episodes.clear()
    ev.evaluate(["random"], ["ball"], parts_dir=parts, **kwargs)
    assert len(episodes) == 2


def test_evaluate_workers_reuse_the_finished_cells(tmp_path):
    from drake_tactile.rl import evaluate as ev

    kwargs = dict(trials=2, episode_steps=3, progress=False)
    parts = tmp_path / "parts"
    first = ev.evaluate(["random"], ["ball"], parts_dir=parts, **kwargs)
    (saved,) = parts.glob("*.json")
    written = saved.stat().st_mtime_ns
    both = ev.evaluate(["random"], ["ball", "diamond"], parts_dir=parts, workers=2, **kwargs)
    assert saved.stat().st_mtime_ns == written and len(list(parts.glob("*.json"))) == 2
    assert both["contact_points"]["ball"] == first["contact_points"]["ball"]
    assert both == ev.evaluate(["random"], ["ball", "diamond"], **kwargs)


def test_evaluate_cli_resumes_from_out_parts_unless_no_resume(tmp_path, capsys):
    from drake_tactile.cli import main
    from drake_tactile.rl import evaluate as ev

    out = tmp_path / "eval"
    ev.evaluate(["random"], ["ball"], trials=1, episode_steps=3, progress=False, parts_dir=out / "parts")
    (part,) = (out / "parts").glob("*.json")
    record = json.loads(part.read_text())
    record["results"]["contact_points"]["ball"]["random"] = [-1]  # marks the saved cell
    part.write_text(json.dumps(record))
    args = [
        "evaluate",
        "--policies",
        "random",
        "--objects",
        "ball",
        "--trials",
        "1",
        "--episode-steps",
        "3",
        "--out",
        str(out),
        "--json",
    ]
    assert main(args) == 0
    assert "resuming" in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["contact_points"]["ball"]["random"] == [-1]
    (out / "parts").mkdir()
    part.write_text(json.dumps(record))
    # An --out holding results is refused, and they stay; --overwrite replaces them.
    assert main(args + ["--no-resume"]) == 2
    assert "already holds an evaluation; pass --update" in capsys.readouterr().err
    assert json.loads((out / "results.json").read_text())["contact_points"]["ball"]["random"] == [-1]
    assert main(args + ["--no-resume", "--overwrite"]) == 0
    assert json.loads((out / "results.json").read_text())["contact_points"]["ball"]["random"] != [-1]


def test_random_policy_is_seeded():
    a, b = RandomPolicy(seed=3), RandomPolicy(seed=3)
    np.testing.assert_array_equal(a(None), b(None))


def test_stochastic_policy_is_seeded_per_trial():
    from drake_tactile.rl.evaluate import MODELS_POLICIES

    policy = load_policy(MODELS_POLICIES / "box")
    obs = np.zeros(policy.observation_size)
    np.testing.assert_array_equal(policy.stochastic(1)(obs), policy.stochastic(1)(obs))
    assert not np.allclose(policy.stochastic(1)(obs), policy.stochastic(2)(obs))
    np.testing.assert_array_equal(policy(obs), policy(obs))  # the mean action


def test_compare_policies_tells_a_real_difference_from_noise(tmp_path):
    import drake_tactile.rl.evaluate as ev

    rng = np.random.default_rng(0)
    apart = {"sdp": list(600 + 10 * rng.standard_normal(10)), "dr": list(500 + 10 * rng.standard_normal(10))}
    same = {"sdp": list(500 + 10 * rng.standard_normal(10)), "dr": list(500 + 10 * rng.standard_normal(10))}
    results = {"contact_points": {"ball": apart, "cone": same, "screw": {"sdp": [1.0, 2.0]}}}
    out = ev.compare_policies(results, "sdp", "dr")
    assert set(out) == {"ball", "cone"}  # the screw has no DR column
    ball, cone = out["ball"], out["cone"]
    assert ball["p_value"] < 1e-6 and 80 < ball["difference"] < 120 and ball["ci95"][0] > 0
    assert cone["p_value"] > 0.05 and cone["ci95"][0] < 0 < cone["ci95"][1]
    assert ev.compare_policies({"contact_points": {"box": {"sdp": [3, 3], "dr": [3, 3]}}}, "sdp", "dr") == {
        "box": {"difference": 0.0, "ci95": (0.0, 0.0), "p_value": 1.0}
    }
    with pytest.raises(KeyError, match="information_gain"):
        ev.compare_policies(results, "sdp", "dr", metric="information_gain")
    # write_table3 reports it whenever both SDP and DR are evaluated.
    full = {
        m: {o: {"sdp": [1.0, 2.0, 3.0], "dr": [0.0, 1.0, 1.5]} for o in ("box", "ball")}
        for m in ("contact_points", "information_gain", "explored_cells")
    }
    md = ev.write_table3(full, tmp_path)["md"].read_text()
    assert "### SDP − DR" in md and "| box | +1.2 |" in md


def test_evaluate_update_checks_only_the_settings_its_columns_have(tmp_path, capsys):
    from drake_tactile.cli import main

    out = tmp_path / "eval"
    args = ["evaluate", "--policies", "random", "--objects", "ball", "--trials", "1", "--episode-steps", "2"]
    args += ["--no-belief-plot", "--out", str(out)]
    assert main(args) == 0
    # Library objects keep their own size, so --size is no setting of these columns.
    assert json.loads((out / "settings.json").read_text())["size"] is None
    assert main(args + ["--update", "--size", "0.1"]) == 0
    with pytest.raises(SystemExit):  # one or the other
        main(args + ["--update", "--overwrite"])
    # A folder from before settings.json was written: merged as before, and no settings
    # are recorded for columns that were never checked against them.
    (out / "settings.json").unlink()
    assert main(args + ["--update", "--seed", "5"]) == 0
    assert not (out / "settings.json").exists()
