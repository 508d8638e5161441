"""Reading world files: lookup by short name, `--set` overrides, one clear error.

Every failure is a `WorldError` whose message names the file, the key path
and what was expected, e.g.
`worlds/x.toml: robots.comm_range: Input should be greater than or equal to 0 (got -1)`.
"""

from __future__ import annotations

import importlib
import inspect
import tomllib
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from sim2d import controllers, robots
from sim2d.types import Registry
from sim2d.world.schema import World, WorldCheckError, check_world


class WorldError(ValueError):
    """A world file (or an override of it) is invalid."""

    def __init__(self, source: str, path: str, message: str) -> None:
        self.source, self.path, self.message = source, path, message
        where = f"{source}: {path}" if path else source
        super().__init__(f"{where}: {message}")


def worlds_dir() -> Path:
    """The folder of shipped worlds: `sim2d/_worlds` (the checkout's `worlds/`, linked into the package)."""
    return Path(__file__).parents[1] / "_worlds"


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
    return key, value


def apply_override(doc: dict[str, Any], key: str, value: Any) -> None:
    """Set `key` (dotted; integer parts index arrays of tables) in the raw document."""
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


def _key_path(loc: tuple[Any, ...]) -> str:
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path += f".{part}" if path else str(part)
    return path


def _first_error(source: str, err: ValidationError) -> WorldError:
    errors = err.errors(include_url=False)
    e = errors[0]
    # tuple/union branches add type names to the location; drop them
    loc = tuple(p for p in e["loc"] if isinstance(p, int) or (not p[:1].isupper()
                and p not in ("function-after", "function-before", "tuple", "list", "none")))
    if e["type"] == "extra_forbidden":
        msg = "unknown key"
    elif e["type"] == "missing":
        msg = "missing required key"
    else:
        got = repr(e.get("input"))
        msg = e["msg"].removeprefix("Value error, ")
        if e["type"] != "value_error" and len(got) <= 60:
            msg += f" (got {got})"
    more = len(errors) - 1
    if more:
        msg += f" (+{more} more error{'s' if more > 1 else ''})"
    return WorldError(source, _key_path(loc), msg)


def resolve_class(name: str, registry: Registry[type]) -> type:
    """A registered class, or a user's class named `package.module:Class`."""
    if ":" not in name:
        return registry.get(name)
    module_name, _, attr = name.partition(":")
    try:
        cls = getattr(importlib.import_module(module_name), attr)
    except (ImportError, AttributeError) as exc:
        raise KeyError(f"cannot load {registry.kind} {name!r}: {exc}") from None
    if not isinstance(cls, type):
        raise KeyError(f"{name!r} is not a class")
    return cls


def build_controller(world: World) -> Any:
    """The world's controller, constructed from its parameters (a fresh instance)."""
    cls = resolve_class(world.controller.name, controllers.CONTROLLERS)
    return cls(**world.controller.params)


def _check_classes(world: World, source: str) -> None:
    try:
        resolve_class(world.robots.model, robots.MODELS)
    except KeyError as exc:
        raise WorldError(source, "robots.model", exc.args[0]) from None
    try:
        cls = resolve_class(world.controller.name, controllers.CONTROLLERS)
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
    except (TypeError, ValueError, KeyError) as exc:
        raise WorldError(source, "controller", str(exc.args[0] if exc.args else exc)) from None


def validate_world(doc: dict[str, Any], source: str, name: str = "world") -> World:
    """A World from a raw document, or a WorldError."""
    if not isinstance(doc, dict):
        raise WorldError(source, "", "expected a table of sections")
    for key in ("name", "source"):
        if key in doc:
            raise WorldError(source, key, "is set by the loader, not the file")
    try:
        world = World.model_validate({**doc, "name": name, "source": source})
    except ValidationError as err:
        raise _first_error(source, err) from None
    try:
        check_world(world)
    except WorldCheckError as exc:
        raise WorldError(source, exc.path, exc.message) from None
    _check_classes(world, source)
    return world


def load_world(ref: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> World:
    """Load and validate a world file (path or shipped short name), with `key=value` overrides."""
    path = resolve_world(ref)
    source = str(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise WorldError(source, "", f"not valid TOML: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise WorldError(source, "", f"cannot read: {exc}") from None
    for text in overrides:
        key, value = parse_override(text)
        apply_override(doc, key, value)
    return validate_world(doc, source, path.stem)
