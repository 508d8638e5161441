"""[network] delay and bits: what the neighbours receive, seeded runs, and the effect on a run."""

from __future__ import annotations

import numpy as np
import pytest

from sim2d.sim.channel import Channel
from sim2d.sim.simulation import Simulation, simulate
from sim2d.world.loading import WorldError, load_world


def test_a_delayed_message_is_the_one_sent_delay_periods_ago_or_at_joining():
    arrives = np.array([0, 0, 3])
    channel = Channel(delay=2, bits=0, comm_range=1.0, arrives=arrives)
    assert not channel.exact
    received = []
    for k in range(7):
        position = np.column_stack([np.full(3, float(k)), np.arange(3.0)])
        received.append(channel.deliver(k, position, np.full(3, 0.1 * k), np.full(3, 10.0 * k)))
    for k, msg in enumerate(received):
        sent_at = [max(k - 2, 0), max(k - 2, 0), min(k, max(k - 2, 3))]
        assert msg.position[:, 0].tolist() == sent_at, k
        assert msg.position[:, 1].tolist() == [0.0, 1.0, 2.0]
        assert msg.heading.tolist() == [0.1 * s for s in sent_at]
        assert msg.coordination.tolist() == [10.0 * s for s in sent_at]


def test_bits_round_positions_to_2_rc_over_2_to_the_bits_and_angles_to_2_pi_over_it():
    channel = Channel(delay=0, bits=4, comm_range=2.0, arrives=np.zeros(2, dtype=int))
    msg = channel.deliver(0, np.array([[0.13, -0.4], [7.01, 3.3]]), np.array([-0.2, 1.0]),
                          np.array([0.2, 3.0]))
    step, turn = 4.0 / 16, 2 * np.pi / 16
    assert msg.position == pytest.approx(np.array([[0.25, -0.5], [7.0, 3.25]]))
    assert np.abs(msg.position / step - np.round(msg.position / step)).max() < 1e-12
    assert msg.heading == pytest.approx([-turn, 3 * turn])
    assert msg.coordination == pytest.approx([turn, 8 * turn])
    assert np.abs(msg.coordination - [0.2, 3.0]).max() <= turn / 2
    assert Channel(0, 0, 1.0, np.zeros(1, dtype=int)).exact


def _consensus(*overrides: str):
    return load_world("consensus_random_66", ["run.duration=20", *overrides])


def test_a_run_sees_its_neighbours_messages_delay_periods_late():
    sim = Simulation(_consensus("network.delay=3"))
    obs = sim.reset()
    positions, headings, received = [], [], []
    while not sim.done and len(positions) < 8:
        positions.append(obs.state.position.copy())
        headings.append(obs.perception.heading.copy())
        received.append(obs.perception.messages)
        obs = sim.step()
    for k in range(len(positions)):
        assert np.array_equal(received[k].position, positions[max(k - 3, 0)])
        assert np.array_equal(received[k].heading, headings[max(k - 3, 0)])


@pytest.mark.parametrize("key", ["network.delay=2", "network.bits=5"])
def test_a_limited_channel_is_deterministic_and_changes_the_run(key):
    exact = simulate(_consensus()).trajectory.heading
    limited = simulate(_consensus(key)).trajectory.heading
    again = simulate(_consensus(key)).trajectory.heading
    assert np.array_equal(limited, again)
    assert not np.array_equal(limited, exact)
    assert np.array_equal(limited[0], exact[0])  # the same deployment


def test_the_exact_channel_gives_the_run_without_the_keys():
    plain = simulate(_consensus()).trajectory
    stated = simulate(_consensus("network.delay=0", "network.bits=0")).trajectory
    assert np.array_equal(plain.heading, stated.heading)
    assert np.array_equal(plain.coordination, stated.coordination)


def test_a_delayed_or_rounded_channel_keeps_the_sweep_line_off_its_targets():
    # seed 0, as in docs/algorithms.md, "Limited communication": exact, the line forms to 2e-8 m
    def error(*keys):
        return simulate(load_world("sweep_line", list(keys))).metrics["formation_error"]

    assert error() < 1e-6
    assert 0.03 < error("network.delay=1") < 0.04
    assert error("network.bits=12") > 0.02


@pytest.mark.parametrize(("key", "expected"), [("network.delay=-1", "greater than or equal to 0"),
                                               ("network.bits=40", "less than or equal to 32")])
def test_bad_channel_keys_are_refused_by_name(key, expected):
    with pytest.raises(WorldError, match=rf"network\.{key.split('.')[1].split('=')[0]}.*{expected}"):
        _consensus(key)
