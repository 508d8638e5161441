"""sim2d: a physics-based 2D simulator for teams of robots running decentralized coverage control.

    >>> import sim2d
    >>> world = sim2d.load_world("consensus_random_66", ["run.duration=5"])
    >>> result = sim2d.simulate(world)
    >>> result.status
    'ok'
"""

__version__ = "0.1.0"

from sim2d.output.results import read_summary, read_trajectory, write_run
from sim2d.sim.simulation import RunResult, SimulationError, simulate
from sim2d.world.loading import WorldError, list_worlds, load_world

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
