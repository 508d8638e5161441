"""Decentralized control laws, registered explicitly by name.

A controller is a class: `__init__(**params)` takes its `[controller]` table
(minus `name`), `reset(n, rng)` is called once before period 0 and
`step(perception) -> Command` once per period. It may expose `coordination`
(the (n,) coordination variables after the last step, with `circular = True`
when they are angles to compare circularly) and `weight_matrix` (the sparse W
of the last step). `message` names what a robot sends its neighbours
("neighbours", a neighbour list, makes the law two-hop; the locality test
reads it). Controllers import numpy, scipy and `sim2d.types` only.
"""

from sim2d.controllers.barrier import Barrier, CorridorSweep
from sim2d.controllers.consensus import Consensus
from sim2d.controllers.quantized import QuantizedHeading
from sim2d.controllers.sweep import Sweep
from sim2d.controllers.weights import SCHEMES
from sim2d.types import Registry

CONTROLLERS: Registry[type] = Registry("controller")
CONTROLLERS.register("consensus")(Consensus)
CONTROLLERS.register("quantized")(QuantizedHeading)
CONTROLLERS.register("sweep")(Sweep)
CONTROLLERS.register("barrier")(Barrier)
CONTROLLERS.register("corridor")(CorridorSweep)

__all__ = ["CONTROLLERS", "SCHEMES", "Barrier", "Consensus", "CorridorSweep", "QuantizedHeading",
           "Sweep"]
