"""[noise]: measured positions and headings, and wheel speeds, each seeded, off by default, and with
the effect it states."""

from __future__ import annotations

import copy

import numpy as np
import pymunk
import pytest

from sim2d.robots import DiffDrive
from sim2d.sim.simulation import Batch, Simulation, robot_spec, simulate
from sim2d.types import Command, wrap
from sim2d.world.loading import WorldError, load_world
from tests.conftest import SMALL, make_world


def _consensus(**noise):
    return load_world("consensus_random_66", ["run.duration=10"] + [f"noise.{k}={v}" for k, v in noise.items()])


def test_measured_positions_and_headings_carry_their_noise():
    sim = Simulation(_consensus(position=0.05, heading=0.02))
    errors_p, errors_h = [], []
    obs = sim.reset()
    while True:
        errors_p.append(obs.perception.position - obs.state.position)
        errors_h.append(wrap(obs.perception.heading - obs.state.heading))
        if sim.done:
            break
        obs = sim.step()
    errors_p, errors_h = np.concatenate(errors_p), np.concatenate(errors_h)
    assert abs(errors_p.std() - 0.05) < 0.003 and abs(errors_p.mean()) < 0.003
    assert abs(errors_h.std() - 0.02) < 0.0015


def test_noise_is_seeded_and_changes_the_run():
    clean = simulate(_consensus()).trajectory.heading
    noisy = simulate(_consensus(heading=0.1)).trajectory.heading
    again = simulate(_consensus(heading=0.1)).trajectory.heading
    assert np.array_equal(noisy, again) and not np.array_equal(noisy, clean)
    other = simulate(load_world("consensus_random_66", ["run.duration=10", "noise.heading=0.1",
                                                        "run.seed=1"])).trajectory.heading
    assert not np.array_equal(other[0], clean[0]) and not np.array_equal(other, noisy)


def _straight(**noise):
    doc = copy.deepcopy(SMALL)
    doc["robots"].update(model="diff_drive", speed=0.5, v_max=0.8, count=3)
    doc["robots"]["deploy"] = {"poses": [[0, 0, 0], [0, 1, 0], [0, 2, 0]]}
    doc["controller"] = {"name": "faulty:Straight"}
    doc["run"] = {"duration": 20.0, "control_period": 1.0}
    doc["noise"] = noise
    return doc


def test_wheel_noise_makes_the_speeds_noisy_around_the_command():
    clean = simulate(make_world(_straight())).trajectory
    noisy = simulate(make_world(_straight(wheel=0.1))).trajectory
    assert np.allclose(clean.speed[3:], 0.5)
    cruising = noisy.speed[3:]
    assert cruising.std() > 0.02 and abs(cruising.mean() - 0.5) < 0.03
    assert np.array_equal(noisy.position, simulate(make_world(_straight(wheel=0.1))).trajectory.position)


def test_wheel_factors_scale_the_wheels_as_stated():
    spec = robot_spec(make_world(_straight()))
    poses = np.array([[0.0, 0.0, 0.0], [0.0, 2.0, 0.0]])
    model = DiffDrive(spec, poses, pymunk.Space())
    model.set_wheel_gains(np.array([[1.1, 1.1], [1.05, 0.95]]))
    for _ in range(5):
        model.advance(Command(np.full(2, 0.5), turn_rate=np.zeros(2)), np.ones(2, bool), 1.0, 60)
    state = model.state()
    assert np.isclose(state.speed[0], 0.55)  # both wheels 10 % faster: 10 % faster straight ahead
    # one wheel 5 % faster, the other 5 % slower: the same speed, turning at v (g_r - g_l) / b
    assert np.isclose(state.turn_rate[1], 0.5 * 0.1 / spec.wheel_base, rtol=1e-6)


def test_a_batch_with_noise_equals_its_single_runs():
    doc = _straight(wheel=0.1, position=0.02)
    doc["robots"]["deploy"] = {"region": [[0, 0], [3, 0], [3, 3], [0, 3]]}
    doc["run"]["duration"] = 5.0
    world = make_world(doc)
    batch = Batch(world, seeds=[0, 1, 2]).run()
    for seed, result in zip([0, 1, 2], batch, strict=True):
        alone = simulate(world.with_seed(seed))
        assert np.array_equal(result.trajectory.position, alone.trajectory.position)


def test_wheel_noise_needs_wheels():
    with pytest.raises(WorldError, match=r"noise\.wheel: robot model 'ideal_unicycle' has no wheels"):
        load_world("consensus_random_66", ["noise.wheel=0.1"])


def test_wheel_noise_is_bounded_in_the_world_and_in_every_draw():
    with pytest.raises(WorldError, match=r"noise\.wheel: Input should be less than or equal to 0.5 \(got 1000000.0\)"):
        load_world("sweep_line", ["robots.model=diff_drive", "noise.wheel=1e6"])
    world = make_world(_straight(wheel=0.5))
    sim = Simulation(world)
    sim.reset()
    gains = np.concatenate([sim.lanes[0].wheel_gains() for _ in range(50_000)])  # 300,000 draws
    assert gains.min() == 0.0 and gains.max() == 3.0  # within 1 +- 4 sigma, never backwards
    assert np.mean(gains == 0.0) == pytest.approx(0.0228, abs=0.002)  # e below -2 sigma stops the wheel
