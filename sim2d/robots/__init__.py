"""Robot models: how a command becomes motion (installed as `sim2d.robots`).

Each model satisfies `sim2d.types.RobotModel`: `Model(spec, poses, space, **params)`
(the params its own `Params` validated from the world's `[robots.MODEL]` table),
a class attribute `physical` (whether it lives in a pymunk space),
`state()`, `advance(command, alive, T, substeps, samples=1)` (returning the
states inside the period the simulation records for frames finer than T)
and `set_present(mask)` (robots not yet present touch nothing). Each model
registers itself by name where it is defined (`@MODELS.register(name)`,
`sim2d.robots.registry`) and is imported here; a world may also name one an installed
package registers, or a class in a plugin file the user names
(docs/architecture.md, "Adding a robot model").
"""

from sim2d.robots.bicycle import Bicycle, IdealBicycle
from sim2d.robots.diff_drive import DiffDrive
from sim2d.robots.holonomic import Holonomic
from sim2d.robots.ideal_unicycle import IdealUnicycle
from sim2d.robots.registry import MODELS

__all__ = ["MODELS", "Bicycle", "DiffDrive", "Holonomic", "IdealBicycle", "IdealUnicycle"]
