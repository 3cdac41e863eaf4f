"""Shape-Belief Encoder, Hopfield memory, data, metrics and baselines (PyTorch).

The inference API for the Drake side::

    from drake_tactile.shape import ShapeBeliefModel, DEFAULT_WEIGHTS
    model = ShapeBeliefModel.from_pretrained(DEFAULT_WEIGHTS)
    out = model.encode(p_OC)   # (N, 3) contact points in the object/workspace frame, metres
    out.z, out.z_completed, out.belief   # (latent_dim,), (latent_dim,), (n_references,)

The names below are imported lazily, so that ``drake_tactile.cli`` (which imports
``drake_tactile.shape.commands``) does not pay for importing torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_LAZY = {
    "EncoderConfig": "drake_tactile.shape.config",
    "ShapeBeliefModel": "drake_tactile.shape.model",
    "BeliefOutput": "drake_tactile.shape.model",
    "WeightsMismatchError": "drake_tactile.shape.model",
    "BadPointCloudError": "drake_tactile.shape.projection",
}
__all__ = [*_LAZY, "DEFAULT_WEIGHTS"]


def __getattr__(name: str) -> Any:
    if name == "DEFAULT_WEIGHTS":  # resolved on use, so importing needs no models/ folder
        from drake_tactile.resources import station_encoder_dir

        return station_encoder_dir()
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'drake_tactile.shape' has no attribute {name!r}")
