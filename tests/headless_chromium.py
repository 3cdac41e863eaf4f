"""Headless Chromium driven over the DevTools protocol, for the browser tests
(tests/test_browser.py): screenshots of Meshcat pages and queries of their scene tree.

A test helper, not part of the drake_tactile API: users open ``meshcat.web_url()`` (or
a ``Meshcat.StaticHtml()`` file) in their own browser.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

CHROMIUM = "/usr/bin/chromium"
"""Debian's chromium (``apt-get install chromium``); ``make test`` installs it."""

CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    # Without these Chromium keeps calling out to Google's hosts, which a closed
    # network refuses.
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


class HeadlessChromium:
    """Headless Chromium driven over the DevTools protocol on a pipe
    (``--remote-debugging-pipe``: no port, no extra package).

    Meshcat pages load their meshes asynchronously and a replay plays in real time, so
    a fixed ``--screenshot`` delay is fragile; this drives one page instead: navigate,
    poll screenshots, evaluate JavaScript (for example to seek a replay's animation).
    Use as a context manager; it starts with a fresh, temporary user-data directory.
    """

    def __init__(self, width: int = 800, height: int = 600, executable: str | None = None):
        import os
        import shutil
        import subprocess
        import tempfile

        executable = executable or shutil.which("chromium") or CHROMIUM
        if not Path(executable).exists():
            raise FileNotFoundError(
                f"no Chromium at {executable}: install Debian's chromium (apt-get install -y chromium)"
            )
        self._user_dir = tempfile.mkdtemp(prefix="drake_tactile_chromium_")
        to_child, from_parent = os.pipe()
        to_parent, from_child = os.pipe()

        def _child_fds():  # DevTools reads commands on fd 3 and writes replies on fd 4.
            a, b = os.dup(to_child), os.dup(from_child)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self._proc = subprocess.Popen(
            [
                executable,
                *CHROMIUM_FLAGS,
                f"--user-data-dir={self._user_dir}",
                f"--window-size={width},{height}",
                "--remote-debugging-pipe",
                "about:blank",
            ],
            preexec_fn=_child_fds,
            close_fds=False,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        os.close(to_child)
        os.close(from_child)
        self._write, self._read = from_parent, to_parent
        self._buffer = b""
        self._next_id = 0
        try:
            targets = self.call("Target.getTargets")["targetInfos"]
            page = next(t for t in targets if t["type"] == "page")
            self._session = self.call("Target.attachToTarget", targetId=page["targetId"], flatten=True)["sessionId"]
            self.page(
                "Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False
            )
        except Exception:
            self.close()
            raise

    def call(self, method: str, session: str | None = None, timeout: float = 60.0, **params) -> dict:
        """Sends a DevTools command and returns its result."""
        import json
        import os
        import select
        import time

        self._next_id += 1
        message = {"id": self._next_id, "method": method, "params": params}
        if session is not None:
            message["sessionId"] = session
        os.write(self._write, json.dumps(message).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" not in self._buffer:
                left = deadline - time.monotonic()
                if left <= 0 or not select.select([self._read], [], [], left)[0]:
                    raise TimeoutError(f"Chromium did not answer {method} within {timeout} s")
                chunk = os.read(self._read, 1 << 20)
                if not chunk:
                    raise RuntimeError(f"Chromium exited (code {self._proc.poll()}) during {method}")
                self._buffer += chunk
            raw, self._buffer = self._buffer.split(b"\0", 1)
            reply = json.loads(raw)
            if reply.get("id") == self._next_id:
                if "error" in reply:
                    raise RuntimeError(f"Chromium: {method} failed: {reply['error']}")
                return reply["result"]

    def page(self, method: str, **params) -> dict:
        """A DevTools command to the page."""
        return self.call(method, session=self._session, **params)

    def goto(self, url: str) -> None:
        self.page("Page.navigate", url=url)

    def evaluate(self, expression: str):
        """Evaluates JavaScript in the page and returns its (JSON) value."""
        result = self.page("Runtime.evaluate", expression=expression, returnByValue=True, awaitPromise=True)
        if "exceptionDetails" in result:
            raise RuntimeError(f"JavaScript error in {expression!r}: {result['exceptionDetails']}")
        return result["result"].get("value")

    def screenshot(self) -> np.ndarray:
        """The page as an (H, W, 3) uint8 RGB array."""
        import base64
        import io

        from PIL import Image

        data = base64.b64decode(self.page("Page.captureScreenshot", format="png")["data"])
        return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))

    def close(self) -> None:
        import os
        import shutil
        import subprocess

        if self._proc.poll() is None:
            try:
                self.call("Browser.close", timeout=5)
            except (OSError, TimeoutError, RuntimeError, ValueError):
                pass  # best effort: the process is waited for and killed below
            try:
                self._proc.wait(10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait()
        for fd in (self._write, self._read):
            try:
                os.close(fd)
            except OSError:
                pass
        shutil.rmtree(self._user_dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def coloured_pixels(image: np.ndarray, min_saturation: int = 60, top: int = 60) -> int:
    """Pixels whose channels differ by more than ``min_saturation``, below the top
    ``top`` rows (Meshcat's controls bar and realtime-rate panel): Meshcat's empty scene
    (background, grid) is grey, so these are the rendered objects."""
    image = np.asarray(image, dtype=np.int16)[top:]
    return int(((image.max(axis=2) - image.min(axis=2)) > min_saturation).sum())


def wait_for_render(browser: HeadlessChromium, timeout: float = 30.0, settle: float = 1.0) -> np.ndarray:
    """Screenshots the page until two in a row ``settle`` s apart agree (the meshes have
    loaded) and returns the last one; raises TimeoutError after ``timeout`` s."""
    import time

    deadline = time.monotonic() + timeout
    previous = None
    while time.monotonic() < deadline:
        time.sleep(settle)
        image = browser.screenshot()
        if previous is not None and coloured_pixels(image) > 0 and np.array_equal(image, previous):
            return image
        previous = image
    raise TimeoutError(f"the page did not settle within {timeout} s")


def screenshot_meshcat(
    url: str,
    png_path: str | Path | None = None,
    seek: float | None = None,
    width: int = 800,
    height: int = 600,
    timeout: float = 30.0,
) -> np.ndarray:
    """A screenshot of a Meshcat page (a live ``meshcat.web_url()`` or a StaticHtml file
    path/URL) once it has rendered; ``seek`` pauses a replay at that time (s) first.
    Writes a PNG to ``png_path`` if given and returns the RGB array."""
    from PIL import Image

    if "://" not in str(url):
        url = Path(url).resolve().as_uri()
    with HeadlessChromium(width, height) as browser:
        browser.goto(str(url))
        wait_for_render(browser, timeout=timeout)
        if seek is not None:
            seek_replay(browser, seek)
        image = wait_for_render(browser, timeout=timeout, settle=0.5)
    if png_path is not None:
        Path(png_path).parent.mkdir(parents=True, exist_ok=True)
        Image.fromarray(image).save(png_path)
    return image


def seek_replay(browser: HeadlessChromium, t: float) -> float:
    """Pauses the Meshcat replay loaded in ``browser`` at time ``t`` (s) and returns the
    animation's duration (s)."""
    return browser.evaluate(
        f"(() => {{ const a = viewer.animator; a.pause(); a.seek({float(t)}); a.viewer.set_dirty();"
        " return a.duration; })()"
    )


def meshcat_visibility(browser: HeadlessChromium, path: str):
    """In a Meshcat page: whether the object at ``path`` ("/a/b") and all its parents
    are visible (three.js ``visible``), or None if the page has no such path."""
    import json

    parts = [p for p in path.split("/") if p]
    return browser.evaluate(
        "(() => { let n = viewer.scene_tree, shown = n.object.visible;"
        f" for (const p of {json.dumps(parts)}) {{ if (!(p in n.children)) return null;"
        " n = n.children[p]; shown = shown && n.object.visible; } return shown; })()"
    )


def meshcat_children(browser: HeadlessChromium, path: str) -> list[str] | None:
    """In a Meshcat page: the names of the children of ``path``, or None if absent."""
    import json

    parts = [p for p in path.split("/") if p]
    return browser.evaluate(
        "(() => { let n = viewer.scene_tree;"
        f" for (const p of {json.dumps(parts)}) {{ if (!(p in n.children)) return null; n = n.children[p]; }}"
        " return Object.keys(n.children); })()"
    )


if __name__ == "__main__":
    import argparse

    parser = argparse.ArgumentParser(description="Screenshot a Meshcat page (e.g. the README's picture).")
    parser.add_argument("page", help="a Meshcat StaticHtml file or URL")
    parser.add_argument("png", help="the PNG to write")
    parser.add_argument("--seek", type=float, default=None, help="pause a replay at this time (s) first")
    parser.add_argument("--width", type=int, default=800)
    parser.add_argument("--height", type=int, default=600)
    args = parser.parse_args()
    screenshot_meshcat(args.page, args.png, seek=args.seek, width=args.width, height=args.height, timeout=60.0)
