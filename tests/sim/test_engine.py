"""The run loop: determinism, faults that keep results, failures, results files."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim2d.output.results import read_summary, read_trajectory, write_run
from sim2d.sim.simulation import Batch, Simulation, SimulationError, simulate
from sim2d.world.loading import WorldError
from tests.conftest import make_world, shipped_doc


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_same_seed_gives_identical_arrays(small_doc, model, tmp_path):
    small_doc["robots"]["model"] = model
    world = make_world(small_doc)
    for run in ("a", "b"):
        write_run(simulate(world), tmp_path / run)
    a, b = (read_trajectory(tmp_path / r).arrays() for r in ("a", "b"))
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].tobytes() == b[key].tobytes(), key
    small_doc["run"]["seed"] = 1
    other = simulate(make_world(small_doc)).trajectory
    assert not np.array_equal(other.position, a["position"])


def test_trajectory_arrays_have_the_documented_shapes(small_doc):
    traj = simulate(make_world(small_doc)).trajectory
    K, n = 10, 5
    assert traj.t.shape == (K + 1,)
    assert traj.position.shape == (K + 1, n, 2)
    for name in ("heading", "speed", "alive", "neighbour_count", "coordination"):
        assert getattr(traj, name).shape == (K + 1, n), name
    assert traj.command_speed.shape == traj.command_heading.shape == (K, n)
    assert traj.command_turn_rate is None
    assert np.allclose(traj.t, 0.5 * np.arange(K + 1))


def test_a_command_is_finite_exactly_when_numpy_finds_every_value_finite():
    from sim2d.sim.simulation import _all_finite

    rng = np.random.default_rng(2)
    seen = set()
    for n in range(12):
        for _ in range(30):
            values = rng.normal(size=n)
            values[rng.random(n) < 0.05] = rng.choice([np.nan, np.inf, -np.inf])
            seen.add(bool(np.isfinite(values).all()))
            assert _all_finite(values) == np.isfinite(values).all()
    assert seen == {True, False}


def test_who_takes_part_and_which_worlds_have_someone_are_numpys_answers():
    from sim2d.sim.simulation import _alive_at, _alive_worlds

    rng = np.random.default_rng(3)
    seen = set()
    for worlds in range(1, 5):
        for n in range(1, 7):
            arrives = rng.integers(0, 4, (worlds, n))
            fails = rng.integers(0, 6, (worlds, n))
            for k in range(6):
                alive = _alive_at(arrives, fails, k)
                expected = (arrives <= k) & (fails > k)
                assert alive.dtype == bool and np.array_equal(alive, expected)
                assert np.array_equal(_alive_worlds(alive), np.flatnonzero(expected.any(axis=1)))
                seen.add(len(_alive_worlds(alive)) / worlds)
    assert {0.0, 1.0} <= seen and len(seen) > 2


def test_non_finite_command_stops_the_run_and_keeps_what_was_computed(small_doc, tmp_path):
    small_doc["controller"] = {"name": "faulty:NanAtPeriod", "at": 3, "robot": 2}
    result = simulate(make_world(small_doc))
    assert result.status == "error"
    assert "non-finite heading (nan) for robot 2 at period 3" in result.error
    assert result.trajectory.periods == 3
    assert result.trajectory.position.shape[0] == 4
    write_run(result, tmp_path)
    assert read_summary(tmp_path)["status"] == "error"
    assert read_trajectory(tmp_path).command_speed.shape == (3, 5)


def test_a_raising_controller_keeps_the_run(small_doc):
    small_doc["controller"] = {"name": "faulty:RaisesAtPeriod", "at": 4}
    result = simulate(make_world(small_doc))
    assert result.status == "error"
    assert result.error == "RuntimeError at period 4: sensor driver crashed"
    assert result.trajectory.periods == 4


def test_failed_robots_stop_and_leave_every_neighbourhood(small_doc):
    small_doc["robots"]["comm_range"] = 10.0  # complete graph
    small_doc["event"] = [{"at": 1.2, "fail": [1, 3]}]
    traj = simulate(make_world(small_doc)).trajectory
    k_fail = 3  # first period with kT >= 1.2 s
    assert traj.alive[:k_fail].all()
    assert not traj.alive[k_fail:, [1, 3]].any()
    assert (traj.neighbour_count[k_fail:, [1, 3]] == 0).all()
    assert (traj.neighbour_count[k_fail:, [0, 2, 4]] == 2).all()
    frozen = traj.position[k_fail:, [1, 3]]
    assert np.allclose(frozen, frozen[0])
    assert (traj.coordination[k_fail:, 1] == traj.coordination[k_fail, 1]).all()


def test_joining_robots_are_absent_until_they_join(small_doc):
    small_doc["robots"]["comm_range"] = 10.0  # complete graph
    small_doc["event"] = [{"at": 1.2, "join": [[1.0, 1.0, 0.0], [1.5, 0.5, "pi/2"]]},
                          {"at": 3.0, "fail": [5]}]
    world = make_world(small_doc)
    assert world.team_size == 7
    traj = simulate(world).trajectory
    k_join, k_fail = 3, 6
    assert traj.position.shape[1] == 7
    assert not traj.alive[:k_join, 5:].any() and traj.alive[k_join:k_fail, 5:].all()
    assert not traj.alive[k_fail:, 5].any() and traj.alive[k_fail:, 6].all()
    assert (traj.neighbour_count[:k_join, :5] == 4).all() and (traj.neighbour_count[:k_join, 5:] == 0).all()
    assert (traj.neighbour_count[k_join:k_fail] == 6).all()
    assert np.allclose(traj.position[:k_join + 1, 5:], [[1.0, 1.0], [1.5, 0.5]])  # waiting at the pose
    assert (traj.coordination[:k_join + 1, 6] == np.pi / 2).all()
    assert traj.coordination[-1, 6] != np.pi / 2  # then it takes part


def test_summary_holds_what_a_user_needs(small_doc, tmp_path):
    result = simulate(make_world(small_doc))
    write_run(result, tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    for key in ("world", "seed", "controller", "robot_count", "versions", "wall_time", "metrics"):
        assert key in summary
    assert summary["versions"]["pymunk"].startswith("7")
    for key in ("heading_spread", "iterations_to_consensus", "iterations_round4",
                "min_separation", "max_speed", "max_turn_rate"):
        assert key in summary["metrics"]
    assert summary["metrics"]["max_speed"] == pytest.approx(0.05)


def test_fixed_topology_and_dropout(small_doc):
    ring = [[1 if abs(i - j) in (1, 4) else 0 for j in range(5)] for i in range(5)]
    small_doc["network"] = {"kind": "fixed", "adjacency": ring}
    traj = simulate(make_world(small_doc)).trajectory
    assert (traj.neighbour_count == 2).all()
    small_doc["network"]["dropout"] = 0.5
    dropped = simulate(make_world(small_doc)).trajectory
    assert dropped.neighbour_count.mean() == pytest.approx(1.0, abs=0.35)
    assert (dropped.neighbour_count <= 2).all()


@pytest.mark.parametrize("model", ["ideal_unicycle", "ideal_bicycle", "diff_drive", "holonomic", "bicycle"])
def test_a_moved_robot_stands_at_its_new_pose_at_rest(model):
    """`move` puts a robot down at the event's period: the state row of that period holds the pose
    (the heading on its stepper level), and it drives on from there."""
    doc = shipped_doc("sweep_line")
    doc["robots"]["model"] = model
    doc["run"]["duration"] = 10.0
    doc["event"] = [{"at": 4.0, "move": [{"robot": 0, "to": [1.0, -3.0, 0.5]}]}]
    traj = simulate(make_world(doc)).trajectory
    assert traj.position[4, 0].tolist() == [1.0, -3.0] and traj.heading[4, 0] == 0.5
    assert np.abs(traj.position[5, 0] - [1.0, -3.0]).max() > 0.05  # on its way again
    unmoved = simulate(make_world({**doc, "event": []})).trajectory
    assert np.array_equal(traj.position[:4], unmoved.position[:4])


@pytest.mark.parametrize("model", ["diff_drive", "faulty:PerWorldUnicycle"])
def test_a_batch_with_moves_equals_its_single_runs(model):
    doc = shipped_doc("sweep_line")
    doc["robots"]["model"] = model
    doc["run"]["duration"] = 12.0
    doc["event"] = [{"at": 3.0, "move": [{"robot": 2, "to": [0.5, 2.5, "pi"]}]},
                    {"at": 6.0, "fail": [1], "move": [{"robot": 1, "to": [2.0, -2.0, 0.0]}]}]
    world = make_world(doc)
    batch = Batch(world, seeds=[0, 4]).run()
    for seed, got in zip([0, 4], batch, strict=True):
        alone = simulate(world.with_seed(seed)).trajectory
        for key, array in got.trajectory.arrays().items():
            assert array.tobytes() == alone.arrays()[key].tobytes(), key
    assert batch[0].trajectory.position[6, 1].tolist() == [2.0, -2.0]  # a failed robot may be moved


def test_bad_moves_are_one_line_naming_the_key():
    doc = shipped_doc("sweep_join")
    doc["event"].append({"at": 1.0, "move": [{"robot": doc["robots"]["count"], "to": [0.0, 0.0, 0.0]}]})
    with pytest.raises(WorldError, match=r"event\[1\]\.move\[0\]: robot \d+ joins at period \d+, after"):
        make_world(doc)
    doc = shipped_doc("sweep_line")
    doc["event"] = [{"at": 1.0, "move": [{"robot": 99, "to": [0.0, 0.0, 0.0]}]}]
    with pytest.raises(WorldError, match=r"event\[0\]\.move: expected robot indices in 0\.\.5"):
        make_world(doc)
    doc = shipped_doc("sweep_obstacle")
    doc["event"] = [{"at": 1.0, "move": [{"robot": 0, "to": [1.5, 14.5, 0.0]}]}]
    with pytest.raises(WorldError, match=r"event\[0\]\.move\[0\]: robot 0 at"):
        make_world(doc)


def test_a_robot_moved_onto_another_stops_the_run_naming_the_event():
    doc = shipped_doc("sweep_line")
    doc["robots"]["model"] = "diff_drive"
    doc["run"]["duration"] = 6.0
    world = make_world(doc)
    there = simulate(world).trajectory.position[3, 1]
    doc["event"] = [{"at": 3.0, "move": [{"robot": 0, "to": [float(there[0]), float(there[1]), 0.0]}]}]
    result = simulate(make_world(doc))
    assert result.status == "error"
    assert result.error.startswith("event[0].move[0]: robot 0 is moved at") and "on robot 1" in result.error


def test_a_model_that_cannot_place_refuses_a_move_naming_it():
    doc = shipped_doc("sweep_line")
    doc["robots"]["model"] = "faulty:UnplaceableUnicycle"
    doc["event"] = [{"at": 2.0, "move": [{"robot": 0, "to": [1.0, 1.0, 0.0]}]}]
    with pytest.raises(SimulationError, match=r"event\[0\]\.move\[0\]: the robot model .* cannot move a robot"):
        Simulation(make_world(doc)).reset()
