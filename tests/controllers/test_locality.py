"""Decentralized means local: a robot no message can reach does not change i's command."""

from __future__ import annotations

import pytest

from sim2d.controllers import CONTROLLERS
from sim2d.sim.checks import PluginCheckError, check_locality
from sim2d.sim.sensing import BoundarySensor
from sim2d.types import BlanketInfo, Command, CorridorInfo, FormationInfo, SweepInfo, TaskInfo

# every shipped controller, with parameter sets that exercise each of its branches
CASES = {
    "consensus": [{"rule": "jadbabaie"}, {"rule": "vicsek"}, {"laziness": 0.3},
                  {"weights": "cosine"}, {"weights": "cosine", "rule": "vicsek", "laziness": 0.1}],
    "quantized": [{"rule": "floor"}, {"rule": "floor", "mean": "vector"},
                  {"rule": "biased", "bias": "ceil"}, {"rule": "biased", "mean": "vector"}],
    "sweep": [{}, {"weights": "boundary"}, {"weights": "cosine"}, {"boundary_rule": "as_written"}],
    "barrier": [{"gain": 0.5}, {"gain": 1.0}],
    "corridor": [{}, {"weights": "cosine"}],
    "lloyd": [{}, {"gain": 0.5, "cells": "limited", "cell_range": 2.0}, {"cells": "heard"}, {"cells": "power"}],
    "formation": [{}, {"leader": True}],
    "forces": [{}, {"push": "linear", "spacing": 1.0, "gain": 0.3}],
    "lattice": [{"agreement": 10.0}, {"agreement": 10.0, "hold": True, "stage_b": "walk"}],  # Stage B at once
}
SENSOR = BoundarySensor([(0.0, -20.0), (0.0, 20.0)], boundary_range=1.5)
TASK = TaskInfo(speed=0.1, heading_steps=20, landmarks=((0.0, 0.0), (8.0, 0.0)),
                sweep=SweepInfo(spacing=1.0, sweep_speed=0.05, side="right"),
                corridor=CorridorInfo(axis=((0.0, 4.0), (8.0, 4.0)), width=8.0, sweep_speed=0.05),
                formation=FormationInfo(shape="wedge", spacing=1.0),
                blanket=BlanketInfo(region=((0.0, 0.0), (8.0, 0.0), (8.0, 8.0), (0.0, 8.0))),
                sensing_range=0.8)


def test_every_controller_has_locality_cases():
    """Every law; `external` has none (its commands come from outside, and asked for one it stops the
    run: tests/robotarium/test_api.py)."""
    assert sorted(CASES) == [name for name in CONTROLLERS.names() if name != "external"]


@pytest.mark.parametrize(("name", "params"), [(n, p) for n, ps in CASES.items() for p in ps])
@pytest.mark.parametrize("channel", [False, True])
def test_far_robots_do_not_change_a_command(name, params, channel):
    checked, reached = check_locality(CONTROLLERS.get(name), params, TASK, SENSOR, channel=channel)
    assert checked > 10
    assert reached > checked // 2  # the check has teeth: neighbours' changes do reach robots


class PeeksAtEveryone:
    """A law that reads the whole team: robot i heads toward the mean of all robots."""

    message = ("position",)

    def reset(self, n, rng):
        """No state."""

    def step(self, p):
        """The team's mean heading, known to nobody in a decentralized team."""
        return Command(speed=p.speed * 0 + 0.1, heading=p.heading * 0 + p.heading.mean())


def test_a_law_that_reads_far_robots_is_caught():
    with pytest.raises(PluginCheckError, match="PeeksAtEveryone is not local: robot 0's heading"):
        check_locality(PeeksAtEveryone, {}, TASK, SENSOR)
