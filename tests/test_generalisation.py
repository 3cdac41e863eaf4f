"""The generalisation rule of docs/corpus_policies.md (drake_tactile.rl.generalisation)."""

import json
import shutil

import pytest

from drake_tactile.rl.generalisation import (
    between_seeds,
    extremes,
    judge,
    plot_shapes,
    plot_verdict,
    verdict_markdown,
    write_seed_summary,
)


def _results(points: dict, coverage: dict) -> dict:
    return {"contact_points": points, "coverage": coverage}


def _corpus(rows):
    """rows: shape -> (a points, b points, a coverage, b coverage), one trial each."""
    pts = {s: {"sdp_gen": [r[0]], "dr_gen": [r[1]]} for s, r in rows.items()}
    cov = {s: {"sdp_gen": [r[2]], "dr_gen": [r[3]]} for s, r in rows.items()}
    return _results(pts, cov)


def _library(rows):
    """rows: object -> (a trials, b trials)."""
    pts = {o: {"sdp_gen": a, "dr_gen": b} for o, (a, b) in rows.items()}
    return _results(pts, {o: {"sdp_gen": [0.1] * len(a), "dr_gen": [0.1] * len(b)} for o, (a, b) in rows.items()})


def test_a_win_needs_both_contact_points_and_coverage():
    corpus = _corpus(
        {
            "s0": (200, 100, 0.3, 0.2),  # win
            "s1": (200, 100, 0.1, 0.2),  # more points, less coverage: no win
            "s2": (40, 100, 0.1, 0.2),  # collapse: below half
            "s3": (60, 100, 0.3, 0.2),  # less points: no win, no collapse
            "s4": (300, 100, 0.5, 0.2),  # win
        }
    )
    library = _library({"box": ([500, 510, 490], [500, 505, 495])})
    v = judge(corpus, library)
    assert v.wins == 2 and v.wins_needed == 4
    assert v.collapses == ["s2"]
    assert v.passed == {"above on the corpus": False, "never collapses": False, "not below on the library": True}


def test_all_parts_pass():
    corpus = _corpus({f"s{i}": (200 + i, 100, 0.3, 0.2) for i in range(5)})
    library = _library({"box": ([500, 510], [505, 500])})
    v = judge(corpus, library)
    assert v.wins == 5 and all(v.passed.values())


def test_library_below_only_beyond_trial_noise():
    noisy = ([400, 600, 500], [520, 560, 540])  # lower mean, but within 2 se
    clear = ([400, 401, 402], [600, 601, 602])  # far below
    v = judge(_corpus({"s": (2, 1, 0.2, 0.1)}), _library({"ball": noisy, "cone": clear}))
    assert v.below == ["cone"]
    assert not v.passed["not below on the library"]


def test_bad_input_is_named():
    corpus = _corpus({"s": (2, 1, 0.2, 0.1)})
    with pytest.raises(ValueError, match="no column 'sdp'"):
        judge(corpus, _library({"box": ([1, 2], [1, 2])}), a="sdp")
    with pytest.raises(ValueError, match="1 trial"):
        judge(corpus, _library({"box": ([1], [1])}))
    with pytest.raises(ValueError, match="share"):
        judge(corpus, _library({"box": ([1, 2], [1, 2])}), share=0)
    with pytest.raises(ValueError, match="coverage"):
        judge({"contact_points": {}}, _library({"box": ([1, 2], [1, 2])}))


def test_markdown_and_plot(tmp_path):
    v = judge(_corpus({"s0": (200, 100, 0.3, 0.2), "s1": (10, 100, 0.1, 0.2)}), _library({"box": ([1, 2], [1, 2])}))
    md = verdict_markdown(v)
    assert "1 of 2 (needed 2)" in md and "s1 | 10.0 | 100.0" in md and "(collapse)" in md
    assert plot_verdict(v, tmp_path / "v.png").stat().st_size > 1000
    json.dumps(v.passed)


def test_the_shape_figure_draws_the_worst_and_best_shapes(tmp_path):
    """Sorted by a's points relative to b's: the worst and the best n, none twice; every
    row needs its mesh."""
    from drake_tactile.shapes import load_objects_spec

    shapes = load_objects_spec("corpus:test:5")
    ratios = [0.5, 2.0, 1.0, 0.9, 1.5]  # a's points over b's, per shape
    corpus = _corpus({s.name: (100 * r, 100, 0.2, 0.2) for s, r in zip(shapes, ratios)})
    v = judge(corpus, _library({"box": ([1, 2], [1, 2])}))
    assert extremes(v, 2) == ([0, 3], [4, 1])
    assert extremes(v, 4) == ([0, 3], [4, 1])  # at most half of the shapes at each end
    assert extremes(v, 1) == ([0], [1])
    with pytest.raises(ValueError, match="n = 0 shapes at each end must be an integer >= 1"):
        extremes(v, 0)
    assert plot_shapes(v, shapes, tmp_path / "shapes.png", n=2).stat().st_size > 10_000
    with pytest.raises(ValueError, match=f"no mesh for the verdict's shape\\(s\\) {shapes[4].name}"):
        plot_shapes(v, shapes[:4], tmp_path / "missing.png")


