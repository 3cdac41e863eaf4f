"""Fuzz the loaders of user files (issue 28): random bytes, truncations, flipped bytes and
random values fed to the mesh, YAML config, policy and encoder loaders in a bounded,
seeded loop. Every outcome must be a success or the project's own error type
(``drake_tactile.errors.InputError``), never another exception; a failure names the
loader, the case number and what was fed, so that it can be replayed."""

from __future__ import annotations

import json
import math
import shutil
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh
import yaml

from drake_tactile.errors import InputError

CASES = 500
ROOT = Path(__file__).resolve().parent.parent


def _random_value(rng: np.random.Generator, depth: int = 0):
    kind = int(rng.integers(10 if depth < 2 else 6))
    if kind == 0:
        return None
    if kind == 1:
        return bool(rng.integers(2))
    if kind == 2:
        return int(rng.choice([0, 1, -1, 3, 7, 256, 2**31, 10**12, -(10**9)]))
    if kind == 3:
        return float(rng.choice([math.nan, math.inf, -math.inf, 0.0, -1.5, 0.12, 1e308, 5.0]))
    if kind == 4:
        return str(rng.choice(["", "x", "box", "cone", "1e-3", "nan", "fast", "point", "sap", "a.obj", "é" * 50]))
    if kind == 5:
        return [float(v) for v in rng.uniform(-2, 2, int(rng.integers(0, 8)))]
    if kind in (6, 7):
        return [_random_value(rng, depth + 1) for _ in range(int(rng.integers(0, 5)))]
    if kind == 8:
        return {
            str(rng.choice(["a", "time_step", "friction", "x"])): _random_value(rng, depth + 1)
            for _ in range(int(rng.integers(0, 3)))
        }
    return [int(v) for v in rng.integers(-2, 300, int(rng.integers(0, 4)))]


def _mutated_bytes(rng: np.random.Generator, data: bytes) -> tuple[str, bytes]:
    """One of: random bytes, a truncation, a few flipped bytes, a few bytes in the first 200."""
    kind = int(rng.integers(4))
    if kind == 0:
        return "random bytes", rng.bytes(int(rng.integers(0, 3000)))
    if kind == 1:
        cut = int(rng.integers(0, len(data)))
        return f"truncated at {cut}", data[:cut]
    buf = bytearray(data)
    span = len(buf) if kind == 2 else min(len(buf), 200)
    for _ in range(int(rng.integers(1, 9))):
        buf[int(rng.integers(span))] = int(rng.integers(256))
    return ("flipped bytes" if kind == 2 else "flipped header bytes"), bytes(buf)


