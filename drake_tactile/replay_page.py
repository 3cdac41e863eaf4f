"""The episode page: a Meshcat replay made small, with a legend, live belief bars and
the episode's plots beside it, in one standalone HTML file.

``Meshcat.StaticHtml()`` embeds every Meshcat command as a base64 msgpack message. For a
120 s episode most of its bytes are the UR5e's OBJ meshes (with normals, about 13 MB)
and the animation, recorded at 64 frames per second for every body (about 11 MB).
``slim_replay`` rewrites those messages: meshes without their normals (three.js
computes them) and with coordinates to 0.1 mm; animation tracks thinned to ``fps`` key
frames per second (three.js interpolates between them) in single precision, and the
tracks of bodies that never move cut to their first and last key.

``episode_page`` wraps the slimmed replay: the Meshcat view on the left; on the right a
time slider with speed buttons (the replay starts at ``speed``, 4x), the legend of every
layer and colour, the belief bars with each object's name and probability at the
replay's time, and the plots of ``EpisodeLog`` with a cursor at that time.
"""

from __future__ import annotations

import base64
import html as html_lib
import io
import json
import re
from dataclasses import dataclass, field

import numpy as np

_COMMAND = re.compile(r'fetch\("data:application/octet-binary;base64,([A-Za-z0-9+/=]*)"\)')

LEGEND_ID = "drake-tactile-legend"
"""The HTML id of the legend element (the browser tests look for it)."""


@dataclass
class EpisodeLog:
    """What the demo records after each action step (one row per step)."""

    time: list[float] = field(default_factory=list)
    contact_points: list[int] = field(default_factory=list)
    coverage: list[float] = field(default_factory=list)
    information_gain: list[float] = field(default_factory=list)
    """Cumulative (the episode's sum of voxel-entropy decrease, nats)."""
    belief: list[list[float]] = field(default_factory=list)
    belief_names: list[str] = field(default_factory=list)

    def append(self, t: float, contact_points: int, coverage: float, gain: float, belief=None) -> None:
        """Adds the readings at time ``t`` (s); ``belief`` only where ``belief_names`` is set."""
        self.time.append(float(t))
        self.contact_points.append(int(contact_points))
        self.coverage.append(float(coverage))
        self.information_gain.append(float(gain))
        if belief is not None:
            self.belief.append([float(b) for b in belief])

    def write_csv(self, path) -> None:
        """One row per step: time, contact points, coverage, cumulative gain, beliefs."""
        import csv

        with open(path, "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(
                ["time_s", "contact_points", "coverage", "information_gain"]
                + [f"belief_{n}" for n in self.belief_names]
            )
            for k, t in enumerate(self.time):
                beliefs = [f"{b:.4f}" for b in self.belief[k]] if self.belief else []
                writer.writerow(
                    [
                        f"{t:g}",
                        self.contact_points[k],
                        f"{self.coverage[k]:.4f}",
                        f"{self.information_gain[k]:.1f}",
                        *beliefs,
                    ]
                )


# ---- slimming the replay's commands ---------------------------------------------------------------


def _slim_obj(text: str, decimals: int = 4) -> str:
    """An OBJ without its vertex normals and with vertices rounded to ``decimals``."""
    out = []
    for line in text.splitlines():
        if line.startswith("vn "):
            continue
        if line.startswith("v "):
            xyz = line.split()[1:4]
            out.append("v " + " ".join(f"{float(c):.{decimals}f}".rstrip("0").rstrip(".") for c in xyz))
        elif line.startswith("f "):
            out.append("f " + " ".join(v.split("/")[0] for v in line.split()[1:]))
        elif line.startswith("s "):
            continue
        else:
            out.append(line)
    return "\n".join(out) + "\n"


def _thin_track(keys: list, step: int) -> list:
    if len(keys) <= 2:
        return keys
    values = [k["value"] for k in keys]
    if all(v == values[0] for v in values):
        return [keys[0], keys[-1]]
    thinned = keys[::step]
    if thinned[-1] is not keys[-1]:
        thinned.append(keys[-1])
    return thinned


