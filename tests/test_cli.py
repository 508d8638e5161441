"""The command line: exit codes, files written, one-line errors."""

from __future__ import annotations

import json
import stat

import pytest

from sim2d.cli import main
from tests.conftest import FAULTY


def test_run_writes_summary_trajectory_and_picture(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "consensus_random_66", "--out", str(out), "--quiet",
                 "--set", "run.duration=5", "--seed", "3"])
    assert code == 0
    assert {p.name for p in out.iterdir()} == {"summary.json", "trajectory.npz", "trajectories.png"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["seed"] == 3
    assert summary["periods"] == 10
    assert (out / "trajectories.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "iterations_to_consensus" in capsys.readouterr().out


def test_bad_world_exits_2_with_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('[run]\nduration = 1.0\n[robots]\ncount = 3\ncomm_range = -1\n'
                   '[robots.deploy]\nposes = [[0,0,0],[1,0,0],[2,0,0]]\n[controller]\nname = "consensus"\n')
    assert main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"sim2d: {bad}: robots.comm_range:")
    assert "\n" not in err
    assert not (tmp_path / "o").exists()


def test_bad_argument_exits_2():
    with pytest.raises(SystemExit) as info:
        main(["run"])
    assert info.value.code == 2
    assert main(["check", "consensus_random_66", "--set", "robots.count"]) == 2


def test_check_and_list(capsys):
    assert main(["check", "consensus_random_66"]) == 0
    assert capsys.readouterr().out.startswith("ok: consensus_random_66 (66 x ideal_unicycle")
    assert main(["list"]) == 0
    listing = capsys.readouterr().out
    for entry in ("consensus_random_66", "consensus", "diff_drive", "ideal_unicycle", "uniform"):
        assert f"  {entry}\n" in listing


def test_a_fault_keeps_results_and_exits_1(tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["run", "consensus_random_66", "--out", str(out), "--quiet",
                 "--set", "controller={name = 'faulty:NanAtPeriod', at = 2}", "--plugin", str(FAULTY),
                 "--set", "run.duration=5"])
    assert code == 1
    assert json.loads((out / "summary.json").read_text())["status"] == "error"
    assert "robot 2 at period 2" in capsys.readouterr().err


def test_a_picture_failure_keeps_results(tmp_path, capsys):
    out = tmp_path / "run"
    out.mkdir()
    (out / "trajectories.png").mkdir()  # cannot be written as a file
    code = main(["run", "consensus_random_66", "--out", str(out), "--quiet",
                 "--set", "run.duration=5"])
    assert code == 1
    assert (out / "summary.json").is_file() and (out / "trajectory.npz").is_file()
    assert "could not draw" in capsys.readouterr().err
    assert stat.S_ISDIR((out / "trajectories.png").stat().st_mode)


def test_compare_in_chunks_gives_the_same_report_as_one_seed_at_a_time(tmp_path):
    args = ["compare", "consensus_random_66", "--set", "controller.rule=vicsek", "--vs",
            "controller.rule=jadbabaie", "--both", "run.duration=10", "--seeds", "0:5", "--quiet"]
    reports = []
    for chunk in ("1", "3"):
        out = tmp_path / f"chunk{chunk}.json"
        assert main([*args, "--chunk", chunk, "--json", str(out)]) == 0
        reports.append(json.loads(out.read_text()))
    assert reports[0] == reports[1]
    assert len(reports[0]["a"]["values"]) == 5


def test_run_warns_when_ideal_robots_drive_through_an_obstacle(tmp_path, capsys):
    world = tmp_path / "through.toml"
    world.write_text('[run]\nduration = 4.0\n[robots]\ncount = 1\nmodel = "ideal_unicycle"\ncomm_range = 1.0\n'
                     'speed = 0.5\n[robots.deploy]\nposes = [[0, 0, 0]]\n[controller]\nname = "faulty:Straight"\n'
                     '[[obstacle]]\npolygon = [[1, -0.5], [1.4, -0.5], [1.4, 0.5], [1, 0.5]]\n')
    code = main(["run", str(world), "--out", str(tmp_path / "o"), "--quiet", "--no-plot",
                 "--plugin", str(FAULTY)])
    assert code == 0  # the run is fine; it says what happened
    err = capsys.readouterr().err
    assert "robots overlapped obstacles or walls by more than 1 cm in" in err
    assert "min_clearance = -0.15 m" in err  # its centre went through: minus its radius


def test_the_headline_says_what_an_overlap_and_a_goal_not_reached_mean(tmp_path, capsys):
    assert main(["run", "sweep_line", "--set", "robots.model=diff_drive", "--set", "run.duration=60",
                 "--quiet", "--no-plot", "--out", str(tmp_path / "r")]) == 0
    said = capsys.readouterr().out
    separation = next(line for line in said.splitlines() if "min_separation" in line)
    assert "two robots' discs overlapped by up to" in separation and "pressed together in the physics" in separation
    assert "periods_to_form = None (not reached in this run)" in said
    assert "spacing_error" in said  # the sweep's own; a barrier has none, and its headline does not list it
    assert main(["run", "barrier_landmarks", "--set", "run.duration=20", "--quiet", "--no-plot", "--out",
                 str(tmp_path / "b")]) == 0
    assert "spacing_error" not in capsys.readouterr().out
