"""The main job: a trained policy explores an object, recorded as a Meshcat replay."""

from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

from drake_tactile.config import EPISODE_STEPS, StationConfig
from drake_tactile.resources import general_encoder_dir

DEMO_POLICY = "sdp"
"""The policy the demo runs by default: the committed SDP, a name under ``models/policies``."""

DEMO_SPEED = 4.0
"""The replay starts at this multiple of real time (a 120 s episode in 30 s)."""


def _demo_camera(meshcat, config: StationConfig) -> None:
    """Frames the whole arm (base at the world origin) and the object, from the front right."""
    import numpy as np

    p_WO = np.asarray(config.object_position, float)
    target = 0.6 * p_WO + [0.0, 0.0, 0.26]
    direction = np.array([0.55, -1.0, 0.45])
    meshcat.SetCameraPose(target + 0.95 * direction / np.linalg.norm(direction), target)


def _hide_clutter(meshcat, station, object_name: str) -> None:
    """Hides what informs nobody: the parked objects (below the floor) and the world axes."""
    from drake_tactile.viz import hide_parked_objects

    hide_parked_objects(meshcat, station, object_name)
    meshcat.SetProperty("/Axes", "visible", False)
    for side in ("top_color", "bottom_color"):  # a plain background: the scene is what stands out
        meshcat.SetProperty("/Background", side, [0.93, 0.94, 0.96])


def demo_legend(object_name: str, shape_from: str = "z_completed") -> list[tuple[str, str]]:
    """The legend of the demo page: (CSS colour, what it shows) for every layer;
    ``shape_from``: the code the predicted shape is decoded from (``meshcat_layers.shape_code``)."""
    from drake_tactile.meshcat_layers import FINGER_COLOURS, SHAPE_COLOUR
    from drake_tactile.objects import OBJECT_COLORS, USER_OBJECT_COLOR
    from drake_tactile.replay_page import _rgb_css

    # The object's own colour in the station: a library object's, else the mesh slot's.
    rgba = [float(c) for c in OBJECT_COLORS.get(object_name, USER_OBJECT_COLOR).split()]
    shapes = {"z_completed": "completed shape", "z": "shape from the points touched"}
    if shape_from not in shapes:
        raise ValueError(f"shape_from {shape_from!r} must be one of {', '.join(shapes)}")
    return [
        ("rgb(200,200,205)", "UR5e arm and the tactile gripper (its two fingertip pads at the tips)"),
        (_rgb_css(rgba[:3]), f"the object explored: {object_name}"),
        (_rgb_css(FINGER_COLOURS["left"]), "contact points felt by the left fingertip pad (the blue pad)"),
        (_rgb_css(FINGER_COLOURS["right"]), "contact points felt by the right fingertip pad (the red pad)"),
        (_rgb_css(SHAPE_COLOUR), f"predicted shape: points of the encoder's {shapes[shape_from]} (translucent)"),
        ("rgb(230,25,25)", "voxel map: cells found occupied (p_c > 0.5, Eq. 5); hidden at first"),
        ("rgb(235,235,235)", "voxel map: uncertain cells (p_c near 0.5, touched and swept)"),
    ]


def trained_station(policy_dir: str | Path | None = None) -> StationConfig:
    """The station the policy in ``policy_dir`` (default the committed SDP) was trained in
    (``rl.evaluate.recorded_scenario``); the defaults when it has no policy.json (the demo
    then says what is missing)."""
    from drake_tactile.rl.evaluate import policy_directory, recorded_scenario
    from drake_tactile.rl.policy_io import load_policy

    try:
        policy_dir = policy_directory(policy_dir if policy_dir is not None else DEMO_POLICY)
    except FileNotFoundError:
        return StationConfig()
    return recorded_scenario(load_policy(policy_dir).config)[0]


