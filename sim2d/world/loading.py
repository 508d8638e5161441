"""Reading world files: lookup by short name, `--set` overrides, the classes a world names, one clear error.

Every failure is a `WorldError` whose message names the file, the key path
and what was expected, e.g.
`worlds/x.toml: robots.comm_range: Input should be greater than or equal to 0 (got -1)`.
"""

from __future__ import annotations

import inspect
import tomllib
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sim2d.params import describe_error
from sim2d.plugins import PluginError, load_plugins, origin, resolve
from sim2d.types import Controller, RobotModel, Task, parameters, sets_wheel_gains, shares_space
from sim2d.world.maps import map_obstacles
from sim2d.world.placement import check_placement
from sim2d.world.resources import check_resources, check_step_travel
from sim2d.world.schema import World, WorldCheckError, check_world, team_error, team_keys, team_world


class WorldError(ValueError):
    """A world file (or an override of it) is invalid."""

    def __init__(self, source: str, path: str, message: str) -> None:
        self.source, self.path, self.message = source, path, message
        where = f"{source}: {path}" if path else source
        super().__init__(f"{where}: {message}")


def worlds_dir() -> Path:
    """The folder of shipped worlds: `sim2d/_worlds` in an installed wheel (the build copies the
    repository's `worlds/` there), else the `worlds/` of the checkout the package runs from (an
    editable install)."""
    packaged = Path(__file__).parents[1] / "_worlds"
    return packaged if packaged.is_dir() else Path(__file__).parents[2] / "worlds"


def list_worlds() -> list[str]:
    """Short names of the shipped worlds."""
    return sorted(p.stem for p in worlds_dir().glob("*.toml"))


def resolve_world(ref: str | Path) -> Path:
    """A world file from a path, or from the short name of a shipped world."""
    path = Path(ref)
    if path.is_file():
        return path
    shipped = worlds_dir() / f"{ref}.toml"
    if shipped.is_file():
        return shipped
    raise WorldError(str(ref), "", f"no such world file, and no shipped world of that name "
                     f"(shipped: {', '.join(list_worlds())})")


MAX_DEPTH = 32  # tables and arrays nested deeper than this are refused


def _depth(value: Any) -> int:
    """How deeply tables and arrays nest in a TOML value (a scalar: 0), iteratively."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        node, depth = stack.pop()
        children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else None
        if children is None:
            continue
        deepest = max(deepest, depth)
        if depth <= MAX_DEPTH:
            stack.extend((child, depth + 1) for child in children)
    return deepest


def parse_override(text: str) -> tuple[str, Any]:
    """`key.path=value` -> (key path, value); the value is read as TOML, else as a string."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise WorldError("--set", text, "expected key=value, e.g. robots.count=12")
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    except RecursionError:
        raise WorldError("--set", key, f"the value is nested more than {MAX_DEPTH} levels deep") from None
    if _depth(value) > MAX_DEPTH:
        raise WorldError("--set", key, f"the value is nested more than {MAX_DEPTH} levels deep")
    return key, value


def apply_override(doc: dict[str, Any], key: str, value: Any) -> None:
    """Set `key` (dotted; integer parts index arrays of tables) in the raw document.

    Naming another controller (`controller.name`) starts its table afresh: the last law's keys
    (a consensus `rule`, a sweep's `weights`) are not the new one's, so its parameters follow.
    """
    controller = doc.get("controller")
    if key == "controller.name" and isinstance(controller, dict) and controller.get("name") != value:
        doc["controller"] = {"name": value}
        return
    parts = key.split(".")
    node: Any = doc
    for depth, part in enumerate(parts):
        last = depth == len(parts) - 1
        where = ".".join(parts[: depth + 1])
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise WorldError("--set", where, f"expected an index below {len(node)}")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise WorldError("--set", where, "is not a table")


def registries():
    """The registries of controllers, robot models and tasks, imported when first needed."""
    from sim2d.controllers import CONTROLLERS
    from sim2d.robots import MODELS
    from sim2d.tasks import TASKS

    return CONTROLLERS, MODELS, TASKS


def controller_class(world: World) -> type:
    """The class `controller.name` names (a KeyError says why not)."""
    return resolve(world.controller.name, registries()[0], Controller)


def model_class(world: World, team: int = 0) -> type:
    """The class `robots.model` names (a mixed team's: the model of team `team`)."""
    return resolve(world.teams[team].model, registries()[1], RobotModel)


