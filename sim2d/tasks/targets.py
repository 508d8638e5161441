"""Tasks with target points (the base of every task but consensus): every robot has a target point
each period, and the error is its distance to it.

Per recorded period the simulation stores each alive robot's target
(`Trajectory.target`, NaN for the others); the metrics here are computed
from those records: the final and mean error, the periods to form (the
error stays below the tolerance from then on, `sim2d.measure.series`),
turning and retreat, and with events the error before the first one and
the periods to re-form. docs/algorithms.md, "Formation metrics", states them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from sim2d.measure.series import period_of, row_of, settles_below
from sim2d.tasks.base import TaskBase
from sim2d.types import Trajectory, wrap
from sim2d.world.events import event_period
from sim2d.world.schema import MAX_COORDINATE, WorldCheckError


def error_series(traj: Trajectory) -> np.ndarray:
    """Per recorded period, the max distance of an alive robot to its target (NaN with none alive)."""
    err = np.linalg.norm(traj.position - traj.target, axis=-1)
    worst = np.where(traj.alive, err, -np.inf).max(axis=1, initial=-np.inf)
    return np.where(traj.alive.any(axis=1), worst, np.nan)


def smoothness(traj: Trajectory, sweep_direction: float | None) -> dict[str, float]:
    """Per robot total turning, worst single-period heading change, distance moved backwards."""
    turn = np.abs(wrap(np.diff(traj.heading, axis=0)))
    total = turn.sum(axis=0)
    out = {"turning_mean": float(total.mean()), "turning_worst": float(total.max()),
           "max_heading_step": float(turn.max(initial=0.0))}
    if sweep_direction is not None:
        t0 = np.array([np.cos(sweep_direction), np.sin(sweep_direction)])
        back = np.maximum(0.0, -(np.diff(traj.position, axis=0) @ t0)).sum(axis=0)
        out |= {"retreat_mean": float(back.mean()), "retreat_worst": float(back.max())}
    return out


def check_sweep_speed(world, speed: float) -> None:
    """A sweep speed that keeps the team within the world's coordinate bound over the run."""
    reach = abs(speed) * world.run.duration
    if reach > MAX_COORDINATE:
        raise WorldCheckError("task.sweep_speed", f"|sweep_speed| x run.duration = {reach:.3g} m: the team "
                              f"would leave the world's {MAX_COORDINATE:.0e} m bound")


class TargetTask(TaskBase):
    """A task whose robots take up target points; subclasses give `targets` and `shape_metrics`.

    "Formed" means below `task.tolerance`, or `task.physical_tolerance` for
    robots in the physics when the world sets one.
    """

    headline = ("formation_error", "periods_to_form", "min_separation", "max_speed")
    converged = "periods_to_form"

    def shape_metrics(self, traj: Trajectory, position: np.ndarray, alive: np.ndarray
                      ) -> dict[str, Any]:
        """The task's own numbers of the final formation (`position`: the alive robots')."""
        return smoothness(traj, None)

    def metrics(self, trajectory: Trajectory, physical: bool) -> dict[str, Any]:
        """formation_error (final max), its mean, periods to form, re-forming after events."""
        traj, task = trajectory, self.world.task
        alive = traj.alive[-1]
        if not alive.any():
            return {}
        tol = task.physical_tolerance if physical else None
        tol = task.tolerance if tol is None else tol
        series = error_series(traj)
        err = np.linalg.norm(traj.position[-1][alive] - traj.target[-1][alive], axis=1)
        metrics = self.shape_metrics(traj, traj.position[-1][alive], alive)
        metrics["formation_error"] = float(err.max())
        metrics["formation_error_mean"] = float(err.mean())
        metrics["periods_to_form"] = period_of(traj.period, settles_below(series, tol))
        if self.world.event:
            k_event = min(event_period(self.world, e.at) for e in self.world.event)
            row = row_of(traj.period, k_event)
            if 0 < row < len(series):
                metrics["formation_error_before_event"] = float(series[row - 1])
                reformed = period_of(traj.period, settles_below(series, tol, row))
                metrics["periods_to_reform"] = None if reformed is None else reformed - k_event
        return metrics
