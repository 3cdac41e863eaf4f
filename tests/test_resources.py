"""drake_tactile.resources: where models/ and configs/ are found (env var, checkout, wheel)."""

import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from tiny_sac import tiny_config

from drake_tactile import resources
from drake_tactile.resources import CONFIGS_ENV, MODELS_ENV, ResourceNotFoundError, configs_dir, models_dir

ROOT = Path(__file__).resolve().parents[1]


def test_the_checkout_is_found(monkeypatch):
    monkeypatch.delenv(MODELS_ENV, raising=False)
    monkeypatch.delenv(CONFIGS_ENV, raising=False)
    assert models_dir() == ROOT / "models"
    assert configs_dir("train", "sdp.yaml") == ROOT / "configs" / "train" / "sdp.yaml"
    assert models_dir("gripper", "tactile_gripper.sdf").is_file()


def test_env_vars_override(monkeypatch, tmp_path):
    monkeypatch.setenv(MODELS_ENV, str(tmp_path / "m"))
    (tmp_path / "m").mkdir()
    monkeypatch.setenv(CONFIGS_ENV, str(tmp_path))
    assert models_dir("policies", "sdp") == tmp_path / "m" / "policies" / "sdp"
    assert configs_dir() == tmp_path


def test_env_var_to_a_missing_folder_is_named(monkeypatch, tmp_path):
    monkeypatch.setenv(MODELS_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(ResourceNotFoundError, match=f"{MODELS_ENV}=.*nowhere.* is not a directory"):
        models_dir()


def test_nothing_found_names_every_place_and_the_env_var(monkeypatch, tmp_path):
    monkeypatch.delenv(CONFIGS_ENV, raising=False)
    monkeypatch.setattr(resources, "_PACKAGE", tmp_path / "site" / "drake_tactile")
    (tmp_path / "configs").mkdir()  # a folder without station/default.yaml is not taken
    with pytest.raises(ResourceNotFoundError) as err:
        configs_dir()
    message = str(err.value)
    assert str(tmp_path / "site" / "configs") in message
    assert str(tmp_path / "site" / "drake_tactile" / "_data" / "configs") in message
    assert CONFIGS_ENV in message and "station/default.yaml" in message


def _tracked(folder: str) -> set[str]:
    out = subprocess.run(["git", "ls-files", folder], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    return set(out.split())


def test_a_wheel_carries_models_and_configs_and_finds_them(tmp_path):
    """A non-editable install (a wheel built from a copy of the package's files) holds
    every committed model and config file, and the resolver finds them there."""
    tracked = _tracked("models") | _tracked("configs")
    if not tracked:
        pytest.skip("not a git checkout")
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "setup.py", "MANIFEST.in", "README.md"):
        shutil.copy(ROOT / name, src / name)
    for name in ("drake_tactile", "models", "configs"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    pip = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
    subprocess.run(
        [*pip, "-w", str(tmp_path), str(src)],
        check=True,
        capture_output=True,
        timeout=300,
    )
    (wheel,) = tmp_path.glob("drake_tactile-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    missing = sorted(p for p in tracked if f"drake_tactile/_data/{p}" not in names)
    assert not missing, f"missing from the wheel: {missing[:5]}"

    site = tmp_path / "site"
    zipfile.ZipFile(wheel).extractall(site)
    # -I -S: only the unpacked wheel on sys.path, neither the checkout nor the editable install.
    code = "from drake_tactile.resources import models_dir, configs_dir; print(models_dir()); print(configs_dir())"
    out = subprocess.run(
        [sys.executable, "-I", "-S", "-c", f"import sys; sys.path.insert(0, {str(site)!r}); {code}"],
        check=True,
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={k: v for k, v in os.environ.items() if k not in (MODELS_ENV, CONFIGS_ENV)},
    ).stdout.split()
    assert out == [str(site / "drake_tactile" / "_data" / "models"), str(site / "drake_tactile" / "_data" / "configs")]


def test_a_recipes_models_path_is_found_outside_the_checkout(monkeypatch, tmp_path):
    """``models/...`` in a recipe (encoder, init_from) names the committed folder from any
    working directory; a path that exists where it is given is taken as given."""
    from drake_tactile.config import load_config
    from drake_tactile.resources import committed_path
    from drake_tactile.rl.policy_io import load_policy
    from drake_tactile.rl.train import TrainConfig, start_steps

    monkeypatch.delenv(MODELS_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    assert committed_path("models/encoder/general") == ROOT / "models" / "encoder" / "general"
    assert committed_path("models/policies/nowhere") == Path("models/policies/nowhere")
    assert committed_path("runs/dr") == Path("runs/dr")
    (tmp_path / "models" / "encoder" / "general").mkdir(parents=True)
    assert committed_path("models/encoder/general") == Path("models/encoder/general")
    recipe = load_config(configs_dir("train", "sdp_gen_warm.yaml"), TrainConfig)
    assert recipe.init_from == "models/policies/dr"
    assert start_steps(recipe) == load_policy(ROOT / "models" / "policies" / "dr").config["total_steps"]


def test_a_warm_start_from_a_models_path_trains_outside_the_checkout_and_records_the_recipe(monkeypatch, tmp_path):
    """From another working directory a recipe's ``init_from: models/policies/dr`` is found,
    and the run records the path as the recipe wrote it, so it resumes from anywhere."""
    from drake_tactile.config import load_config
    from drake_tactile.rl.policy_io import load_policy
    from drake_tactile.rl.train import TrainConfig, train_policy

    monkeypatch.delenv(MODELS_ENV, raising=False)
    monkeypatch.chdir(tmp_path)
    start = load_policy(ROOT / "models" / "policies" / "dr").config["total_steps"]
    cfg = tiny_config(init_from="models/policies/dr", net_arch=[256, 256], total_steps=start + 5)
    policy = train_policy(cfg, tmp_path / "run")
    assert load_policy(policy).config["total_steps"] == start + 5
    assert load_config(tmp_path / "run" / "config.yaml", TrainConfig).init_from == "models/policies/dr"