@pytest.fixture(autouse=True)
def _one_torch_thread():
    """One intra-op thread, as the envs and training use: on a busy machine torch's
    thread pool makes each small weight copy several times slower."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def _run(name: str, cases, load) -> None:
    """Feeds every case to ``load``; InputError counts as a clean rejection."""
    outcomes = {"loaded": 0, "rejected": 0}
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # OpenMeshWarning, UnverifiedWeightsWarning, numpy's
        for i, (what, case) in enumerate(cases):
            try:
                load(case)
                outcomes["loaded"] += 1
            except InputError:
                outcomes["rejected"] += 1
            except Exception as e:  # noqa: BLE001 - the point of the test
                pytest.fail(f"{name} case {i} ({what}): {type(e).__name__}: {e}")
    assert sum(outcomes.values()) == CASES
    # The time is reported, not asserted (`pytest -s`): the machine is shared.
    print(f"{name}: {outcomes} in {time.perf_counter() - t0:.1f} s")


def test_fuzz_mesh_loader(tmp_path):
    from drake_tactile.objects import load_mesh_file

    rng = np.random.default_rng(28)
    sources = {}
    for suffix in (".obj", ".stl", ".ply", ".off"):
        for shape in (trimesh.creation.box(extents=(0.1, 0.1, 0.1)), trimesh.creation.icosphere(1, radius=0.05)):
            path = tmp_path / f"source{suffix}"
            shape.export(path)
            sources.setdefault(suffix, []).append(path.read_bytes())

    def cases():
        for i in range(CASES):
            suffix = str(rng.choice(list(sources)))
            data = sources[suffix][int(rng.integers(2))]
            if suffix in (".obj", ".off") and rng.random() < 0.4:  # a bad number in the text
                words = data.decode().split(" ")
                j = int(rng.integers(len(words)))
                words[j] = str(rng.choice(["nan", "inf", "-inf", "1e999", "x", "", "99999", "-3", "0.5"]))
                what, data = f"word {j} = {words[j]!r}", " ".join(words).encode()
            else:
                what, data = _mutated_bytes(rng, data)
            path = tmp_path / f"case{i}{suffix}"
            path.write_bytes(data)
            yield f"{suffix} {what}", path

    _run("mesh", cases(), load_mesh_file)


_STATION_FIELDS = [
    "object",
    "objects",
    "user_mesh",
    "user_mesh_scale",
    "user_mesh_size",
    "object_position",
    "table",
    "plant",
    "action_period",
    "max_joint_step",
    "q_start",
    "joint_range",
    "arm_kp",
    "gripper_open_width",
    "pad",
    "not_a_field",
]
_TRAIN_FIELDS = [
    "variant",
    "object",
    "total_steps",
    "seed",
    "episode_steps",
    "net_arch",
    "object_weights",
    "gamma",
    "learning_rate",
    "init_from",
    "stages",
    "encoder",
    "bogus",
]
_PLANT_FIELDS = [
    "time_step",
    "contact_model",
    "discrete_contact_approximation",
    "penetration_allowance",
    "contact_surface_representation",
    "stiction_tolerance",
    "frobnicate",
]


def test_fuzz_yaml_config_loader(tmp_path):
    from drake_tactile.config import StationConfig, dump_config, load_config
    from drake_tactile.rl.train import TrainConfig

    rng = np.random.default_rng(28)
    valid = {StationConfig: dump_config(StationConfig()).encode(), TrainConfig: dump_config(TrainConfig()).encode()}

    def cases():
        for _ in range(CASES):
            schema = StationConfig if rng.random() < 0.6 else TrainConfig
            if rng.random() < 0.7:  # random values of (mostly) real fields
                fields = _STATION_FIELDS if schema is StationConfig else _TRAIN_FIELDS
                doc = {str(k): _random_value(rng) for k in rng.choice(fields, int(rng.integers(1, 4)), replace=False)}
                if "plant" in doc and rng.random() < 0.7:
                    doc["plant"] = {str(k): _random_value(rng) for k in rng.choice(_PLANT_FIELDS, 2, replace=False)}
                if "pad" in doc and rng.random() < 0.7:
                    doc["pad"] = {str(rng.choice(["friction", "hydroelastic_modulus", "x"])): _random_value(rng)}
                yield f"{schema.__name__} {doc!r:.300}", (schema, yaml.safe_dump(doc).encode())
            else:
                what, data = _mutated_bytes(rng, valid[schema])
                yield f"{schema.__name__} {what}", (schema, data)

    def load(case):
        schema, data = case
        path = tmp_path / "config.yaml"
        path.write_bytes(data)
        load_config(path, schema)

    _run("yaml config", cases(), load)


def _weights_cases(rng, files: dict[str, bytes], json_name: str):
    """Mutations of one file of a weights directory, or random values of its JSON fields."""
    doc = json.loads(files[json_name])
    for _ in range(CASES):
        if rng.random() < 0.45:
            mutated = json.loads(files[json_name])
            keys = list(doc) + ["sha256"]
            key = str(rng.choice(keys))
            target = mutated
            if isinstance(mutated.get(key), dict) and mutated[key] and rng.random() < 0.7:  # a nested field
                target = mutated[key]
                key = str(rng.choice(list(target)))
            if rng.random() < 0.15:
                target.pop(key, None)
                what = f"{json_name} without {key}"
            else:
                target[key] = _random_value(rng)
                what = f"{json_name} {key} = {target[key]!r:.200}"
            yield what, {json_name: json.dumps(mutated).encode()}
        else:
            name = str(rng.choice(list(files)))
            what, data = _mutated_bytes(rng, files[name])
            yield f"{name} {what}", {name: data}


def _fuzz_weights_dir(name: str, source: Path, json_name: str, load, tmp_path: Path) -> None:
    directory = Path(shutil.copytree(source, tmp_path / source.name, ignore=shutil.ignore_patterns("*.png", "*.csv")))
    files = {p.name: p.read_bytes() for p in directory.iterdir() if p.suffix in (".json", ".safetensors")}
    rng = np.random.default_rng(28)

    def fed(changes: dict[str, bytes]) -> Path:
        for file_name, data in files.items():  # the pristine directory, then this case's change
            (directory / file_name).write_bytes(changes.get(file_name, data))
        return directory

    _run(
        name,
        ((what, changes) for what, changes in _weights_cases(rng, files, json_name)),
        lambda changes: load(fed(changes)),
    )


def test_fuzz_policy_loader(tmp_path):
    from drake_tactile.rl.policy_io import load_policy

    _fuzz_weights_dir("policy", ROOT / "models" / "policies" / "box", "policy.json", load_policy, tmp_path)


def test_fuzz_encoder_loader(tmp_path):
    from drake_tactile.shape.model import ShapeBeliefModel

    _fuzz_weights_dir(
        "encoder", ROOT / "models" / "encoder" / "station", "config.json", ShapeBeliefModel.from_pretrained, tmp_path
    )
