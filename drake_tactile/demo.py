"""The main job: a trained policy explores an object, recorded as a Meshcat replay."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from drake_tactile.config import StationConfig

DEFAULT_POLICY = Path(__file__).resolve().parent.parent / "models" / "policies" / "sdp"


def run_policy_demo(
    html_path: str | Path,
    object_name: str = "box",
    policy_dir: str | Path = DEFAULT_POLICY,
    steps: int = 120,
    base_config: StationConfig | None = None,
    progress: bool = True,
    seed: int | None = 0,
) -> dict:
    """Runs ``steps`` action steps of the policy in ``policy_dir`` on ``object_name``
    in a plain Simulator (PolicySystem closing the loop, no gym), records the episode in
    Meshcat and writes a standalone HTML replay. Returns a summary dict.

    ``seed``: the policy samples its actions from SAC's distribution with this seed, as
    ``evaluate --stochastic`` (Table III) does; None takes the mean action instead."""
    import numpy as np
    from pydrake.systems.analysis import Simulator
    from tqdm import tqdm

    from drake_tactile.exploration import DEFAULT_ENCODER, reset_closed_loop
    from drake_tactile.rl.policy_io import load_policy
    from drake_tactile.viz import build_layered_closed_loop, frame_station, start_meshcat

    policy_dir = Path(policy_dir)
    saved = load_policy(policy_dir)
    policy = saved if seed is None else saved.stochastic(int(seed))
    # A robot-only policy still gets the belief and shape layers from the station encoder.
    encoder = policy_dir / policy.config["encoder"] if policy.config.get("encoder") else DEFAULT_ENCODER
    config = base_config or StationConfig()
    if object_name == "user":
        config = dataclasses.replace(config, objects=[], object="user")
    else:
        config = dataclasses.replace(config, objects=[object_name], object=object_name)
    config.validate()
    meshcat = start_meshcat()
    # The contact points by finger, the voxel map, the predicted shape and the belief
    # are drawn as Meshcat layers that change over time in the replay too.
    diagram, exploration, _ = build_layered_closed_loop(policy, policy.config["observation"], config,
                                                        shape_model=encoder, meshcat=meshcat, record=True)  # fmt: skip
    context = diagram.CreateDefaultContext()
    reset_closed_loop(diagram, exploration, context, object_name)
    simulator = Simulator(diagram, context)
    visualizer = exploration.station().visualizer
    frame_station(meshcat, config, distance=0.6)
    visualizer.StartRecording(False)
    simulator.Initialize()
    period = config.action_period
    for k in tqdm(range(steps), desc=f"{policy.config.get('name', 'policy')} exploring {object_name}", unit="step",
                  disable=not progress):  # fmt: skip
        simulator.AdvanceTo((k + 1) * period)
    visualizer.StopRecording()
    visualizer.PublishRecording()
    html_path = Path(html_path)
    html_path.parent.mkdir(parents=True, exist_ok=True)
    html_path.write_text(meshcat.StaticHtml())
    summary = {
        "html": str(html_path),
        "policy": policy.config.get("name", policy_dir.name),
        "object": object_name,
        "information_gain": float(diagram.GetOutputPort("cumulative_gain").Eval(context)[0]),
        "explored_cells": int(diagram.GetOutputPort("explored_cells").Eval(context)[0]),
        "contact_points": int(diagram.GetOutputPort("contact_points").Eval(context)[0]),
        "actions": "mean" if seed is None else f"sampled (seed {seed})",
    }
    if exploration.shape_belief is not None:
        belief = np.asarray(diagram.GetOutputPort("belief").Eval(context))
        summary["belief"] = dict(zip(exploration.reference_names, np.round(belief, 3).tolist()))
    return summary