def _slim_message(message: dict, fps: float) -> tuple[dict, bool]:
    """The message slimmed, and whether to pack it in single precision."""
    kind = message.get("type")
    if kind == "set_object":
        obj = message.get("object", {}).get("object", {})
        if obj.get("type") == "_meshfile_object" and obj.get("format") == "obj" and isinstance(obj.get("data"), str):
            obj["data"] = _slim_obj(obj["data"])
        return message, False
    if kind == "set_animation":
        for animation in message.get("animations", []):
            clip = animation["clip"]
            step = max(1, round(float(clip.get("fps", fps)) / fps))
            for track in clip["tracks"]:
                track["keys"] = _thin_track(track["keys"], step)
        return message, True
    return message, False


def slim_replay(html: str, fps: float = 16.0) -> str:
    """``html`` (a ``Meshcat.StaticHtml()`` page) with its meshes and animation slimmed
    (see the module docstring); ``fps``: animation key frames kept per second."""
    import msgpack

    if not fps > 0:
        raise ValueError(f"fps {fps!r} must be > 0")

    def rewrite(match: re.Match) -> str:
        message = msgpack.unpackb(base64.b64decode(match.group(1)), raw=False, strict_map_key=False)
        message, single = _slim_message(message, fps)
        packed = msgpack.packb(message, use_bin_type=True, use_single_float=single)
        return f'fetch("data:application/octet-binary;base64,{base64.b64encode(packed).decode()}")'

    return _COMMAND.sub(rewrite, html)


def replay_breakdown(html: str) -> dict[str, int]:
    """Bytes of a StaticHtml page by what they carry: "meshes", "animation", each
    top-level Meshcat path's other objects, and "page" (the viewer's script and the rest)."""
    import msgpack

    sizes: dict[str, int] = {}
    total = 0
    for match in _COMMAND.finditer(html):
        n = len(match.group(0))
        total += n
        message = msgpack.unpackb(base64.b64decode(match.group(1)), raw=False, strict_map_key=False)
        kind = message.get("type")
        if kind == "set_animation":
            key = "animation"
        elif kind == "set_object" and message.get("path", "").startswith("/drake"):
            key = "meshes"
        else:
            key = "/" + message.get("path", "/").strip("/").split("/")[0]
        sizes[key] = sizes.get(key, 0) + n
    sizes["page"] = len(html) - total
    return dict(sorted(sizes.items(), key=lambda kv: -kv[1]))


# ---- the page around it ---------------------------------------------------------------------------


def _rgb_css(rgb) -> str:
    r, g, b = (int(round(255 * float(c))) for c in rgb[:3])
    return f"rgb({r},{g},{b})"


def episode_plots_png(log: EpisodeLog, dpi: int = 80) -> tuple[str, list[tuple[float, float, float, float]]]:
    """The episode's plots as one PNG (base64) of four panels (belief over time as the
    paper's Fig. 11, contact points, surface coverage, cumulative information gain),
    and each panel's axes box in figure fractions (x0, y0, x1, y1; y from the top)."""
    from drake_tactile.figures import save_figure, subplots
    from drake_tactile.meshcat_layers import _palette

    t = np.asarray(log.time)
    fig, axes = subplots(2, 2, figsize=(6.4, 4.6), dpi=dpi, sharex=True)
    ax = axes[0, 0]
    if log.belief:
        b = np.asarray(log.belief)
        for i, name in enumerate(log.belief_names):
            ax.plot(t, b[:, i], color=_palette(i), label=name, lw=1.6)
        ax.set_ylim(-0.02, 1.02)
        ax.legend(fontsize=7, loc="center right", frameon=False)
    ax.set_title("belief over the objects", fontsize=9)
    panels = (
        (axes[0, 1], log.contact_points, "contact points", "tab:gray"),
        (axes[1, 0], 100 * np.asarray(log.coverage), "surface coverage (%)", "tab:green"),
        (axes[1, 1], log.information_gain, "cumulative information gain (nats)", "tab:blue"),
    )
    for a, y, title, colour in panels:
        a.plot(t, y, color=colour, lw=1.6)
        a.set_title(title, fontsize=9)
    for a in axes.flat:
        a.tick_params(labelsize=7)
        a.grid(alpha=0.3)
        a.set_xlim(0, max(float(t[-1]) if len(t) else 1.0, 1e-6))
    for a in axes[1]:
        a.set_xlabel("time (s)", fontsize=8)
    fig.tight_layout(pad=0.6)
    boxes = []
    for a in axes.flat:
        p = a.get_position()
        boxes.append((p.x0, 1 - p.y1, p.x1, 1 - p.y0))
    buffer = io.BytesIO()
    save_figure(fig, buffer, dpi=dpi, tight_layout=False, format="png")
    return base64.b64encode(buffer.getvalue()).decode(), boxes