def build_controller(world: World) -> Controller:
    """The world's controller, constructed from its parameters (a fresh instance)."""
    return controller_class(world)(**world.controller.params)


def build_task(world: World) -> Task:
    """The world's task, bound to it (validates the task's own keys)."""
    return resolve(world.task.kind, registries()[2], Task)(world)


def _raised(cls: type, source: str, key: str, exc: Exception) -> WorldError:
    """The one line for a class that raised while it was built: naming its plugin file, if it has one."""
    where = origin(cls)
    return WorldError(where or source, key, f"{cls.__name__}.__init__ raised {type(exc).__name__}: {exc}"
                      + (f" (the world {source} names it)" if where else ""))


def _check_model_tables(world: World, source: str) -> None:
    """Each `[robots.MODEL]` (and `[team.MODEL]`) table names a robot model and holds that model's
    parameters."""
    tables = [("robots", world.robots)] + [(f"team[{i}]", team) for i, team in enumerate(world.team)]
    for prefix, section in tables:
        for name, table in (section.model_extra or {}).items():
            try:
                cls = resolve(name, registries()[1], RobotModel)
            except KeyError as exc:
                raise WorldError(source, f"{prefix}.{name}",
                                 f"unknown key: not a robot model's table ({exc.args[0]})") from None
            found = parameters(cls)
            if found is None:
                raise WorldError(source, f"{prefix}.{name}", f"robot model {name!r} takes no parameters")
            try:
                found.model_validate(table)
            except ValidationError as err:
                raise WorldError(source, *describe_error(err, f"{prefix}.{name}")) from None


def _check_models(world: World, source: str) -> None:
    """Each team's robot model exists, and the machine and the physics step can hold its robots; a
    mixed team's models all in the physics (sharing its space) or none."""
    physical = set()
    for i, key in enumerate(team_keys(world)):
        try:
            found = model_class(world, i)
        except KeyError as exc:
            raise WorldError(source, f"{key}.model", exc.args[0]) from None
        physical.add(bool(found.physical))
        if world.team and found.physical and not shares_space(found):
            raise WorldError(source, f"{key}.model", f"robot model {world.teams[i].model!r} cannot share "
                             "a mixed team's space (a mixed team's robots in the physics are diff_drive, "
                             "holonomic or bicycle robots)")
        if len(physical) > 1:
            raise WorldError(source, f"{key}.model", "a mixed team's robots are all in the physics or all "
                             "ideal (team[0]'s model is " + ("not " if found.physical else "") + "physical)")
        alone = team_world(world, i)
        try:
            if i == 0:
                check_resources(world, bool(found.physical))
            if found.physical:
                check_step_travel(alone)
            if world.noise.wheel and not sets_wheel_gains(found):
                raise WorldCheckError("noise.wheel", f"robot model {alone.robots.model!r} has no wheels "
                                      "to make noisy (no set_wheel_gains)")
        except WorldCheckError as exc:
            exc = team_error(exc, world, i)
            raise WorldError(source, exc.path, exc.message) from None


def _check_classes(world: World, source: str) -> None:
    _check_model_tables(world, source)
    _check_models(world, source)
    try:
        build_task(world)
    except KeyError as exc:
        raise WorldError(source, "task.kind", exc.args[0]) from None
    except WorldCheckError as exc:
        raise WorldError(source, exc.path, exc.message) from None
    except Exception as exc:  # a plugin task failing as it is built
        raise _raised(resolve(world.task.kind, registries()[2], Task), source, "task.kind", exc) from None
    try:
        cls = controller_class(world)
    except KeyError as exc:
        raise WorldError(source, "controller.name", exc.args[0]) from None
    sig = inspect.signature(cls.__init__)
    takes_any = any(p.kind is p.VAR_KEYWORD for p in sig.parameters.values())
    accepted = [p for p in sig.parameters if p != "self"]
    for key in world.controller.params:
        if not takes_any and key not in accepted:
            raise WorldError(source, f"controller.{key}",
                             f"unknown parameter of {world.controller.name!r} "
                             f"(accepts: {', '.join(accepted) or 'none'})")
    try:
        cls(**world.controller.params)
    except ValidationError as err:  # a law that validates its parameters as a Parameters table
        path, message = describe_error(err, "controller")
        if message.startswith("unknown key"):
            table = parameters(cls)
            accepts = ", ".join(table.model_fields) if table is not None else "none"
            message = message.replace("unknown key", f"unknown parameter of {world.controller.name!r} "
                                                     f"(accepts: {accepts})", 1)
        raise WorldError(source, path, message) from None
    except (TypeError, ValueError, KeyError) as exc:
        if origin(cls):
            raise _raised(cls, source, "controller", exc) from None
        raise WorldError(source, "controller", str(exc.args[0] if exc.args else exc)) from None
    except Exception as exc:  # a plugin controller failing as it is built
        raise _raised(cls, source, "controller", exc) from None


