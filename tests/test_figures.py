"""drake_tactile.figures: figures are written without touching pyplot's state."""

import io

import matplotlib
import matplotlib.pyplot as plt

from drake_tactile.figures import save_figure, subplots


def test_save_figure_writes_a_png_into_a_new_folder_and_leaves_pyplot_alone(tmp_path):
    backend = matplotlib.get_backend()
    open_before = plt.get_fignums()
    fig, axes = subplots(1, 2, figsize=(4, 2), dpi=50, sharey=True)
    axes[0].plot([0, 1], [0, 1])
    path = save_figure(fig, tmp_path / "new" / "folder" / "plot.png", dpi=50)
    assert path == tmp_path / "new" / "folder" / "plot.png"
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert matplotlib.get_backend() == backend
    assert plt.get_fignums() == open_before


def test_save_figure_writes_a_stream_in_the_named_format():
    fig, ax = subplots()
    ax.plot([0, 1])
    buffer = io.BytesIO()
    assert save_figure(fig, buffer, tight_layout=False, format="svg") is buffer
    assert b"<svg" in buffer.getvalue()
