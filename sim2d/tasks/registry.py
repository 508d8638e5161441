"""The tasks by name, filled where each class is defined (`@TASKS.register(name)`)."""

from sim2d.types import Registry

TASKS: Registry[type] = Registry("task")
