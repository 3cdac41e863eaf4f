"""Bad input and faults (issue 28): each is a clear error naming the file or field, the
bad value and what would be valid (exit status 2 from the CLI), or a warning where the
input is legal but suspicious; nothing computed or saved is lost."""

from __future__ import annotations

import csv
import dataclasses
import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
from tiny_sac import tiny_config

from drake_tactile.cli import main
from drake_tactile.config import ConfigError, StationConfig, drake_plant_choices, load_config
from drake_tactile.errors import (
    InputError,
    MeshError,
    OpenMeshWarning,
    UnverifiedWeightsWarning,
    WeightsFileError,
)
from drake_tactile.objects import MAX_OBJECT_SIZE, fit_user_mesh, load_mesh_file, load_object_mesh

ROOT = Path(__file__).resolve().parent.parent
BOX_POLICY = ROOT / "models" / "policies" / "box"
ENCODER = ROOT / "models" / "encoder" / "station"


def _box_with(tmp_path: Path, suffix: str, bad: float | None, every: bool = False) -> Path:
    mesh = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    vertices = mesh.vertices.copy()
    if bad is not None:
        vertices[:, 0] = bad if every else vertices[:, 0]
        vertices[3, 1] = bad
    path = tmp_path / f"box{suffix}"
    with np.errstate(invalid="ignore"):  # STL export computes normals of the bad faces
        trimesh.Trimesh(vertices, mesh.faces, process=False).export(path)
    return path


