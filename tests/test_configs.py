"""configs/ as the recipe of every committed model: ``train-policy --config`` and its
flags, staged training, and the committed models' records against their recipes."""

import dataclasses
import json
from pathlib import Path

import pytest
from tiny_sac import tiny_config

from drake_tactile.cli import main
from drake_tactile.config import ConfigError, StationConfig, dump_config, load_config
from drake_tactile.rl.policy_io import load_policy
from drake_tactile.rl.train import TrainConfig, TrainStage, config_record, export_checkpoint, start_steps, train_policy

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "configs"
POLICIES = (
    "sdp",
    "dr",
    "box",
    "ball",
    "cylinder",
    "bell",
    "cone",
    "sdp_gen",
    "dr_gen",
    "sdp_gen_warm",
    "dr_gen_warm",
    "sdp_60k",
    "dr_60k",
    "sdp_gen_touch",
    "dr_gen_touch",
    "sdp_gen_scaled",
    "sdp_gen_long",
)
RUN_SPECIFIC = ("encoder",)
"""TrainConfig fields that name a run's own files, not part of a recipe."""


def _print_config(capsys, *argv) -> TrainConfig:
    assert main(["train-policy", *argv, "--print-config"]) == 0
    return load_config(capsys.readouterr().out, TrainConfig, from_string=True)


def test_print_config_keeps_the_yaml_variant_and_seed(capsys, tmp_path):
    cfg = _print_config(capsys, "--config", str(CONFIGS / "train" / "dr.yaml"))
    assert (cfg.variant, cfg.seed, cfg.total_steps) == ("dr", 0, 230000)
    assert [s.total_steps for s in cfg.stages] == [100000, 230000]
    seeded = tmp_path / "dr7.yaml"
    seeded.write_text((CONFIGS / "train" / "dr.yaml").read_text().replace("seed: 0", "seed: 7"))
    assert _print_config(capsys, "--config", str(seeded)).seed == 7
    single = _print_config(capsys, "--config", str(CONFIGS / "train" / "cone.yaml"))
    assert (single.variant, single.object) == ("single", "cone")


def test_flags_given_override_the_config(capsys):
    dr = str(CONFIGS / "train" / "dr.yaml")
    cfg = _print_config(capsys, "--config", dr, "--seed", "3", "--steps", "250000", "--contact-reward", "2")
    assert (cfg.variant, cfg.seed, cfg.contact_reward, cfg.total_steps) == ("dr", 3, 2.0, 250000)
    assert [s.total_steps for s in cfg.stages] == [100000, 250000]  # the last stage ends at --steps
    assert _print_config(capsys, "--config", dr, "--variant", "sdp").variant == "sdp"
    box = _print_config(capsys, "--config", str(CONFIGS / "train" / "box.yaml"), "--object", "bell")
    assert (box.variant, box.object) == ("single", "bell")
    assert _print_config(capsys, "--config", str(CONFIGS / "train" / "box.yaml"), "--variant", "dr").object is None
    assert _print_config(capsys).variant == "sdp"  # no config: TrainConfig's defaults


