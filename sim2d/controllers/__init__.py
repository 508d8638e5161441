"""Decentralized control laws by name (installed as `sim2d.controllers`): each registers itself where it is
defined (`@CONTROLLERS.register(name)`, `sim2d.controllers.registry`), and is imported here.

A controller satisfies `sim2d.types.Controller`: `__init__(**params)` takes
its `[controller]` table (minus `name`), `reset(n, rng)` is called once
before period 0 and `step(perception) -> Command` once per period;
`message` names what a robot sends its neighbours ("neighbours", a
neighbour list, makes the law two-hop; the locality check reads it). It may
also be `Coordinating` (`coordination`, the (n,) coordination variables
after the last step, and `circular`, whether they are angles) and a
`WeightMatrixSource` (`weight_matrix`, the sparse W of the last step).
Controllers import numpy, scipy, shapely, `sim2d.types` and the leaf
modules `sim2d.lattice`, `sim2d.shapes` and `sim2d.density` only
(docs/architecture.md, "Adding a controller").
"""

from sim2d.controllers.barrier import Barrier
from sim2d.controllers.consensus import Consensus
from sim2d.controllers.corridor import CorridorSweep
from sim2d.controllers.external import External
from sim2d.controllers.forces import VirtualForces
from sim2d.controllers.formation import FormationBuilding
from sim2d.controllers.lattice import TriangularLattice
from sim2d.controllers.lloyd import Lloyd
from sim2d.controllers.quantized import QuantizedHeading
from sim2d.controllers.registry import CONTROLLERS
from sim2d.controllers.sweep import Sweep
from sim2d.controllers.weights import SCHEMES

__all__ = ["CONTROLLERS", "SCHEMES", "Barrier", "Consensus", "CorridorSweep", "External", "FormationBuilding",
           "Lloyd", "QuantizedHeading", "Sweep", "TriangularLattice", "VirtualForces"]
