"""Training a policy on a shape corpus (TrainConfig.objects): a new corpus shape at each
reset through the station's mesh slot, recorded by name in the episode log."""

from __future__ import annotations

import csv

import pytest

from drake_tactile.config import ConfigError
from drake_tactile.rl.train import TrainConfig, train_policy


def test_dr_trains_on_corpus_shapes_and_logs_their_names(tmp_path):
    cfg = TrainConfig(
        variant="dr",
        objects="corpus:train:3",
        total_steps=24,
        episode_steps=6,
        learning_starts=8,
        batch_size=8,
        net_arch=[16, 16],
        checkpoint_every=24,
        buffer_size=500,
    )
    policy_dir = train_policy(cfg, tmp_path / "run")
    assert (policy_dir / "policy.safetensors").is_file()
    rows = list(csv.DictReader((tmp_path / "run" / "episodes.csv").open()))
    assert len(rows) == 4
    drawn = {r["object"] for r in rows}
    assert drawn <= {"train_0000_box", "train_0001_sphere", "train_0002_cylinder"}, drawn


@pytest.mark.parametrize(
    "changes,match",
    [
        (dict(variant="single", object="box", objects="corpus:train"), "single"),
        (dict(variant="dr", objects="my_folder"), "corpus spec"),
        (dict(variant="sdp", objects="corpus:train", object_weights=[1, 1, 1, 1, 3]), "object_weights"),
    ],
)
def test_bad_corpus_objects_are_named(changes, match):
    with pytest.raises(ConfigError, match=match):
        TrainConfig(**changes).validate()