# ---------------------------------------------------------------------------- meshes
@pytest.mark.parametrize("suffix", [".obj", ".stl", ".ply", ".off"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_a_mesh_with_one_non_finite_vertex_is_rejected_by_name(tmp_path, suffix, bad):
    path = _box_with(tmp_path, suffix, bad)
    with pytest.raises(MeshError, match=rf"box{suffix}.*NaN or infinite.*every vertex must be finite"):
        load_mesh_file(path)


def test_a_mesh_whose_vertices_are_all_nan_is_rejected_by_name(tmp_path, capsys):
    path = _box_with(tmp_path, ".obj", float("nan"), every=True)
    with pytest.raises(MeshError, match=r"8 of 8 vertices with NaN"):
        load_mesh_file(path)
    assert main(["view", "--object", str(path), "--html", str(tmp_path / "x.html")]) == 2
    assert "box.obj' has 8 of 8 vertices with NaN" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_an_object_larger_than_the_workspace_is_rejected(tmp_path, capsys):
    path = _box_with(tmp_path, ".obj", None)
    assert main(["view", "--object", str(path), "--size", "5", "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "--size: mesh size 5.0 m is out of range" in err and f"<= {MAX_OBJECT_SIZE} m" in err
    with pytest.raises(ConfigError, match="user_mesh_size = 5"):
        load_config(f"object: user\nuser_mesh: {path}\nuser_mesh_size: 5\n", from_string=True)
    # By scale: the fitted size is checked (the station fits user meshes with this bound).
    with pytest.raises(MeshError, match=r"1 m across at scale 10.*at most 0.2 m"):
        fit_user_mesh(load_mesh_file(path), scale=10.0, max_size=MAX_OBJECT_SIZE)
    # --size on a library object would be ignored: said so instead.
    assert main(["view", "--object", "box", "--size", "0.1"]) == 2
    assert "--size 0.1 is for a mesh path" in capsys.readouterr().err


def test_an_open_mesh_loads_with_a_warning(tmp_path):
    triangle = tmp_path / "triangle.obj"
    triangle.write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nf 1 2 3\n")
    with pytest.warns(OpenMeshWarning, match=r"triangle.obj.*not a closed surface \(1 triangles"):
        mesh = load_mesh_file(triangle)
    assert len(mesh.faces) == 1
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    open_box = tmp_path / "open_box.stl"
    trimesh.Trimesh(box.vertices, box.faces[:-2]).export(open_box)
    with pytest.warns(OpenMeshWarning, match="open_box.stl"):
        load_mesh_file(open_box)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_object_mesh("screw")  # closed library meshes: no warning


# ---------------------------------------------------------------------------- YAML configs
@pytest.mark.parametrize(
    "text, schema, message",
    [
        ("object_position: 3", "station", r"object_position = 3 must be a list of numbers"),
        ("net_arch: 256", "train", r"net_arch = 256 must be a list of integers"),
        ("action_period: fast", "station", r"action_period = 'fast' must be a number"),
        ("pad:\n  friction: x\n", "station", r"pad.friction = 'x' must be a number"),
        ("objects: box", "station", r"objects = 'box' must be a list of strings"),
        ("object: [box, ball\n", "station", r"not valid YAML at line 2, column 1"),
        ("object: box\n  bad indent: 1\n", "station", r"not valid YAML at line 2"),
        (
            "plant:\n  bogus: 1\n",
            "station",
            r"unknown field 'plant.bogus'; the fields of MultibodyPlantConfig are time_st",
        ),
    ],
)
def test_yaml_type_and_syntax_errors_name_the_file_and_field(tmp_path, text, schema, message):
    from drake_tactile.rl.train import TrainConfig

    path = tmp_path / "bad.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=f"config file '{path}'.*{message}"):
        load_config(path, StationConfig if schema == "station" else TrainConfig)


def test_bad_yaml_is_exit_status_2_from_the_cli(tmp_path, capsys):
    path = tmp_path / "bad.yaml"
    path.write_text("action_period: fast\n")
    assert main(["view", "--object", "box", "--config", str(path)]) == 2
    assert "action_period = 'fast' must be a number" in capsys.readouterr().err
    path.write_text("net_arch: 256\n")
    assert main(["train-policy", "--config", str(path), "--out", str(tmp_path / "run")]) == 2
    assert "net_arch = 256 must be a list of integers" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_contact_model_is_checked_against_drakes_valid_values():
    assert {"point", "hydroelastic", "hydroelastic_with_fallback"} <= set(drake_plant_choices("contact_model"))
    assert set(drake_plant_choices("contact_surface_representation")) == {"triangle", "polygon"}
    with pytest.raises(ConfigError, match=r"plant.contact_model 'bogus': valid are .*'hydroelastic_with_fallback'"):
        load_config("plant:\n  contact_model: bogus\n", from_string=True)
    cfg = StationConfig()
    cfg.plant.contact_model = "bogus"
    with pytest.raises(ConfigError, match="plant.contact_model 'bogus'"):
        cfg.validate()
    for name in drake_plant_choices("contact_model"):
        cfg.plant.contact_model = name
        cfg.validate()


# ---------------------------------------------------------------------------- weights
@pytest.fixture
def policy_dir(tmp_path) -> Path:
    return Path(shutil.copytree(BOX_POLICY, tmp_path / "box", ignore=shutil.ignore_patterns("*.png", "*.csv")))


@pytest.fixture
def encoder_dir(tmp_path) -> Path:
    return Path(shutil.copytree(ENCODER, tmp_path / "encoder"))


def _load_policy(d):
    from drake_tactile.rl.policy_io import load_policy

    return load_policy(d)


def _load_encoder(d):
    from drake_tactile.shape.model import ShapeBeliefModel

    return ShapeBeliefModel.from_pretrained(d)


@pytest.mark.parametrize("which", ["policy", "encoder"])
@pytest.mark.parametrize("damage", ["truncated", "header", "data"])
def test_damaged_weights_are_rejected_naming_the_file(policy_dir, encoder_dir, which, damage):
    d, name, load = (
        (policy_dir, "policy.safetensors", _load_policy)
        if which == "policy"
        else (encoder_dir, "model.safetensors", _load_encoder)
    )
    path = d / name
    data = bytearray(path.read_bytes())
    if damage == "truncated":
        data = data[: len(data) // 2]
    elif damage == "header":
        data[8:16] = b"#!garbag"
    else:  # a few bytes of one tensor: the header still parses, so only the checksum sees it
        data[-100:-96] = bytes(b ^ 0x5A for b in data[-100:-96])
    path.write_bytes(bytes(data))
    message = "SHA-256" if damage == "data" else "not a readable safetensors file"
    with pytest.raises(WeightsFileError, match=rf"{name}.*{message}"):
        load(d)


@pytest.mark.parametrize("which", ["policy", "encoder"])
@pytest.mark.parametrize("cut", [0, 30])
def test_empty_or_truncated_json_is_rejected_naming_the_file(policy_dir, encoder_dir, which, cut):
    d, name, load = (
        (policy_dir, "policy.json", _load_policy) if which == "policy" else (encoder_dir, "config.json", _load_encoder)
    )
    path = d / name
    path.write_text(path.read_text()[:cut])
    with pytest.raises(WeightsFileError, match=rf"{name}' \({cut} bytes\) is not valid JSON"):
        load(d)


def test_demo_with_a_damaged_policy_is_exit_status_2(policy_dir, tmp_path, capsys):
    weights = policy_dir / "policy.safetensors"
    weights.write_bytes(weights.read_bytes()[:-1] + b"\0")
    assert main(["demo", "--policy", str(policy_dir), "--steps", "2", "--html", str(tmp_path / "d.html")]) == 2
    assert "policy.safetensors" in capsys.readouterr().err


def test_new_directories_record_checksums_and_old_ones_load_with_a_warning(tmp_path, encoder_dir):
    from stable_baselines3 import SAC

    from drake_tactile.checksums import main as checksums_main
    from drake_tactile.rl.policy_io import POLICY_CONFIG, load_policy, save_policy

    model = SAC("MlpPolicy", "Pendulum-v1", policy_kwargs=dict(net_arch=[8]), device="cpu")
    policy = save_policy(model, tmp_path / "policy")
    recorded = json.loads((policy / POLICY_CONFIG).read_text())["sha256"]
    assert set(recorded) == {"policy.safetensors", "training_state.safetensors"}
    encoder = _load_encoder(encoder_dir).save_pretrained(tmp_path / "encoder2")
    assert set(json.loads((encoder / "config.json").read_text())["sha256"]) == {"model.safetensors"}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_policy(policy)
        _load_encoder(encoder)
    # A directory written before checksums were recorded loads, with a warning that says how to add one.
    doc = json.loads((policy / POLICY_CONFIG).read_text())
    del doc["sha256"]
    (policy / POLICY_CONFIG).write_text(json.dumps(doc))
    with pytest.warns(UnverifiedWeightsWarning, match="python -m drake_tactile.checksums"):
        load_policy(policy)
    assert checksums_main([str(policy)]) == 0
    assert json.loads((policy / POLICY_CONFIG).read_text())["sha256"] == recorded


def test_every_committed_weights_directory_records_checksums_that_match():
    """The committed models load without UnverifiedWeightsWarning (docs/weights_checksums.md)."""
    result = subprocess.run(
        [sys.executable, "-m", "drake_tactile.checksums", "--check", "models"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 0, result.stderr
    listed = sorted(p for p in (ROOT / "models").rglob("*.safetensors"))
    assert listed, "no committed weights?"
    for weights in listed:
        doc = json.loads(
            (weights.parent / ("policy.json" if weights.name != "model.safetensors" else "config.json")).read_text()
        )
        assert weights.name in doc.get("sha256", {}), weights


# ---------------------------------------------------------------------------- CLI arguments
@pytest.mark.parametrize(
    "argv, message",
    [
        (["view", "--port", "99999"], "'99999' is not a port Meshcat can use: give an integer in 1024..65535"),
        (["view", "--port", "80"], "give an integer in 1024..65535"),
        (["demo", "--steps", "0"], "argument --steps: '0': give an integer >= 1"),
        (["demo", "--steps", "-5"], "argument --steps: '-5': give an integer >= 1"),
        (["demo", "--scripted", "--grid", "0"], "argument --grid: '0': give an integer >= 1"),
        (["evaluate", "--episode-steps", "0"], "argument --episode-steps: '0': give an integer >= 1"),
        (["evaluate", "--workers", "0"], "argument --workers: '0': give an integer >= 1"),
    ],
)
def test_out_of_range_arguments_are_usage_errors(argv, message, capsys):
    with pytest.raises(SystemExit) as exited:
        main(argv)
    assert exited.value.code == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "argv, message",
    [
        (
            ["view", "--object", "m.stl", "--size", "0.3"],
            "--size: mesh size 0.3 m is out of range: valid sizes are > 0 and <= 0.2 m",
        ),
        (["demo", "--object", "m.stl", "--size", "nan"], "--size: mesh size nan m is out of range"),
        (["view", "--object", "m.stl", "--scale", "0"], "--scale 0 must be > 0"),
        (
            ["train-policy", "--config", "configs/train/dr.yaml", "--steps", "150", "--out", "OUT"],
            "--steps 150 must be above 100000, where the config's stage before its last ends",
        ),
    ],
)
def test_bad_flags_are_named_by_the_flag(argv, message, capsys, tmp_path):
    argv = [str(tmp_path / a) if a in ("m.stl", "OUT") else a for a in argv]
    assert main(argv) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "OUT").exists()  # refused before anything is written


def test_view_on_a_port_in_use_is_a_clear_error(capsys):
    from drake_tactile.viz import start_meshcat

    taken = start_meshcat()
    assert main(["view", "--object", "box", "--port", str(taken.port()), "--duration", "0"]) == 2
    err = capsys.readouterr().err
    assert f"--port {taken.port()}: Meshcat could not listen on it" in err and "in use" in err


def test_input_errors_are_value_errors_of_one_type():
    from drake_tactile.objects import UnknownObjectError
    from drake_tactile.shape.model import WeightsMismatchError

    for error in (ConfigError, UnknownObjectError, WeightsMismatchError, MeshError, WeightsFileError):
        assert issubclass(error, InputError) and issubclass(error, ValueError)


# ---------------------------------------------------------------------------- training logs


def _logged_steps(run: Path) -> list[int]:
    return [int(line.split(",")[0]) for line in (run / "episodes.csv").read_text().splitlines()[1:]]


def _progress_steps(run: Path) -> list[int]:
    with (run / "logs" / "progress.csv").open() as f:
        return [int(float(r["time/total_timesteps"])) for r in csv.DictReader(f)]


def test_a_run_killed_before_its_first_checkpoint_logs_each_episode_once(tmp_path, monkeypatch):
    from stable_baselines3.common.callbacks import BaseCallback

    from drake_tactile.rl import train

    class KillAt15(BaseCallback):  # as SIGKILL would: no checkpoint, no clean-up
        def _on_step(self) -> bool:
            if self.num_timesteps == 15:
                raise KeyboardInterrupt
            return True

    callbacks = train._callbacks
    monkeypatch.setattr(train, "_callbacks", lambda *a: callbacks(*a) + [KillAt15()])
    cfg = tiny_config(variant="single", object="box", total_steps=20, checkpoint_every=20)
    run = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train.train_policy(cfg, run)
    assert _logged_steps(run) == [10] and train.latest_checkpoint(run) is None
    monkeypatch.setattr(train, "_callbacks", callbacks)
    train.train_policy(cfg, run)  # starts again from 0
    assert _logged_steps(run) == [10, 20]
    assert _progress_steps(run) == [10, 20]


def test_a_resumed_run_keeps_its_progress_log_and_cleans_partial_files(tmp_path, monkeypatch):
    import os
    import signal

    from stable_baselines3.common.callbacks import BaseCallback

    from drake_tactile.rl import train

    class SigtermAt25(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps == 25:
                os.kill(os.getpid(), signal.SIGTERM)
            return True

    callbacks = train._callbacks
    monkeypatch.setattr(train, "_callbacks", lambda *a: [SigtermAt25()] + callbacks(*a))
    cfg = tiny_config(variant="single", object="box", total_steps=40, checkpoint_every=10)
    run = tmp_path / "run"
    with pytest.raises(train.TrainingInterrupted):
        train.train_policy(cfg, run)
    assert _progress_steps(run) == [10, 20]
    # What a second Ctrl+C during a save leaves behind.
    stale = run / "checkpoints" / "sac_replay_buffer_30_steps.partial.pkl"
    stale.write_bytes(b"half a buffer")
    monkeypatch.setattr(train, "_callbacks", callbacks)
    train.train_policy(cfg, run)  # resumes at 25
    assert not stale.exists() and not list((run / "checkpoints").glob("*.partial.*"))
    # The first session's rows kept, none twice; the resumed session's episode (a new one
    # from step 25) ends at 35.
    assert _progress_steps(run) == _logged_steps(run) == [10, 20, 35]


def test_a_second_ctrl_c_while_saving_leaves_no_partial_file(tmp_path, monkeypatch):
    from stable_baselines3 import SAC

    from drake_tactile.rl import train

    def interrupted(self, path):
        Path(path).write_bytes(b"half")
        raise KeyboardInterrupt

    monkeypatch.setattr(SAC, "save_replay_buffer", interrupted)
    cfg = tiny_config(variant="single", object="box", total_steps=20, checkpoint_every=10)
    with pytest.raises(KeyboardInterrupt):
        train.train_policy(cfg, tmp_path / "run")
    assert not list((tmp_path / "run" / "checkpoints").glob("*.partial.*"))


def test_station_config_replace_of_a_bad_type_is_named():
    with pytest.raises(ConfigError, match="object_position = 3 must be a list of 3 numbers"):
        dataclasses.replace(StationConfig(), object_position=3).validate()
    assert np.isfinite(MAX_OBJECT_SIZE)


def test_a_warm_start_from_a_damaged_policy_json_names_it(tmp_path, capsys):
    policy = Path(
        shutil.copytree(
            ROOT / "models" / "policies" / "dr", tmp_path / "dr", ignore=shutil.ignore_patterns("*.png", "*.csv")
        )
    )
    (policy / "policy.json").write_text("{")
    assert (
        main(
            [
                "train-policy",
                "--variant",
                "dr",
                "--init-from",
                str(policy),
                "--out",
                str(tmp_path / "run"),
                "--steps",
                "10",
            ]
        )
        == 2
    )
    assert "policy.json' (1 bytes) is not valid JSON" in capsys.readouterr().err
