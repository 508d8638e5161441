"""The robot models by name, filled where each class is defined (`@MODELS.register(name)`)."""

from sim2d.types import Registry

MODELS: Registry[type] = Registry("robot model")
