"""Training a policy on a shape corpus (TrainConfig.objects): a new corpus shape at each
reset through the station's mesh slot, recorded by name in the episode log."""

from __future__ import annotations

import csv

import pytest
from tiny_sac import tiny_config

from drake_tactile.config import ConfigError, load_config
from drake_tactile.rl.train import TrainConfig, train_policy


def test_dr_trains_on_corpus_shapes_and_logs_their_names(tmp_path):
    cfg = tiny_config(
        objects="corpus:train:3",
        total_steps=24,
        episode_steps=6,
        learning_starts=8,
        checkpoint_every=24,
        buffer_size=500,
    )
    policy_dir = train_policy(cfg, tmp_path / "run")
    assert (policy_dir / "policy.safetensors").is_file()
    rows = list(csv.DictReader((tmp_path / "run" / "episodes.csv").open()))
    assert len(rows) == 4
    drawn = {r["object"] for r in rows}
    assert drawn <= {"train_0000_box", "train_0001_sphere", "train_0002_cylinder"}, drawn


def _write_user_meshes(folder):
    """Two meshes in the user's own units (about 1 unit across), as a CAD export gives them."""
    import trimesh

    folder.mkdir(parents=True)
    trimesh.creation.box(extents=(1.0, 0.6, 0.4)).export(folder / "cube.stl")
    trimesh.creation.cylinder(radius=0.3, height=1.0).export(folder / "can.obj")
    return folder


def test_dr_trains_on_a_folder_of_the_users_meshes(tmp_path):
    from drake_tactile.cli import main
    from drake_tactile.rl.policy_io import load_policy

    meshes = _write_user_meshes(tmp_path / "my_meshes")
    run = tmp_path / "run"
    small = tmp_path / "small.yaml"
    small.write_text(
        "variant: dr\ntotal_steps: 24\nepisode_steps: 6\nlearning_starts: 8\nbatch_size: 8\n"
        "net_arch: [16, 16]\ncheckpoint_every: 24\nbuffer_size: 500\n"
    )
    args = ["train-policy", "--config", str(small), "--objects", str(meshes), "--size", "0.1", "--name", "my_dr"]
    assert main(args + ["--out", str(run)]) == 0
    rows = list(csv.DictReader((run / "episodes.csv").open()))
    assert {r["object"] for r in rows} <= {"cube", "can"} and rows
    saved = load_config(run / "config.yaml", TrainConfig)
    assert (saved.objects, saved.mesh_size) == (str(meshes), 0.1)
    policy = load_policy(run / "policy").config
    assert (policy["objects"], policy["name"]) == (str(meshes), "my_dr")
    # Each mesh is fitted to the size: its largest extent is 0.1 m, whatever its units.
    shapes = saved.env_kwargs()["objects"]
    assert len(shapes) == 2
    assert [max(s.mesh.extents) for s in shapes] == pytest.approx([0.1, 0.1])


def test_a_single_mesh_file_is_a_training_set_of_one(tmp_path):
    meshes = _write_user_meshes(tmp_path / "m")
    shapes = TrainConfig(variant="sdp", objects=str(meshes / "can.obj")).validate().env_kwargs()["objects"]
    assert [s.name for s in shapes] == ["can"]
    assert max(shapes[0].mesh.extents) == pytest.approx(0.12)  # the default size, as evaluate's


@pytest.mark.parametrize(
    "changes,match",
    [
        (dict(variant="single", object="box", objects="corpus:train"), "single"),
        (
            dict(variant="dr", objects="my_folder"),
            "objects: 'my_folder' is neither a folder nor a mesh file.*and does not exist",
        ),
        (dict(variant="dr", objects="missing.stl"), "mesh file 'missing.stl' does not exist"),
        (dict(variant="dr", objects="my_meshes", mesh_size=0.5), "mesh_size: mesh size 0.5 m is out of range"),
        (dict(variant="dr", objects="corpus:train", mesh_size=0.1), "mesh_size 0.1 is for mesh files"),
        (dict(variant="dr", objects="corpus:trian"), "unknown corpus split 'trian'"),
        (dict(variant="dr", objects=""), "objects path '' is empty"),
        (dict(variant="sdp", objects="corpus:train", object_weights=[1, 1, 1, 1, 3]), "object_weights"),
    ],
)
def test_bad_corpus_objects_are_named(changes, match):
    with pytest.raises(ConfigError, match=match):
        TrainConfig(**changes).validate()


def test_a_split_mesh_folder_trains_on_its_train_folder_only(tmp_path):
    _write_user_meshes(tmp_path / "parts" / "train")
    _write_user_meshes(tmp_path / "parts" / "test")
    (tmp_path / "parts" / "test" / "can.obj").rename(tmp_path / "parts" / "test" / "held_out.obj")
    shapes = TrainConfig(variant="dr", objects=str(tmp_path / "parts")).validate().env_kwargs()["objects"]
    assert sorted(s.name for s in shapes) == ["can", "cube"]
    (tmp_path / "only_test" / "test").mkdir(parents=True)
    (tmp_path / "parts" / "test" / "cube.stl").rename(tmp_path / "only_test" / "test" / "cube.stl")
    with pytest.raises(ConfigError, match="has test sub-folders but no train/"):
        TrainConfig(variant="dr", objects=str(tmp_path / "only_test")).validate()


def test_a_broken_mesh_is_named_before_training(tmp_path):
    meshes = _write_user_meshes(tmp_path / "m")
    (meshes / "broken.stl").write_text("solid nothing\nendsolid nothing\n")
    cfg = TrainConfig(variant="dr", objects=str(meshes), total_steps=24, episode_steps=6).validate()
    with pytest.raises(ConfigError, match="cannot be used: .*broken.stl"):
        train_policy(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()  # nothing started


def test_an_empty_mesh_folder_is_named(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ConfigError, match="holds no"):
        TrainConfig(variant="dr", objects=str(tmp_path / "empty")).validate()
