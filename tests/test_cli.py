"""The drake-tactile command line: view, demo and their errors."""

from __future__ import annotations

import subprocess
import sys

import pytest

from drake_tactile.cli import main


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "drake_tactile.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def test_view_prints_a_localhost_meshcat_url():
    result = run_cli("view", "--object", "tetrahedron", "--duration", "0.2")
    assert result.returncode == 0, result.stderr
    assert "Meshcat: http://localhost:" in result.stdout


def test_view_html_writes_a_standalone_replay(tmp_path):
    out = tmp_path / "ball.html"
    result = run_cli("view", "--object", "ball", "--html", str(out))
    assert result.returncode == 0, result.stderr
    html = out.read_text()
    assert html.startswith("<!DOCTYPE html>") or "<html" in html[:200]
    assert "animation" in html.lower()  # the recorded motion is in the page
    assert "ws://" not in html.split("<script")[0]  # nothing to connect to: standalone


def test_unknown_object_is_a_clear_error(capsys):
    assert main(["view", "--object", "sphere"]) == 2
    err = capsys.readouterr().err
    assert "unknown object 'sphere'" in err and "box, ball, cylinder" in err


def test_missing_mesh_is_a_clear_error(capsys, tmp_path):
    assert main(["view", "--object", str(tmp_path / "part.stl")]) == 2
    assert "does not exist" in capsys.readouterr().err


def test_demo_without_a_policy_says_what_to_do(capsys, tmp_path):
    assert main(["demo", "--policy", str(tmp_path), "--html", str(tmp_path / "d.html")]) == 2
    assert "train-policy" in capsys.readouterr().err


def test_policy_demo_is_seeded_and_writes_a_replay(tmp_path):
    from drake_tactile.demo import run_policy_demo

    a = run_policy_demo(tmp_path / "a.html", "ball", steps=3, progress=False, seed=1)
    b = run_policy_demo(tmp_path / "b.html", "ball", steps=3, progress=False, seed=1)
    mean = run_policy_demo(tmp_path / "m.html", "ball", steps=3, progress=False, seed=None)
    assert a["information_gain"] == b["information_gain"] > 0
    assert a["actions"] == "sampled (seed 1)" and mean["actions"] == "mean"
    assert a["policy"] == "sdp" and set(a["belief"]) == {"box", "ball", "cylinder", "bell", "cone"}
    assert (tmp_path / "a.html").stat().st_size > 100_000


def test_a_robot_only_policy_demo_draws_the_corpus_encoders_shape_from_z(tmp_path):
    from drake_tactile.demo import run_policy_demo
    from drake_tactile.exploration import load_shape_model
    from drake_tactile.meshcat_layers import shape_code
    from drake_tactile.resources import general_encoder_dir, models_dir, station_encoder_dir

    # The station encoder's memory holds whole objects, which z' completes a touch to; the
    # general encoder's z from touches is the closer shape on unseen objects.
    assert shape_code(load_shape_model(station_encoder_dir())) == "z_completed"
    assert shape_code(load_shape_model(general_encoder_dir())) == "z"
    dr = models_dir("policies", "dr_gen_touch")
    out = run_policy_demo(tmp_path / "dr.html", "ball", dr, steps=2, progress=False, seed=0)
    assert out["encoder"] == str(general_encoder_dir())
    assert set(out["belief"]) == {"box", "ball", "cylinder", "bell", "cone"}
    assert (
        "predicted shape: points of the encoder&#x27;s shape from the points touched"
        in (tmp_path / "dr.html").read_text()
    )  # the legend, escaped in the page
    station = run_policy_demo(tmp_path / "s.html", "ball", dr, steps=2, progress=False, encoder=station_encoder_dir())
    assert station["encoder"] == str(station_encoder_dir()) and station["contact_points"] == out["contact_points"]
    with pytest.raises(ValueError, match="reads its own encoder"):
        run_policy_demo(tmp_path / "x.html", "ball", steps=2, progress=False, encoder=station_encoder_dir())


def test_every_help_page_formats():
    # A help string is a %-format: a bare % in one breaks `drake-tactile --help`.
    import argparse

    from drake_tactile.cli import build_parser

    parser = build_parser()
    assert "evaluate" in parser.format_help()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    for name, sub in commands.choices.items():
        assert sub.format_help().startswith("usage: "), name


def test_demo_takes_a_policy_name_and_names_the_available_ones(tmp_path, capsys):
    from drake_tactile.demo import run_policy_demo

    out = run_policy_demo(tmp_path / "d.html", "ball", "dr_gen_touch", steps=1, progress=False)
    assert out["policy"] == "dr_gen_touch"
    assert main(["demo", "--policy", "dr_gen_tuoch", "--steps", "1", "--html", str(tmp_path / "x.html")]) == 2
    err = capsys.readouterr().err
    assert "no policy 'dr_gen_tuoch'" in err and "dr_gen_touch" in err and "train-policy" in err


def test_demo_on_a_mesh_names_it_and_takes_an_encoder_through_the_cli(tmp_path, capsys, monkeypatch):
    import trimesh

    from drake_tactile.resources import station_encoder_dir

    mesh = tmp_path / "ring.stl"
    trimesh.creation.annulus(0.02, 0.05, 0.03).export(mesh)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "dr_gen_touch").mkdir()  # a stray folder of the policy's name is not the policy
    args = ["demo", "--policy", "dr_gen_touch", "--object", str(mesh), "--steps", "1", "--html", "d.html"]
    assert main(args + ["--encoder", str(station_encoder_dir())]) == 0
    out = capsys.readouterr().out
    assert "mesh:ring" in out and str(station_encoder_dir().resolve()) in out
    assert "the object explored: mesh:ring" in (tmp_path / "d.html").read_text()
    assert main(["demo", "--scripted", "--encoder", "x", "--html", "s.html"]) == 2
    assert "--encoder 'x' is for a policy demo" in capsys.readouterr().err


def test_an_interrupted_command_says_what_is_kept(monkeypatch, capsys):
    import drake_tactile.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "cmd_view", interrupted)
    assert main(["view", "--object", "box"]) == 130
    assert "interrupted; what was saved is kept" in capsys.readouterr().err