_CSS = """
body { margin: 0; font-family: system-ui, sans-serif; font-size: 13px; color: #222; }
#dt-main { display: flex; width: 100vw; height: 100vh; }
#dt-view { position: relative; flex: 1 1 auto; min-width: 0; height: 100vh; }
#dt-view #meshcat-pane { width: 100%; height: 100%; }
#dt-panel { flex: 0 0 430px; height: 100vh; overflow-y: auto; padding: 8px 12px; box-sizing: border-box;
  background: #fafafa; border-left: 1px solid #ccc; }
#dt-panel h1 { font-size: 15px; margin: 2px 0 6px; }
#dt-panel h2 { font-size: 12px; margin: 8px 0 3px; text-transform: uppercase; color: #555; }
.dt-row { display: flex; align-items: center; gap: 6px; margin: 2px 0; }
.dt-swatch { width: 12px; height: 12px; border-radius: 6px; border: 1px solid #555; flex: 0 0 12px; }
.dt-bar { height: 10px; background: #ddd; flex: 1 1 auto; position: relative; }
.dt-bar div { height: 100%; }
.dt-name { width: 64px; } .dt-p { width: 40px; text-align: right; font-variant-numeric: tabular-nums; }
#dt-plots { position: relative; width: 100%; }
#dt-plots img { width: 100%; display: block; }
.dt-cursor { position: absolute; width: 1px; background: #d00; }
#dt-time { width: 100%; }
button.dt-speed { font-size: 11px; padding: 1px 6px; }
button.dt-speed.on { background: #333; color: #fff; }
.dt-small { color: #666; font-size: 11px; }
"""

_JS = """
(function () {
  const data = __DATA__;
  const slider = document.getElementById("dt-time"), label = document.getElementById("dt-time-label");
  let configured = false, dragging = false;
  function animator() { return (typeof viewer !== "undefined") ? viewer.animator : null; }
  function setSpeed(s) {
    const a = animator(); if (a && a.mixer) a.mixer.timeScale = s;
    document.querySelectorAll("button.dt-speed").forEach(b => b.classList.toggle("on", +b.dataset.speed === s));
  }
  document.querySelectorAll("button.dt-speed").forEach(b => b.onclick = () => setSpeed(+b.dataset.speed));
  document.getElementById("dt-play").onclick = () => { const a = animator(); if (a) (a.playing ? a.pause() : a.play()); };
  slider.oninput = () => { const a = animator(); if (a) { dragging = true; a.pause(); a.seek(+slider.value);
    a.display_progress(+slider.value); update(+slider.value); } };
  slider.onchange = () => { dragging = false; };
  function stepAt(t) {
    let k = 0; while (k + 1 < data.time.length && data.time[k + 1] <= t + 1e-9) k++;
    return (data.time.length && t + 1e-9 >= data.time[0]) ? k : -1;
  }
  function update(t) {
    const k = stepAt(t);
    label.textContent = "t = " + t.toFixed(1) + " s" + (k >= 0 ? "  (step " + (k + 1) + " of " + data.time.length
      + ", " + data.contacts[k] + " contact points, coverage " + (100 * data.coverage[k]).toFixed(1) + " %)" : "");
    data.names.forEach((n, i) => {
      const p = (k >= 0 && data.belief.length) ? data.belief[k][i] : (data.names.length ? 1 / data.names.length : 0);
      document.getElementById("dt-bar-" + i).style.width = (100 * p).toFixed(1) + "%";
      document.getElementById("dt-p-" + i).textContent = p.toFixed(2);
    });
    const T = Math.max(data.duration, 1e-9);
    document.querySelectorAll(".dt-cursor").forEach(c => {
      const x0 = +c.dataset.x0, x1 = +c.dataset.x1;
      c.style.left = (100 * (x0 + (x1 - x0) * Math.min(t, T) / T)).toFixed(2) + "%";
    });
  }
  setInterval(() => {
    const a = animator(); if (!a) return;
    if (!configured && a.duration > 0) {
      configured = true; slider.max = a.duration; setSpeed(data.speed);
      if (viewer.gui && viewer.gui.close) viewer.gui.close();
    }
    if (!dragging) slider.value = a.time;
    update(a.time);
  }, 100);
  update(0);
})();
"""