def test_seed_summary_counts_seeds_and_shapes_above_the_reference(tmp_path):
    """Per seed: a's mean points less b's over the corpus shapes, and the shapes on which b
    has more mean points than the reference column; over seeds, how many have a below b."""
    for seed, (a_points, ref_points) in enumerate([((50, 250), (90, 90)), ((50, 50), (150, 50))]):
        corpus = _corpus({f"s{i}": (a_points[i], 100, 0.3, 0.2) for i in range(2)})
        for i, shape in enumerate(corpus["contact_points"]):
            corpus["contact_points"][shape]["dr"] = [ref_points[i]]
            corpus["coverage"][shape]["dr"] = [0.1]
        library = _library({"box": ([1, 2], [1, 2])})
        library["contact_points"]["box"]["dr"] = library["coverage"]["box"]["dr"] = [1, 2]
        for part, results in (("corpus", corpus), ("library", library)):
            (tmp_path / f"seed{seed}" / part).mkdir(parents=True)
            (tmp_path / f"seed{seed}" / part / "results.json").write_text(json.dumps(results))
    paths = write_seed_summary(tmp_path, reference="dr")
    summary = json.loads(paths["json"].read_text())
    seeds = summary["seeds"]
    assert (seeds["seed 0"]["points_difference"], seeds["seed 1"]["points_difference"]) == (50.0, -50.0)
    assert (seeds["seed 0"]["above_reference"], seeds["seed 1"]["above_reference"]) == (2, 1)
    assert summary["fewer_points_in"] == 1
    md = paths["md"].read_text()
    assert "| sdp_gen − dr_gen points | shapes dr_gen > dr in points |" in md
    assert "| +50.0 | 2 of 2 |" in md and "| -50.0 | 1 of 2 |" in md and "in 1 of 2 seeds" in md
    with pytest.raises(ValueError, match="no column 'ppo'"):
        write_seed_summary(tmp_path, reference="ppo")


def _write_seed(out, seed, points, coverage, prefix="s"):
    """A seed folder whose two columns hold the same per-shape means (one trial each), on
    shapes PREFIX0, PREFIX1, ..."""
    both = lambda v: {"sdp_gen": [v], "dr_gen": [v]}  # noqa: E731
    corpus = _results(
        {f"{prefix}{i}": both(p) for i, p in enumerate(points)},
        {f"{prefix}{i}": both(c) for i, c in enumerate(coverage)},
    )
    library = _library({"box": ([1, 2], [1, 2])})
    for part, results in (("corpus", corpus), ("library", library)):
        (out / f"seed{seed}" / part).mkdir(parents=True, exist_ok=True)
        (out / f"seed{seed}" / part / "results.json").write_text(json.dumps(results))


def test_two_seeds_of_one_recipe_are_judged_against_each_other(tmp_path):
    """Seed 1 wins where it is above seed 0 in both measures; the advantage it needed is
    the factor that would have made the 4th of 5 shapes (80%) a win."""
    _write_seed(tmp_path, 0, [100] * 5, [0.2] * 5)
    _write_seed(tmp_path, 1, [110, 90, 120, 100, 50], [0.3, 0.3, 0.1, 0.3, 0.3])
    one_over_zero, zero_over_one = between_seeds(tmp_path, "dr_gen")
    assert one_over_zero["seeds"] == [0, 1] and zero_over_one["seeds"] == [1, 0]
    assert (one_over_zero["wins"], one_over_zero["wins_needed"], zero_over_one["wins"]) == (1, 4, 0)
    # per shape seed 1 needs x 0.91, 1.11, 1.99 (coverage), 1.0, 1.98: the 4th smallest is 101/51
    assert one_over_zero["advantage_needed"] == pytest.approx(101 / 51 - 1)
    with pytest.raises(ValueError, match="no column 'ppo'"):
        between_seeds(tmp_path, "ppo")
    with pytest.raises(ValueError, match=r"share = 0 must be in \(0, 1\]"):
        between_seeds(tmp_path, "dr_gen", share=0)
    md = write_seed_summary(tmp_path)["md"].read_text()
    assert "| dr_gen | 1 over 0 | 1 of 5 (4) | +98.0% |" in md and "| sdp_gen | 0 over 1 |" in md
    # a seed evaluated on other shapes is compared on those both have, or not at all
    _write_seed(tmp_path, 2, [100] * 4, [0.2] * 4)
    _write_seed(tmp_path, 3, [1], [0.1], prefix="t")  # no shape in common with the others
    _write_seed(tmp_path, 4, [], [])
    with pytest.raises(ValueError, match="seed 4's corpus results have no shapes"):
        between_seeds(tmp_path, "dr_gen")
    shutil.rmtree(tmp_path / "seed4")
    rows = {tuple(r["seeds"]): r for r in between_seeds(tmp_path, "dr_gen")}
    assert set(rows) == {(0, 1), (1, 0), (0, 2), (2, 0), (1, 2), (2, 1)}
    assert (rows[(1, 2)]["shapes"], rows[(1, 2)]["wins_needed"], rows[(2, 1)]["wins"]) == (4, 4, 1)


def test_one_seed_has_no_seeds_to_compare(tmp_path):
    _write_seed(tmp_path, 0, [100] * 5, [0.2] * 5)
    paths = write_seed_summary(tmp_path)
    assert "Two trainings of one recipe" not in paths["md"].read_text()
    assert json.loads(paths["json"].read_text())["between_seeds"] == []
