"""What a recording of every m-th period ([run] record_every) cannot measure.

The metrics of the final state and the periods until a series settles
(read at the recorded periods) come from the rows recorded. A metric that
needs every period's state (a peak speed, a path, a sweep between two
consecutive periods, the last period's step, a count of periods) would be
measured on a sample of them and come out wrong without saying so; a
decimated run reports it as None instead. Physical robots' obstacle
violations stay: their contact series keep every period.
"""

from __future__ import annotations

from typing import Any

EVERY_PERIOD = frozenset({
    "max_speed", "max_turn_rate", "min_separation", "min_clearance", "links_beyond_range",
    "turning_mean", "turning_worst", "max_heading_step", "retreat_mean", "retreat_worst",
    "periods_across_boundary", "periods_against_boundary", "sweep_speed_error",
})
EVERY_PERIOD_OF_A_TEAM = (".path_length", ".peak_speed", ".peak_turn_rate")  # `name.path_length`, ...


def unmeasured(metrics: dict[str, Any], physical: bool) -> list[str]:
    """The keys of `metrics` that need every period's state (and, for robots outside the physics, the
    obstacle violations, found sweeping between consecutive periods)."""
    return [key for key in metrics
            if key in EVERY_PERIOD or key.endswith(EVERY_PERIOD_OF_A_TEAM)
            or (key == "obstacle_violations" and not physical)]
