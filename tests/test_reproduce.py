"""``drake-tactile reproduce``: each artefact end to end, at settings far below ``--quick``."""

import json
from pathlib import Path

import pytest

from drake_tactile import reproduce as rp
from drake_tactile.cli import main
from drake_tactile.config import load_config
from drake_tactile.resources import configs_dir
from drake_tactile.rl.train import TrainConfig

TINY = rp.Budget(
    rp.PolicyBudget(
        policies=("box", "random"), objects=("box",), trials=1, episode_steps=6, deterministic=True, train_steps=24
    ),
    rp.EncoderBudget(
        table_budgets_s=(0.5,),
        train_per_family=1,
        test_per_family=1,
        fig7_trials=1,
        fig8_steps=2,
        fig8_pair_steps=1,
        encoder_steps=2,
        general_test="corpus:test:2",
        general_budget_s=0.5,
        general_corpus={"train_corpus": "corpus:train:3", "val_corpus": "corpus:val:1", "completion_patterns": 4},
        beta_sweep_trials=1,
        touch_trials=1,
    ),
)


@pytest.fixture
def tiny_quick(monkeypatch):
    monkeypatch.setattr(rp, "QUICK", TINY)


def test_quick_recipe_keeps_the_stages():
    sdp = load_config(configs_dir("train", "sdp.yaml"), TrainConfig)
    quick = rp.quick_recipe(sdp, 300, episode_steps=30)
    assert [s.total_steps for s in quick.stages] == [170, 300]  # 130k of 230k, then the end
    assert quick.stages[1].object_weights == sdp.stages[1].object_weights
    assert (quick.learning_starts, quick.checkpoint_every, quick.episode_steps) == (75, 75, 30)
    assert (quick.variant, quick.seed, quick.contact_reward) == (sdp.variant, sdp.seed, sdp.contact_reward)


def test_unknown_artefact_is_named(capsys):
    assert main(["reproduce", "table4", "--quick"]) == 2
    assert (
        "unknown artefact 'table4'; valid are encoder-tables, general-encoder, general-encoder-long, general-encoder-pointnet, general-encoder-pointnet-cd1, general-encoder-pointnet-2x, general-encoder-pointnet-4x, encoder-recognition, table3, table3-60k, fig11, seeds, corpus-policies, corpus-policies-warm, corpus-policies-touch, corpus-policies-scaled, corpus-policies-long, all"
        in capsys.readouterr().err
    )


def test_table3_retrains_from_the_recipes_and_evaluates(tiny_quick, tmp_path, capsys):
    out = tmp_path / "table3"
    assert main(["reproduce", "table3", "--quick", "--retrain", "--out", str(out)]) == 0
    # The box policy was trained from configs/train/box.yaml, shrunk, in OUT/runs.
    trained = load_config(out / "runs" / "box" / "config.yaml", TrainConfig)
    assert (trained.variant, trained.object, trained.total_steps, trained.contact_reward) == ("single", "box", 24, 10)
    table = (out / "table3.md").read_text()
    assert "| object | box | random |" in table and "over 1 trials" in table
    assert (out / "deterministic" / "table3.md").is_file() and not (out / "parts").exists()
    record = json.loads((out / "reproduce.json").read_text())
    assert record["command"] == f"drake-tactile reproduce table3 --quick --retrain --out {out}"
    assert record["budget"] == "quick" and record["settings"]["trials"] == 1
    assert record["policies"]["box"] == str(out / "runs" / "box" / "policy")
    assert record["policies"]["random"] == "random"
    # The cells stay in OUT/runs/evaluation-cells: run again, nothing is evaluated twice.
    cells = {p: p.stat().st_mtime_ns for p in (out / "runs" / rp.EVALUATION_CELLS).glob("*.json")}
    assert len(cells) == 2 * 2  # box and random on the box, sampled and mean actions
    assert main(["reproduce", "table3", "--quick", "--retrain", "--out", str(out)]) == 0  # the run is finished
    assert {p: p.stat().st_mtime_ns for p in (out / "runs" / rp.EVALUATION_CELLS).glob("*.json")} == cells


