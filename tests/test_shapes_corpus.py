"""The shape corpus (drake_tactile.shapes): families, splits, folders, specs, CLI."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest
import trimesh

from drake_tactile.shapes import (
    ALL_FAMILIES,
    CLASSIC_FAMILIES,
    SPLITS,
    CorpusShape,
    ShapeCorpus,
    load_objects_spec,
    solid_problem,
)


def _digest(mesh: trimesh.Trimesh) -> str:
    return hashlib.sha256(np.ascontiguousarray(mesh.vertices).tobytes() + mesh.faces.tobytes()).hexdigest()


def _assert_corpus_solid(mesh: trimesh.Trimesh, label: str) -> None:
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.volume > 0, label
    assert mesh.body_count == 1, label
    lo, hi = mesh.bounds
    assert abs(lo[2]) < 1e-9, label  # base on z = 0
    assert np.allclose((lo[:2] + hi[:2]) / 2, 0, atol=1e-9), label  # footprint centred
    assert 0.05 - 1e-9 <= mesh.extents.max() <= 0.15 + 1e-9, label
    assert len(mesh.faces) <= 6000, label


def test_api_constants_and_defaults():
    assert SPLITS == ("train", "val", "test")
    assert set(CLASSIC_FAMILIES) < set(ALL_FAMILIES) and len(ALL_FAMILIES) == 19
    corpus = ShapeCorpus.procedural(seed=0)
    assert corpus.splits == SPLITS
    assert [len(corpus.split(s)) for s in SPLITS] == [4000, 200, 500]
    small = ShapeCorpus(seed=1, n_train=7, n_val=2, n_test=3)
    assert [len(small.split(s)) for s in SPLITS] == [7, 2, 3]


@pytest.mark.parametrize("family", ALL_FAMILIES)
def test_every_family_gives_corpus_solids_in_frame_o(family):
    corpus = ShapeCorpus(seed=0, families=(family,))
    for i in range(3):
        s = corpus.split("test")[i]
        assert s.family == family and s.name == f"test_{i:04d}_{family}"
        _assert_corpus_solid(s.mesh, s.name)
        assert solid_problem(s.mesh) is None


def test_shapes_are_deterministic_and_distinct():
    a = ShapeCorpus.procedural(seed=0).split("train")
    b = ShapeCorpus.procedural(seed=0).split("train")
    for i in (0, 5, 18, 123):
        assert a[i].name == b[i].name and np.array_equal(a[i].mesh.vertices, b[i].mesh.vertices)
    # Same family (i and i + 19), different index -> a different shape; another seed too.
    assert a[3].family == a[22].family and _digest(a[3].mesh) != _digest(a[22].mesh)
    other = ShapeCorpus.procedural(seed=1).split("train")
    assert _digest(other[3].mesh) != _digest(a[3].mesh)
    # The families cycle through a split.
    assert [a[i].family for i in range(len(ALL_FAMILIES))] == list(ALL_FAMILIES)


def test_split_shape_depends_on_its_index_only():
    fresh = ShapeCorpus.procedural(seed=0).split("test")[37]
    corpus = ShapeCorpus.procedural(seed=0)
    for i in range(40):
        corpus.split("train")[i]
    corpus.split("val")[3]
    again = corpus.split("test")[37]
    assert again.name == fresh.name == f"test_0037_{ALL_FAMILIES[37 % 19]}"
    assert np.array_equal(again.mesh.vertices, fresh.mesh.vertices)
    assert np.array_equal(ShapeCorpus(seed=0, n_test=40).split("test")[37].mesh.vertices, fresh.mesh.vertices)


def test_splits_are_disjoint():
    corpus = ShapeCorpus.procedural(seed=0)
    digests = {s: {_digest(corpus.split(s)[i].mesh) for i in range(19)} for s in SPLITS}
    assert all(len(d) == 19 for d in digests.values())
    assert not digests["train"] & digests["val"] and not digests["train"] & digests["test"]
    assert not digests["val"] & digests["test"]
    names = [corpus.split(s)[0].name for s in SPLITS]
    assert len(set(names)) == 3


def test_split_sequence_protocol():
    split = ShapeCorpus(seed=0, n_train=0, n_val=0, n_test=4).split("test")
    shapes = list(split)
    assert len(shapes) == 4 and all(isinstance(s, CorpusShape) for s in shapes)
    assert split[-1] is split[3] and [s.name for s in split[1:3]] == [shapes[1].name, shapes[2].name]
    with pytest.raises(IndexError, match="out of range"):
        split[4]
    assert len(ShapeCorpus(seed=0, n_train=0).split("train")) == 0


def test_corpus_poses_are_not_only_yaws():
    from drake_tactile.shapes.corpus import _orient

    # A 1 x 2 x 3 box keeps height 3 under a yaw; on its side or on a hull face it is 1 or 2 high.
    heights = set()
    for k in range(40):
        m = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
        _orient(m, np.random.default_rng([3, k]))
        heights.add(round(float(m.extents[2]), 6))
    assert {1.0, 2.0, 3.0} <= heights, heights


def test_corpus_pickles_for_worker_processes():
    import pickle

    corpus = pickle.loads(pickle.dumps(ShapeCorpus(seed=2, n_test=5)))
    assert np.array_equal(corpus.split("test")[4].mesh.vertices, ShapeCorpus(seed=2).split("test")[4].mesh.vertices)


def test_write_gives_a_loadable_obj(tmp_path):
    s = ShapeCorpus.procedural(seed=0).split("val")[4]
    path = s.write(tmp_path / "meshes")
    assert path == tmp_path / "meshes" / f"{s.name}.obj"
    back = trimesh.load(path, force="mesh")
    assert back.is_watertight and np.allclose(back.bounds, s.mesh.bounds, atol=1e-6)


def test_folder_corpus(tmp_path):
    import pickle

    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0))
    (tmp_path / "mugs").mkdir()
    box.export(tmp_path / "mugs" / "a.obj")
    trimesh.creation.icosphere().export(tmp_path / "ball.stl")
    trimesh.creation.icosphere().export(tmp_path / "ball.obj")  # same stem, other format
    (tmp_path / "notes.txt").write_text("not a mesh")
    corpus = ShapeCorpus.from_folder(tmp_path, size=0.12)
    assert corpus.splits == ("all",)
    shapes = list(corpus.split("all"))
    assert [s.name for s in shapes] == ["ball.obj", "ball.stl", "mugs__a"]
    assert [s.family for s in shapes] == ["ball", "ball", "mugs"]
    for s in shapes:
        assert math.isclose(s.mesh.extents.max(), 0.12, rel_tol=1e-6) and abs(s.mesh.bounds[0, 2]) < 1e-9
        assert s.source is not None and s.source.parent.is_relative_to(tmp_path)
    kept = ShapeCorpus.from_folder(tmp_path).split("all")[2]
    assert math.isclose(kept.mesh.extents.max(), 3.0, rel_tol=1e-6)
    # train / val / test sub-folders are the splits.
    for split in ("train", "test"):
        (tmp_path / "split" / split).mkdir(parents=True)
        box.export(tmp_path / "split" / split / f"{split}_box.stl")
    sc = pickle.loads(pickle.dumps(ShapeCorpus.from_folder(tmp_path / "split", size=0.1)))
    assert sc.splits == ("train", "test") and sc.split("test")[0].name == "test_box"


def test_procedural_shapes_cycle_the_classic_families():
    from drake_tactile.shapes import procedural_shapes

    shapes = procedural_shapes(3, seed=4)
    assert [s.name for s in shapes] == ["box_0000", "sphere_0001", "cylinder_0002"]
    assert shapes[1].category == "sphere"


def test_objects_spec():
    shapes = load_objects_spec("corpus:test:3")
    ref = ShapeCorpus.procedural(seed=0).split("test")
    assert [s.name for s in shapes] == [ref[i].name for i in range(3)]
    seeded = load_objects_spec("corpus:val:2@seed=3")
    assert np.array_equal(seeded[1].mesh.vertices, ShapeCorpus.procedural(seed=3).split("val")[1].mesh.vertices)


def test_errors_name_the_bad_value_and_the_valid_ones(tmp_path):
    corpus = ShapeCorpus.procedural(seed=0)
    with pytest.raises(ValueError, match=r"'tst'.*train, val, test"):
        corpus.split("tst")
    with pytest.raises(ValueError, match=r"'blob'.*superquadric"):
        ShapeCorpus(seed=0, families=("box", "blob"))
    with pytest.raises(ValueError, match="n_test -1"):
        ShapeCorpus(seed=0, n_test=-1)
    with pytest.raises(ValueError, match="size range"):
        ShapeCorpus(seed=0, size_range=(0.1, 0.05))
    for bad, what in [
        ("corpus", "corpus:SPLIT"),
        ("test:5", "corpus:SPLIT"),
        ("corpus:tst:5", "'tst'"),
        ("corpus:test:0", "'0'"),
        ("corpus:test:x", "'x'"),
        ("corpus:test:5@seed=q", "'q'"),
        ("corpus:val:201", "has 200"),
    ]:
        with pytest.raises(ValueError, match=what):
            load_objects_spec(bad)
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "readme.txt").write_text("no meshes")
    with pytest.raises(ValueError, match=r"holds no \.obj, \.stl"):
        ShapeCorpus.from_folder(tmp_path / "empty")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        ShapeCorpus.from_folder(tmp_path / "nope")
    trimesh.creation.box().export(tmp_path / "one.stl")
    with pytest.raises(ValueError, match=r"'test'; valid splits are all"):
        ShapeCorpus.from_folder(tmp_path).split("test")
    with pytest.raises(ValueError, match="is a file, not a folder"):
        ShapeCorpus.from_folder(tmp_path / "one.stl")
    with pytest.raises(ValueError, match="mesh size -1"):
        ShapeCorpus.from_folder(tmp_path, size=-1)


def test_cli_corpus_lists_writes_and_draws(tmp_path, capsys):
    import json

    from drake_tactile.cli import main

    rc = main(
        [
            "corpus",
            "--split",
            "val",
            "--n",
            "3",
            "--start",
            "2",
            "--write",
            str(tmp_path / "m"),
            "--gallery",
            str(tmp_path / "g.png"),
            "--json",
        ]
    )
    assert rc == 0
    out = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert [r["name"] for r in out["shapes"]] == ["val_0002_cylinder", "val_0003_cone", "val_0004_bell"]
    assert all(r["watertight"] for r in out["shapes"])
    assert len(list((tmp_path / "m").glob("*.obj"))) == 3 and (tmp_path / "g.png").stat().st_size > 1000
    assert main(["corpus", "--split", "nope"]) == 2
    assert "valid splits are train, val, test" in capsys.readouterr().err


def test_corpus_stats_reports_every_family_and_disjoint_splits(tmp_path):
    import json

    from drake_tactile.cli import main
    from drake_tactile.shapes import ALL_FAMILIES

    out = tmp_path / "stats.json"
    assert main(["corpus-stats", "--n", "19", "--draws", "1", "--out", str(out)]) == 0
    stats = json.loads(out.read_text())
    assert {s: t["shapes"] for s, t in stats["timing"].items()} == {"train": 19, "val": 19, "test": 19}
    assert stats["failed_checks"] == [] and set(stats["shared_between_splits"].values()) == {0}
    assert set(stats["families"]) == set(ALL_FAMILIES)
    assert main(["corpus-stats", "--n", "0"]) == 2
