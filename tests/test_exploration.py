"""The one exploration builder (``make_exploration``) and the one reset (``reset_episode``)."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from drake_tactile.config import StationConfig
from drake_tactile.exploration import (
    LAYERS,
    make_exploration,
    observation_variant,
    reference_names,
    shape_belief,
)
from drake_tactile.rl.env import TactileExploreEnv
from drake_tactile.station import current_object, make_station, reset_episode


def output_names(system) -> list[str]:
    return [system.get_output_port(i).get_name() for i in range(system.num_output_ports())]


def test_open_loop_exports_the_exploration_diagrams_ports_and_resets_to_time_zero():
    loop = make_exploration("robot")
    diagram, exploration, layers = loop
    assert layers == {}
    env = TactileExploreEnv(["box"], "robot", episode_steps=1, with_belief=False)
    assert output_names(diagram) == output_names(env.exploration)
    assert diagram.HasInputPort("action") and exploration.shape_belief is None
    context = diagram.CreateDefaultContext()
    reset_episode(diagram, context, "ball", seed=3)
    diagram.GetInputPort("action").FixValue(context, np.r_[np.zeros(6), 1.0])
    simulator = Simulator(diagram, context)
    simulator.Initialize()
    simulator.AdvanceTo(0.5)
    reset_episode(diagram, context, "box", seed=3)
    assert context.get_time() == 0.0
    assert current_object(exploration.station(), context) == "box"
    assert diagram.GetOutputPort("num_points").Eval(context)[0] == 0


def test_the_diagrams_systems_are_found_by_name():
    """What the diagram holds is read from it: the belief, its objects, the observation."""
    bare = make_exploration("robot").diagram
    assert shape_belief(bare) is None and reference_names(bare) == [] and observation_variant(bare) == "robot"
    with_belief = make_exploration("robot", shape_model="default").diagram
    assert shape_belief(with_belief) is with_belief.GetSubsystemByName("shape_belief")
    assert reference_names(with_belief) == shape_belief(with_belief).reference_names != []
    assert observation_variant(with_belief) == "robot"
    assert with_belief.GetOutputPort("belief").size() == len(reference_names(with_belief))
    assert with_belief.GetSubsystemByName("reward").GetOutputPort("reward").size() == 1


def test_closed_loop_has_no_action_input():
    loop = make_exploration("robot", policy=lambda obs: np.zeros(7))
    assert loop.diagram.num_input_ports() == 0
    assert loop.diagram.GetSubsystemByName("policy") is not None


def test_bad_layers_and_layers_without_meshcat_are_named():
    with pytest.raises(ValueError, match="'colour'.*contact_points"):
        make_exploration("robot", layers=["colour"])
    with pytest.raises(ValueError, match="meshcat"):
        make_exploration("robot", layers="all")
    assert "belief" in LAYERS


def test_station_reset_is_reset_episode_and_a_seed_needs_the_sensor():
    station = make_station(StationConfig())
    context = station.CreateDefaultContext()
    context.SetTime(2.0)
    reset_episode(station, context, "cone")
    assert context.get_time() == 0.0 and current_object(station, context) == "cone"
    with pytest.raises(ValueError, match="seed = 1 needs the tactile sensor"):
        reset_episode(station, context, "box", seed=1)


def test_the_station_operations_take_every_diagram_that_holds_the_station():
    """The station's functions find the station (itself or subsystem "station") and its
    plant, commander and sensor by name, so one call serves the station, the perception
    station and the exploration diagram alike."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource

    from drake_tactile.perception import make_perception_station
    from drake_tactile.station import GRIPPER_MODEL, arm_positions, set_arm_positions, station_of

    config = StationConfig()
    q = np.asarray(config.q_start) + [0.1, -0.1, 0.1, 0.0, 0.0, 0.05]
    for diagram in (make_station(config), make_perception_station(config), make_exploration("robot").diagram):
        context = diagram.CreateDefaultContext()
        reset_episode(diagram, context, "cone")
        assert current_object(diagram, context) == "cone"
        set_arm_positions(diagram, context, q, gripper_open=True)
        np.testing.assert_array_equal(arm_positions(diagram, context), q)
        np.testing.assert_array_equal(diagram.GetOutputPort("joint_targets").Eval(context), np.r_[q, 1.0])
        plant = station_of(diagram).GetSubsystemByName("plant")
        fingers = plant.GetPositions(plant.GetMyContextFromRoot(context), plant.GetModelInstanceByName(GRIPPER_MODEL))
        np.testing.assert_array_equal(fingers, [config.gripper_open_width] * 2)
    builder = DiagramBuilder()
    builder.AddSystem(ConstantVectorSource([0.0]))
    no_station = builder.Build()
    with pytest.raises(ValueError, match="holds no station"):
        current_object(no_station, no_station.CreateDefaultContext())
    slot_first = make_station(StationConfig(objects=["box"], mesh_slot=True, object="mesh"))
    with pytest.raises(ValueError, match="the configured object is the mesh slot"):
        reset_episode(slot_first, slot_first.CreateDefaultContext())