def test_table3_60k_trains_the_cheaper_recipe_and_judges_it_against_the_committed_pair(monkeypatch, tmp_path):
    monkeypatch.setattr(rp, "QUICK", rp.dataclasses.replace(TINY, policy=rp.dataclasses.replace(TINY.policy, trials=2)))
    out = tmp_path / "table3-60k"
    assert main(["reproduce", "table3-60k", "--quick", "--retrain", "--out", str(out)]) == 0
    for name, variant in (("sdp_60k", "sdp"), ("dr_60k", "dr")):
        trained = load_config(out / "runs" / name / "config.yaml", TrainConfig)
        assert (trained.variant, trained.total_steps, trained.policy_name, trained.stages) == (variant, 24, name, [])
    results = json.loads((out / "results.json").read_text())
    assert set(results["contact_points"]["box"]) == {"sdp_60k", "dr_60k", "sdp", "dr"}
    adoption = json.loads((out / "adoption.json").read_text())
    assert adoption["needed"] == 1 and set(adoption["candidates"]) == {"sdp_60k", "dr_60k"}
    assert adoption["candidates"]["sdp_60k"]["replaces"] == "sdp"
    assert "reproduce table3-60k" in (out / "adoption.md").read_text() and (out / "adoption.png").is_file()
    record = json.loads((out / "reproduce.json").read_text())
    assert record["policies"]["sdp"] == "models/policies/sdp"


