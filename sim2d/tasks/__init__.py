"""Coverage problems as plugins: one module per task, registered by name.

A world's `[task] kind` names one of `TASKS` (or a task an installed package
registers under the entry-point group `sim2d.tasks`, or a class in a plugin
file the user names). A task is built as `Task(world)`: it validates its
own `[task]` keys and what it needs of the world, tells the robots what
they must know (`info`), gives each alive robot's target point per period,
and measures a run. Adding a task is one module whose class registers
itself (`@TASKS.register("name")`, `sim2d.tasks.registry`) and its import
here (or the same decorator in your own code); see docs/architecture.md,
"Adding a task".
"""

from sim2d.tasks.barrier import Barrier
from sim2d.tasks.blanket import Blanket
from sim2d.tasks.consensus import Consensus
from sim2d.tasks.corridor import Corridor
from sim2d.tasks.formation import Formation
from sim2d.tasks.registry import TASKS
from sim2d.tasks.sweep import Sweep


def converged_metrics() -> tuple[str, ...]:
    """The metrics that count a run as converged, one per registered task (each named once)."""
    return tuple(dict.fromkeys(TASKS.get(name).converged for name in TASKS.names()))


def headline_metrics() -> tuple[str, ...]:
    """Every registered task's headline metrics, each named once."""
    return tuple(dict.fromkeys(m for name in TASKS.names() for m in TASKS.get(name).headline))


__all__ = ["TASKS", "Barrier", "Blanket", "Consensus", "Corridor", "Formation", "Sweep", "converged_metrics",
           "headline_metrics"]
