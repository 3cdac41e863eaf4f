"""Shared helpers of the encoder experiment scripts (plots, CSV, evaluation protocol)."""

from __future__ import annotations

import csv
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
RESULTS = ROOT / "results" / "encoder"


def write_csv(path: Path, rows: list[dict]) -> None:
    """Writes dict rows (union of keys, in first-seen order)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    keys: list[str] = []
    for r in rows:
        keys += [k for k in r if k not in keys]
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.5g}" if isinstance(v, float) else v) for k, v in r.items()})


def scatter_grid(path: Path, grid: list[list[np.ndarray | None]], row_labels: list[str], col_labels: list[str],
                 title: str = "", max_points: int = 1200) -> None:
    """A grid of 3-D scatter plots (None leaves a cell empty)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nr, nc = len(grid), len(grid[0])
    fig = plt.figure(figsize=(1.9 * nc, 1.9 * nr))
    rng = np.random.default_rng(0)
    for i, row in enumerate(grid):
        for j, pts in enumerate(row):
            ax = fig.add_subplot(nr, nc, i * nc + j + 1, projection="3d")
            ax.set_axis_off()
            if pts is not None and len(pts):
                p = pts if len(pts) <= max_points else pts[rng.choice(len(pts), max_points, replace=False)]
                ax.scatter(p[:, 0], p[:, 1], p[:, 2], s=0.6, c=p[:, 2], cmap="viridis", depthshade=False)
            ax.set_xlim(-0.08, 0.08)
            ax.set_ylim(-0.08, 0.08)
            ax.set_zlim(0.0, 0.16)
            ax.view_init(elev=20, azim=35)
            if i == 0:
                ax.set_title(col_labels[j], fontsize=7)
            if j == 0:
                ax.text2D(-0.1, 0.5, row_labels[i], transform=ax.transAxes, rotation=90, va="center", fontsize=7)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.35 / (1.9 * nr)))
    if title:
        fig.suptitle(title, fontsize=9, y=0.998)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