def test_fig11_uses_the_committed_sdp_and_quick_never_writes_over_the_report(tiny_quick, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    committed = {p: p.stat().st_mtime_ns for p in (rp.RESULTS / "fig11").iterdir()}
    written = rp.reproduce("fig11", quick=True, log=lambda s: None)["fig11"]  # no --out
    assert written["json"].resolve().parent == (tmp_path / "out" / "quick" / "fig11").resolve()
    assert {p: p.stat().st_mtime_ns for p in (rp.RESULTS / "fig11").iterdir()} == committed
    belief = json.loads(written["json"].read_text())
    assert belief["policy"] == "sdp" and belief["object"] == "box" and len(belief["belief"]) == 7  # start + 6 steps
    assert json.loads(written["record"].read_text())["policy"].endswith("models/policies/sdp")


def test_encoder_tables_write_every_table(tiny_quick, tmp_path):
    out = tmp_path / "enc"
    written = rp.reproduce("encoder-tables", out, quick=True, retrain=True, log=lambda s: None)["encoder-tables"]
    md = written["md"].read_text()
    for heading in ("## Table I/II analogue", "## Fig. 7 analogue", "## Fig. 8 analogue", "Trained in pair"):
        assert heading in md
    for name in ("table_0.5s.csv", "table_0.5s.png", "fig7_station_patch.png", "fig7_full_only_subset.png", "fig8.png"):
        assert (out / name).is_file(), name
    # Retrained from the recipes, in OUT/runs/encoder, with the quick step count.
    record = json.loads(written["record"].read_text())
    assert record["encoders"] == [str(out / "runs" / "encoder" / n) for n in rp.ENCODERS]
    saved = json.loads((out / "runs" / "encoder" / "full_only" / "config.json").read_text())["encoder_config"]
    assert (saved["steps"], saved["min_fraction"], saved["patch_probability"]) == (2, 1.0, 0.0)


@pytest.mark.parametrize("artefact", list(rp.GENERAL_ENCODERS))
def test_general_encoder_trains_from_its_recipe_and_writes_the_corpus_table(tiny_quick, tmp_path, artefact):
    out = tmp_path / "general"
    written = rp.reproduce(artefact, out, quick=True, log=lambda s: None)[artefact]
    md = written["md"].read_text()
    for model in ("Ours", "TopNet", "PCN", "FoldingNet", "Memory ablation"):
        assert model in md
    name = rp.GENERAL_ENCODERS[artefact].encoder
    trained = json.loads((out / "runs" / "encoder" / name / "config.json").read_text())
    assert trained["meta"]["command"] == f"drake-tactile reproduce {artefact} (configs/encoder/{name}.yaml)"
    assert json.loads((out / "reproduce.json").read_text())["encoder"] == str(out / "runs" / "encoder" / name)
    saved = trained["encoder_config"]
    assert (saved["steps"], saved["train_corpus"], saved["completion_patterns"]) == (2, "corpus:train:3", 4)
    assert saved["chamfer_weight"] > 0  # the rest is the committed recipe
    result = json.loads((out / "corpus_table.json").read_text())
    assert result["n_test"] == 2 and result["budget_cpu_seconds"] == 0.5


def test_a_general_encoder_that_shares_baselines_gives_them_the_other_encoders_cpu_seconds():
    from drake_tactile.resources import models_dir

    encoders = {recipe.encoder for recipe in rp.GENERAL_ENCODERS.values()}
    for recipe in rp.GENERAL_ENCODERS.values():
        if recipe.baselines_of is None:
            assert recipe.baselines_budget_s() is None
            continue
        assert recipe.baselines_of in encoders and recipe.baselines_of != recipe.encoder
        shared = json.loads((models_dir("encoder", recipe.baselines_of) / "config.json").read_text())
        assert recipe.baselines_budget_s() == shared["meta"]["loop_cpu_seconds"] > 0
    assert rp.GENERAL_ENCODERS["general-encoder-pointnet"].baselines_of == "general_long"


def test_encoder_recognition_uses_the_committed_station_encoder_and_trains_the_contacts_one(tiny_quick, tmp_path):
    from drake_tactile.resources import models_dir
    from drake_tactile.shape.experiments import read_csv
    from drake_tactile.shape.recognition import TOUCHES

    out = tmp_path / "recognition"
    written = rp.reproduce("encoder-recognition", out, quick=True, log=lambda s: None)["encoder-recognition"]
    trained = out / "runs" / "encoder" / "station_contacts"
    encoders = [Path(e).resolve() for e in json.loads(written["record"].read_text())["encoders"]]
    assert encoders == [models_dir("encoder", "station").resolve(), trained.resolve()]
    saved = json.loads((trained / "config.json").read_text())["encoder_config"]
    assert (saved["steps"], saved["contact_probability"]) == (2, 0.25)
    sweep = read_csv(written["beta_sweep"])
    # The committed station memory has a cosine automatic beta, and it is in the sweep.
    assert {r["similarity"] for r in sweep} == {"cosine", "dot"}
    assert sum(str(r["is_auto"]) == "True" for r in sweep if r["similarity"] == "cosine") == 1
    touches = read_csv(written["contacts"])
    assert [(r["weights"], int(r["touches"])) for r in touches] == [
        (w, n) for w in ("station", "station_contacts") for n in TOUCHES
    ]
    # No touch: no points and a uniform belief over the five objects.
    assert all(float(r["true_belief_z"]) == pytest.approx(0.2) for r in touches if int(r["touches"]) == 0)
    for name in ("beta_sweep.png", "contacts.png"):
        assert (out / name).is_file()


def test_seeds_compare_the_committed_pairs(monkeypatch, tmp_path):
    import dataclasses

    monkeypatch.setattr(rp, "QUICK", dataclasses.replace(TINY, policy=dataclasses.replace(TINY.policy, trials=2)))
    written = rp.reproduce("seeds", tmp_path, quick=True, log=lambda s: None)["seeds"]
    table = written["md"].read_text()
    assert "| object | seed 0: SDP − DR (p) | seed 1: SDP − DR (p) |" in table and "\n| box | " in table
    assert written["png"].is_file()
    over_seeds = written["seed_stats"].read_text()
    assert "mean over 2 seeds [95% interval over seeds]" in over_seeds and (tmp_path / "per_seed.png").is_file()
    for name in ("learning_curves", "learning_curves_by_object"):
        assert written[name].stat().st_size > 1000  # the four committed runs' episodes.csv
    # Each seed's own Table III, its columns named sdp and dr whatever its policy.json names say.
    assert "| object | sdp | dr |" in (tmp_path / "seed0" / "table3.md").read_text()
    assert "| object | sdp | dr |" in (tmp_path / "seed1" / "table3.md").read_text()


def test_corpus_policies_trains_a_seed_and_summarises_every_seed_folder(monkeypatch, tmp_path):
    """``reproduce corpus-policies --seed 1``: seed 1's sdp_gen and dr_gen trained from their
    recipes with seed 1, judged into OUT/seed1; the summary also covers a seed folder already
    in OUT (here the committed seed 0's, whose numbers it must repeat)."""
    import shutil

    corpus_budget = rp.dataclasses.replace(
        TINY.policy, objects=("box",), corpus_objects="corpus:test:1", corpus_trials=1, library_trials=2
    )
    monkeypatch.setattr(rp, "QUICK", rp.Budget(corpus_budget, TINY.encoder))
    out = tmp_path / "corpus-policies"
    shutil.copytree(rp.RESULTS / "corpus-policies" / "seed0", out / "seed0")
    assert main(["reproduce", "corpus-policies", "--quick", "--retrain", "--seed", "1", "--out", str(out)]) == 0
    for name in ("sdp_gen", "dr_gen"):
        trained = load_config(out / "runs" / "seed1" / name / "config.yaml", TrainConfig)
        assert (trained.seed, trained.objects, trained.total_steps) == (1, "corpus:train", 24)
        assert trained.policy_name == f"{name}_seed1"  # as the committed seed replicates are named
    seed1 = json.loads((out / "seed1" / "corpus" / "results.json").read_text())
    ((shape, cells),) = seed1["coverage"].items()
    assert shape.startswith("test_0000_") and set(cells) == {"sdp_gen", "dr_gen", "random"}
    assert (out / "seed1" / "verdict.md").is_file() and (out / "seed1" / "library" / "table3.md").is_file()
    assert (out / "seed1" / "shapes.png").is_file()  # the per-shape bars and the gallery of the extremes
    summary = json.loads((out / "verdict.json").read_text())
    assert list(summary["seeds"]) == ["seed 0", "seed 1"]
    # the two trainings of each recipe compared on the one shape both seeds were evaluated on
    assert [(r["policy"], r["seeds"], r["shapes"]) for r in summary["between_seeds"]] == [
        (p, s, 1) for p in ("sdp_gen", "dr_gen") for s in ([0, 1], [1, 0])
    ]
    seed0 = summary["seeds"]["seed 0"]
    committed = json.loads((rp.RESULTS / "corpus-policies" / "seed0" / "verdict.json").read_text())
    assert (seed0["wins"], seed0["passed"]) == (committed["wins"], committed["passed"])
    assert "| [seed 1](seed1/verdict.md) |" in (out / "verdict.md").read_text()
    record = json.loads((out / "reproduce.json").read_text())
    assert record["command"] == f"drake-tactile reproduce corpus-policies --quick --retrain --out {out} --seed 1"


def test_corpus_policies_warm_trains_from_the_committed_dr_and_reports_it(monkeypatch, tmp_path):
    """Recipe 2: both policies go on from the committed DR's 230,000 steps, their policy is
    the checkpoint chosen on validation shapes, and the committed DR is a column beside them."""
    corpus_budget = rp.dataclasses.replace(
        TINY.policy, objects=("box",), corpus_objects="corpus:test:1", corpus_trials=1, library_trials=2
    )
    monkeypatch.setattr(rp, "QUICK", rp.Budget(corpus_budget, TINY.encoder))
    out = tmp_path / "warm"
    assert main(["reproduce", "corpus-policies-warm", "--quick", "--retrain", "--seed", "0", "--out", str(out)]) == 0
    for name in ("sdp_gen_warm", "dr_gen_warm"):
        run = out / "runs" / name
        trained = load_config(run / "config.yaml", TrainConfig)
        assert (trained.init_from, trained.total_steps, trained.policy_name) == ("models/policies/dr", 230024, name)
        chosen = [r for r in (run / "selection" / "validation.csv").read_text().splitlines()[1:] if r.endswith("True")]
        assert len(chosen) == 1 and int(chosen[0].split(",")[0]) > 230000  # the start policy is no candidate
    record = json.loads((out / "seed0" / "reproduce.json").read_text())
    assert record["policies"]["sdp_gen_warm"].endswith("runs/sdp_gen_warm/selection/best")
    assert record["policies"]["dr"] == "models/policies/dr"
    seed0 = json.loads((out / "seed0" / "corpus" / "results.json").read_text())
    assert set(next(iter(seed0["contact_points"].values()))) == {"sdp_gen_warm", "dr_gen_warm", "dr", "random"}
    assert "Generalisation: sdp_gen_warm against dr_gen_warm" in (out / "seed0" / "verdict.md").read_text()
    summary = (out / "verdict.md").read_text()
    assert "reproduce corpus-policies-warm" in summary and "| dr points |" in summary
    # The cells stay in runs/evaluation-cells: run again, nothing is evaluated twice.
    cells = {p: p.stat().st_mtime_ns for p in (out / "runs" / rp.EVALUATION_CELLS).glob("*.json")}
    assert len(cells) == 4 * 2  # four policies, on one corpus shape and the box
    assert main(["reproduce", "corpus-policies-warm", "--quick", "--retrain", "--seed", "0", "--out", str(out)]) == 0
    assert {p: p.stat().st_mtime_ns for p in (out / "runs" / rp.EVALUATION_CELLS).glob("*.json")} == cells
    assert json.loads((out / "seed0" / "corpus" / "results.json").read_text()) == seed0


def test_corpus_policies_names_an_unknown_seed(capsys):
    assert main(["reproduce", "corpus-policies", "--quick", "--seed", "7"]) == 2
    assert "training seed(s) [7] have no models folder; the seeds are 0, 1" in capsys.readouterr().err
    assert main(["reproduce", "table3", "--quick", "--seed", "1"]) == 2
    assert "--seed is for corpus-policies" in capsys.readouterr().err


def test_a_recipe_judged_on_seed_0_first_judges_seed_1_only_when_asked():
    """A recipe whose rule trains seed 1 only after seed 0 passes (``seeds=(0,)``) judges
    seed 0 by default, so ``reproduce`` does not train seed 1 unasked."""
    first = rp.CorpusRecipe(("sdp_gen_long", "dr_gen_touch"), seeds=(0,))
    assert first.judged_seeds() == [0] and first.judged_seeds([1]) == [1]
    assert rp.CorpusRecipe(("sdp_gen", "dr_gen")).judged_seeds() == list(rp.SEED_REPLICATES)
    with pytest.raises(ValueError, match=r"training seed\(s\) \[2\] have no models folder"):
        rp.CorpusRecipe(("a", "b"), seeds=(2,)).judged_seeds()


def test_committed_records_name_a_commit_of_the_history():
    """Every committed ``reproduce.json`` names the commit it was made from, or, where that
    commit never reached main, the one that brought the record in (``landed_in``)."""
    import subprocess

    root = Path(__file__).resolve().parents[1]

    def git(*args):
        return subprocess.run(["git", *args], cwd=root, capture_output=True, text=True)

    if git("rev-parse", "--is-shallow-repository").stdout.strip() != "false":
        pytest.skip("needs a git checkout with its full history")
    records = sorted((root / "docs" / "results").rglob("reproduce.json"))
    assert records
    for path in records:
        record = json.loads(path.read_text())
        commit = (record.get("landed_in") or record["commit"]).split()[0]
        assert git("merge-base", "--is-ancestor", commit, "HEAD").returncode == 0, (path, commit)
