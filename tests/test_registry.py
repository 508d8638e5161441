"""Registries and folders stay in sync; names are unique; every module imports first without a cycle."""

from __future__ import annotations

import importlib
import importlib.util
import inspect
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import sim2d
from sim2d import controllers, robots, tasks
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


def test_every_task_module_is_registered():
    found = {cls for cls in classes_with(tasks, "metrics") if cls.__module__.split(".")[-1]
             not in ("base", "targets")}  # the shared bases are not tasks
    shipped = {cls for cls in registered(tasks.TASKS) if cls.__module__.startswith("sim2d.tasks.")}
    assert found == shipped  # (a test module may register a toy task of its own)


def test_duplicate_names_are_errors():
    reg: Registry[type] = Registry("thing")
    reg.register("a")(int)
    with pytest.raises(ValueError, match="duplicate thing name 'a'"):
        reg.register("a")(float)
    with pytest.raises(KeyError, match="known: a"):
        reg.get("b")


def all_modules() -> list[str]:
    names = ["sim2d"]
    for info in pkgutil.walk_packages(sim2d.__path__, "sim2d."):
        names.append(info.name)
    return sorted(names)


def module_imports(module: str, modules: set[str]) -> set[str]:
    """The sim2d modules `module` imports when it is imported (its top-level imports; an import inside
    a function runs later, when the function does)."""
    import ast

    tree = ast.parse(Path(importlib.util.find_spec(module).origin).read_text(encoding="utf-8"))
    found = set()
    for node in tree.body:  # module level only
        if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("sim2d"):
            for alias in node.names:  # `from sim2d.x import y`: module x.y if there is one, else x
                found.add(f"{node.module}.{alias.name}" if f"{node.module}.{alias.name}" in modules
                          else node.module)
        elif isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.startswith("sim2d")}
    return found & modules


def cycles_of(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every cycle a depth-first walk of `graph` (node: the nodes it imports) meets, as node paths."""
    found: list[list[str]] = []
    state: dict[str, int] = {}  # 1: on the path being walked, 2: done

    def walk(node: str, path: list[str]) -> None:
        state[node] = 1
        for other in sorted(graph[node]):
            if state.get(other) == 1:
                found.append([*path[path.index(other):], other])
            elif other not in state:
                walk(other, [*path, other])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            walk(node, [node])
    return found


def test_the_import_graph_has_no_cycle():
    """No module imports, at import time, one that imports it back (through any number of modules):
    the static form of importing each module first in a fresh interpreter."""
    modules = set(all_modules())
    assert {"sim2d.controllers.sweep", "sim2d.robots.diff_drive", "sim2d.sim.simulation",
            "sim2d.tasks.sweep", "sim2d.cli"} <= modules
    assert not cycles_of({m: module_imports(m, modules) - {m} for m in modules})
    assert cycles_of({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c", "a"]]  # it finds one


def test_the_package_face_and_the_types_load_no_heavy_dependency():
    code = ("import sys, sim2d, sim2d.types; "
            "heavy = [m for m in ('pymunk', 'shapely', 'scipy', 'pydantic') if m in sys.modules]; "
            "assert not heavy, heavy; sim2d.Simulation; assert 'pymunk' in sys.modules")
    subprocess.run([sys.executable, "-c", code], check=True)


# which rooms each room may import (docs/architecture.md, "Rooms"); names resolve through the loader
ALLOWED = {
    "types": set(),
    "progress": set(),
    "interrupts": set(),
    "params": set(),
    "chipmunk": {"types"},
    "entry": {"interrupts", "cli"},
    "lattice": set(),
    "shapes": set(),
    "density": set(),
    "cells": set(),
    "sparse": set(),
    "cell_list": set(),
    "plugins": {"types"},
    "world": {"types", "params", "world", "plugins"},
    "controllers": {"types", "params", "lattice", "shapes", "density", "cells", "sparse", "controllers"},
    "robots": {"types", "params", "chipmunk", "robots"},
    "measure": {"types", "lattice", "density", "cell_list", "measure"},
    "tasks": {"types", "params", "shapes", "density", "cells", "world", "measure", "tasks"},
    "sim": {"types", "world", "plugins", "measure", "sim", "controllers", "robots", "chipmunk", "sparse",
            "cell_list"},
    "output": {"types", "cells", "world", "measure", "sim", "tasks", "output"},
    "experiments": {"types", "world", "measure", "sim", "tasks", "output", "experiments", "interrupts"},
    "envs": {"types", "world", "measure", "sim", "robots", "output", "live", "envs"},
    "live": {"types", "world", "measure", "sim", "output", "live", "interrupts", "cell_list"},
    "robotarium": {"types", "shapes", "world", "sim", "output", "live", "robotarium"},
}
LOADER_REGISTRIES = {"controllers", "robots", "tasks"}  # sim2d.world.loading looks names up in these


def room_of(module: str) -> str:
    return module.split(".")[1] if module.count(".") else "__init__"


def test_imports_run_one_way_between_the_rooms():
    import ast

    bad = []
    modules = set(all_modules())
    for module in sorted(modules):
        room = room_of(module)
        if room in ("__init__", "cli"):
            continue
        source = importlib.util.find_spec(module).origin
        tree = ast.parse(Path(source).read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([node.module] if isinstance(node, ast.ImportFrom) and node.module != "sim2d" else
                     [f"sim2d.{a.name}" for a in node.names if f"sim2d.{a.name}" in modules]
                     if isinstance(node, ast.ImportFrom) else
                     [a.name for a in node.names] if isinstance(node, ast.Import) else [])
            names = [n for n in names if n]
            for name in names:
                if not name.startswith("sim2d."):
                    continue
                target = room_of(name.removesuffix(".py"))
                allowed = ALLOWED[room] | (LOADER_REGISTRIES if module == "sim2d.world.loading" else set())
                if target not in allowed:
                    bad.append(f"{module} imports {name}")
    assert not bad, bad


CAPABILITIES = ("lockstep", "team_targets", "set_wheel_gains", "place", "neighbourhood", "Params", "message",
                "region", "density", "warnings")


def test_optional_members_are_probed_in_one_place():
    """A protocol's optional member is read by its function in sim2d.types (`lockstep`, `team_targets`,
    ...), never by getattr or hasattr elsewhere."""
    import re

    names = "|".join(CAPABILITIES)
    probe = re.compile(rf"""(?:getattr|hasattr)\([^)]*["']({names})["']""")
    found = [f"{path}: {m.group(0)}" for path in sorted(Path(sim2d.__file__).parent.rglob("*.py"))
             if path.name != "types.py" or path.parent.name != "sim2d"
             for m in probe.finditer(path.read_text())]
    assert not found, found


def test_the_tests_mirror_the_package_rooms():
    """tests/ROOM/ holds the tests of sim2d/ROOM/; what spans rooms (the command line, docs, plugins)
    stays at the top."""
    tests = Path(__file__).parent
    folders = {p.name for p in tests.iterdir() if p.is_dir() and p.name not in ("golden", "__pycache__")}
    rooms = {p.name for p in Path(sim2d.__file__).parent.iterdir() if (p / "__init__.py").is_file()}
    assert folders <= rooms and {"controllers", "robots", "sim", "world", "tasks"} <= folders
    assert all((tests / f / "__init__.py").is_file() for f in folders)