def test_bad_configs_are_named(capsys, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("variant: dr\ntotal_step: 5\n")
    assert main(["train-policy", "--config", str(bad), "--print-config"]) == 2
    assert "total_step" in capsys.readouterr().err
    bad.write_text("variant: dr\ntotal_steps: 300\nstages:\n  - total_steps: 200\n  - total_steps: 100\n")
    with pytest.raises(ConfigError, match=r"stages end at total_steps \[200, 100\]"):
        load_config(bad, TrainConfig)
    bad.write_text("variant: dr\ntotal_steps: 300\nstages:\n  - total_steps: 200\n")
    with pytest.raises(ConfigError, match="the last stage ends at 200 steps but total_steps = 300"):
        load_config(bad, TrainConfig)
    bad.write_text("variant: dr\ntotal_steps: 300\nstages:\n  - total_steps: 300\n    object_weights: [1, 2]\n")
    with pytest.raises(ConfigError, match=r"stages\[0\]: .*weights"):
        load_config(bad, TrainConfig)


def _recipe(name: str) -> TrainConfig:
    return load_config(CONFIGS / "train" / f"{name}.yaml", TrainConfig)


COMMITTED = [("policies", name, None) for name in POLICIES] + [
    ("seed1", name, 1) for name in ("sdp", "dr", "sdp_gen", "dr_gen", "sdp_gen_long", "dr_gen_touch")
]
"""(models/ folder, recipe, the seed it was trained with instead of the recipe's)."""


@pytest.mark.parametrize(("folder", "name", "seed"), COMMITTED)
def test_committed_policies_were_made_by_their_recipe(folder, name, seed):
    """models/FOLDER/NAME/config.yaml is the recipe (all but run-specific paths), and the
    settings recorded in its policy.json are those of the recipe's last stage."""
    recipe = _recipe(name)
    if seed is not None:  # a seed replicate: the recipe with its seed, named as reproduce names it
        recipe = dataclasses.replace(recipe, seed=seed, policy_name=f"{recipe.name}_seed{seed}")
    directory = ROOT / "models" / folder / name
    committed = load_config(directory / "config.yaml", TrainConfig)
    # A policy committed before policy_name existed was named at export (--name).
    blank = dict.fromkeys(RUN_SPECIFIC + ("policy_name",) * (committed.policy_name is None))
    assert dataclasses.replace(committed, **blank) == dataclasses.replace(recipe, **blank)
    policy = load_policy(directory)
    assert policy.config["name"] == recipe.name
    if recipe.selection is None:
        assert policy.config["total_steps"] == recipe.total_steps
    else:  # the chosen checkpoint: one of those compared, after the start
        steps = policy.config["total_steps"]
        assert start_steps(recipe) < steps <= recipe.total_steps
        # a multiple's own checkpoint or its stand-in (select_checkpoint), or the last
        assert steps % recipe.selection.every < recipe.checkpoint_every or steps == recipe.total_steps
    assert policy.config["seed"] == recipe.seed
    last = config_record(recipe.stage_configs("run")[-1])
    recorded = policy.config["train_config"]
    # Policies from before a field existed record no value for it; init_from named the run
    # folder the last stage went on from.
    for key in set(recorded) & set(last) - {"init_from", "stages", *RUN_SPECIFIC}:
        assert recorded[key] == last[key], key


@pytest.mark.parametrize("variant", ("sdp", "dr"))
def test_the_corpus_recipes_differ_only_where_they_say(variant):
    """Recipe 3 is recipe 2 with the reward reweighted (a contact point pays the same in
    SAC's units, Eq. 7 a tenth); each pair differs only in the shape input."""
    warm, touch = (config_record(_recipe(f"{variant}_gen_{r}")) for r in ("warm", "touch"))
    differing = {key for key in warm if warm[key] != touch[key]}
    assert differing == {"policy_name", "reward_scale", "contact_reward"}
    assert touch["reward_scale"] * touch["contact_reward"] == pytest.approx(
        warm["reward_scale"] * warm["contact_reward"]
    )
    assert touch["reward_scale"] == pytest.approx(warm["reward_scale"] / 10)
    for recipe in ("warm", "touch"):
        sdp, dr = (config_record(_recipe(f"{v}_gen_{recipe}")) for v in ("sdp", "dr"))
        assert {key for key in sdp if sdp[key] != dr[key]} == {"policy_name", "variant", "encoder"}


def test_recipe_4_is_recipe_3_with_the_shape_codes_scaled():
    """sdp_gen_scaled differs from sdp_gen_touch only in the factor on the shape codes;
    its DR twin is dr_gen_touch, which has no shape codes to scale."""
    touch, scaled = (config_record(_recipe(name)) for name in ("sdp_gen_touch", "sdp_gen_scaled"))
    assert {key for key in touch if touch[key] != scaled[key]} == {"policy_name", "shape_input_scale"}
    assert scaled["shape_input_scale"] == 0.1
    assert _recipe("dr_gen_touch").shape_input_scale == 1.0


def test_recipe_5_is_recipe_4_with_the_longer_trained_encoder():
    """sdp_gen_long differs from sdp_gen_scaled only in the encoder it reads."""
    scaled, long = (config_record(_recipe(name)) for name in ("sdp_gen_scaled", "sdp_gen_long"))
    assert {key for key in scaled if scaled[key] != long[key]} == {"policy_name", "encoder"}
    assert long["encoder"] == "models/encoder/general_long"


@pytest.mark.parametrize("variant", ("sdp", "dr"))
def test_the_60k_recipe_is_the_committed_one_stopped_at_60000_steps(variant):
    """docs/learner.md's cheaper Table III recipe: only the budget (and so the cone stage,
    which began at 130,000 steps) and the name differ from the committed recipe."""
    committed, cheaper = _recipe(variant), _recipe(f"{variant}_60k")
    assert (cheaper.total_steps, cheaper.stages, cheaper.policy_name) == (60000, [], f"{variant}_60k")
    blank = dict(total_steps=0, stages=[], policy_name=None)
    assert dataclasses.replace(cheaper, **blank) == dataclasses.replace(committed, **blank)


@pytest.mark.parametrize(
    "name",
    (
        "station",
        "full_only",
        "general",
        "general_long",
        "general_pointnet",
        "general_pointnet_cd1",
        "general_pointnet_2x",
        "general_pointnet_4x",
    ),
)
def test_committed_encoders_were_made_by_their_recipe(name):
    from drake_tactile.shape.config import EncoderConfig

    recipe = EncoderConfig.load(CONFIGS / "encoder" / f"{name}.yaml").to_dict()
    recorded = json.loads((ROOT / "models" / "encoder" / name / "config.json").read_text())["encoder_config"]
    # A beta of 0 asks for the automatic value, which training writes back.
    chosen = {"hopfield_beta"} | ({"completion_beta"} if recipe["completion_patterns"] else set())
    for key in chosen:
        assert recipe[key] == 0 and recorded[key] > 0, key
    for key in set(recorded) - chosen:
        assert recorded[key] == recipe[key], key


def test_the_heavier_chamfer_recipe_is_general_pointnet_with_the_term_weighted_1():
    from drake_tactile.shape.config import EncoderConfig

    base = EncoderConfig.load(CONFIGS / "encoder" / "general_pointnet.yaml").to_dict()
    recipe = EncoderConfig.load(CONFIGS / "encoder" / "general_pointnet_cd1.yaml").to_dict()
    # The code refinement was adopted for general_pointnet after cd1 was judged without it.
    assert {k for k in base if base[k] != recipe[k]} == {"chamfer_weight", "refine_steps", "refine_lr"}
    assert (recipe["refine_steps"], recipe["refine_lr"]) == (0, 0.01)  # judged unrefined
    assert (base["chamfer_weight"], recipe["chamfer_weight"]) == (0.1, 1.0)


@pytest.mark.parametrize("name, factor", [("general_pointnet_2x", 2), ("general_pointnet_4x", 4)])
def test_the_longer_recipes_are_general_pointnet_with_more_steps(name, factor):
    from drake_tactile.shape.config import EncoderConfig

    base = EncoderConfig.load(CONFIGS / "encoder" / "general_pointnet.yaml").to_dict()
    recipe = EncoderConfig.load(CONFIGS / "encoder" / f"{name}.yaml").to_dict()
    assert {k for k in base if base[k] != recipe[k]} == {"steps"}
    assert recipe["steps"] == factor * base["steps"]


def test_station_config_is_the_default():
    assert dump_config(load_config(CONFIGS / "station" / "default.yaml")) == dump_config(StationConfig())


def test_a_recipe_holds_its_scenario_and_the_env_simulates_it(tmp_path):
    """TrainConfig.station and .perception: the world and the sensing are part of the recipe,
    recorded in the run's config.yaml and passed to the env; a bad value is named."""
    from drake_tactile.rl.env import TactileExploreEnv

    recipe = "variant: dr\nstation:\n  plant:\n    time_step: 0.02\nperception:\n  sample_rate: 10.0\n"
    cfg = load_config(recipe, TrainConfig, from_string=True)
    assert cfg.station.plant.time_step == 0.02 and cfg.perception.sample_rate == 10.0
    assert cfg.station != StationConfig() and load_config(dump_config(cfg), TrainConfig, from_string=True) == cfg
    env = TactileExploreEnv(**{**cfg.env_kwargs(), "objects": ["box"]})
    assert env.station_config.plant.time_step == 0.02 and env.station_config.objects == ["box"]
    assert env.exploration.GetSubsystemByName("contact_point_cloud").sample_period == pytest.approx(0.1)
    env.close()
    assert load_config("variant: dr", TrainConfig, from_string=True).station == StationConfig()
    with pytest.raises(ConfigError, match=r"station: plant.time_step = -0.01 must be > 0"):
        load_config("variant: dr\nstation:\n  plant:\n    time_step: -0.01\n", TrainConfig, from_string=True)
    with pytest.raises(ConfigError, match="perception: action_period 1.0 s holds 0.5 samples"):
        load_config("variant: dr\nperception:\n  sample_rate: 0.5\n", TrainConfig, from_string=True)


def test_a_policy_is_evaluated_in_the_scenario_its_recipe_recorded(tmp_path):
    """policy.json records the recipe's station and perception; evaluate builds that world
    for the policy, and the defaults for a policy without them (and for random)."""
    from drake_tactile.perception import PerceptionConfig
    from drake_tactile.rl import evaluate as ev

    cfg = dataclasses.replace(
        tiny_config(total_steps=10),
        station=load_config("plant:\n  time_step: 0.02\n", StationConfig, from_string=True),
        perception=PerceptionConfig(sample_rate=10.0),
    )
    policy = train_policy(cfg, tmp_path / "run")
    spec = ev.resolve_policy(str(policy))
    assert spec.station == cfg.station and spec.perception == cfg.perception
    env = spec.make_env(["box"], 3)
    assert env.station_config.plant.time_step == 0.02
    assert env.exploration.GetSubsystemByName("contact_point_cloud").sample_period == pytest.approx(0.1)
    env.close()
    results = ev.evaluate([str(policy), "random"], ["box"], trials=1, episode_steps=3, progress=False)
    assert set(results["contact_points"]["box"]) == {spec.name, "random"}
    assert ev.resolve_policy("random").station == StationConfig()
    # Committed policies exported before recipes held a scenario were trained in the defaults.
    assert "station" not in load_policy(ROOT / "models" / "policies" / "dr").config["train_config"]
    assert ev.resolve_policy("dr").station == StationConfig()


def test_staged_training_goes_on_from_each_stage_and_resumes(tmp_path):
    cfg = tiny_config(total_steps=40, stages=[TrainStage(total_steps=20), TrainStage(40, [1, 1, 1, 1, 3])])
    run = tmp_path / "run"
    policy = train_policy(cfg, run)
    assert policy == run / "stage2" / "policy"
    assert load_policy(policy).config["total_steps"] == 40
    assert load_policy(policy).config["train_config"]["object_weights"] == [1, 1, 1, 1, 3]
    assert load_config(run / "config.yaml", TrainConfig) == cfg
    # Stage 2 started from stage 1's end, and its history covers both.
    rows = (run / "stage2" / "episodes.csv").read_text().splitlines()[1:]
    assert [int(r.split(",")[0]) for r in rows] == [10, 20, 30, 40]
    timing = json.loads((run / "stage2" / "timing.json").read_text())
    assert [(s["start_steps"], "from" in s) for s in timing["sessions"]] == [(0, True), (20, False)]
    # Done: running it again trains nothing; a longer last stage goes on from its end.
    mtime = (policy / "policy.safetensors").stat().st_mtime_ns
    assert train_policy(cfg, run) == policy and (policy / "policy.safetensors").stat().st_mtime_ns == mtime
    longer = dataclasses.replace(cfg, total_steps=50, stages=[cfg.stages[0], TrainStage(50, [1, 1, 1, 1, 3])])
    assert load_policy(train_policy(longer, run)).config["total_steps"] == 50
    assert not (run / "stage1" / "checkpoints" / "sac_50_steps.zip").exists()
    # Exported with its history, the last stage is recorded by the run's staged recipe.
    for source in (run, run / "stage2"):  # the run or its last stage
        exported = export_checkpoint(source, tmp_path / f"exported_{source.name}", with_history=True)
        assert load_config(exported / "config.yaml", TrainConfig) == longer
        assert load_policy(exported).config["total_steps"] == 50
    other = dataclasses.replace(longer, seed=1)
    with pytest.raises(ConfigError, match="holds a run with a different config"):
        train_policy(other, run)


def test_two_envs_in_subprocesses_simulate_the_recipes_scenario():
    """n_envs > 1: each SubprocVecEnv worker gets the recipe's station and perception
    (StationConfig pickles through its YAML; Drake's MultibodyPlantConfig does not pickle)."""
    from drake_tactile.rl.train import make_vec_env

    cfg = tiny_config(n_envs=2, episode_steps=2, station=StationConfig(max_joint_step=0.05)).validate()
    envs = make_vec_env(cfg)
    try:
        assert [s.max_joint_step for s in envs.get_attr("station_config")] == [0.05, 0.05]
        envs.reset()
        _, rewards, _, _ = envs.step([[0, 1, 0, 0, 0, 0, 0]] * 2)
        assert rewards.shape == (2,)
    finally:
        envs.close()
