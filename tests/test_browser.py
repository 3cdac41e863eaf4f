"""Meshcat in a real browser: headless Chromium renders the live station and a
standalone replay (checked from screenshots, not just from the HTML)."""

from __future__ import annotations

import os
import re
import shutil
import time

import headless_chromium as chromium
import numpy as np
import pytest

from drake_tactile import viz
from drake_tactile.config import StationConfig
from drake_tactile.station import make_station, reset_episode

if shutil.which("chromium") is None and not os.path.exists(chromium.CHROMIUM):
    if os.environ.get("CI"):
        raise RuntimeError("the browser tests need Debian's chromium; `make test` installs it (make browser)")
    pytest.skip("no chromium: run `make browser` (apt-get install -y chromium)", allow_module_level=True)

MIN_SCENE_PIXELS = 2000
"""Coloured pixels of the station at the default camera (table, object, arm): about
8000 at 800 x 600. Meshcat's empty scene has none (checked below)."""


@pytest.fixture(scope="module")
def browser():
    with chromium.HeadlessChromium(800, 600) as b:
        yield b


def test_live_meshcat_renders_the_station(browser, tmp_path):
    meshcat = viz.start_meshcat()
    assert meshcat.web_url().startswith("http://localhost:")
    browser.goto(meshcat.web_url())
    time.sleep(1.5)
    empty = browser.screenshot()
    assert empty.std() > 1.0, "the Meshcat page did not load at all"
    assert chromium.coloured_pixels(empty) < 500  # Meshcat's empty scene: grey, and the world axes
    config = StationConfig()
    station = make_station(config, meshcat)
    context = station.CreateDefaultContext()
    reset_episode(station, context, "box")
    station.ForcedPublish(context)
    browser.goto(meshcat.web_url())
    image = chromium.wait_for_render(browser, timeout=40)
    assert meshcat.GetNumActiveConnections() >= 1
    assert chromium.coloured_pixels(image) > MIN_SCENE_PIXELS
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200  # shaded meshes, not flat fills

    # The live layers draw into the same page: contact points on the box top, by finger.
    from drake_tactile.meshcat_layers import ContactPointsLayer

    viz.frame_station(meshcat, config, distance=0.35)
    before = chromium.wait_for_render(browser, settle=0.5)
    layer = ContactPointsLayer(meshcat, ("left", "right"))
    layer_context = layer.CreateDefaultContext()
    top = np.asarray(config.object_position) + [0.0, 0.0, 0.1]  # the box's top face
    layer.GetInputPort("p_WC").FixValue(layer_context, np.concatenate([top - [0.02, 0, 0], top + [0.02, 0, 0]]))
    layer.GetInputPort("touch").FixValue(layer_context, [1.0, 1.0])
    grid = [top + [dx, dy, 0.0] for dx in np.linspace(-0.04, 0.04, 9) for dy in (-0.02, 0.0, 0.02)]
    layer.GetInputPort("point_cloud").FixValue(layer_context, _cloud(grid))
    layer.ForcedPublish(layer_context)
    after = chromium.wait_for_render(browser, settle=0.5)
    changed = (np.abs(before.astype(int) - after.astype(int)).sum(axis=2) > 30).sum()
    assert changed > 300, f"the live contact-point layer drew nothing visible ({changed} pixels changed)"


def test_standalone_replay_renders_and_its_layers_grow(browser, tmp_path):
    html = viz.record_layered_exploration(
        StationConfig(), tmp_path / "layers.html", n=1, progress=False, camera_distance=0.3
    )
    text = html.read_text()
    assert "<script" in text
    assert not re.search(r"<(script|link)[^>]+(src|href)=[\"']?(https?:)?//", text), (
        "the replay fetches from the network"
    )
    browser.goto(html.resolve().as_uri())
    chromium.wait_for_render(browser, timeout=40)
    assert chromium.meshcat_visibility(browser, "/drake/station/box") is True
    assert chromium.meshcat_visibility(browser, "/drake/station/ball") is False, (
        "a parked object is drawn below the floor"
    )
    chunks = {side: chromium.meshcat_children(browser, f"/contact_points/{side}") or [] for side in ("left", "right")}
    assert chunks["left"] and chunks["right"], f"no contact-point chunks of both fingers in the replay: {chunks}"
    snapshots = chromium.meshcat_children(browser, "/voxels/cells")
    assert snapshots and len(snapshots) >= 2
    duration = chromium.seek_replay(browser, 0.0)
    start = chromium.wait_for_render(browser, settle=0.5)
    shown_at_start = [
        chromium.meshcat_visibility(browser, f"/contact_points/{s}/{k}") for s in chunks for k in chunks[s]
    ]
    voxels_at_start = [chromium.meshcat_visibility(browser, f"/voxels/cells/{k}") for k in snapshots]
    chromium.seek_replay(browser, duration)
    end = chromium.wait_for_render(browser, settle=0.5)
    shown_at_end = [chromium.meshcat_visibility(browser, f"/contact_points/{s}/{k}") for s in chunks for k in chunks[s]]
    voxels_at_end = [chromium.meshcat_visibility(browser, f"/voxels/cells/{k}") for k in snapshots]
    assert not any(shown_at_start), "contact points are shown before any touch"
    assert all(shown_at_end), "the replay's end does not show every contact point"
    assert sum(voxels_at_start) <= 1 and voxels_at_end[-1] and sum(voxels_at_end) == 1, (voxels_at_start, voxels_at_end)
    assert chromium.coloured_pixels(end) > MIN_SCENE_PIXELS
    changed = (np.abs(start.astype(int) - end.astype(int)).sum(axis=2) > 30).sum()
    assert changed > 500, "the replay shows the same picture at its start and its end"


