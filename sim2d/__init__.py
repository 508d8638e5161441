"""sim2d: a physics-based 2D simulator for teams of robots running decentralized coverage control.

    >>> import sim2d
    >>> world = sim2d.load_world("consensus_random_66", ["run.duration=5"])
    >>> result = sim2d.simulate(world)
    >>> result.status
    'ok'

The names below are loaded on first use, so `import sim2d` (and
`import sim2d.types`, for a plugin author) loads neither pymunk, shapely,
scipy nor pydantic until something needs them.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS = {
    "Batch": "sim2d.sim.simulation",
    "Simulation": "sim2d.sim.simulation",
    "Observation": "sim2d.sim.simulation",
    "Observations": "sim2d.sim.simulation",
    "RunResult": "sim2d.sim.simulation",
    "SimulationError": "sim2d.sim.simulation",
    "simulate": "sim2d.sim.simulation",
    "generate": "sim2d.world.generate",
    "check_controller": "sim2d.sim.checks",
    "check_model": "sim2d.sim.checks",
    "PluginCheckError": "sim2d.sim.checks",
    "WorldError": "sim2d.world.loading",
    "list_worlds": "sim2d.world.loading",
    "load_world": "sim2d.world.loading",
    "load_plugin": "sim2d.plugins",
    "read_summary": "sim2d.output.results",
    "read_trajectory": "sim2d.output.results",
    "read_world": "sim2d.output.results",
    "write_run": "sim2d.output.results",
}

__all__ = [
    "Batch",
    "Observation",
    "Observations",
    "PluginCheckError",
    "RunResult",
    "Simulation",
    "SimulationError",
    "WorldError",
    "__version__",
    "check_controller",
    "check_model",
    "generate",
    "list_worlds",
    "load_plugin",
    "load_world",
    "read_summary",
    "read_trajectory",
    "read_world",
    "simulate",
    "write_run",
]

if TYPE_CHECKING:
    from sim2d.output.results import read_summary, read_trajectory, read_world, write_run
    from sim2d.plugins import load_plugin
    from sim2d.sim.checks import PluginCheckError, check_controller, check_model
    from sim2d.sim.simulation import (
        Batch,
        Observation,
        Observations,
        RunResult,
        Simulation,
        SimulationError,
        simulate,
    )
    from sim2d.world.generate import generate
    from sim2d.world.loading import WorldError, list_worlds, load_world


def __getattr__(name: str) -> Any:
    """Load a public name from its module on first use."""
    if name not in _EXPORTS:
        raise AttributeError(f"module 'sim2d' has no attribute {name!r}")
    value = getattr(importlib.import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_EXPORTS))
