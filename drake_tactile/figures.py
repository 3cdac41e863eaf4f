"""Figures written to files.

The library draws with matplotlib's object-oriented API and never through ``pyplot``:
writing a figure then neither switches the backend of the caller's session (a notebook
keeps its inline backend) nor leaves the figure open in pyplot's registry.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO

import numpy as np
from matplotlib.figure import Figure


def ranked_ends(values, n: int, what: str = "values") -> tuple[list[int], list[int]]:
    """The indices of the ``n`` lowest ``values`` (lowest first) and of the ``n`` highest
    (highest last), as a gallery of the worst and best shows them: fewer when there are
    under 2n values, and no index twice (one value: it is the lowest, and there is no
    highest). Ties keep the values' order. ``what`` names the values in the error for none."""
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise ValueError(f"n = {n!r} shapes at each end must be an integer >= 1")
    if len(values) == 0:
        raise ValueError(f"no {what} to rank")
    order = [int(i) for i in np.argsort(np.asarray(values, float), kind="stable")]
    k = min(int(n), max(1, len(order) // 2))
    lowest = order[:k]
    return lowest, [i for i in order[-k:] if i not in lowest]


def subplots(
    nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] | None = None, dpi: float | None = None, **kwargs
):
    """A new figure and its grid of axes, as ``pyplot.subplots`` (other keyword arguments
    go to ``Figure.subplots``: ``squeeze``, ``sharex``, ``subplot_kw``, ...)."""
    fig = Figure(figsize=figsize, dpi=dpi)
    return fig, fig.subplots(nrows, ncols, **kwargs)


def save_figure(fig: Figure, path: str | Path | IO[bytes], *, dpi: int = 100, tight_layout: bool = True, **kwargs):
    """Lays ``fig`` out (``tight_layout``, unless False because the caller placed the axes
    itself) and writes it to ``path``, creating its folder; a binary stream is written as
    is (``format=`` then names the format). Returns ``path``."""
    if tight_layout:
        fig.tight_layout()
    if isinstance(path, (str, Path)):
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi, **kwargs)
    return path
