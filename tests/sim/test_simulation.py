"""The steppable Simulation: stepping by hand equals simulate(), your own commands, tasks as plugins."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import Field

from sim2d import (
    Batch,
    Observation,
    Observations,
    RunResult,
    Simulation,
    SimulationError,
    list_worlds,
    load_world,
    simulate,
)
from sim2d.controllers import CONTROLLERS
from sim2d.params import Parameters, PositiveFinite
from sim2d.sim import simulation
from sim2d.sim.simulation import run_rngs
from sim2d.tasks import TASKS
from sim2d.tasks.targets import TargetTask
from sim2d.types import Command
from sim2d.world.loading import WorldError
from tests.conftest import make_world, shipped_doc

PHYSICAL_PERIODS = 60  # physical runs of the long worlds are cut to this many periods
BATCH_PERIODS = 150  # the batch equality test cuts every run to this many periods


def world_for(name: str, model: str, most: int | None = None):
    """A shipped world on `model` (a mixed team's: every team on it), physical runs of the long worlds
    cut to PHYSICAL_PERIODS, and every run to `most` periods if given."""
    teams = len(load_world(name).team)
    sets = [f"team.{i}.model={model}" for i in range(teams)] if teams else [f"robots.model={model}"]
    world = load_world(name, sets)
    limit = min(PHYSICAL_PERIODS if model == "diff_drive" else np.inf, most or np.inf)
    if world.run.periods > limit:
        world = load_world(name, [*sets, f"run.duration={limit * world.run.control_period}"])
    return world


def assert_same(a, b) -> None:
    arrays_a, arrays_b = a.trajectory.arrays(), b.trajectory.arrays()
    assert arrays_a.keys() == arrays_b.keys()
    for key in arrays_a:
        assert arrays_a[key].tobytes() == arrays_b[key].tobytes(), key
    assert a.metrics == b.metrics
    assert (a.status, a.error) == (b.status, b.error)


def assert_rows_are_single_runs(world, seeds, batch) -> None:
    """Each row of a batch over `seeds` equals the single run of its seed, bit for bit."""
    assert len(batch) == len(seeds)
    for seed, got in zip(seeds, batch, strict=True):
        assert_same(got, simulate(world.with_seed(seed)))


@pytest.mark.parametrize("length", ["short", pytest.param("full", marks=pytest.mark.slow)])
@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
@pytest.mark.parametrize("name", list_worlds())
def test_stepping_by_hand_equals_simulate(name, model, length):
    world = world_for(name, model, BATCH_PERIODS if length == "short" else None)  # full: the slow tier's
    sim = Simulation(world)
    obs = sim.reset()
    assert obs.perception.k == 0 and not sim.done
    periods = 0
    while not sim.done:
        obs = sim.step()
        periods += 1
        assert obs.perception.k == periods
        assert obs.state.position.shape == (world.team_size, 2)
    assert periods == world.run.periods
    assert_same(sim.result(), simulate(world))


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
@pytest.mark.parametrize("name", list_worlds())
def test_each_seed_of_a_batch_equals_its_single_run(name, model):
    """Worlds in lockstep move exactly as alone: `sim2d run WORLD --seed N` reproduces a batch row."""
    world = world_for(name, model, BATCH_PERIODS)
    seeds = [world.run.seed + 1, world.run.seed, world.run.seed + 7]
    batch = Batch(world, seeds=seeds).run()
    assert len(batch) == len(seeds)
    for seed, got in zip(seeds, batch, strict=True):
        alone = simulate(world.with_seed(seed))
        assert got.world == alone.world
        assert_same(got, alone)


def test_a_batch_with_contacts_equals_its_single_runs():
    """Robots pushing each other and the shore: contacts solved per world, exactly as alone."""
    world = load_world("sweep_line", ["robots.model=diff_drive", "robots.radius=0.45", "run.duration=40"])
    seeds = list(range(4))
    batch = Batch(world, seeds=seeds).run()
    assert_rows_are_single_runs(world, seeds, batch)
    assert min(r.metrics["min_separation"] for r in batch) < 0.01  # they did touch


@pytest.mark.parametrize("model", ["diff_drive", "holonomic"])
def test_a_batch_run_in_chunks_of_worlds_equals_its_single_runs(monkeypatch, model):
    """A physical batch larger than CHUNK_ROBOTS runs as models of a few worlds each, one after
    another: with chunks of two worlds (and one left over), contacts, wheel noise, a failure, a move, a join
    and states inside the periods, each row is its single run bit for bit."""
    contacts = shipped_doc("sweep_line")
    contacts["robots"] |= {"model": model, "radius": 0.45}
    contacts["run"]["duration"] = 30.0
    contacts["noise"] = {"wheel": 0.05}
    contacts["event"] = [{"at": 12.0, "fail": [2]}, {"at": 18.0, "move": [{"robot": 4, "to": [3.0, 2.0, 1.0]}]}]
    doc = shipped_doc("sweep_join")
    doc["robots"]["model"] = model
    doc["run"] |= {"duration": 30.0, "frame_period": 0.25}
    doc["event"][0]["at"] = 15.0
    for world in (make_world(contacts), make_world(doc)):
        monkeypatch.setattr(simulation, "CHUNK_ROBOTS", 2 * world.team_size + 1)
        seeds = [4, 0, 9, 2, 7]
        sim = Batch(world, seeds=seeds)
        sim.reset()
        assert [len(m.spaces) for m in sim.model.models] == [2, 2, 1]
        while not sim.done:
            sim.step()
        assert_rows_are_single_runs(world, seeds, sim.result())


SENSED = {"robots.range_sensor": "{rays = 8, max_range = 1.5, noise = 0.02}", "noise.position": "0.01",
          "noise.heading": "0.02", "network.delay": "2", "network.bits": "10"}


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_a_batch_with_sensors_noise_a_channel_and_a_join_equals_its_single_runs(model):
    """Noisy range readings, positions and headings, a delayed and rounded channel (a law's
    coordination variables in it) and a robot joining: sensed once over every world, each world's
    draws from its own generators, and each row its single run bit for bit."""
    sets = [f"{key}={value}" for key, value in SENSED.items()]
    for world in (load_world("consensus_random_66", [f"robots.model={model}", "run.duration=15", *sets]),
                  load_world("sweep_join", [f"robots.model={model}", "run.duration=40", "event.0.at=20", *sets])):
        seeds = [world.run.seed, world.run.seed + 3, world.run.seed + 8]
        batch = Batch(world, seeds=seeds).run()
        assert_rows_are_single_runs(world, seeds, batch)
        ranges = [r.trajectory.ranges for r in batch]
        assert not np.array_equal(ranges[0], ranges[1])  # each world reads its own
        assert all(((r > 0) & (r < 1.5)).any() for r in ranges)  # something in reach


@pytest.mark.parametrize("law", ["faulty:StepFailsForSomeSeeds", "faulty:NanBeyond"])
def test_a_batch_sensing_together_after_some_worlds_ended_equals_its_single_runs(small_doc, law):
    """Worlds whose law failed (a law of their own raising, or a lockstep law's NaN) leave the
    batch's sensing and its avoidance and safety layers; the others' ranges, noise, delayed
    messages (of a robot that joined after them too) and layered commands go on as alone."""
    small_doc["controller"] = {"name": law}
    small_doc["robots"]["range_sensor"] = {"rays": 6, "max_range": 1.0, "noise": 0.01}
    small_doc["avoid"] = {"distance": 0.8}
    small_doc["safety"] = {"clearance": 0.4}
    small_doc["noise"] = {"position": 0.01, "heading": 0.01}
    small_doc["network"] = {"delay": 3, "bits": 12}
    small_doc["event"] = [{"at": 2.0, "join": [[1.0, 1.0, 0.0]]}]
    world = make_world(small_doc)
    seeds = list(range(6))
    batch = Batch(world, seeds=seeds).run()
    assert_rows_are_single_runs(world, seeds, batch)
    assert {r.status for r in batch} == {"ok", "error"}


def test_a_lockstep_law_gives_each_world_its_own_weight_matrices_for_the_diagnostics():
    """[diagnostics] weight_matrices in a batch: the law runs once over every world and each world's
    products are of its own block of W, equal to its single run's bit for bit."""
    world = load_world("consensus_two_cliques", ["run.duration=20", "network.dropout=0.2"])
    seeds = [0, 1, 2]
    sim = Batch(world, seeds=seeds)
    batch = sim.run()
    assert sim.shared is not None
    assert_rows_are_single_runs(world, seeds, batch)
    assert not np.array_equal(batch[0].trajectory.product_kappa, batch[1].trajectory.product_kappa)
    assert batch[0].metrics["product_kappa_final"] < 1.0
    without = load_world("barrier_landmarks", ["run.duration=5", "diagnostics.weight_matrices=true"])
    for got in [simulate(without), *Batch(without, seeds=[0, 1]).run()]:  # a law with no W
        assert got.error == "controller 'barrier' exposes no weight_matrix, needed by [diagnostics] weight_matrices"


def test_a_fault_in_one_world_of_a_batch_leaves_the_others(small_doc):
    """A controller failing for some seeds ends those worlds only; the others run to the end."""
    small_doc["controller"] = {"name": "faulty:StepFailsForSomeSeeds"}
    world = make_world(small_doc)
    seeds = list(range(6))
    batch = Batch(world, seeds=seeds).run()
    assert_rows_are_single_runs(world, seeds, batch)
    assert {r.status for r in batch} == {"ok", "error"}


def test_a_lockstep_law_runs_once_for_the_batch_and_its_faults_stay_per_world(small_doc):
    """One controller over every world (the class declares lockstep); a NaN command ends only the
    worlds it was given to."""
    small_doc["controller"] = {"name": "faulty:NanBeyond"}
    world = make_world(small_doc)
    seeds = list(range(6))
    sim = Batch(world, seeds=seeds)
    batch = sim.run()
    assert sim.shared is not None
    assert_rows_are_single_runs(world, seeds, batch)
    assert {r.status for r in batch} == {"ok", "error"}
    assert all("non-finite speed" in r.error for r in batch if r.status == "error")


@pytest.mark.parametrize("name", ["sweep_line", "barrier_landmarks"])
def test_a_batch_with_a_lockstep_law_takes_commands_for_every_world_or_none(name):
    world = load_world(name, ["run.duration=10"])
    seeds = [0, 1]
    sim = Batch(world, seeds=seeds)
    obs = sim.reset()
    assert sim.shared is not None
    mine = [CONTROLLERS.get(world.controller.name)(**world.controller.params) for _ in seeds]
    for law, seed in zip(mine, seeds, strict=True):
        law.reset(world.team_size, run_rngs(world.with_seed(seed))[2])
    with pytest.raises(SimulationError, match="runs once over every world of this batch"):
        sim.step([Command(np.zeros(world.team_size), heading=np.zeros(world.team_size)), None])
    while not sim.done:
        obs = sim.step([law.step(o.perception) for law, o in zip(mine, obs, strict=True)])
    for seed, got in zip(seeds, sim.result(), strict=True):
        alone = simulate(world.with_seed(seed))
        assert got.trajectory.position.tobytes() == alone.trajectory.position.tobytes()


@pytest.mark.parametrize("model", ["diff_drive", "faulty:PerWorldUnicycle"])
def test_a_batch_with_frames_and_joins_equals_its_single_runs(model):
    """States inside periods ([run] frame_period) and joining robots, on a lockstep model and on a
    plugin model that drives one world at a time."""
    doc = shipped_doc("sweep_join")
    doc["robots"]["model"] = model
    doc["run"] |= {"duration": 40.0, "frame_period": 0.25}
    doc["event"][0]["at"] = 20.0
    world = make_world(doc)
    seeds = [3, 5]
    batch = Batch(world, seeds=seeds).run()
    assert_rows_are_single_runs(world, seeds, batch)
    assert batch[0].trajectory.frame_position.shape[0] == 4 * 40 + 1
    assert not batch[0].trajectory.alive[19, -1] and batch[0].trajectory.alive[-1, -1]  # it joined


@pytest.mark.parametrize("name", ["sweep_line", "consensus_random_66", "barrier_landmarks"])
def test_your_own_commands_drive_the_robots(name):
    """The controller's commands, computed outside and passed to step(), give the same motion."""
    world = load_world(name, ["run.duration=30"])
    reference = simulate(world)
    sim = Simulation(world)
    obs = sim.reset()
    mine = CONTROLLERS.get(world.controller.name)(**world.controller.params)
    mine.reset(world.team_size, run_rngs(world)[2])
    while not sim.done:
        obs = sim.step(mine.step(obs.perception))
    got = sim.result()
    for key in ("position", "heading", "command_speed", "command_heading", "links", "target"):
        a, b = getattr(got.trajectory, key), getattr(reference.trajectory, key)
        assert (a is None and b is None) or a.tobytes() == b.tobytes(), key
    assert got.trajectory.coordination is None  # the simulation's own controller never ran
    assert got.status == "ok"


def test_a_bad_command_of_yours_ends_the_run_and_keeps_it(small_doc):
    sim = Simulation(make_world(small_doc))
    sim.reset()
    sim.step()
    sim.step(Command(speed=np.zeros(3), heading=np.zeros(3)))
    assert sim.done and sim.result().status == "error"
    assert "speed of shape (3,), expected (5,) at period 1" in sim.result().error
    assert sim.result().trajectory.periods == 1
    with pytest.raises(SimulationError, match="call reset"):
        sim.step()
    sim.reset()  # and the same simulation runs again, from the same seed
    while not sim.done:
        sim.step()
    assert_same(sim.result(), simulate(make_world(small_doc)))


@pytest.mark.parametrize("seeds", [None, [0, 1]])
def test_commands_that_switch_from_headings_to_turn_rates_end_the_run(small_doc, seeds):
    """A run commanded by heading stays so: a turn-rate command later ends it (every world of a batch
    given one side by side), keeping the periods run."""
    world = make_world(small_doc)
    sim = Simulation(world) if seeds is None else Batch(world, seeds=seeds)
    sim.reset()
    size = 5 * (1 if seeds is None else len(seeds))
    sim.step(Command(np.zeros(size), heading=np.zeros(size)))
    sim.step(Command(np.zeros(size), turn_rate=np.zeros(size)))
    results = sim.result() if seeds is not None else [sim.result()]
    assert sim.done
    for result in results:
        assert result.status == "error" and result.trajectory.periods == 1
        assert "must not switch between heading and turn-rate commands" in result.error


def test_a_run_and_a_batch_are_two_types(small_doc):
    """A Simulation gives one observation and result, a Batch one per seed."""
    world = make_world(small_doc)
    sim, batch = Simulation(world), Batch(world, seeds=[0, 1])
    assert sim.observation is None and batch.observation is None
    assert isinstance(sim.reset(), Observation) and isinstance(batch.reset(), Observations)
    assert isinstance(sim.step(), Observation) and len(batch.step()) == 2
    assert (sim.status, sim.error, sim.ended) == ("ok", None, False)
    assert (batch.status, batch.error, batch.ended) == (["ok", "ok"], [None, None], [False, False])
    assert isinstance(sim.run(), RunResult) and [type(r) for r in batch.run()] == [RunResult, RunResult]
    assert sim.trajectory().periods == world.run.periods == batch.trajectory()[1].periods
    with pytest.raises(TypeError):
        Simulation(world, seeds=[0])
    with pytest.raises(ValueError, match="at least one seed"):
        Batch(world, [])


def test_result_before_reset_says_what_to_do(small_doc):
    with pytest.raises(SimulationError, match="reset"):
        Simulation(make_world(small_doc)).result()


# ---- a task added by one class and one registration, here in the test module -----------------

class RendezvousParams(Parameters):
    """The toy task's own [task] key."""

    gather: PositiveFinite = Field(description="m, the distance from the centre counted as gathered")


class Rendezvous(TargetTask):
    """Every robot's target is the team's centre; `gathered` counts robots within `gather` of it."""

    Params = RendezvousParams
    headline = ("formation_error", "gathered")

    def targets(self, position):
        """The centre of the alive robots, for each of them."""
        return np.repeat(position.mean(axis=0)[None], len(position), axis=0)

    def shape_metrics(self, traj, position, alive):
        """How many robots are within `gather` of the centre at the end."""
        centre = position.mean(axis=0)
        return {"gathered": int((np.linalg.norm(position - centre, axis=1) <= self.settings.gather).sum())}


TASKS.register("rendezvous_toy")(Rendezvous)


def test_a_task_registered_here_runs_end_to_end(small_doc, tmp_path):
    from sim2d import read_trajectory, write_run
    from sim2d.cli import main

    small_doc["task"] = {"kind": "rendezvous_toy", "gather": 0.8, "tolerance": 0.5}
    result = simulate(make_world(small_doc))
    pos = result.trajectory.position[-1]
    dist = np.linalg.norm(pos - pos.mean(axis=0), axis=1)
    assert result.metrics["formation_error"] == pytest.approx(dist.max(), abs=1e-12)
    assert result.metrics["gathered"] == int((dist <= 0.8).sum())
    assert np.allclose(result.trajectory.target[3], result.trajectory.position[3].mean(axis=0))
    write_run(result, tmp_path / "run")
    assert read_trajectory(tmp_path / "run").target.shape == (11, 5, 2)
    assert main(["render", str(tmp_path / "run"), "--out", str(tmp_path / "toy.gif"), "--quiet",
                 "--width", "320", "--height", "240"]) == 0
    small_doc["task"]["gathr"] = 1.0
    with pytest.raises(WorldError, match=r"test.toml: task.gathr: unknown key"):
        make_world(small_doc)


class TargetsFailForSomeTeams(Rendezvous):
    """The toy task, whose targets raise at the third period for the teams whose first robot then
    stands at an odd micrometre (about half the seeds)."""

    def targets(self, position):
        """The centre, or a ValueError."""
        self.asked = getattr(self, "asked", 0) + 1
        if self.asked == 3 and int(abs(position[0, 0]) * 1e6) % 2:
            raise ValueError("no target for this team")
        return super().targets(position)


TASKS.register("targets_fail_toy")(TargetsFailForSomeTeams)


def test_a_task_failing_for_one_world_of_a_batch_ends_that_world_only(small_doc):
    """A task without `team_targets` is asked a lane at a time: its error ends that world, at its
    last whole period, as in its single run, and the other worlds run to the end."""
    small_doc["task"] = {"kind": "targets_fail_toy", "gather": 0.8, "tolerance": 0.5}
    world = make_world(small_doc)
    seeds = list(range(8))
    batch = Batch(world, seeds=seeds).run()
    assert_rows_are_single_runs(world, seeds, batch)
    assert {r.status for r in batch} == {"ok", "error"}
    assert all("no target for this team" in r.error for r in batch if r.status == "error")


def test_an_unknown_task_lists_the_known_ones(small_doc):
    small_doc["task"] = {"kind": "nonesuch"}
    with pytest.raises(WorldError, match=r"task.kind: unknown task 'nonesuch' \(known: barrier, blanket, consensus"):
        make_world(small_doc)


def test_a_batch_takes_every_worlds_commands_side_by_side():
    """step(Command) of a batch: rows b n .. (b + 1) n are seed b's; each world equals its single run
    driven by its rows, bit for bit, and a NaN in one world's rows ends that world only."""
    world = load_world("sweep_line", ["run.duration=6"])
    seeds, n = [0, 1, 2], world.team_size

    def command(k: int, worlds: int) -> Command:
        speed = np.repeat(0.1 * (1 + np.arange(worlds)), n)
        heading = np.full(worlds * n, 0.2 * k)
        if k == 2 and worlds > 1:
            speed[1 * n] = np.nan  # world 1's first robot
        return Command(speed, heading=heading)

    sim = Batch(world, seeds=seeds)
    obs = sim.reset()
    while not sim.done:
        obs = sim.step(command(sim.k, len(seeds)))
    assert isinstance(obs, Observations) and len(obs) == 3
    assert [o.perception.k for o in obs] == [6, 2, 6]  # an ended world shows its last period
    together = obs.side_by_side()  # joined from each world's own, as they did not sense together
    assert together.state.position.tobytes() == np.concatenate([o.state.position for o in obs]).tobytes()
    assert together.perception.neighbours.shape == (3 * n, 3 * n)
    results = sim.result()
    assert [r.status for r in results] == ["ok", "error", "ok"]
    assert "non-finite speed" in results[1].error and results[1].trajectory.periods == 2
    for b in (0, 2):
        alone = Simulation(world.with_seed(seeds[b]))
        alone.reset()
        while not alone.done:
            whole = command(alone.k, len(seeds))
            rows = slice(b * n, (b + 1) * n)
            alone.step(Command(whole.speed[rows], heading=whole.heading[rows]))
        got, want = results[b].trajectory, alone.result().trajectory
        assert got.position.tobytes() == want.position.tobytes()
        assert got.command_speed.tobytes() == want.command_speed.tobytes()


def test_each_world_of_a_batch_observes_what_its_single_run_does():
    """`Observations`: world b's observation, taken out of the side-by-side one, equals its single run's
    field by field (graph, boundary, obstacles, targets); the side-by-side one is as sensed."""
    world = load_world("sweep_obstacle", ["run.duration=3"])
    seeds = [4, 5]
    sim = Batch(world, seeds=seeds)
    batch = [sim.reset(), sim.step()]
    alone = [Simulation(world.with_seed(s)) for s in seeds]
    singles = [[a.reset(), a.step()] for a in alone]
    for k, obs in enumerate(batch):
        assert obs.side_by_side().perception.position.shape == (2 * world.team_size, 2)
        for b, own in enumerate(obs):
            want = singles[b][k]
            got, ref = own.perception, want.perception
            assert got.k == ref.k and got.position.tobytes() == ref.position.tobytes()
            assert (got.neighbours != ref.neighbours).nnz == 0
            assert got.boundary.distance.tobytes() == ref.boundary.distance.tobytes()
            assert np.array_equal(got.obstacles.distance, ref.obstacles.distance, equal_nan=True)
            assert all(np.array_equal(x, y, equal_nan=True)
                       for x, y in zip(got.obstacles.surfaces(), ref.obstacles.surfaces(), strict=True))
            assert np.array_equal(own.target, want.target, equal_nan=True)
