"""[run] record_every: a recording of every m-th period (and the last) is the whole recording's rows at
those periods, bit for bit; the metrics that need every period are None, the others are read at the
recorded periods."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from sim2d import Batch, Simulation, load_world, simulate
from sim2d.measure.decimated import unmeasured
from sim2d.output.render import RenderError, frame_times
from sim2d.output.results import read_trajectory, write_run
from sim2d.tasks.targets import error_series
from sim2d.world.events import event_period
from sim2d.world.loading import WorldError
from sim2d.world.resources import recording_bytes
from tests.conftest import make_world, shipped_doc

STATE = ("t", "position", "heading", "speed", "turn_rate", "alive", "neighbour_count", "coordination",
         "target", "ranges")
COMMANDS = ("command_speed", "command_heading", "command_turn_rate")
PER_PERIOD = ("contact_separation", "contact_clearance", "contact_violations")
# metrics read at the recorded periods: the first recorded period from which a series stays settled
SETTLING = ("iterations_to_consensus", "iterations_round4", "periods_to_form", "periods_to_cover")


def assert_decimated(whole, part, m: int) -> None:
    """`part`'s trajectory is `whole`'s at periods 0, m, 2m, ... and the last; its commands are those
    of its rows but the last; its contact series are whole."""
    full, kept = whole.trajectory, part.trajectory
    last = full.periods
    assert kept.period.tolist() == sorted({*range(0, last + 1, m), last})
    for key in STATE:
        a, b = getattr(full, key), getattr(kept, key)
        assert (a is None) == (b is None), key
        if a is not None:
            assert a[kept.period].tobytes() == b.tobytes(), key
    for key in COMMANDS:
        a, b = getattr(full, key), getattr(kept, key)
        assert (a is None) == (b is None), key
        if a is not None:
            assert a[kept.period[:-1]].tobytes() == b.tobytes(), key
    for key in PER_PERIOD:
        a, b = getattr(full, key), getattr(kept, key)
        assert (a is None) == (b is None) and (a is None or a.tobytes() == b.tobytes()), key
    for row, k in enumerate(kept.period):
        assert np.array_equal(kept.period_links(row), full.period_links(k))


def assert_metrics(whole, part, physical: bool) -> None:
    """The decimated run's metrics: None where they need every period, the first recorded period at or
    after the whole run's where a series settles (these worlds settle once and stay), the error
    before an event at the last recorded period before it, else equal."""
    none = set(unmeasured(whole.metrics, physical))
    assert none and none <= set(whole.metrics)
    kept = part.trajectory.period
    event = min((event_period(whole.world, e.at) for e in whole.world.event), default=None)
    for key, value in whole.metrics.items():
        got = part.metrics[key]
        if key in none:
            assert got is None, key
        elif key in SETTLING and value is not None:
            assert got == min(k for k in kept if k >= value), key
        elif key == "periods_to_reform" and value is not None:
            assert got == min(k for k in kept if k >= value + event) - event, key
        elif key == "formation_error_before_event":
            assert got == error_series(whole.trajectory)[max(k for k in kept if k < event)], key
        else:
            assert got == value, key


@pytest.mark.parametrize(("name", "model", "m", "duration"), [
    ("sweep_failure", "ideal_unicycle", 7, 600),  # a failure at 500 s: periods to form and to re-form
    ("sweep_join", "ideal_unicycle", 4, 600),  # robots joining at 500 s
    ("consensus_random_66", "ideal_unicycle", 3, 100),
    ("blanket_lloyd", "ideal_unicycle", 5, 120),  # periods to cover
    ("sweep_obstacle", "diff_drive", 6, 120),  # contacts, every period's
])
def test_a_decimated_run_is_the_whole_run_at_its_recorded_periods(name, model, m, duration):
    sets = [f"robots.model={model}", f"run.duration={duration}"]
    world = load_world(name, sets)
    whole = simulate(world)
    part = simulate(load_world(name, [*sets, f"run.record_every={m}"]))
    assert part.status == whole.status == "ok"
    assert len(part.trajectory.t) == -(-world.run.periods // m) + 1
    assert_decimated(whole, part, m)
    assert_metrics(whole, part, model == "diff_drive")


def test_a_batch_recording_every_m_th_period_equals_its_single_runs():
    world = load_world("sweep_failure", ["run.duration=100", "run.record_every=8"])
    seeds = [0, 3, 5]
    for seed, got in zip(seeds, Batch(world, seeds=seeds).run(), strict=True):
        alone = simulate(world.with_seed(seed))
        for key, value in alone.trajectory.arrays().items():
            assert getattr(got.trajectory, key).tobytes() == value.tobytes(), key
        assert got.metrics == alone.metrics


@pytest.mark.parametrize("stop", [9, 12, 13])
def test_a_run_stopped_between_recorded_periods_ends_on_its_last_period(stop):
    """Stepped by hand and stopped anywhere: the recording's last row is the period reached, and the
    row it took over is written again as the run goes on."""
    world = load_world("consensus_random_66", ["run.record_every=4"])
    whole = simulate(load_world("consensus_random_66"))
    sim = Simulation(world)
    sim.reset()
    for _ in range(stop):
        sim.step()
    kept = sim.trajectory()
    assert kept.period.tolist() == sorted({*range(0, stop + 1, 4), stop}) and kept.periods == stop
    assert kept.position.tobytes() == whole.trajectory.position[kept.period].tobytes()
    assert np.array_equal(kept.period_links(len(kept.t) - 1), whole.trajectory.period_links(stop))
    while not sim.done:
        sim.step()
    assert_decimated(whole, sim.result(), 4)


def test_a_fault_between_recorded_periods_keeps_the_last_period_recorded(small_doc):
    """A controller failing at some period: the decimated run ends where the whole one does."""
    small_doc["controller"] = {"name": "faulty:StepFailsForSomeSeeds"}
    small_doc["run"]["record_every"] = 3
    world = make_world(small_doc)
    for seed in range(6):
        part = simulate(world.with_seed(seed))
        whole = simulate(make_world({**small_doc, "run": {**small_doc["run"], "record_every": 1}})
                         .with_seed(seed))
        assert (part.status, part.error) == (whole.status, whole.error)
        assert part.trajectory.periods == whole.trajectory.periods
        assert_decimated(whole, part, 3)


def test_a_decimated_run_folder_reads_back_and_renders_at_its_recorded_periods(tmp_path):
    world = load_world("sweep_line", ["run.duration=50", "run.record_every=5"])
    result = simulate(world)
    write_run(result, tmp_path / "run")
    back = read_trajectory(tmp_path / "run")
    assert back.period.tolist() == list(range(0, 51, 5)) and back.periods == 50
    assert np.array_equal(frame_times(world, back, None), np.arange(0.0, 51.0, 5.0))
    with pytest.raises(RenderError, match="record_every = 1"):
        frame_times(world, back, 1.0)


def test_record_every_is_checked_and_shrinks_the_recording(small_doc):
    for bad, why in [(0, "greater than or equal to 1"), (1.5, "integer")]:
        small_doc["run"]["record_every"] = bad
        with pytest.raises(WorldError, match=f"test.toml: run.record_every: .*{why}"):
            make_world(small_doc)
    small_doc["run"] |= {"record_every": 2, "frame_period": small_doc["run"]["control_period"] / 2}
    with pytest.raises(WorldError, match=r"run: .*record_every = 2 .*frame_period"):
        make_world(small_doc)
    del small_doc["run"]["frame_period"]
    small_doc["run"]["record_every"] = 1
    whole = make_world(small_doc)
    small_doc["run"]["record_every"] = 10
    part = make_world(small_doc)
    assert part.run.rows == -(-whole.run.periods // 10) + 1
    assert recording_bytes(part) / recording_bytes(whole) == part.run.rows / whole.run.rows


def test_a_row_taken_over_by_a_period_without_targets_has_none():
    """Every robot fails between two kept periods: the rows after show no targets, as recorded whole."""
    doc = shipped_doc("formation_wedge")
    doc["run"]["duration"] = 30.0
    doc["event"] = [{"at": 14.0, "fail": list(range(7))}]  # period 13 wrote targets into its row
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no mean of no robots' variables
        whole = simulate(make_world(doc))
    assert whole.metrics["final_coordination_mean"] is None
    doc["run"]["record_every"] = 4
    part = simulate(make_world(doc))
    assert np.isnan(part.trajectory.target[-1]).all() and not np.isnan(part.trajectory.target[3]).all()
    assert_decimated(whole, part, 4)


def _resident_mib() -> float:
    with open("/proc/self/status") as status:
        return next(int(line.split()[1]) for line in status if line.startswith("VmRSS")) / 1024


def test_a_batch_recording_is_resident_as_it_is_written_and_rows_without_targets_have_none():
    """A batch's (worlds, rows, n) arrays are mapped page by page as written (numpy's 2 MiB pages made
    every world's rows resident at the first period), and still read as zeros; a world's rows after
    its targets end hold none, as its single run's."""
    from sim2d.sim.recorder import _zeros

    before = _resident_mib()
    position = _zeros((256, 4001, 10, 2))  # 164 MiB
    position[:, 0] = 1.0  # one period of every world
    assert _resident_mib() - before < 16 and position.sum() == 256 * 20 and position.flags.writeable
    assert type(_zeros((1, 4001, 10, 2))) is np.ndarray and _zeros((3, 0, 2), bool).dtype == bool
    doc = shipped_doc("formation_wedge")
    doc["run"]["duration"] = 30.0
    doc["event"] = [{"at": 14.0, "fail": list(range(7))}]
    world = make_world(doc)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # no mean of no robots' variables
        alone = [simulate(world.with_seed(s)).trajectory.target for s in (0, 1)]
        batch = [r.trajectory.target for r in Batch(world, seeds=[0, 1]).run()]
    assert np.isnan(alone[0][-1]).all() and not np.isnan(alone[0][3]).all()
    assert [t.tobytes() for t in batch] == [t.tobytes() for t in alone]