def run_policy_demo(
    html_path: str | Path,
    object_name: str = "box",
    policy_dir: str | Path | None = None,
    steps: int = EPISODE_STEPS,
    base_config: StationConfig | None = None,
    progress: bool = True,
    seed: int | None = 0,
    encoder: str | Path | None = None,
) -> dict:
    """Runs ``steps`` action steps of the policy ``policy_dir`` (a policy directory or a
    name under ``models/policies``; default the committed SDP, ``sdp``) on ``object_name``
    in a plain Simulator (PolicySystem closing the loop, no gym), records the episode in
    Meshcat and writes the episode page (``drake_tactile.replay_page``: the slimmed
    replay, its legend, belief bars and plots) to ``html_path``, and the per-step
    series beside it (same name, ``.csv``). Returns a summary dict.

    ``seed``: the policy samples its actions from SAC's distribution with this seed, as
    ``evaluate --stochastic`` (Table III) does; None takes the mean action instead.
    ``base_config``: the station (default: the one the policy was trained in, as
    ``evaluate`` uses; the perception is always the policy's). ``encoder``: the weights
    of the belief and the predicted-shape layer for a policy without a shape input
    (default ``resources.general_encoder_dir()``, trained on the shape corpus); a policy
    with a shape input always uses its own."""
    import numpy as np
    from pydrake.systems.analysis import Simulator
    from tqdm import tqdm

    from drake_tactile.coverage import SurfaceCoverage
    from drake_tactile.exploration import load_shape_model, make_exploration
    from drake_tactile.meshcat_layers import shape_code
    from drake_tactile.objects import load_object_mesh
    from drake_tactile.replay_page import EpisodeLog, episode_page, slim_replay
    from drake_tactile.rl.evaluate import mesh_row, policy_directory, recorded_scenario
    from drake_tactile.rl.policy_io import load_policy
    from drake_tactile.viz import start_meshcat

    try:
        policy_dir = policy_directory(policy_dir if policy_dir is not None else DEMO_POLICY)
    except FileNotFoundError as e:
        raise FileNotFoundError(
            f"{e}; train one with `drake-tactile train-policy` or run `drake-tactile demo --scripted`"
        ) from None
    saved = load_policy(policy_dir)
    policy = saved if seed is None else saved.stochastic(int(seed))
    own = policy.config.get("encoder")
    if own and encoder is not None:
        raise ValueError(
            f"policy {str(policy_dir)!r} reads its own encoder ({own!r}), so encoder {str(encoder)!r} cannot "
            "replace it; an encoder is for a policy without a shape input (e.g. dr_gen_touch)"
        )
    # A robot-only policy still gets the belief and shape layers, from an encoder of any shape.
    encoder = (policy_dir / own if own else Path(encoder) if encoder is not None else general_encoder_dir()).resolve()
    shape_model = load_shape_model(encoder)
    trained_station, perception = recorded_scenario(saved.config)
    config = base_config or trained_station
    if object_name == "user":
        config = dataclasses.replace(config, objects=[], object="user")
    else:
        config = dataclasses.replace(config, objects=[object_name], object=object_name)
    config.validate()
    # A mesh file goes by evaluate's row name; "user" is only the station's slot for it.
    label = mesh_row(Path(config.user_mesh).stem) if object_name == "user" else object_name
    drake_log = logging.getLogger("drake")
    level = drake_log.level
    drake_log.setLevel(logging.WARNING)  # no "Meshcat listening..." line: the page is the output
    try:
        meshcat = start_meshcat()
    finally:
        drake_log.setLevel(level)
    # The contact points by finger, the voxel map and the predicted shape are Meshcat
    # layers that change over time in the replay too; the belief is drawn in the page.
    loop = make_exploration(
        policy.config["observation"],
        config,
        perception,
        shape_model=shape_model,
        policy=policy,
        meshcat=meshcat,
        layers=("contact_points", "voxels", "shape"),
        record=True,
    )
    diagram, exploration, layers = loop
    if "voxels" in layers:  # only the cells that inform: occupied or uncertain, small and light
        voxels = layers["voxels"]
        voxels.min_p, voxels.point_scale, voxels.free_scale, voxels.opacity = 0.35, 0.45, 0.3, 0.7
    if "shape" in layers:  # sparse and translucent, so the contact points show through
        layers["shape"].n_points, layers["shape"].point_size, layers["shape"].opacity = 192, 0.004, 0.45
    context = diagram.CreateDefaultContext()
    from drake_tactile.station import meshcat_visualizer, reset_episode, user_mesh

    reset_episode(diagram, context, object_name)
    simulator = Simulator(diagram, context)

    station = exploration.station()
    visualizer = meshcat_visualizer(station)
    _demo_camera(meshcat, config)
    visualizer.StartRecording(False)
    simulator.Initialize()
    mesh = user_mesh(config) if object_name == "user" else load_object_mesh(object_name)
    coverage = SurfaceCoverage(mesh, config.object_position)
    reward_context = exploration.reward.GetMyContextFromRoot(context)
    log = EpisodeLog(belief_names=list(exploration.reference_names) if exploration.shape_belief is not None else [])
    period = config.action_period
    for k in tqdm(
        range(steps),
        desc=f"{policy.config.get('name', 'policy')} exploring {label}",
        unit="step",
        disable=not progress,
        leave=False,
    ):
        simulator.AdvanceTo((k + 1) * period)
        belief = diagram.GetOutputPort("belief").Eval(context) if log.belief_names else None
        log.append(
            context.get_time(),
            diagram.GetOutputPort("contact_points").Eval(context)[0],
            coverage(exploration.reward.counted_points(reward_context)),
            diagram.GetOutputPort("cumulative_gain").Eval(context)[0],
            belief,
        )
    visualizer.StopRecording()
    visualizer.PublishRecording()
    _hide_clutter(meshcat, station, object_name)
    meshcat.SetProperty("/voxels", "visible", False)  # on in Open Controls > Scene
    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    csv_path = html_path.with_suffix(".csv")
    name = policy.config.get("name", policy_dir.name)
    summary = {
        "policy": name,
        "object": label,
        "steps": steps,
        "actions": "mean" if seed is None else f"sampled (seed {seed})",
        "encoder": str(encoder),
        "information_gain": float(diagram.GetOutputPort("cumulative_gain").Eval(context)[0]),
        "explored_cells": int(diagram.GetOutputPort("explored_cells").Eval(context)[0]),
        "contact_points": int(diagram.GetOutputPort("contact_points").Eval(context)[0]),
        "coverage": log.coverage[-1] if log.coverage else 0.0,
    }
    if log.belief_names:
        summary["belief"] = dict(zip(log.belief_names, np.round(log.belief[-1], 3).tolist()))
    shown = {
        "policy": name,
        "object": label,
        "steps": steps,
        "information gain (nats)": f"{summary['information_gain']:.0f}",
        "contact points": summary["contact_points"],
        "surface coverage": f"{100 * summary['coverage']:.1f} %",
    }
    page = episode_page(
        slim_replay(meshcat.StaticHtml()),
        log,
        f"{name} policy exploring the {label}",
        demo_legend(label, shape_code(shape_model)),
        shown,
        speed=DEMO_SPEED,
    )
    html_path.write_text(page)
    log.write_csv(csv_path)
    summary["html"] = str(html_path)
    summary["csv"] = str(csv_path)
    summary["html_mb"] = html_path.stat().st_size / 1e6
    return summary


def format_summary(summary: dict) -> str:
    """The demo's summary as a short table with rounded numbers and the output paths."""
    rows = [
        ("policy", f"{summary['policy']} ({summary['actions']} actions)"),
        ("object", summary["object"]),
        ("steps", summary["steps"]),
        ("information gain", f"{summary['information_gain']:.0f} nats"),
        ("contact points", summary["contact_points"]),
        ("explored cells", summary["explored_cells"]),
        ("surface coverage", f"{100 * summary['coverage']:.1f} %"),
    ]
    if "belief" in summary:
        top = sorted(summary["belief"].items(), key=lambda kv: -kv[1])[:3]
        rows.append(("belief", ", ".join(f"{n} {p:.2f}" for n, p in top)))
    rows.append(("encoder", summary["encoder"]))
    rows += [
        ("episode page", f"{summary['html']} ({summary['html_mb']:.1f} MB; open it in a browser)"),
        ("per-step series", summary["csv"]),
    ]
    width = max(len(k) for k, _ in rows)
    return "\n".join(f"{k:<{width}}  {v}" for k, v in rows)
