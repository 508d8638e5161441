"""`sim2d export robotarium WORLD`: a shipped law as a self-contained Robotarium experiment, run on
`sim2d.robotarium` (its one import changed) and on the Robotarium's own simulator, reaching the task's
own tolerance in the scaled world."""

from __future__ import annotations

import ast
import runpy

import numpy as np
import pytest

from sim2d import read_trajectory
from sim2d.cli import main
from sim2d.robotarium.export import arena_world
from sim2d.world.loading import build_task, load_world

LAWS = ["consensus_two_cliques", "formation_wedge", "blanket_lloyd", "barrier_landmarks"]


def export(name: str, folder) -> str:
    path = folder / f"{name}_experiment.py"
    assert main(["export", "robotarium", name, "--out", str(path)]) == 0
    return path.read_text(encoding="utf-8")


def task_error(name: str, position: np.ndarray, heading: np.ndarray) -> tuple[float, float]:
    """(the task's error at the final poses, its tolerance for physical robots), in the scaled world."""
    arena, _ = arena_world(load_world(name))
    if arena.controller.name == "consensus":
        mean = np.angle(np.exp(1j * heading).sum())
        return float(np.abs(np.angle(np.exp(1j * (heading - mean)))).max()), arena.task.consensus_tolerance
    target = build_task(arena).targets(position)
    return float(np.hypot(*(position - target).T).max()), arena.task.physical_tolerance


@pytest.mark.slow
@pytest.mark.parametrize("name", LAWS)
def test_an_exported_law_reaches_its_tolerance_on_sim2d(name, tmp_path, monkeypatch):
    text = export(name, tmp_path)
    imported = {alias.name for node in ast.walk(ast.parse(text)) if isinstance(node, ast.Import | ast.ImportFrom)
                for alias in (node.names if isinstance(node, ast.Import) else [ast.alias(node.module)])}
    assert imported == {"numpy", "rps.robotarium", "rps.utilities.barrier_certificates"}  # no sim2d
    script = tmp_path / "on_sim2d.py"
    script.write_text(text.replace("import rps.robotarium as robotarium", "import sim2d.robotarium as robotarium"))
    monkeypatch.setenv("SIM2D_ROBOTARIUM_OUT", str(tmp_path / "run"))
    runpy.run_path(str(script), run_name="__main__")
    traj = read_trajectory(tmp_path / "run")
    error, tolerance = task_error(name, traj.position[-1], traj.heading[-1])
    assert error <= tolerance, (error, tolerance)
    start, _ = task_error(name, traj.position[0], traj.heading[0])
    assert start > 10 * tolerance  # it had somewhere to go


@pytest.mark.slow
def test_an_exported_law_runs_on_the_robotariums_own_simulator(tmp_path, monkeypatch, capsys):
    """The barrier script as written (its import unchanged) on rps.robotarium: it runs, and its
    kinematic unicycles reach the same tolerance."""
    import rps.robotarium

    poses = []
    step = rps.robotarium.Robotarium.step

    def recorded(self):
        poses.append(np.array(self.poses, copy=True))
        step(self)

    monkeypatch.setattr(rps.robotarium.Robotarium, "step", recorded)
    runpy.run_path(_write(tmp_path), run_name="__main__")
    error, tolerance = task_error("barrier_landmarks", poses[-1][:2].T, poses[-1][2])
    assert error <= tolerance
    assert "##### DEBUG OUTPUT #####" in capsys.readouterr().out


def _write(folder) -> str:
    path = folder / "barrier.py"
    path.write_text(export("barrier_landmarks", folder), encoding="utf-8")
    return str(path)


@pytest.mark.parametrize(("name", "key"), [("sweep_line", "controller.name"), ("consensus_path_4", "controller.weights"),
                                           ("consensus_random_66", "robots.count"), ("barrier_obstacle", "obstacle")])
def test_what_the_export_cannot_carry_is_one_line_naming_the_key(name, key, tmp_path, capsys):
    assert main(["export", "robotarium", name, "--out", str(tmp_path / "x.py")]) == 2
    err = capsys.readouterr().err
    assert f": {key}: " in err and err.count("\n") == 1
    assert not (tmp_path / "x.py").exists()
