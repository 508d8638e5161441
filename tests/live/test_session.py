"""A live run's interventions become world events, and the folder it writes runs again bit for bit."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from sim2d import Simulation, load_world, read_trajectory, read_world, simulate
from sim2d.cli import main
from sim2d.live import frames
from sim2d.live.session import LiveRun, Refused, check_speed


class Recorder:
    """What a run publishes, by kind."""

    def __init__(self) -> None:
        self.seen: dict[str, list] = {}

    def __call__(self, kind, data) -> None:
        self.seen.setdefault(kind, []).append(data)


def started(world, out=None, speed=0.0) -> tuple[LiveRun, Recorder, threading.Thread]:
    said = Recorder()
    run = LiveRun(world, speed=speed, out=out, publish=said)
    run.command("pause")
    thread = threading.Thread(target=run.run, daemon=True)
    thread.start()
    return run, said, thread


def do(run: LiveRun, op: str, **args) -> None:
    assert run.command(op, **args).wait(10)


def assert_same_run(folder) -> None:
    again = simulate(read_world(folder)).trajectory.arrays()
    kept = read_trajectory(folder).arrays()
    assert again.keys() == kept.keys()
    for key in kept:
        assert again[key].tobytes() == kept[key].tobytes(), key


@pytest.mark.parametrize("model", ["ideal_unicycle", "diff_drive"])
def test_interventions_become_events_and_the_folder_runs_again_the_same(model, tmp_path):
    world = load_world("sweep_line", ["run.duration=200", f"robots.model={model}"])
    run, said, thread = started(world, tmp_path / "live")
    for _ in range(5):
        do(run, "step")
    assert run.k == 5
    y = float(run.sim.observation.state.position[0, 1])
    do(run, "move", robot=0, x=3.0, y=y + 4.0, heading=1.0)
    assert run.k == 5 and run.sim.observation.state.position[0].tolist() == [3.0, y + 4.0]
    do(run, "step")
    do(run, "fail", robot=1)
    assert not run.sim.observation.perception.alive[1]
    do(run, "add", x=3.5, y=y - 3.0, heading=0.0)
    assert run.sim.n == 7 and run.sim.observation.perception.alive[6]
    for _ in range(3):
        do(run, "step")
    run.stop()
    thread.join(30)
    assert run.k == 9
    events = read_world(tmp_path / "live").event
    assert [(e.at, bool(e.move), e.fail, len(e.join)) for e in events] == [(5.0, True, [], 0), (6.0, False, [1], 0),
                                                                          (6.0, False, [], 1)]
    assert read_world(tmp_path / "live").run.duration == 9.0  # stopped: the world cut to what ran
    assert_same_run(tmp_path / "live")
    assert [len(said.seen["scene"]), said.seen["ended"][0]["periods"]] == [2, 9]  # the add: a new team


def test_a_refused_intervention_changes_nothing_and_says_why(tmp_path):
    world = load_world("sweep_obstacle", ["run.duration=100"])
    run, said, thread = started(world)
    do(run, "step")
    before = run.world
    there = run.sim.observation.state.position[2]
    do(run, "move", robot=0, x=1.5, y=14.5)  # inside the obstacle
    do(run, "add", x=float(there[0]), y=float(there[1]))  # onto robot 2
    do(run, "fail", robot=99)
    do(run, "speed", value=50)
    do(run, "move", robot=0, x="here", y=1.0)
    do(run, "restart")
    do(run, "jump")
    run.stop()
    thread.join(30)
    notes = said.seen["refused"]
    assert notes[0] == "move refused: event[0].move[0]: robot 0 at (1.5, 14.5): its disc (radius 0.15 m) overlaps obstacle[0]"
    assert notes[1].startswith("add refused: at (") and "would overlap robot 2's" in notes[1]
    assert notes[2] == "expected a robot index in 0..5, got 99"
    assert notes[3].startswith("speed must be 0 (as fast as possible) or within 0.1..10")
    assert notes[4].startswith("move: bad arguments {'robot': 0, 'x': 'here', 'y': 1.0} (ValueError:")
    assert notes[5] == "restart: bad arguments {} (KeyError: 'seed')"
    assert notes[6] == "unknown command 'jump'"
    assert run.world.event == before.event


def test_a_finished_run_is_written_and_can_restart_with_another_seed(tmp_path):
    world = load_world("consensus_random_66", ["run.duration=5"])
    run, said, thread = started(world, tmp_path / "live")
    do(run, "resume")
    for _ in range(200):
        if run.result is not None:
            break
        thread.join(0.05)
    assert run.result is not None and run.result.status == "ok" and run.k == 10
    assert_same_run(tmp_path / "live")
    do(run, "move", robot=0, x=1.0, y=1.0)
    assert said.seen["refused"][-1] == "the run is over: restart it to intervene"
    do(run, "pause")
    do(run, "restart", seed=7)
    assert run.world.run.seed == 7 and run.k == 0 and not run.finished
    run.stop()
    thread.join(30)
    assert read_world(tmp_path / "live").run.seed == 7


def test_the_run_folder_is_a_world_for_sim2d_run(tmp_path, capsys):
    world = load_world("sweep_join", ["run.duration=30"])
    run, _, thread = started(world, tmp_path / "live")
    for _ in range(3):
        do(run, "step")
    do(run, "move", robot=2, x=2.0, y=1.0)
    run.stop()
    thread.join(30)
    assert main(["run", str(tmp_path / "live"), "--out", str(tmp_path / "again"), "--quiet", "--no-plot"]) == 0
    a, b = read_trajectory(tmp_path / "live").arrays(), read_trajectory(tmp_path / "again").arrays()
    assert all(a[key].tobytes() == b[key].tobytes() for key in a)


def test_a_row_holds_the_period_as_the_docstring_lays_it_out():
    sim = Simulation(load_world("sweep_obstacle", ["run.duration=10"]))
    obs = sim.reset()
    names = frames.metric_names(obs)
    data = frames.row(sim.world, obs, np.where(obs.perception.alive, 1, 0), names)
    k, n, m, rays, flags = map(int, np.frombuffer(data[:20], "<u4"))
    assert (k, n, rays, flags) == (0, 6, 0, frames.TARGETS) and m == obs.perception.neighbours.nnz // 2
    x = np.frombuffer(data[20:20 + 4 * n], "<f4")
    assert np.array_equal(x, obs.state.position[:, 0].astype("<f4"))
    size = 20 + 3 * 4 * n + n + (-n % 4) + 2 * 4 * n + 8 * m + 4 * len(names)
    assert len(data) == size


def test_speed_is_a_real_time_factor():
    assert [check_speed(v) for v in (0, 0.1, 1, 10)] == [0.0, 0.1, 1.0, 10.0]
    for bad in (-1, 0.05, 11):
        with pytest.raises(Refused):
            check_speed(bad)


@pytest.mark.slow
def test_sigterm_ends_sim2d_live_with_its_folder_whole(tmp_path):
    import signal
    import subprocess
    import sys

    out = tmp_path / "live"
    proc = subprocess.Popen([sys.executable, "-m", "sim2d.entry", "live", "sweep_line", "--speed", "10",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout.readline().startswith("sim2d live: sweep_line at http://127.0.0.1:")
    threading.Event().wait(2.0)
    proc.send_signal(signal.SIGTERM)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr
    assert "sweep_line: ok," in stdout and read_trajectory(out).periods > 5
    assert_same_run(out)
