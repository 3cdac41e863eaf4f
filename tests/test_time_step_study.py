"""The time-step study's acceptance rule and the baseline StationConfig it compares against."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from drake_tactile.config import StationConfig, load_config

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def study():
    spec = importlib.util.spec_from_file_location("time_step_study", ROOT / "benchmarks" / "time_step_study.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _rows(label, objects, points, touches, distances, failures=0, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for obj in objects:
        for trial in range(3):
            rows.append(
                {
                    "object": obj,
                    "config": label,
                    "trial": trial,
                    "contact_points": int(points + rng.integers(-5, 6)),
                    "touch_samples": int(touches),
                    "surface_distance_mm": list(distances),
                    "first_point": [0.45, 0.0, 0.1 + 1e-3 * trial],
                    "simulator_failures": failures,
                    "cpu_s": 1.0,
                }
            )
    return rows


def test_rule_accepts_an_equivalent_candidate_and_rejects_shifted_ones(study):
    objects = ["box", "cone"]
    ref = _rows("0.01", objects, 500, 1000, [0.05, 0.1, 0.7])
    same = _rows("0.02", objects, 500, 1000, [0.05, 0.1, 0.7], seed=1)
    v = study.verdict(ref + same, objects, "0.02")
    assert v["accepted"], v["checks"]

    more = _rows("0.025", objects, 650, 1000, [0.05, 0.1, 0.7], seed=1)  # +30% contact points
    v = study.verdict(ref + more, objects, "0.025")
    assert not v["accepted"]
    assert not v["checks"]["pooled_contact_points_within_15pct"]
    assert not v["checks"]["per_object_contact_points_within_3se"]

    off_surface = _rows("0.02u", objects, 500, 1000, [0.9, 1.0, 2.5], seed=1)  # points 1 mm further out
    v = study.verdict(ref + off_surface, objects, "0.02u")
    assert not v["checks"]["median_surface_distance_within_0.5mm"] and not v["accepted"]

    failing = _rows("0.025u", objects, 500, 1000, [0.05, 0.1, 0.7], failures=1, seed=1)
    assert not study.verdict(ref + failing, objects, "0.025u")["accepted"]


def test_config_labels_round_trip(study):
    for dt, sampled in ((0.01, True), (0.025, False)):
        assert study.parse_label(study.config_label(dt, sampled)) == (dt, sampled)
    assert study.config_label(0.02, False) == "0.02u"


def test_baseline_config_is_main_at_56b974d():
    """The side-by-side baseline: 0.01 s with sampled output ports; today's default plant
    differs from it only in the port setting chosen by the study."""
    baseline = load_config(ROOT / "configs" / "station" / "main_56b974d.yaml")
    default = StationConfig()
    assert baseline.plant.time_step == default.plant.time_step == 0.01
    assert baseline.plant.use_sampled_output_ports and not default.plant.use_sampled_output_ports
    baseline.plant.use_sampled_output_ports = False
    from drake_tactile.config import dump_config

    assert dump_config(baseline.plant) == dump_config(default.plant)