# ---- the layers without a browser (what they draw where) ------------------------------


def _cloud(points):
    from pydrake.perception import BaseField, Fields, PointCloud

    pts = np.asarray(points, float).reshape(-1, 3)
    cloud = PointCloud(len(pts), Fields(BaseField.kXYZs))
    if len(pts):
        cloud.mutable_xyzs()[:] = pts.T
    return cloud


def test_contact_points_layer_labels_points_by_the_nearest_touching_pad():
    from drake_tactile.meshcat_layers import ContactPointsLayer

    meshcat = viz.start_meshcat()
    layer = ContactPointsLayer(meshcat, ("left", "right"), record=False)
    context = layer.CreateDefaultContext()
    layer.GetInputPort("p_WC").FixValue(context, [0.0, 0.0, 0.0, 0.1, 0.0, 0.0])
    layer.GetInputPort("touch").FixValue(context, [1.0, 0.0])
    layer.GetInputPort("point_cloud").FixValue(context, _cloud([[0.09, 0, 0]]))  # only the left pad touches
    layer.ForcedPublish(context)
    layer.GetInputPort("touch").FixValue(context, [1.0, 1.0])
    layer.GetInputPort("point_cloud").FixValue(context, _cloud([[0.09, 0, 0], [0.002, 0, 0], [0.098, 0, 0]]))
    context.SetTime(0.5)
    layer.ForcedPublish(context)
    by_finger = layer.points_by_finger()
    np.testing.assert_allclose(by_finger["left"], [[0.09, 0, 0], [0.002, 0, 0]])
    np.testing.assert_allclose(by_finger["right"], [[0.098, 0, 0]])
    assert meshcat.HasPath("/contact_points/left") and meshcat.HasPath("/contact_points/right")
    context.SetTime(0.0)  # a new episode: the layer starts over
    layer.GetInputPort("point_cloud").FixValue(context, _cloud([]))
    layer.ForcedPublish(context)
    assert all(len(p) == 0 for p in layer.points_by_finger().values())


def test_recording_layers_draw_each_change_into_a_new_path():
    from drake_tactile.meshcat_layers import BeliefLayer, VoxelLayer
    from drake_tactile.systems.voxel_entropy_map import VoxelSnapshot

    meshcat = viz.start_meshcat()
    voxels = VoxelLayer(meshcat, record=True)
    context = voxels.CreateDefaultContext()
    for t, n in ((0.0, 1), (0.5, 1), (1.0, 3)):  # the second is unchanged: no new path
        snap = VoxelSnapshot(
            np.arange(n),
            np.zeros((n, 3)) + [[0.01 * i, 0, 0] for i in range(n)],
            np.linspace(0, 1, n),
            np.ones(n, np.int32),
            np.ones(n, np.int32),
            0.0075,
        )
        voxels.GetInputPort("voxel_cells").FixValue(context, snap)
        context.SetTime(t)
        voxels.ForcedPublish(context)
    assert meshcat.HasPath("/voxels/cells/0/free") and meshcat.HasPath("/voxels/cells/1/occupied")
    assert not meshcat.HasPath("/voxels/cells/2")
    with pytest.raises(ValueError, match="colour_by"):
        VoxelLayer(meshcat, colour_by="pressure")
    by_entropy = VoxelLayer(meshcat, colour_by="entropy", prefix="voxel_entropy")
    entropy_context = by_entropy.CreateDefaultContext()
    by_entropy.GetInputPort("voxel_cells").FixValue(entropy_context, snap)
    by_entropy.ForcedPublish(entropy_context)
    assert meshcat.HasPath("/voxel_entropy/cells/occupied")
    belief = BeliefLayer(meshcat, ["box", "ball"], record=True)
    context = belief.CreateDefaultContext()
    belief.GetInputPort("belief").FixValue(context, [0.7, 0.3])
    belief.ForcedPublish(context)
    assert meshcat.HasPath("/belief/box/bar/unit") and meshcat.HasPath("/belief/box/icon")


# ---- the demo's episode page ------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_page(tmp_path_factory):
    from drake_tactile.demo import run_policy_demo

    path = tmp_path_factory.mktemp("demo") / "demo.html"
    summary = run_policy_demo(path, "box", steps=8, progress=False, seed=0)
    return path, summary


