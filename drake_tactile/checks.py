"""Value checks shared by the config dataclasses and the LeafSystems: each returns the
value as a float (or list of floats) or raises ``error`` (ValueError; the configs pass
their ConfigError) with a message that names the value and what would be valid, e.g.
``voxels.resolution = 0 must be > 0``."""

import math


def _unit(unit: str) -> str:
    return f" ({unit})" if unit else ""


def finite(what: str, value, error: type[ValueError] = ValueError) -> float:
    """A finite number."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise error(f"{what} = {value!r} is not a number") from None
    if not math.isfinite(v):
        raise error(f"{what} = {value!r} must be finite")
    return v


def positive(what: str, value, unit: str = "", error: type[ValueError] = ValueError) -> float:
    """A finite number > 0, in ``unit``."""
    v = finite(what, value, error)
    if v <= 0:
        raise error(f"{what} = {value!r} must be > 0{_unit(unit)}")
    return v


def nonnegative(what: str, value, unit: str = "", error: type[ValueError] = ValueError) -> float:
    """A finite number >= 0, in ``unit``."""
    v = finite(what, value, error)
    if v < 0:
        raise error(f"{what} = {value!r} must be >= 0{_unit(unit)}")
    return v


def period(what: str, value, error: type[ValueError] = ValueError) -> float:
    """A sample or action period: a finite time > 0 (s)."""
    return positive(what, value, "s", error)


def vector(what: str, value, n: int, error: type[ValueError] = ValueError) -> list[float]:
    """A list of ``n`` finite numbers."""
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__"):
        raise error(f"{what} = {value!r} must be a list of {n} numbers")
    if len(value) != n:
        raise error(f"{what} has {len(value)} values; it needs {n}")
    return [finite(f"{what}[{i}]", v, error) for i, v in enumerate(value)]
