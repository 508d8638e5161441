"""Registries and folders stay in sync; names are unique."""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import subprocess
import sys

import pytest

from sim2d import controllers, robots
from sim2d.types import Registry


def classes_with(package, method: str) -> set[type]:
    found = set()
    for info in pkgutil.iter_modules(package.__path__):
        module = importlib.import_module(f"{package.__name__}.{info.name}")
        for _, obj in inspect.getmembers(module, inspect.isclass):
            public = not obj.__name__.startswith("_")  # private bases are not plugins
            if public and obj.__module__ == module.__name__ and hasattr(obj, method):
                found.add(obj)
    return found


def registered(registry: Registry) -> set[type]:
    return {registry.get(name) for name in registry.names()}


def test_every_controller_in_the_folder_is_registered():
    assert classes_with(controllers, "step") == registered(controllers.CONTROLLERS)


def test_every_robot_model_in_the_folder_is_registered():
    assert classes_with(robots, "advance") == registered(robots.MODELS)


def test_every_weighting_scheme_is_registered():
    assert classes_with(controllers, "weights") == registered(controllers.SCHEMES)


def test_duplicate_names_are_errors():
    reg: Registry[type] = Registry("thing")
    reg.register("a")(int)
    with pytest.raises(ValueError, match="duplicate thing name 'a'"):
        reg.register("a")(float)
    with pytest.raises(KeyError, match="known: a"):
        reg.get("b")


@pytest.mark.parametrize("module", ["robots.diff_drive", "robots.limits", "controllers.sweep", "sim2d.types"])
def test_every_room_imports_first_without_a_cycle(module):
    subprocess.run([sys.executable, "-c", f"import {module}"], check=True)