def _object_and_arm_pixels(view: np.ndarray) -> dict[str, np.ndarray]:
    """Masks of the box's orange (the table's brown is less saturated) and the UR5e's
    light-blue joint caps in a screenshot of the view."""
    rgb = view.astype(int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return {"object": (r - b > 110) & (r > 150) & (g > 60) & (g < 170), "arm": (b - r > 25) & (b > 150)}


def test_demo_page_frames_the_arm_and_the_object_beside_its_legend_and_plots(demo_page):
    from drake_tactile.replay_page import LEGEND_ID

    path, summary = demo_page
    with chromium.HeadlessChromium(1400, 860) as b:
        b.goto(path.resolve().as_uri())
        deadline = time.monotonic() + 60
        while not b.evaluate("(typeof viewer !== 'undefined' && viewer.animator) ? viewer.animator.duration : 0"):
            assert time.monotonic() < deadline, "the replay's animation never loaded"
            time.sleep(0.5)
        assert b.evaluate("viewer.animator.mixer.timeScale") == pytest.approx(4.0)  # starts at 4x
        chromium.seek_replay(b, 0.0)
        first = chromium.wait_for_render(b, timeout=40, settle=0.7)
        legend = b.evaluate(f"document.getElementById({LEGEND_ID!r}).innerText")
        panel = b.evaluate("document.getElementById('dt-panel').innerText")
        view_width = b.evaluate("document.getElementById('meshcat-pane').getBoundingClientRect().width")
        plots = b.evaluate("document.querySelector('#dt-plots img').getBoundingClientRect().bottom")
        slider = b.evaluate("+document.getElementById('dt-time').max")
    for words in ("arm", "object explored: box", "left fingertip", "right fingertip", "predicted shape", "voxel"):
        assert words in legend, f"the legend does not name {words!r}: {legend!r}"
    for name in ("box", "ball", "cylinder", "bell", "cone"):
        assert re.search(rf"{name}\s+\d\.\d\d", panel), f"no belief bar labelled {name} with its probability"
    assert 0 < plots <= 860, "the episode's plots are not on the first screen"
    assert slider == pytest.approx(8.0, abs=0.1), "the time slider does not span the episode"
    view = first[:, : int(view_width)]
    h, w = view.shape[:2]
    for name, mask in _object_and_arm_pixels(view).items():
        ys, xs = np.nonzero(mask)
        assert len(ys) > 1500, f"the {name} is not in the first frame ({len(ys)} pixels of its colour)"
        assert ys.min() > 5 and ys.max() < h - 5 and xs.min() > 5 and xs.max() < w - 5, (
            f"the {name} is cut off by the frame's edge (rows {ys.min()}-{ys.max()}, columns {xs.min()}-{xs.max()})"
        )
    assert summary["html_mb"] < 15


def test_demo_page_is_slim(demo_page):
    import base64

    import msgpack

    from drake_tactile.replay_page import _COMMAND, replay_breakdown

    path, _ = demo_page
    text = path.read_text()
    sizes = replay_breakdown(text)
    assert sizes["meshes"] < 7e6, sizes  # the UR5e's OBJ meshes are 13.6 MB as Drake sends them
    for match in _COMMAND.finditer(text):
        message = msgpack.unpackb(base64.b64decode(match.group(1)), raw=False, strict_map_key=False)
        if message.get("type") == "set_object" and message["object"].get("object", {}).get("format") == "obj":
            assert "\nvn " not in message["object"]["object"]["data"]
        if message.get("type") == "set_animation":
            for animation in message["animations"]:
                for track in animation["clip"]["tracks"]:  # 8 s at 64 fps thinned to 16 fps, or 2 keys
                    assert len(track["keys"]) <= 8 * 16 + 2, (animation["path"], len(track["keys"]))


def test_demo_page_writes_its_series_and_rejects_bad_input(demo_page):
    import csv

    from drake_tactile.replay_page import EpisodeLog, episode_page, slim_replay

    path, summary = demo_page
    rows = list(csv.DictReader(open(summary["csv"])))
    assert len(rows) == 8 and float(rows[-1]["time_s"]) == pytest.approx(8.0)
    assert int(rows[-1]["contact_points"]) == summary["contact_points"]
    assert {f"belief_{n}" for n in ("box", "ball", "cylinder", "bell", "cone")} <= set(rows[0])
    with pytest.raises(ValueError, match="fps"):
        slim_replay("<html></html>", fps=0)
    with pytest.raises(ValueError, match="not a Meshcat StaticHtml page"):
        episode_page("<html><body>nothing</body></html>", EpisodeLog(), "t", [])


def test_the_demo_legend_shows_each_object_in_its_station_colour():
    from drake_tactile.demo import demo_legend
    from drake_tactile.objects import OBJECT_COLORS, USER_OBJECT_COLOR

    def css(rgba: str) -> str:
        return "rgb({},{},{})".format(*(round(255 * float(c)) for c in rgba.split()[:3]))

    for name in ("box", "ball", "diamond"):
        assert demo_legend(name)[1] == (css(OBJECT_COLORS[name]), f"the object explored: {name}")
    assert demo_legend("part.stl")[1][0] == css(USER_OBJECT_COLOR)  # a mesh or corpus shape, in the mesh slot
