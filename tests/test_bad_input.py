"""Every bad input of the command line is one line and exit 2; faults say their cause; signals keep results.

One case per class of the hardening issue, through `sim2d.cli.main` as a
user types it (in-process; the signal tests run `sim2d` as a process).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from sim2d import progress
from sim2d.cli import main
from sim2d.output.render import _cause
from tests.conftest import FAULTY

SIM2D = str(Path(sys.executable).with_name("sim2d"))
BIG_REGION = "robots.deploy.region=[[0, 0], [1e9, 0], [1e9, 1e9], [0, 1e9]]"

CASES = [  # (arguments, what the one line says)
    (["check", "sweep_line", "--set", "run.seed=-1"], "run.seed: Input should be greater than or equal to 0"),
    (["run", "sweep_line", "--seed", "-1"], "run.seed: Input should be greater than or equal to 0"),
    (["check", "sweep_line", "--set", "run.duration=1e300"], "more than 1e+12"),
    (["check", "sweep_line", "--set", "run.control_period=1e-12", "--set", "run.physics_dt=1e-12"],
     "control periods, more than 1e+12"),
    (["check", "sweep_line", "--set", "robots.model=diff_drive", "--set", "run.physics_dt=1e-300"],
     "run.physics_dt: control_period / physics_dt = 1e+300 physics steps per control period"),
    (["check", "sweep_line", "--set", "robots.radius=1e308"], "robots.radius: Input should be less than"),
    (["check", "consensus_random_66", "--set", "robots.count=10000000000", "--set", BIG_REGION],
     "robots.count: this run needs about"),
    (["check", "consensus_random_66", "--set", "robots.count=1000000", "--set", "robots.radius=0.01", "--set",
      "robots.deploy.region=[[0, 0], [100, 0], [100, 100], [0, 100]]"],
     "robots.comm_range: this run needs about 459 GiB (the robots' links: about 3.08e+08 a period"),
    (["check", "sweep_line", "--set", "task.spacing=nan"], "task.spacing: Input should be a finite number"),
    (["check", "sweep_line", "--set", "task.sweep_speed=inf"], "task.sweep_speed: Input should be a finite"),
    (["check", "sweep_line", "--set", 'robots.count="6"'], "robots.count: Input should be a valid integer"),
    (["check", "sweep_line", "--set", "robots.count=true"], "robots.count: Input should be a valid integer"),
    (["check", "sweep_line", "--set", 'robots.deploy.connected="yes"'], "Input should be a valid boolean"),
    (["check", "sweep_line", "--set", "robots.radius=true"], "robots.radius: Input should be a valid number"),
    (["check", "sweep_line", "--set", "robots.speed=1e8"], "robots.speed: |speed| x run.duration"),
    (["check", "barrier_landmarks", "--set", "landmark.1.at=[1e-300, 0]"], "must be at least 1e-06 m apart"),
    (["check", "sweep_line", "--set", "robots.deploy.heading=[0, 1e300]"], "robots.deploy.heading"),
    (["check", "sweep_line", "--set", "x=" + "[" * 40 + "]" * 40], "nested more than 32 levels deep"),
    (["render", "no_such_run", "--out", "x.mp4"], "no_such_run: not a run folder (no such folder"),
    (["figures", "no_such_run"], "no_such_run: not a run folder"),
    (["render", "RUN", "--out", "x.mp4", "--fps", "0"], "argument --fps: expected a positive float, got 0"),
    (["render", "RUN", "--out", "x.mp4", "--frame-period", "-1"], "expected a positive float, got -1"),
    (["render", "RUN", "--out", "x.mp4", "--width", "301", "--height", "201"],
     "an MP4 needs an even width and height, got 301 x 201"),
    (["render", "RUN", "--out", "x.mp4", "--width", "100000", "--height", "100000"],
     "argument --width: expected at most 8192 pixels, got 100000"),
    (["figures", "RUN", "--height", "9000"], "argument --height: expected at most 8192 pixels, got 9000"),
    (["run", "sweep_line", "--out", "FILE"], "exists and is not a folder"),
    (["batch", "sweep_line", "--out", "FILE", "--seeds", "0:2"], "exists and is not a folder"),
    (["batch", "sweep_line", "--out", "b", "--chunk", "0"], "argument --chunk: expected a positive int, got 0"),
    (["compare", "sweep_line", "--chunk", "-3"], "argument --chunk: expected a positive int, got -3"),
    (["run", "sweep_line", "--out", "FILE/run"], "cannot create the folder: Not a directory"),
    (["batch", "sweep_line", "--out", "b", "--seeds=-3:2"], "--seeds: seeds are 0 or more"),
    (["batch", "sweep_line", "--out", "b", "--seeds", "0:1000000000"],
     "0:1000000000 holds 1,000,000,000 seeds, more than 1,000,000"),
    (["batch", "sweep_line", "--out", "b", "--seeds", "0:2", "--grid", "controller.bogus=1,2"],
     "--grid controller.bogus=1: controller.bogus: unknown parameter of 'sweep'"),
    (["batch", "sweep_line", "--out", "b", "--seeds", "0:2", "--grid", "robots.speed=fast,0.1"],
     "--grid robots.speed=fast: robots.speed: Input should be a valid number"),
    (["compare", "sweep_line", "--seeds=-1:3"], "--seeds: seeds are 0 or more"),
    # each robot model's own table
    (["check", "sweep_obstacle", "--set", 'robots.diff_drive.slow_while_turning="yes"'],
     "robots.diff_drive.slow_while_turning: Input should be a valid boolean (got 'yes')"),
    (["check", "sweep_line", "--set", "robots.bicycle.min_turn_radius=-1"],
     "robots.bicycle.min_turn_radius: Input should be greater than 0"),
    (["check", "sweep_line", "--set", "robots.diff_drive.min_turn_radius=1"], "robots.diff_drive.min_turn_radius: unknown key"),
    (["check", "sweep_line", "--set", "robots.tank.gears=3"], "robots.tank: unknown key: not a robot model's table"),
    (["check", "sweep_line", "--set", "robots.slow_while_turning=true"],
     "robots.slow_while_turning: unknown key (a robot model's own parameters are a table named after it"),
    # every law's and task's own parameters, as strictly as the world schema
    (["check", "blanket_lloyd", "--set", 'task.density=[{at = [1, 1], sigma = "1", weight = 1}]'],
     "task.density[0].sigma: Input should be a valid number (got '1')"),
    (["check", "blanket_lloyd", "--set", "task.density=[{at = [1, 1], sigma = 1e300, weight = 1}]"],
     "task.density[0].sigma: Input should be less than or equal to 1000000000"),
    (["check", "blanket_lloyd", "--set", "task.coverage_tolerance=true"],
     "task.coverage_tolerance: Input should be a valid number (got True)"),
    (["check", "formation_wedge", "--set", "task.spacing=inf"], "task.spacing: Input should be a finite number"),
    (["check", "formation_wedge", "--set", 'controller.leader="false"'],
     "controller.leader: Input should be a valid boolean (got 'false')"),
    (["check", "blanket_lattice_square", "--set", 'controller.hold="no"'],
     "controller.hold: Input should be a valid boolean (got 'no')"),
    (["check", "blanket_vff", "--set", "controller.attraction=1e300"],
     "controller.attraction: Input should be less than or equal to 1000000"),
    (["check", "blanket_lloyd", "--set", "controller.cells=limited", "--set", "controller.cell_range=inf"],
     "controller.cell_range: Input should be a finite number"),
    (["check", "barrier_landmarks", "--set", 'controller.gain="0.5"'],
     "controller.gain: Input should be a valid number (got '0.5')"),
    (["check", "blanket_lattice_square", "--set", "controller.hold=1", "--set", "controller.arrival=-1"],
     "controller.hold: Input should be a valid boolean (got 1) (and 1 more: controller.arrival: Input "
     "should be greater than 0"),
    (["compare", "sweep_line", "--seeds", "5,-2"], "--seeds: seeds are 0 or more"),
]


@pytest.fixture
def place(tmp_path, monkeypatch):
    """A working folder with a file FILE, an empty folder EMPTY and a finished run RUN."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "FILE").write_text("not a folder")
    (tmp_path / "EMPTY").mkdir()
    assert main(["run", "consensus_complete_12", "--out", "RUN", "--quiet", "--no-plot"]) == 0
    return tmp_path


