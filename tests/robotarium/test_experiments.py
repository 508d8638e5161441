"""Robotarium experiments written as its published examples are, run on sim2d with only their import
changed (`import rps.robotarium` -> `import sim2d.robotarium`), each checked to reach its goal from
the run folder it leaves. The Robotarium's utilities (`rps.utilities`) are its own, from the
robotarium-python-simulator package."""

from __future__ import annotations

import json
import runpy
from pathlib import Path

import numpy as np
import pytest

from sim2d import read_trajectory

EXPERIMENTS = Path(__file__).parent / "experiments"
ROBOTARIUM_IMPORT = "import rps.robotarium as robotarium"


def run_experiment(name: str, folder: Path, monkeypatch) -> tuple[Path, str]:
    """The experiment `name` with its one line changed, run in `folder`; its run folder and printout."""
    text = (EXPERIMENTS / f"{name}.py").read_text(encoding="utf-8")
    assert text.count(ROBOTARIUM_IMPORT) == 1
    script = folder / f"{name}.py"
    script.write_text(text.replace(ROBOTARIUM_IMPORT, "import sim2d.robotarium as robotarium"), encoding="utf-8")
    monkeypatch.chdir(folder)
    monkeypatch.setenv("SIM2D_ROBOTARIUM_OUT", str(folder / "run"))
    runpy.run_path(str(script), run_name="__main__")
    return folder / "run", script.read_text(encoding="utf-8")


def from_axle(position: np.ndarray, heading: np.ndarray, distance: float = 0.05) -> np.ndarray:
    """Points `distance` ahead of each robot (the single-integrator point of create_si_to_uni_mapping)."""
    return position + distance * np.column_stack([np.cos(heading), np.sin(heading)])


pytestmark = pytest.mark.slow


def test_only_the_import_line_differs(tmp_path, monkeypatch):
    """Every experiment here holds the Robotarium's import once; the run changes that line alone."""
    for path in sorted(EXPERIMENTS.glob("*.py")):
        text = path.read_text(encoding="utf-8")
        changed = text.replace(ROBOTARIUM_IMPORT, "import sim2d.robotarium as robotarium")
        diff = [(a, b) for a, b in zip(text.splitlines(), changed.splitlines(), strict=True) if a != b]
        assert diff == [(ROBOTARIUM_IMPORT, "import sim2d.robotarium as robotarium")], path.name
    assert len(list(EXPERIMENTS.glob("*.py"))) == 6


def test_consensus_on_a_cycle_gathers_the_team(tmp_path, monkeypatch, capsys):
    run, _ = run_experiment("consensus", tmp_path, monkeypatch)
    p = read_trajectory(run).position
    spread = [np.hypot(*(q - q.mean(axis=0)).T).max() for q in (p[0], p[-1])]
    assert spread[0] > 1.0 and spread[1] < 0.4  # 8 robots packed at the barriers' 0.17 m safety radius
    out = capsys.readouterr().out
    assert "Your script will run on the Robotarium" in out or "will run on the Robotarium!" in out
    assert "robot-robot contacts: 0" in out


def test_formation_control_holds_every_edge_length(tmp_path, monkeypatch):
    run, _ = run_experiment("formation_control", tmp_path, monkeypatch)
    traj = read_trajectory(run)
    d, diagonal = 0.4, np.sqrt(5) * 0.4
    edges = {(0, 1): d, (0, 3): d, (0, 5): diagonal, (1, 2): d, (1, 4): d, (2, 3): diagonal, (3, 4): d, (4, 5): d}

    def worst(k: int) -> float:
        xi = from_axle(traj.position[k], traj.heading[k])
        return max(abs(np.linalg.norm(xi[i] - xi[j]) - length) for (i, j), length in edges.items())

    assert worst(0) > 0.3 and worst(-1) < 0.01


def test_go_to_pose_with_the_clf_controller_arrives(tmp_path, monkeypatch):
    run, _ = run_experiment("go_to_pose", tmp_path, monkeypatch)
    traj = read_trajectory(run)
    goals = np.load(tmp_path / "goal_points.npy")
    assert traj.periods < 3000  # the loop ended because every robot was at its pose
    assert np.hypot(*(traj.position[-1] - goals[:2].T).T).max() <= 0.05
    assert np.abs(np.angle(np.exp(1j * (traj.heading[-1] - goals[2])))).max() <= 0.2


def test_leader_follower_visits_the_waypoints_with_the_chain_kept(tmp_path, monkeypatch):
    run, _ = run_experiment("leader_follower", tmp_path, monkeypatch)
    traj = read_trajectory(run)
    assert int(np.load(tmp_path / "visited.npy")) >= 4  # the leader went round all four waypoints
    for k in range(len(traj.t) // 2, len(traj.t), 60):  # the second half: the chain held
        xi = from_axle(traj.position[k], traj.heading[k])
        gaps = np.hypot(*np.diff(xi, axis=0).T)
        assert np.all((gaps > 0.2) & (gaps < 0.45)), (k, gaps)


def test_distance_sensor_avoidance_keeps_off_the_walls(tmp_path, monkeypatch):
    """The robots know the walls only by their distance sensors (with the Robotarium's noise, dropouts
    and outliers): none touches one, and each keeps moving. They do brush past each other side by
    side, which only sensors facing ahead cannot see; sim2d counts it, as the Robotarium cannot."""
    run, _ = run_experiment("distance_sensor_avoidance", tmp_path, monkeypatch)
    traj = read_trajectory(run)
    measured = json.loads((run / "summary.json").read_text())["robotarium"]
    assert measured["wall_contacts"] == 0 and measured["stalls"] == 0
    travelled = np.hypot(*np.diff(traj.position, axis=0).transpose(2, 0, 1)).sum(axis=0)
    assert travelled.min() > 2.0
    assert np.all(np.abs(traj.position[..., 0]) < 1.5) and np.all(np.abs(traj.position[..., 1]) < 0.9)


def test_voronoi_coverage_settles_at_the_centroids(tmp_path, monkeypatch):
    run_experiment("voronoi_coverage", tmp_path, monkeypatch)
    costs = np.load(tmp_path / "costs.npy")
    assert costs[-1] < 0.3 * costs[0]
    assert abs(costs[-100] - costs[-1]) < 1e-3 * costs[-1]  # settled: a centroidal Voronoi configuration
