"""The controllers by name, filled where each class is defined (`@CONTROLLERS.register(name)`)."""

from sim2d.types import Registry

CONTROLLERS: Registry[type] = Registry("controller")
