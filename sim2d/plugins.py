"""Which code a world may name: shipped classes, installed packages' entry points, plugin files you name.

A world file, and a run folder, is data: opening it never runs code that the
user did not choose. A name in a world (`controller.name`, `robots.model`,
`task.kind`) resolves to

- a class shipped with sim2d (`sim2d.controllers.CONTROLLERS`,
  `sim2d.robots.MODELS`, `sim2d.tasks.TASKS`, or one registered there by
  code the user runs);
- a class that an installed package registers under the entry-point group
  `sim2d.controllers`, `sim2d.robot_models` or `sim2d.tasks`;
- `stem:Class`, a class in a plugin file the user named: `--plugin
  path/to/stem.py` on the command line, `plugins=[...]` in Python.

Anything else (`subprocess:Popen`, `os:system`) is refused before any
import, and a class must have the members of its protocol
(`sim2d.types`) before it is instantiated.
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Iterable
from importlib import metadata
from pathlib import Path
from types import ModuleType

from sim2d.types import Registry, missing_members

GROUPS = {"controller": "sim2d.controllers", "robot model": "sim2d.robot_models", "task": "sim2d.tasks"}
_MODULES: dict[Path, ModuleType] = {}  # every plugin file loaded, by resolved path (loaded once)
_LOADED: dict[str, tuple[Path, ModuleType]] = {}  # stem -> the file last named with that stem


class PluginError(ValueError):
    """A plugin file cannot be loaded, or a name does not resolve to a class of its kind."""


def load_plugin(path: str | Path) -> ModuleType:
    """Load a plugin file (once per process: by its resolved path) and name its classes `stem:Class`.

    Naming another file with the same stem later points `stem` at that file;
    a simulation re-points the stems to the files its world was loaded with.
    """
    resolved = Path(path).expanduser().resolve()
    if resolved.suffix != ".py" or not resolved.is_file():
        raise PluginError(f"{path}: no such plugin file (expected a .py file)")
    stem = resolved.stem
    if not stem.isidentifier():
        raise PluginError(f"{path}: a plugin file's name must be a Python identifier, got {stem!r}")
    if resolved not in _MODULES:
        name = f"sim2d_plugin_{len(_MODULES)}_{stem}"
        spec = importlib.util.spec_from_file_location(name, resolved)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        try:
            spec.loader.exec_module(module)
        except SystemExit as exc:  # a plugin must not end the process that loads it
            del sys.modules[name]
            raise PluginError(f"{path}: loading the plugin failed: it called sys.exit({exc.code!r}) "
                              "at import") from None
        except Exception as exc:
            del sys.modules[name]
            raise PluginError(f"{path}: loading the plugin failed: {type(exc).__name__}: {exc}") from None
        _MODULES[resolved] = module
    _LOADED[stem] = (resolved, _MODULES[resolved])
    return _MODULES[resolved]


def load_plugins(paths: Iterable[str | Path]) -> tuple[str, ...]:
    """Load every plugin file; their resolved paths, in order. Two files with one stem are an error."""
    resolved = [Path(p).expanduser().resolve() for p in paths]
    stems = [p.stem for p in resolved]
    for stem in set(stems):
        if stems.count(stem) > 1:
            raise PluginError(f"two plugin files named {stem!r}: "
                              f"{', '.join(str(p) for p in resolved if p.stem == stem)}")
    return tuple(str(load_plugin(p).__file__) for p in paths)


def origin(cls: type) -> str | None:
    """The plugin file a class was loaded from, or None for a class sim2d or a package ships."""
    module = sys.modules.get(cls.__module__)
    for path, loaded in _MODULES.items():
        if loaded is module:
            return str(path)
    return None


def _entry_points(kind: str) -> dict[str, metadata.EntryPoint]:
    return {ep.name: ep for ep in metadata.entry_points(group=GROUPS[kind])}


def resolve(name: str, registry: Registry[type], protocol: type) -> type:
    """The class a world names, from the places above; a KeyError that says where to look otherwise."""
    kind = registry.kind
    if ":" in name:
        stem, _, attr = name.partition(":")
        if stem not in _LOADED:
            raise KeyError(f"{kind} {name!r} names {stem!r}, which is not a plugin file you named: "
                           "a world cannot import modules (give the file with --plugin PATH, "
                           "or plugins=[...] in Python)")
        cls = getattr(_LOADED[stem][1], attr, None)
        if not isinstance(cls, type):
            raise KeyError(f"plugin {_LOADED[stem][0]} has no class {attr!r}")
    elif name in registry.names():
        cls = registry.get(name)
    else:
        installed = _entry_points(kind)
        if name not in installed:
            known = ", ".join(registry.names() + sorted(installed))
            raise KeyError(f"unknown {kind} {name!r} (known: {known}; a class of your own: "
                           "stem:Class with --plugin stem.py)")
        try:
            cls = installed[name].load()
        except Exception as exc:
            raise KeyError(f"{kind} {name!r} from an installed package failed to load: "
                           f"{type(exc).__name__}: {exc}") from None
    missing = missing_members(cls, protocol)
    if missing:
        raise KeyError(f"{name!r} is not a {kind}: it has no {', '.join(missing)} "
                       f"(see sim2d.types.{protocol.__name__})")
    return cls
