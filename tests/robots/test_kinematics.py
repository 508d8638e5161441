"""Physics invariants of the holonomic and bicycle models: limits held, no slip beyond the model's,
worlds in lockstep as alone, and the ideal bicycle's turns (walls and contacts: tests/robots/test_physics.py,
for every pymunk model)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sim2d import check_model, load_world, simulate
from sim2d.robots import MODELS, Bicycle, Holonomic, IdealBicycle
from sim2d.robots.limits import speed_cap
from sim2d.sim.space import build_space
from sim2d.types import Command, RobotSpec, wrap
from sim2d.world.geometry import Walls

DT = 1.0 / 60.0
SPEC = RobotSpec(v_max=0.8, w_max=1.5)
R_MIN = 0.6
NO_WALLS = Walls(np.empty((0, 2, 2)), (), ())
commands = st.lists(st.tuples(st.floats(-3, 3), st.floats(-10, 10), st.booleans()), min_size=1, max_size=4)


def spread_out(n: int) -> np.ndarray:
    return np.column_stack([10.0 * np.arange(n), np.zeros(n), np.linspace(0, 3, n)])


def _command(cmds) -> Command:
    speed, angle = np.array([c[0] for c in cmds]), np.array([c[1] for c in cmds])
    return Command(speed, heading=angle) if cmds[0][2] else Command(speed, turn_rate=angle)


@settings(max_examples=25, deadline=None)
@given(commands)
def test_a_bicycle_turns_no_tighter_than_its_radius_and_does_not_slip(cmds):
    n = len(cmds)
    model = Bicycle(SPEC, spread_out(n), build_space(NO_WALLS), min_turn_radius=R_MIN)
    model.set_command(_command(cmds), np.ones(n, dtype=bool))
    for _ in range(90):
        before = model.state()
        model.step_physics(DT)
        after = model.state()
        speed = np.hypot(*np.array([b.velocity for b in model.spaces[0].bodies]).T)
        assert (speed <= speed_cap(SPEC) * (1 + 1e-9)).all()
        limit = np.minimum(speed / R_MIN, SPEC.w_max)  # the body speed is the set |v|
        assert (np.abs(after.turn_rate) <= limit * (1 + 1e-9) + 1e-12).all()
        step = after.position - before.position
        length = np.hypot(step[:, 0], step[:, 1])
        mid = before.heading + 0.5 * wrap(after.heading - before.heading)
        normal = np.abs(-step[:, 0] * np.sin(mid) + step[:, 1] * np.cos(mid))
        assert (normal[length > 1e-9] <= 0.01 * length[length > 1e-9]).all()


@settings(max_examples=25, deadline=None)
@given(commands)
def test_a_holonomic_robot_keeps_its_speed_and_acceleration_limits(cmds):
    n = len(cmds)
    model = Holonomic(SPEC, spread_out(n), build_space(NO_WALLS))
    model.set_command(_command(cmds), np.ones(n, dtype=bool))
    last = np.zeros((n, 2))
    for _ in range(90):
        model.step_physics(DT)
        velocity = np.array([b.velocity for b in model.spaces[0].bodies])
        assert (np.hypot(*velocity.T) <= speed_cap(SPEC) * (1 + 1e-9)).all()
        assert (np.hypot(*(velocity - last).T) <= SPEC.accel_max * DT * (1 + 1e-9)).all()
        last = velocity


def test_a_holonomic_robot_drives_sideways_without_turning_first():
    model = Holonomic(SPEC, np.array([[0.0, 0.0, 0.0]]), build_space(NO_WALLS))
    model.advance(Command(np.array([0.5]), heading=np.array([np.pi / 2])), np.array([True]), 1.0, 60)
    x, y = model.state().position[0]
    ramp = 0.5 ** 2 / (2 * SPEC.accel_max)  # the distance lost speeding up, to half a step of travel
    assert abs(x) < 1e-9 and y == pytest.approx(0.5 - ramp, abs=0.5 * DT * 0.5)


def test_the_ideal_bicycle_turns_round_on_an_arc_no_tighter_than_its_radius():
    model = IdealBicycle(SPEC, np.array([[0.0, 0.0, 0.0]]), min_turn_radius=R_MIN)
    path = [model.state().position[0]]
    for _ in range(40):
        model.advance(Command(np.array([0.4]), heading=np.array([np.pi])), np.array([True]), 0.25, 1)
        path.append(model.state().position[0])
    path = np.array(path)
    assert wrap(model.state().heading[0] - np.pi) == pytest.approx(0.0, abs=1e-12)
    turn = np.abs(np.diff(np.unwrap(np.arctan2(*np.diff(path, axis=0)[:, ::-1].T))))
    assert (turn <= 0.25 * 0.4 / R_MIN + 1e-12).all()
    assert path[:, 1].max() >= 2 * R_MIN * 0.95  # the U-turn's width: 2 R_min


@pytest.mark.parametrize("model", ["holonomic", "bicycle", "ideal_bicycle"])
def test_the_models_run_in_lockstep_as_alone(model):
    assert "lockstep" in check_model(MODELS.get(model), load_world("formation_wedge"))


@pytest.mark.parametrize("model", ["holonomic", "bicycle", "ideal_bicycle"])
def test_the_wedge_forms_on_every_new_model(model):
    result = simulate(load_world("formation_wedge", [f"robots.model={model}"]))
    assert result.metrics["periods_to_form"] is not None
