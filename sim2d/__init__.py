"""sim2d: a physics-based 2D simulator for teams of robots running decentralized coverage control.

    >>> import sim2d
    >>> world = sim2d.load_world("consensus_random_66", ["run.duration=5"])
    >>> result = sim2d.simulate(world)
    >>> result.status
    'ok'
"""

__version__ = "0.1.0"

from sim2d.engine import RunResult, SimulationError, simulate
from sim2d.loading import WorldError, list_worlds, load_world
from sim2d.results import read_summary, read_trajectory, write_run

__all__ = [
    "RunResult",
    "SimulationError",
    "WorldError",
    "__version__",
    "list_worlds",
    "load_world",
    "read_summary",
    "read_trajectory",
    "simulate",
    "write_run",
]
