"""The ``drake-tactile`` command."""

from __future__ import annotations

import argparse
import sys
import time

from drake_tactile.config import ConfigError, StationConfig, load_config


def _station_config(args) -> StationConfig:
    from drake_tactile.viz import station_config_for

    base = load_config(args.config) if args.config else None
    return station_config_for(args.object, base, size=args.size, scale=args.scale)


def _add_station_args(p: argparse.ArgumentParser, default_object: str = "box") -> None:
    p.add_argument("--object", default=default_object,
                   help="library object (box, ball, cylinder, bell, cone, screw, tetrahedron, diamond) "
                        "or a mesh path (OBJ, STL, PLY, OFF)")  # fmt: skip
    p.add_argument("--size", type=float, default=None, help="largest extent (m) for a user mesh (default 0.12)")
    p.add_argument("--scale", type=float, default=None, help="uniform scale for a user mesh")
    p.add_argument("--config", default=None, help="StationConfig YAML file")


def cmd_view(args) -> int:
    """Shows the station in Meshcat, or writes a standalone HTML replay and exits."""
    from drake_tactile.station import TactileStation
    from drake_tactile.viz import record_scripted_exploration, start_meshcat

    config = _station_config(args)
    if args.html:
        path = record_scripted_exploration(config, args.html, n=2)
        print(f"wrote {path}")
        return 0
    meshcat = start_meshcat(args.port)
    station = TactileStation(config, meshcat)
    context = station.CreateDefaultContext()
    station.reset(context, config.object)
    station.ForcedPublish(context)
    print(f"Meshcat: {meshcat.web_url()}", flush=True)
    if args.duration is None:
        print("Press Ctrl+C to stop.", flush=True)
    try:
        end = float("inf") if args.duration is None else time.monotonic() + args.duration
        while time.monotonic() < end:
            time.sleep(0.1)
    except KeyboardInterrupt:
        pass
    return 0


def cmd_demo(args) -> int:
    """Runs a scripted exploration and writes a Meshcat HTML replay."""
    from drake_tactile.viz import record_scripted_exploration

    config = _station_config(args)
    path = record_scripted_exploration(config, args.html, n=args.grid)
    print(f"wrote {path} (open it in a browser)")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="drake-tactile", description="Active tactile exploration in Drake.")
    sub = parser.add_subparsers(dest="command", required=True)

    view = sub.add_parser("view", help="show the station with an object in Meshcat")
    _add_station_args(view)
    view.add_argument("--html", default=None, help="write a standalone HTML replay of a short scripted motion")
    view.add_argument("--port", type=int, default=None, help="Meshcat port (default: Drake picks 7000+)")
    view.add_argument("--duration", type=float, default=None, help="seconds to serve (default: until Ctrl+C)")
    view.set_defaults(func=cmd_view)

    demo = sub.add_parser("demo", help="explore an object and write a Meshcat HTML replay")
    _add_station_args(demo)
    demo.add_argument("--html", default="out/demo.html", help="output HTML file")
    demo.add_argument("--grid", type=int, default=3, help="touches per side of the scripted poke grid")
    demo.set_defaults(func=cmd_demo)

    from drake_tactile.shape import commands as shape_commands

    shape_commands.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ConfigError, ValueError, FileNotFoundError) as e:
        print(f"drake-tactile {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