def _map_paths(doc: dict[str, Any], source: str) -> dict[str, Any]:
    """`doc` with its `[map]` file or image made absolute, relative to the world file's folder (so a
    run folder's world, read back, still finds it)."""
    table = doc.get("map")
    if not isinstance(table, dict):
        return doc
    base = Path(source).parent if Path(source).is_file() else Path.cwd()
    fixed = {k: str((base / Path(v).expanduser()).resolve()) if k in ("file", "image") and isinstance(v, str)
             else v for k, v in table.items()}
    return {**doc, "map": fixed}


def validate_world(doc: dict[str, Any], source: str, name: str = "world",
                   plugins: Iterable[str | Path] = (), resolve_names: bool = True) -> World:
    """A World from a raw document, or a WorldError.

    With `resolve_names` (the default) the plugin files are loaded and the
    controller, robot model and task the world names are looked up
    (`sim2d.plugins`), checked against their protocols, and the controller
    constructed once from its parameters. Without, the world is checked as
    data only and nothing it names is loaded: how a run folder is read back.
    """
    if not isinstance(doc, dict):
        raise WorldError(source, "", "expected a table of sections")
    if _depth(doc) > MAX_DEPTH:
        raise WorldError(source, "", f"tables or arrays nested more than {MAX_DEPTH} levels deep")
    for key in ("name", "source", "plugins"):
        if key in doc:
            raise WorldError(source, key, "is set by the loader, not the file")
    doc = _map_paths(doc, source)
    try:
        loaded = load_plugins(plugins) if resolve_names else ()
    except PluginError as exc:
        raise WorldError("--plugin", "", str(exc)) from None
    try:
        world = World.model_validate({**doc, "name": name, "source": source, "plugins": loaded})
    except ValidationError as err:
        raise WorldError(source, *describe_error(err)) from None
    try:
        check_world(world)
        if world.map is not None:
            map_obstacles(world.map)  # read now: a map that cannot be is the world's error
        check_placement(world)
    except WorldCheckError as exc:
        raise WorldError(source, exc.path, exc.message) from None
    if resolve_names:
        _check_classes(world, source)
    return world


def load_world(ref: str | Path, overrides: list[str] | tuple[str, ...] = (),
               plugins: Iterable[str | Path] = ()) -> World:
    """Load and validate a world file (path or shipped short name), with `key=value` overrides.

    `plugins` are .py files whose classes the world may name as `stem:Class`.
    """
    path = resolve_world(ref)
    source = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(source, "", f"not valid TOML: {exc}") from None
    except RecursionError:
        raise WorldError(source, "", f"tables or arrays nested more than {MAX_DEPTH} levels deep") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError(source, "", f"cannot read: {exc}") from None
    for text in overrides:
        key, value = parse_override(text)
        apply_override(doc, key, value)
    return validate_world(doc, source, path.stem, plugins)


def world_of(world: World | str | Path, overrides: list[str] | tuple[str, ...] = (),
             plugins: Iterable[str | Path] = ()) -> World:
    """A World from a World (the overrides applied to a copy, validated again), a shipped world's
    short name or a path, with `key=value` overrides and plugin files as `load_world` takes them."""
    if isinstance(world, World):
        if not overrides and not plugins:
            return world
        doc = world.model_dump(mode="json", exclude={"name", "source", "plugins"})
        for text in overrides:
            apply_override(doc, *parse_override(text))
        files = dict.fromkeys([*world.plugins, *(str(Path(p).expanduser().resolve()) for p in plugins)])
        return validate_world(doc, world.source or world.name, world.name, list(files))
    if not isinstance(world, str | Path):
        raise TypeError(f"expected a World, a shipped world's name or a path, got {type(world).__name__}")
    return load_world(world, overrides, plugins)


def with_events(world: World, events: Iterable[dict]) -> World:
    """`world` with `events` (`[[event]]` tables as dicts) after its own, validated and checked again
    (a WorldError or WorldCheckError names the key)."""
    doc = world.model_dump(mode="json", exclude={"name", "source", "plugins"})
    doc["event"] = [*doc.get("event", []), *events]
    return validate_world(doc, world.source or world.name, world.name, list(world.plugins))
