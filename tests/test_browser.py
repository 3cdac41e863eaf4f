"""Meshcat in a real browser: headless Chromium renders the live station and a
standalone replay (checked from screenshots, not just from the HTML)."""

from __future__ import annotations

import os
import re
import shutil
import time

import numpy as np
import pytest

from drake_tactile import viz
from drake_tactile.config import StationConfig
from drake_tactile.station import TactileStation

if shutil.which("chromium") is None and not os.path.exists(viz.CHROMIUM):
    if os.environ.get("CI"):
        raise RuntimeError("the browser tests need Debian's chromium; `make test` installs it (make browser)")
    pytest.skip("no chromium: run `make browser` (apt-get install -y chromium)", allow_module_level=True)

MIN_SCENE_PIXELS = 2000
"""Coloured pixels of the station at the default camera (table, object, arm): about
8000 at 800 x 600. Meshcat's empty scene has none (checked below)."""


@pytest.fixture(scope="module")
def browser():
    with viz.HeadlessChromium(800, 600) as b:
        yield b


def test_live_meshcat_renders_the_station(browser, tmp_path):
    meshcat = viz.start_meshcat()
    assert meshcat.web_url().startswith("http://localhost:")
    browser.goto(meshcat.web_url())
    time.sleep(1.5)
    empty = browser.screenshot()
    assert empty.std() > 1.0, "the Meshcat page did not load at all"
    assert viz.coloured_pixels(empty) < 500  # Meshcat's empty scene: grey, and the world axes
    station = TactileStation(StationConfig(), meshcat)
    context = station.CreateDefaultContext()
    station.reset(context, "box")
    station.ForcedPublish(context)
    browser.goto(meshcat.web_url())
    image = viz.wait_for_render(browser, timeout=40)
    assert meshcat.GetNumActiveConnections() >= 1
    assert viz.coloured_pixels(image) > MIN_SCENE_PIXELS
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200  # shaded meshes, not flat fills


def test_standalone_replay_renders_and_its_layers_grow(browser, tmp_path):
    html = viz.record_layered_exploration(StationConfig(), tmp_path / "layers.html", n=1, progress=False,
                                          camera_distance=0.3)  # fmt: skip
    text = html.read_text()
    assert "<script" in text
    assert not re.search(r"<(script|link)[^>]+(src|href)=[\"']?(https?:)?//", text), "the replay fetches from the network"
    browser.goto(html.resolve().as_uri())
    viz.wait_for_render(browser, timeout=40)
    chunks = {side: viz.meshcat_children(browser, f"/contact_points/{side}") or [] for side in ("left", "right")}
    assert chunks["left"] and chunks["right"], f"no contact-point chunks of both fingers in the replay: {chunks}"
    snapshots = viz.meshcat_children(browser, "/voxels/cells")
    assert snapshots and len(snapshots) >= 2
    duration = viz.seek_replay(browser, 0.0)
    start = viz.wait_for_render(browser, settle=0.5)
    shown_at_start = [viz.meshcat_visibility(browser, f"/contact_points/{s}/{k}") for s in chunks for k in chunks[s]]
    voxels_at_start = [viz.meshcat_visibility(browser, f"/voxels/cells/{k}") for k in snapshots]
    viz.seek_replay(browser, duration)
    end = viz.wait_for_render(browser, settle=0.5)
    shown_at_end = [viz.meshcat_visibility(browser, f"/contact_points/{s}/{k}") for s in chunks for k in chunks[s]]
    voxels_at_end = [viz.meshcat_visibility(browser, f"/voxels/cells/{k}") for k in snapshots]
    assert not any(shown_at_start), "contact points are shown before any touch"
    assert all(shown_at_end), "the replay's end does not show every contact point"
    assert sum(voxels_at_start) <= 1 and voxels_at_end[-1] and sum(voxels_at_end) == 1, (voxels_at_start, voxels_at_end)
    assert viz.coloured_pixels(end) > MIN_SCENE_PIXELS
    changed = (np.abs(start.astype(int) - end.astype(int)).sum(axis=2) > 30).sum()
    assert changed > 500, "the replay shows the same picture at its start and its end"
