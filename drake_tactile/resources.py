"""Where the committed ``models/`` and ``configs/`` folders are found.

Every module that reads a committed file (the gripper SDF, the object meshes, the
encoders, the policies, the training recipes) asks this module for the folder, so one
rule holds for editable and non-editable installs. Each folder is looked for in turn:

1. the environment variable (``DRAKE_TACTILE_MODELS`` / ``DRAKE_TACTILE_CONFIGS``), if set;
2. the checkout next to the package (``<repo>/models``: an editable install or a clone);
3. the copy installed with the package (``drake_tactile/_data/models``: ``pip install .``
   ships both folders inside the wheel, see ``setup.py``).

A folder found nowhere raises ``ResourceNotFoundError`` naming every place looked at.
Recipes name committed files as ``models/...`` paths; ``committed_path`` finds them the
same way when the working directory is not a checkout.
"""

from __future__ import annotations

import os
from pathlib import Path

MODELS_ENV = "DRAKE_TACTILE_MODELS"
CONFIGS_ENV = "DRAKE_TACTILE_CONFIGS"

_PACKAGE = Path(__file__).resolve().parent
# A file each real folder holds, so an unrelated ``models/`` beside site-packages is not taken.
_MARKERS = {"models": Path("gripper") / "tactile_gripper.sdf", "configs": Path("station") / "default.yaml"}


class ResourceNotFoundError(FileNotFoundError):
    """A committed folder (models/ or configs/) that is in none of the places looked at."""


def _candidates(name: str) -> list[Path]:
    """The automatic places of folder ``name``, in the order they are tried."""
    return [_PACKAGE.parent / name, _PACKAGE / "_data" / name]


def _resolve(name: str, env: str) -> Path:
    if os.environ.get(env):
        path = Path(os.environ[env]).expanduser()
        if not path.is_dir():
            raise ResourceNotFoundError(f"{env}={os.environ[env]!r} is not a directory; set it to the {name}/ folder")
        return path
    for path in _candidates(name):
        if (path / _MARKERS[name]).is_file():
            return path
    tried = ", ".join(str(p) for p in _candidates(name))
    raise ResourceNotFoundError(
        f"no {name}/ folder found (looked for {_MARKERS[name].as_posix()} in: {tried}); "
        f"set {env} to the {name}/ folder of a drake-tactile checkout"
    )


def models_dir(*parts: str) -> Path:
    """The ``models/`` folder (or ``models/<parts...>``): gripper SDF, objects, encoders, policies."""
    return _resolve("models", MODELS_ENV).joinpath(*parts)


def station_encoder_dir() -> Path:
    """The committed Shape-Belief Encoder of the paper's station (its memory: the five
    training objects), the encoder every ``sdp`` policy and ``ShapeBelief`` uses by default."""
    return models_dir("encoder", "station")


def general_encoder_dir() -> Path:
    """The committed encoder trained on the shape corpus with the lowest Chamfer distance on
    its unseen test shapes (``general_pointnet_4x``; ``docs/general_encoder.md``): the shape
    layer and belief of a demo whose policy has no shape input."""
    return models_dir("encoder", "general_pointnet_4x")


def configs_dir(*parts: str) -> Path:
    """The ``configs/`` folder (or ``configs/<parts...>``): station scenario and training recipes."""
    return _resolve("configs", CONFIGS_ENV).joinpath(*parts)


def committed_path(path: str | Path) -> Path:
    """A path as a recipe writes it (``models/encoder/general``): as given when it exists
    (relative to the working directory), else the same path inside the committed
    ``models/`` or ``configs/`` folder when it is there, so that a recipe runs from any
    directory and from a non-editable install. Other paths are returned unchanged."""
    given = Path(path).expanduser()
    if given.exists() or given.is_absolute() or len(given.parts) < 2:
        return given
    folder = {"models": models_dir, "configs": configs_dir}.get(given.parts[0])
    if folder is None:
        return given
    try:
        found = folder(*given.parts[1:])
    except ResourceNotFoundError:
        return given
    return found if found.exists() else given
