"""SHA-256 checksums of weight files, recorded in the JSON beside them and checked at load.

A policy directory's ``policy.json`` and an encoder directory's ``config.json`` carry

    "sha256": {"policy.safetensors": "<hex digest>", ...}

for each of their weight files. ``save_policy`` and ``ShapeBeliefModel.save_pretrained``
always write it; the loaders check it and raise WeightsFileError naming the file whose
bytes changed (safetensors itself checks only the header, so damaged data bytes would
otherwise load as different weights without a word). A directory written before
checksums were recorded loads with an UnverifiedWeightsWarning; to record them::

    python -m drake_tactile.checksums models/policies/sdp ...   # add or refresh
    python -m drake_tactile.checksums --check models             # verify, exit 1 on a mismatch

(the directories are searched for ``policy.json`` and encoder ``config.json`` files;
only the ``sha256`` field is added, the rest of each JSON file is kept byte for byte).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import warnings
from pathlib import Path

from drake_tactile.errors import UnverifiedWeightsWarning, WeightsFileError

CHECKSUM_KEY = "sha256"


def sha256_file(path: str | Path) -> str:
    """The hex SHA-256 digest of a file's bytes."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def checksums(directory: str | Path, names: list[str]) -> dict[str, str]:
    """``{name: sha256}`` of the files ``names`` in ``directory``."""
    return {name: sha256_file(Path(directory) / name) for name in names}


def read_json(path: str | Path, what: str) -> dict:
    """The JSON object in ``path`` (a ``what`` file); WeightsFileError naming the file
    when it is unreadable, not JSON (e.g. empty or cut short) or not an object."""
    path = Path(path)
    try:
        doc = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise WeightsFileError(f"{what} {str(path)!r} could not be read: {e}") from None
    except json.JSONDecodeError as e:
        size = path.stat().st_size
        raise WeightsFileError(
            f"{what} {str(path)!r} ({size} bytes) is not valid JSON: {e.msg} at line {e.lineno} column {e.colno}"
            + (" (the file is empty)" if size == 0 else "")
            + "; it may be cut short or damaged: restore it or export the directory again"
        ) from None
    if not isinstance(doc, dict):
        raise WeightsFileError(f"{what} {str(path)!r} must hold a JSON object, not {type(doc).__name__}")
    return doc


def load_safetensors(path: str | Path) -> dict:
    """The tensors of a safetensors file; WeightsFileError naming it when it is not one
    (cut short, or its header damaged)."""
    from safetensors.torch import load_file

    try:
        return load_file(str(path))
    except Exception as e:  # SafetensorError, and OSError or MemoryError from a damaged length field
        raise WeightsFileError(
            f"weights file {str(path)!r} is not a readable safetensors file ({type(e).__name__}: {e}); "
            "it may be cut short or damaged: restore it or export the directory again"
        ) from None


def safetensors_shapes(path: str | Path) -> dict[str, tuple[int, ...]]:
    """Name -> shape of each tensor in a safetensors file, from its header alone."""
    from safetensors import safe_open

    try:
        with safe_open(str(path), "pt") as f:
            return {k: tuple(f.get_slice(k).get_shape()) for k in f.keys()}
    except Exception as e:
        raise WeightsFileError(
            f"weights file {str(path)!r} is not a readable safetensors file ({type(e).__name__}: {e}); "
            "it may be cut short or damaged: restore it or export the directory again"
        ) from None


def verify(doc: dict, json_path: str | Path, weights_path: str | Path) -> None:
    """Checks ``weights_path`` against the SHA-256 that ``doc`` (read from ``json_path``)
    records for it: WeightsFileError on a mismatch, UnverifiedWeightsWarning when none
    is recorded."""
    json_path, weights_path = Path(json_path), Path(weights_path)
    recorded = doc.get(CHECKSUM_KEY)
    if recorded is not None and not (isinstance(recorded, dict) and all(isinstance(v, str) for v in recorded.values())):
        raise WeightsFileError(
            f"{str(json_path)!r}: {CHECKSUM_KEY!r} must map file names to hex SHA-256 digests; it is {recorded!r:.80}"
        )
    expected = (recorded or {}).get(weights_path.name)
    if expected is None:
        warnings.warn(
            UnverifiedWeightsWarning(
                f"{str(json_path)!r} records no SHA-256 of {weights_path.name}, so damage to that file cannot be "
                f"detected; record one with `python -m drake_tactile.checksums {json_path.parent}`"
            ),
            stacklevel=3,
        )
        return
    actual = sha256_file(weights_path)
    if actual != expected:
        raise WeightsFileError(
            f"weights file {str(weights_path)!r} has SHA-256 {actual[:16]}..., not the {expected[:16]}... recorded in "
            f"{str(json_path)!r}: the file is damaged or was replaced; restore it (e.g. `git checkout`) or export "
            "the directory again"
        )


def _weight_files(json_path: Path) -> "list[str] | None":
    """The weight files that the JSON file ``json_path`` describes (None: not a policy's
    or an encoder's JSON)."""
    from drake_tactile.rl.policy_io import POLICY_CONFIG, POLICY_WEIGHTS, TRAINING_STATE
    from drake_tactile.shape.model import CONFIG_FILE, FORMAT, WEIGHTS_FILE

    directory = json_path.parent
    if json_path.name == POLICY_CONFIG:
        names = [POLICY_WEIGHTS, TRAINING_STATE]
    elif json_path.name == CONFIG_FILE and read_json(json_path, "encoder config").get("format") == FORMAT:
        names = [WEIGHTS_FILE]
    else:
        return None
    return [n for n in names if (directory / n).is_file()]


def main(argv: "list[str] | None" = None) -> int:
    """``python -m drake_tactile.checksums``: records the checksums in each JSON under ``paths``, or with
    ``--check`` verifies them; returns the exit status (1 if any check fails)."""
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("paths", nargs="+", type=Path, help="policy or encoder directories, or folders holding them")
    parser.add_argument("--check", action="store_true", help="only verify the recorded checksums")
    args = parser.parse_args(argv)
    bad = 0
    for root in args.paths:
        candidates = sorted(root.rglob("*.json")) if root.is_dir() else [root]
        for json_path in candidates:
            names = _weight_files(json_path)
            if not names:
                continue
            text = json_path.read_text()
            doc = json.loads(text)
            if args.check:
                for name in names:
                    try:
                        with warnings.catch_warnings():
                            warnings.simplefilter("error", UnverifiedWeightsWarning)
                            verify(doc, json_path, json_path.parent / name)
                    except (WeightsFileError, UnverifiedWeightsWarning) as e:
                        print(f"FAIL {e}", file=sys.stderr)
                        bad += 1
                continue
            doc[CHECKSUM_KEY] = checksums(json_path.parent, names)
            json_path.write_text(json.dumps(doc, indent=2) + ("\n" if text.endswith("\n") else ""))
            print(f"{json_path}: {', '.join(names)}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
