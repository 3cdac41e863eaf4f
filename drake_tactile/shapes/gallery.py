"""A gallery image of corpus shapes (matplotlib 3-D, headless), all panels at one scale."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from drake_tactile.shapes.corpus import CorpusShape


def render_gallery(
    shapes: Sequence[CorpusShape],
    path: str | Path,
    cols: int = 6,
    panel_size: float = 2.0,
    extent: float | None = 0.16,
    dpi: int = 80,
) -> Path:
    """Draws every shape shaded on a grid of 3-D panels and writes the image to ``path``.

    Every panel spans the same ``extent`` (m) in x, y and z (None: each panel fits its
    shape), so the panels compare sizes; the title gives the name and largest extent.
    """
    from matplotlib.figure import Figure

    from drake_tactile.figures import save_figure

    if not shapes:
        raise ValueError("a gallery needs at least one shape")
    if cols < 1:
        raise ValueError(f"gallery columns {cols!r} must be >= 1")
    cols = min(cols, len(shapes))
    rows = math.ceil(len(shapes) / cols)
    fig = Figure(figsize=(cols * panel_size, rows * panel_size * 1.05))
    for k, s in enumerate(shapes):
        ax = fig.add_subplot(rows, cols, k + 1, projection="3d")
        draw_shape(ax, s.mesh, f"{s.name}\n{100 * s.mesh.extents.max():.1f} cm", extent)
    fig.subplots_adjust(left=0, right=1, bottom=0.03, top=0.97, wspace=0, hspace=0.1)
    return save_figure(fig, path, dpi=dpi, tight_layout=False)


def draw_shape(ax, mesh, title: str, extent: float | None = 0.16, fontsize: float = 7) -> None:
    """Draws ``mesh`` shaded into the 3-D axes ``ax``, spanning ``extent`` (m) in x, y and z
    (None: fitted to the mesh), seen from the upper left, with ``title`` at the top."""
    import matplotlib.colors
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    light = np.array([-0.3, -0.6, 0.75])  # from the viewer's upper left
    light /= np.linalg.norm(light)
    base = np.array(matplotlib.colors.to_rgb("tab:blue"))
    shade = 0.25 + 0.75 * np.clip(mesh.face_normals @ light, 0, 1)
    rgb = shade[:, None] * base + (1 - shade[:, None]) * 0.08
    # Edges drawn in the face colour hide the seams that antialiasing leaves between triangles.
    ax.add_collection3d(Poly3DCollection(mesh.triangles, facecolors=rgb, edgecolors=rgb, linewidths=0.2))
    _frame(ax, extent if extent is not None else mesh.extents.max(), title, fontsize)


def draw_points(ax, p_OP: np.ndarray, title: str, extent: float = 0.16, fontsize: float = 7) -> None:
    """Draws the points ``p_OP`` (N, 3; object frame, m) into the 3-D axes ``ax`` as
    ``draw_shape`` draws a mesh, at the same scale and view, shaded by height."""
    p_OP = np.asarray(p_OP, float)
    if p_OP.ndim != 2 or p_OP.shape[1] != 3:
        raise ValueError(f"points of shape {p_OP.shape} must be (N, 3)")
    ax.scatter(*p_OP.T, s=1.5, c=p_OP[:, 2], cmap="viridis", vmin=0, vmax=extent, linewidths=0, depthshade=True)
    _frame(ax, extent, title, fontsize)


def _frame(ax, extent: float, title: str, fontsize: float) -> None:
    """The gallery's axes: a cube of side ``extent`` (m) standing on the table, centred in
    x and y, seen from the upper left, with ``title`` at the top."""
    half = extent / 2
    ax.set_xlim(-half, half)
    ax.set_ylim(-half, half)
    ax.set_zlim(0, 2 * half)
    ax.set_box_aspect((1, 1, 1), zoom=1.3)
    ax.view_init(elev=22, azim=-55)
    ax.set_axis_off()
    ax.text2D(0.5, 0.97, title, transform=ax.transAxes, ha="center", va="top", fontsize=fontsize)
