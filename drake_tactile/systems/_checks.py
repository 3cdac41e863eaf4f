"""Argument checks shared by the LeafSystems: each returns the value as a float or
raises a ValueError that names the bad value and what would be valid."""

import math


def _as_float(what: str, value) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{what} {value!r} is not a number") from None


def period(what: str, value) -> float:
    """A sample or action period: finite and > 0 (s)."""
    v = _as_float(what, value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{what} {value!r} must be a finite time > 0 (s)")
    return v


def nonnegative(what: str, value, unit: str) -> float:
    """A finite value >= 0, in ``unit``."""
    v = _as_float(what, value)
    if not math.isfinite(v) or v < 0:
        raise ValueError(f"{what} {value!r} must be finite and >= 0 ({unit})")
    return v


def positive(what: str, value, unit: str) -> float:
    """A finite value > 0, in ``unit``."""
    v = _as_float(what, value)
    if not math.isfinite(v) or v <= 0:
        raise ValueError(f"{what} {value!r} must be finite and > 0 ({unit})")
    return v