def exit_code(args: list[str]) -> int:
    """What `sim2d ARGS` exits with (argument errors end in SystemExit, as from the shell)."""
    try:
        return main(args)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize(("args", "message"), CASES, ids=[" ".join(a)[:60] for a, _ in CASES])
def test_a_bad_input_is_one_line_and_exit_2(place, capsys, args, message):
    capsys.readouterr()
    code = exit_code(args)
    err = capsys.readouterr().err
    assert code == 2
    assert err.count("\n") == 1 and message in err, err


def test_deeply_nested_toml_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text("x = " + "[" * 5000 + "]" * 5000 + "\n")
    assert main(["check", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nested more than 32 levels deep" in err


def test_an_empty_run_folder_is_one_line(place, capsys):
    assert main(["render", "EMPTY", "--out", "x.gif"]) == 2
    assert "EMPTY: not a run folder (no summary.json or trajectory.npz" in capsys.readouterr().err


@pytest.mark.slow
def test_an_unreachable_scheduler_is_one_line(tmp_path, capsys):
    started = time.monotonic()
    code = main(["batch", "consensus_complete_12", "--out", str(tmp_path / "b"), "--seeds", "0:2",
                 "--scheduler", "tcp://127.0.0.1:1", "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and err.count("\n") == 1 and "cannot reach the Dask scheduler" in err
    assert time.monotonic() - started < 30


def test_render_faults_name_their_cause(place, capsys):
    assert main(["render", "RUN", "--out", "/proc/sim2d/x.mp4", "--quiet"]) == 2
    assert "cannot create the folder" in capsys.readouterr().err
    ffmpeg = ("[vost#0:0/libx264 @ 0x5] Error submitting a packet to the muxer: No space left on device\n"
              "    Last message repeated 1 times\n[out#0/mp4 @ 0x5] Error muxing a packet\n")
    assert _cause(BrokenPipeError(32, "Broken pipe"), ffmpeg) == \
        "Error submitting a packet to the muxer: No space left on device"
    assert _cause(BrokenPipeError(32, "Broken pipe"), "[libx264 @ 0x1] width not divisible by 2 (301x201)\n") \
        == "width not divisible by 2 (301x201)"
    assert _cause(PermissionError(13, "Permission denied"), "") == "Permission denied"


def test_non_finite_numbers_keep_the_summary(tmp_path):
    """A controller parameter of NaN reaches summary.json as the string "nan", and the folder is whole."""
    out = tmp_path / "run"
    code = main(["run", "consensus_complete_12", "--plugin", str(FAULTY), "--quiet", "--no-plot", "--out", str(out),
                 "--set", "controller={name = 'faulty:FailsForSomeSeeds', gain = nan}"])
    summary = json.loads((out / "summary.json").read_text())
    assert code in (0, 1) and summary["controller"]["gain"] == "nan"


def test_progress_lines_when_stderr_is_not_a_terminal(capsys, monkeypatch, tmp_path):
    monkeypatch.setattr(progress, "LOG_SECONDS", 0.0)
    assert main(["run", "sweep_line", "--out", str(tmp_path / "r"), "--no-plot", "--set", "run.duration=50"]) == 0
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("sweep_line: ")]
    assert lines[0].startswith("sweep_line: 1/50 periods (2%)") and "sweep_line: 50/50 periods (100%)" in lines[-1]


def _signal_at(marker: Path, args: list[str], sig: int) -> tuple[int, str]:
    """Run `sim2d ARGS`, send `sig` as soon as the file `marker` appears; (exit code, stderr)."""
    run = subprocess.Popen([SIM2D, *args], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not marker.exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    run.send_signal(sig)
    return run.wait(timeout=120), run.communicate()[1]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_while_the_run_is_built_waits_for_its_first_period(tmp_path, sig):
    out, marker = tmp_path / "run", tmp_path / "building"
    code, err = _signal_at(marker, ["run", "consensus_complete_12", "--plugin", str(FAULTY), "--quiet",
                                    "--no-plot", "--out", str(out), "--set",
                                    f"controller={{name = 'faulty:SlowStart', marker = '{marker}', seconds = 2.0}}"],
                           sig)
    summary = json.loads((out / "summary.json").read_text())
    assert code == 1 and summary["status"] == "interrupted" and summary["error"].endswith("at period 0")
    assert summary["metrics"]["periods"] == 0 and sorted(os.listdir(out)) == ["summary.json", "trajectory.npz"]
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("sim2d: run stopped:")


@pytest.mark.slow
def test_a_signal_while_the_results_are_written_keeps_the_finished_run(tmp_path):
    out, marker = tmp_path / "run", tmp_path / "measuring"
    code, err = _signal_at(marker, ["run", "consensus_complete_12", "--plugin", str(FAULTY), "--quiet",
                                    "--out", str(out), "--set",
                                    f"task={{kind = 'faulty:SlowMeasures', marker = '{marker}', seconds = 1.0}}"],
                           signal.SIGTERM)
    summary = json.loads((out / "summary.json").read_text())
    assert code == 1 and summary["status"] == "ok" and summary["metrics"]["periods"] == summary["periods"] == 20
    assert sorted(os.listdir(out)) == ["summary.json", "trajectory.npz"]  # whole, no temporaries, no picture
    assert err.strip().splitlines()[-1].startswith("sim2d: terminated by SIGTERM after the run: its folder is whole")


@pytest.mark.slow
def test_ctrl_c_while_drawing_keeps_the_results_and_exits_1(tmp_path):
    out = tmp_path / "run"
    code, err = _signal_at(out / "trajectories.png", ["run", "sweep_line", "--quiet", "--out", str(out),
                                                      "--figures", "--render", str(tmp_path / "v.mp4")],
                           signal.SIGINT)  # the first picture is drawn: the figures and the video follow
    assert code == 1 and json.loads((out / "summary.json").read_text())["status"] == "ok"
    assert "Traceback" not in err and err.strip().splitlines()[-1].startswith("sim2d: interrupted while drawing")


def _catches(pid: int, sig: int) -> bool:
    """Whether process `pid` has a handler for `sig` (its SigCgt mask, Linux)."""
    status = Path(f"/proc/{pid}/status").read_text()
    caught = int(next(line for line in status.splitlines() if line.startswith("SigCgt:")).split()[1], 16)
    return bool(caught >> (sig - 1) & 1)


@pytest.mark.slow
def test_a_file_that_cannot_be_written_is_named_and_leaves_no_temporary(tmp_path):
    """A write that fails part-way (here a file-size limit, as a full disk fails it): one line naming the
    file, exit 1, and no temporary left behind."""
    import resource

    out = tmp_path / "run"

    def small_files() -> None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))

    run = subprocess.run([SIM2D, "run", "consensus_random_66", "--quiet", "--no-plot", "--out", str(out)],
                         capture_output=True, text=True, preexec_fn=small_files, timeout=120)
    assert run.returncode == 1
    assert run.stderr.strip() == f"sim2d: {out / 'trajectory.npz'}: File too large", run.stderr
    assert os.listdir(out) == []


@pytest.mark.slow
def test_a_signal_before_anything_ran_is_one_line():
    run = subprocess.Popen([SIM2D, "list"], stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    while not _catches(run.pid, signal.SIGTERM):  # the entry point has started: the command line is
        time.sleep(0.001)  # still being imported (for about a second)
    run.send_signal(signal.SIGTERM)
    err = run.communicate(timeout=60)[1]
    assert (run.returncode, err.strip()) == (130, "sim2d: terminated by SIGTERM before anything ran")


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_keeps_what_was_run(tmp_path, sig):
    out = tmp_path / "run"
    run = subprocess.Popen([SIM2D, "run", "sweep_arbitrary", "--set", "robots.model=diff_drive", "--quiet",
                            "--no-plot", "--out", str(out)], stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not out.exists() and time.monotonic() < deadline:  # the folder is made as the run starts
        time.sleep(0.05)
    time.sleep(1.0)
    run.send_signal(sig)
    err = run.communicate(timeout=60)[1]
    summary = json.loads((out / "summary.json").read_text())
    assert run.returncode == 1 and summary["status"] == "interrupted"
    reason = "terminated by SIGTERM" if sig == signal.SIGTERM else "interrupted"
    assert summary["error"].startswith(f"{reason} at period ")
    assert 0 <= summary["metrics"]["periods"] < 2600  # period 0 when the signal came as the run was built
    assert err.strip().splitlines()[-1].startswith("sim2d: run stopped:")
    assert os.path.getsize(out / "trajectory.npz") > 0


def _rewrite(npz: Path, **change) -> None:
    """The run's arrays again, with `change` (None drops an array)."""
    with np.load(npz) as data:
        arrays = {k: data[k] for k in data.files}
    for key, value in change.items():
        if value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    np.savez(npz, **arrays)


def _claims_a_trillion_periods(npz: Path) -> None:
    """A position.npy whose header says 10^12 periods, in front of a few bytes."""
    import zipfile

    header = {"descr": "<f8", "fortran_order": False, "shape": (10**12, 12, 2)}
    with zipfile.ZipFile(npz, "a") as archive, archive.open("position.npy", "w", force_zip64=True) as fh:
        np.lib.format.write_array_header_1_0(fh, header)
        fh.write(b"\0" * 64)


DAMAGES = {  # how a run folder's trajectory.npz is damaged: what the one line says
    "truncated": (lambda f: f.write_bytes(f.read_bytes()[: f.stat().st_size // 2]), "not a readable trajectory"),
    "not a zip": (lambda f: f.write_bytes(os.urandom(5000)), "not a readable trajectory archive"),
    "no position": (lambda f: _rewrite(f, position=None), "no position (not a sim2d trajectory"),
    "misshapen": (lambda f: _rewrite(f, position=np.zeros((21, 12, 3))),
                  "position has shape (21, 12, 3), expected (periods + 1, robots, 2)"),
    "short heading": (lambda f: _rewrite(f, heading=np.zeros((5, 12))),
                      "heading has shape (5, 12), expected (21, 12) for 20 periods of 12 robots"),
    "NaN position": (lambda f: _rewrite(f, position=np.full((21, 12, 2), float("nan"))),
                     "the position of robot 0, alive, is not finite at period 0"),
    "a trillion periods": (lambda f: (_rewrite(f, position=None), _claims_a_trillion_periods(f)),
                           "position.npy is damaged: its header claims 192,000,000,000,000 bytes"),
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_run_folder_is_one_line_naming_the_file(place, capsys, damage):
    import shutil

    shutil.copytree(place / "RUN", place / "BAD")
    spoil, message = DAMAGES[damage]
    spoil(place / "BAD" / "trajectory.npz")
    for args in (["render", "BAD", "--out", "x.gif", "--quiet"], ["figures", "BAD"]):
        capsys.readouterr()
        assert exit_code(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "BAD/trajectory.npz: " in err and message in err, err


PARQUET_DAMAGES = {
    "truncated": (lambda f: f.write_bytes(f.read_bytes()[:100]), "not a readable Parquet table"),
    "random": (lambda f: f.write_bytes(os.urandom(3000)), "not a readable Parquet table"),
    "no rows": (lambda f: pq.write_table(pa.table({"status": pa.array([], "string")}), f), "holds no rows"),
    "no status": (lambda f: pq.write_table(pa.table({"seed": [0, 1]}), f), "no status column (not a sim2d batch"),
}


@pytest.mark.parametrize("damage", PARQUET_DAMAGES)
def test_a_damaged_batch_table_is_one_line_naming_the_file(tmp_path, capsys, damage):
    table = tmp_path / "results.parquet"
    pq.write_table(pa.table({"seed": [0, 1], "status": ["ok", "ok"], "periods_to_form": [3, 4]}), table)
    spoil, message = PARQUET_DAMAGES[damage]
    spoil(table)
    assert exit_code(["figures", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"{table}: {message}" in err, err
