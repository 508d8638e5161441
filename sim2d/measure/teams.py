"""A mixed team's numbers, team by team (`[[team]]`): how far and how fast each team's robots went."""

from __future__ import annotations

import numpy as np

from sim2d.types import Trajectory


def team_metrics(traj: Trajectory, names: tuple[str, ...], team: np.ndarray) -> dict[str, float | int]:
    """Per team `name`: `name.robots`, `name.path_length` (m, the mean over its robots of the distance
    each travelled between recorded periods), `name.peak_speed` (m/s, the largest |forward speed|
    any of its alive robots had at a period) and `name.peak_turn_rate` (rad/s, likewise)."""
    step = np.hypot(*np.diff(traj.position, axis=0).transpose(2, 0, 1)) if len(traj.position) > 1 else None
    out: dict[str, float | int] = {}
    for t, name in enumerate(names):
        mine = team == t
        alive = traj.alive[:, mine]
        out[f"{name}.robots"] = int(mine.sum())
        out[f"{name}.path_length"] = float(step[:, mine].sum(axis=0).mean()) if step is not None else 0.0
        out[f"{name}.peak_speed"] = float(np.abs(traj.speed[:, mine][alive]).max(initial=0.0))
        out[f"{name}.peak_turn_rate"] = float(np.abs(traj.turn_rate[:, mine][alive]).max(initial=0.0))
    return out