def episode_page(
    replay_html: str,
    log: EpisodeLog,
    title: str,
    legend: list[tuple[str, str]],
    summary: dict | None = None,
    speed: float = 4.0,
) -> str:
    """The replay page ``replay_html`` (a StaticHtml page) with the side panel: title,
    time slider and speed buttons (starting at ``speed``), ``legend`` (pairs of a CSS
    colour and what it means), belief bars synced to the replay's time, and the plots
    of ``log`` with a cursor at that time. ``summary``: name -> value rows shown too."""
    if "<body>" not in replay_html or '<div id="meshcat-pane">' not in replay_html:
        raise ValueError("replay_html is not a Meshcat StaticHtml page (no <body> or meshcat-pane)")
    png, boxes = episode_plots_png(log) if log.time else ("", [])
    esc = html_lib.escape
    rows = "".join(
        f'<div class="dt-row"><span class="dt-swatch" style="background:{c}"></span>{esc(text)}</div>'
        for c, text in legend
    )
    from drake_tactile.meshcat_layers import _palette

    bars = "".join(
        f'<div class="dt-row"><span class="dt-name">{esc(n)}</span><span class="dt-bar">'
        f'<div id="dt-bar-{i}" style="width:0;background:{_rgb_css(_palette(i))}"></div></span>'
        f'<span class="dt-p" id="dt-p-{i}"></span></div>'
        for i, n in enumerate(log.belief_names)
    )
    cursors = "".join(
        f'<div class="dt-cursor" data-x0="{x0:.4f}" data-x1="{x1:.4f}" '
        f'style="top:{100 * y0:.2f}%;height:{100 * (y1 - y0):.2f}%"></div>'
        for x0, y0, x1, y1 in boxes
    )
    plots = (
        f'<div id="dt-plots"><img alt="episode plots" src="data:image/png;base64,{png}">{cursors}</div>' if png else ""
    )
    table = ""
    if summary:
        table = (
            "<table class='dt-small'>"
            + "".join(f"<tr><td>{esc(str(k))}</td><td>{esc(str(v))}</td></tr>" for k, v in summary.items())
            + "</table>"
        )
    speeds = "".join(f'<button class="dt-speed" data-speed="{s:g}">{s:g}x</button>' for s in (1, 4, 16))
    panel = f"""<div id="dt-panel">
<h1>{esc(title)}</h1>
<div class="dt-row"><button id="dt-play">play / pause</button>{speeds}</div>
<input id="dt-time" type="range" min="0" max="1" step="0.05" value="0">
<div id="dt-time-label" class="dt-small"></div>
<div id="{LEGEND_ID}"><h2>Legend</h2>{rows}
<div class="dt-small">Show or hide each layer in Meshcat's Open Controls &#9656; Scene.</div></div>
<h2>Belief (at the replay's time)</h2>{bars or '<div class="dt-small">no shape belief in this episode</div>'}
<h2>Episode</h2>{plots}{table}
</div>"""
    data = {
        "time": log.time,
        "contacts": log.contact_points,
        "coverage": log.coverage,
        "belief": log.belief,
        "names": log.belief_names,
        "speed": float(speed),
        "duration": log.time[-1] if log.time else 0.0,
    }
    page = replay_html.replace("<body>", f'<body>\n<style>{_CSS}</style>\n<div id="dt-main"><div id="dt-view">', 1)
    # The view's container closes after the meshcat pane (whose size our CSS sets, a more
    # specific rule than StaticHtml's); the panel follows it.
    page = re.sub(
        r'(<div id="meshcat-pane">\s*</div>)', lambda m: m.group(1) + "</div>" + panel + "</div>", page, count=1
    )
    script = "<script>" + _JS.replace("__DATA__", json.dumps(data)) + "</script>"
    return page.replace("</body>", script + "\n</body>", 1)


def main(argv=None) -> int:
    """``python -m drake_tactile.replay_page PAGE.html``: what the page's bytes carry."""
    import argparse
    from pathlib import Path

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("html", help="a Meshcat StaticHtml page or a demo episode page")
    args = parser.parse_args(argv)
    path = Path(args.html)
    if not path.is_file():
        parser.error(f"no file {str(path)!r}")
    sizes = replay_breakdown(path.read_text())
    print(f"{path}: {path.stat().st_size / 1e6:.1f} MB")
    for key, n in sizes.items():
        if n >= 10_000:
            print(f"  {key:<20} {n / 1e6:6.2f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
