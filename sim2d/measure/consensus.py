"""Task-independent numbers of a recorded run: spreads, consensus counts, separation, limits reached.

See docs/algorithms.md, "Metrics".
"""

from __future__ import annotations

import numpy as np

from sim2d.measure.series import period_of, settles_below
from sim2d.types import Trajectory, link_rows


def circular_mean(angles: np.ndarray) -> float:
    """Mean direction of a set of angles (rad)."""
    return float(np.arctan2(np.sin(angles).mean(), np.cos(angles).mean()))


def circular_spread(angles: np.ndarray) -> float:
    """Twice the largest angular distance from the circular mean (rad); 0 for one angle.

    For angles whose resultant vanishes (no mean direction) the spread is 2 pi.
    """
    return float(_spreads(angles[None])[0]) if len(angles) > 1 else 0.0


def circular_spreads(angles: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Each row's `circular_spread` of its alive angles ((rows, n) angles and alive; 0 for a row with
    fewer than two alive): the rows whose every angle counts in one pass, each other row alone (each
    row's value is the one `circular_spread` gives, to the bit: a row's sums are the same sums)."""
    count = alive.sum(axis=1)
    spread = np.zeros(len(angles))
    whole = count == angles.shape[1]
    if angles.shape[1] > 1 and whole.any():
        spread[whole] = _spreads(angles[whole])
    for row in np.flatnonzero(~whole & (count > 1)):
        spread[row] = _spreads(angles[row, alive[row]][None])[0]
    return spread


def _spreads(angles: np.ndarray) -> np.ndarray:
    """The circular spread of each row of (rows, m) angles, m >= 2, every angle counted."""
    s, c = np.sin(angles).sum(axis=1), np.cos(angles).sum(axis=1)
    dev = np.angle(np.exp(1j * (angles - np.arctan2(s, c)[:, None])))
    return np.where(np.hypot(s, c) < 1e-12 * angles.shape[1], 2.0 * np.pi, 2.0 * np.abs(dev).max(axis=1))


def spread_series(values: np.ndarray, alive: np.ndarray, circular: bool) -> np.ndarray:
    """Per period: max - min of the alive robots' values (circular spread for angles); 0 with fewer
    than two alive."""
    if circular:
        return circular_spreads(values, alive)
    spread = np.where(alive, values, -np.inf).max(axis=1, initial=-np.inf) - np.where(
        alive, values, np.inf).min(axis=1, initial=np.inf)
    return np.where(alive.sum(axis=1) > 1, spread, 0.0)


def iterations_to_consensus(values: np.ndarray, alive: np.ndarray, tol: float,
                            circular: bool = False) -> int | None:
    """First row k from which the spread stays below `tol` to the end; None if never."""
    return settles_below(spread_series(values, alive, circular), tol)


def iterations_round4(values: np.ndarray, alive: np.ndarray) -> int | None:
    """The report's count: first row at which all alive values agree rounded to 4 decimals."""
    rounded = np.round(values, 4)
    first = rounded[np.arange(len(values)), np.argmax(alive, axis=1)]  # each period's first alive robot's
    agree = np.flatnonzero(np.all(~alive | (rounded == first[:, None]), axis=1))
    return int(agree[0]) if len(agree) else None


SETTLE_PERIODS = 20


def settled(values: np.ndarray, alive: np.ndarray, period: np.ndarray, periods: int = SETTLE_PERIODS) -> bool:
    """Whether the alive robots' values stayed exactly constant over the last `periods` periods (the
    rows of them recorded: `period` holds each row's)."""
    if not len(period) or period[-1] < periods:
        return False
    tail, mask = values[period >= period[-1] - periods], alive[-1]
    return bool((tail[:, mask] == tail[-1, mask]).all())


def _finite_or_none(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def consensus_metrics(traj: Trajectory, tol: float, circular: bool) -> dict[str, float | int | bool | None]:
    """The foundation metrics: spreads, consensus counts and the motion limits seen."""
    final_alive = traj.alive[-1]
    phi = traj.coordination if traj.coordination is not None else traj.heading
    phi_circular = circular or traj.coordination is None
    final_phi = phi[-1][final_alive]
    metrics: dict[str, float | int | bool | None] = {
        "periods": traj.periods,
        "heading_spread": circular_spread(traj.heading[-1][final_alive]),
        "iterations_to_consensus": period_of(traj.period, iterations_to_consensus(phi, traj.alive, tol,
                                                                                    phi_circular)),
        "iterations_round4": period_of(traj.period, iterations_round4(phi, traj.alive)),
        "final_coordination_spread": (circular_spread(final_phi) if phi_circular
                                      else float(np.ptp(final_phi)) if len(final_phi) else 0.0),
        "final_coordination_mean": (None if not len(final_phi) else circular_mean(final_phi) if phi_circular
                                    else float(final_phi.mean())),
        "max_speed": _finite_or_none(np.abs(traj.speed).max(initial=0.0)),
        "max_turn_rate": _finite_or_none(np.abs(traj.turn_rate).max(initial=0.0)),
        "alive_final": int(final_alive.sum()),
    }
    return metrics


def links_beyond_range(traj: Trajectory, radius: float) -> int:
    """How many recorded link-periods joined robots farther apart than `radius` (R_c): links a
    law heard beyond the radio (a Voronoi neighbour's, `Controller.neighbourhood`)."""
    if traj.links is None or not len(traj.links):
        return 0
    period = link_rows(traj.link_offsets)
    gap = traj.position[period, traj.links[:, 0]] - traj.position[period, traj.links[:, 1]]
    return int(np.count_nonzero(gap[:, 0] * gap[:, 0] + gap[:, 1] * gap[:, 1] > radius * radius))
