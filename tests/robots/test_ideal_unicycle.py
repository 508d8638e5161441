"""The ideal unicycle's compiled period against its numpy arithmetic, bit for bit: speeds and turn rates
clipped, dead robots' commands ignored (NaN among them), headings on stepper levels, by heading and by
turn rate, and the states inside a period."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.robots import IdealUnicycle
from sim2d.robots.limits import snap_heading
from sim2d.types import Command, RobotSpec, RobotState, wrap

T = 0.7


def numpy_advance(spec: RobotSpec, position: np.ndarray, old: np.ndarray, command: Command,
                  alive: np.ndarray, samples: int) -> tuple[RobotState, list[RobotState]]:
    """One period of the ideal unicycle in numpy, as the model computed it before its kernels: the
    state after it and the states inside it."""
    v = np.where(alive, command.speed, 0.0)
    if spec.v_max is not None:
        v = np.clip(v, -spec.v_max, spec.v_max)
    if command.heading is not None:
        new = np.where(alive, command.heading, old)
        if spec.heading_steps:
            new = snap_heading(new, spec.heading_steps)
        travel = new
    else:
        w = np.where(alive, command.turn_rate, 0.0)
        if spec.w_max is not None:
            w = np.clip(w, -spec.w_max, spec.w_max)
        new = old + T * w
        if spec.heading_steps:
            new = snap_heading(new, spec.heading_steps)
        travel = old + 0.5 * T * w
    step = (T * v)[:, None] * np.column_stack((np.cos(travel), np.sin(travel)))
    turn_rate = wrap(new - old) / T
    inside = [RobotState(position + (j / samples) * step,
                         new if command.heading is not None else old + (j * T / samples) * w,
                         v, turn_rate) for j in range(1, samples)]
    return RobotState(position + step, new, v, turn_rate), inside


def _equal(a: RobotState, b: RobotState) -> bool:
    return all(np.array_equal(x, y) and np.array_equal(np.signbit(x), np.signbit(y))
               for x, y in ((a.position, b.position), (a.heading, b.heading), (a.speed, b.speed),
                            (a.turn_rate, b.turn_rate)))


@pytest.mark.parametrize("steps", [0, 1, 7, 360])
@pytest.mark.parametrize("limits", [(None, None), (0.4, 0.9), (0.0, 0.0)])
@pytest.mark.parametrize("by_heading", [True, False])
def test_the_compiled_period_is_numpys_bit_for_bit(steps, limits, by_heading):
    rng = np.random.default_rng(steps * 10 + by_heading)
    n = 40
    spec = RobotSpec(v_max=limits[0], w_max=limits[1], heading_steps=steps or None)
    poses = np.column_stack([rng.uniform(-5, 5, (n, 2)), rng.uniform(-4, 4, n)])
    model = IdealUnicycle(spec, poses)
    for period in range(6):
        alive = rng.random(n) < 0.8
        speed = rng.normal(0, 1, n)
        steer = rng.normal(0, 3, n) * (10.0 if period == 3 else 1.0)
        speed[::9], steer[::7] = -0.0, 0.0  # signed zeros through the clip and the sums
        speed[~alive], steer[~alive] = np.nan, np.inf  # ignored for dead robots
        command = Command(speed, heading=steer) if by_heading else Command(speed, turn_rate=steer)
        before = model.state()
        samples = 1 + period % 3
        expected, expected_inside = numpy_advance(spec, before.position, before.heading, command, alive,
                                                  samples)
        inside = model.advance(command, alive, T, 1, samples)
        assert _equal(model.state(), expected)
        assert len(inside) == len(expected_inside) == samples - 1
        assert all(_equal(a, b) for a, b in zip(inside, expected_inside, strict=True))
