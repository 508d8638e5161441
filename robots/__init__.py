"""Robot models: how a command becomes motion.

Each model is a class `Model(spec, poses, space)` with a class attribute
`physical` (whether it lives in a pymunk space), `state() -> RobotState` and
`advance(command, alive, T, substeps, samples=1) -> list[RobotState]` (the
states at j T / samples inside the period, 0 < j < samples, which the engine
records for frames finer than T), and, for worlds where robots join,
`set_present(mask)` (robots not yet present must touch nothing). Models are
registered here by name, explicitly; a world may also name a user's class as
`package.module:Class`.
"""

from sim2d.robots.diff_drive import DiffDrive
from sim2d.robots.ideal_unicycle import IdealUnicycle
from sim2d.types import Registry

MODELS: Registry[type] = Registry("robot model")
MODELS.register("diff_drive")(DiffDrive)
MODELS.register("ideal_unicycle")(IdealUnicycle)

__all__ = ["MODELS", "DiffDrive", "IdealUnicycle"]
