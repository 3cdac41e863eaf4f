"""The adoption rule of a cheaper training recipe (docs/learner.md)."""

import json

import pytest

from drake_tactile.rl.recipe_adoption import judge_adoption, write_adoption

OBJECTS = ("box", "ball", "cylinder", "bell", "cone", "screw", "tetrahedron", "diamond")
PAIRS = {"sdp_60k": "sdp", "dr_60k": "dr"}


def _results(sdp_60k_below: int) -> dict:
    """Four columns over the 8 objects, 3 trials each: dr_60k ties dr everywhere; sdp_60k is
    far below sdp on the first ``sdp_60k_below`` objects and within noise on the rest."""
    table = {}
    for i, row in enumerate(OBJECTS):
        low = i < sdp_60k_below
        table[row] = {
            "sdp": [500.0, 510.0, 490.0],
            "sdp_60k": [300.0, 310.0, 290.0] if low else [480.0, 520.0, 470.0],
            "dr": [400.0, 420.0, 380.0],
            "dr_60k": [410.0, 390.0, 400.0],
        }
    return {"contact_points": table}


@pytest.mark.parametrize(("below", "adopted"), [(0, True), (2, True), (3, False)])
def test_each_candidate_must_not_be_below_on_6_of_8_objects(below, adopted):
    a = judge_adoption(_results(below), PAIRS)
    assert a.needed == 6
    assert a.below("sdp_60k") == list(OBJECTS[:below]) and a.below("dr_60k") == []
    assert a.passed == {"sdp_60k": adopted, "dr_60k": True} and a.adopted is adopted


def test_noise_is_the_standard_error_of_the_difference():
    # 500 - 480 = 20 apart: within 2 se when the trials spread, beyond it when they do not.
    spread = {"box": {"a": [460.0, 500.0, 480.0], "b": [520.0, 480.0, 500.0]}}
    tight = {"box": {"a": [479.0, 481.0, 480.0], "b": [499.0, 501.0, 500.0]}}
    assert judge_adoption({"contact_points": spread}, {"a": "b"}).below("a") == []
    assert judge_adoption({"contact_points": tight}, {"a": "b"}).below("a") == ["box"]


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="no column 'dr_60k'; their columns are dr, sdp, sdp_60k"):
        judge_adoption({"contact_points": {"box": {"sdp": [1, 2], "sdp_60k": [1, 2], "dr": [1, 2]}}}, PAIRS)
    with pytest.raises(ValueError, match="no 'contact_points'"):
        judge_adoption({}, PAIRS)
    with pytest.raises(ValueError, match="'box' has 1 trial"):
        judge_adoption({"contact_points": {"box": {"a": [1.0], "b": [2.0, 3.0]}}}, {"a": "b"})
    with pytest.raises(ValueError, match=r"share 0 must be in \(0, 1\]"):
        judge_adoption(_results(0), PAIRS, share=0)


def test_written_files_say_the_result(tmp_path):
    paths = write_adoption(judge_adoption(_results(3), PAIRS), tmp_path, "intro line")
    md = paths["md"].read_text()
    assert "intro line" in md and "**Not adopted**" in md
    assert "| sdp_60k | sdp | 5 of 8 | 6 | no |" in md and "| dr_60k | dr | 8 of 8 | 6 | yes |" in md
    summary = json.loads(paths["json"].read_text())
    assert summary["adopted"] is False and summary["candidates"]["sdp_60k"]["below"] == ["box", "ball", "cylinder"]
    assert paths["png"].stat().st_size > 0
