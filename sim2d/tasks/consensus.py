"""Heading consensus: the robots agree on a common heading (the report's chapters 4 to 6)."""

from __future__ import annotations

from sim2d.tasks.base import TaskBase


class Consensus(TaskBase):
    """Agree on a coordination variable; measured by the task-independent consensus metrics.

    No parameters of its own; `[task] consensus_tolerance` is the spread
    counted as agreement (`iterations_to_consensus`).
    """

    headline = ("iterations_to_consensus", "iterations_round4", "heading_spread",
                "min_separation", "max_speed")
    converged = "iterations_to_consensus"
