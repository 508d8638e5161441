"""The world-file reference, generated from the schema itself (so the documentation cannot drift).

`reference()` is Markdown: a table per section with every key, its type, its
default, what it means (with its unit) and its constraints, then the
parameters of every registered controller and task. The documentation
site's `docs/worlds.md` is this text (`docs/hooks.py`).
"""

from __future__ import annotations

import inspect
import types
import typing
from typing import Any, get_args, get_origin

from pydantic import BaseModel
from pydantic.fields import FieldInfo
from pydantic_core import PydanticUndefined

from sim2d.params import Parameters
from sim2d.world.loading import registries
from sim2d.world.schema import Section, World

SYMBOLS = {"Gt": ">", "Ge": ">=", "Lt": "<", "Le": "<="}


def type_name(annotation: Any) -> str:
    """A world-file reader's name for a type: number, integer, boolean, text, [a, b], ..."""
    origin, args = get_origin(annotation), get_args(annotation)
    if annotation is float:
        return "number"
    if annotation is int:
        return "integer"
    if annotation is bool:
        return "boolean"
    if annotation is str:
        return "text"
    if origin is typing.Literal:
        return " or ".join(f'"{a}"' for a in args)
    if origin in (typing.Union, types.UnionType):
        kept = [a for a in args if a is not type(None)]
        return " or ".join(type_name(a) for a in kept) + (" (optional)" if len(kept) < len(args) else "")
    if origin is tuple:
        return "[" + ", ".join(type_name(a) for a in args) + "]"
    if origin is list:
        return f"array of {type_name(args[0])}" if args else "array"
    if origin is typing.Annotated:
        return type_name(args[0])
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return f"table [{annotation.__name__}]"
    return getattr(annotation, "__name__", str(annotation))


def constraints(field: FieldInfo) -> str:
    """The field's bounds and strictness, as text."""
    out = []
    for item in field.metadata:
        kind = type(item).__name__
        if kind in SYMBOLS:
            out.append(f"{SYMBOLS[kind]} {getattr(item, kind.lower()):g}")
        elif kind == "MinLen":
            out.append(f"at least {item.min_length} items")
        elif kind == "Strict":
            out.append("strict")
        elif getattr(item, "allow_inf_nan", None) is False:
            out.append("finite")
    return ", ".join(dict.fromkeys(out))


def _default(field: FieldInfo) -> str:
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.get_default(call_default_factory=True)
    if isinstance(value, BaseModel):
        return "(defaults)"
    return f"`{value!r}`" if value not in ([], None) else ("none" if value is None else "`[]`")


def section_table(model: type[Parameters]) -> str:
    """The Markdown table of one section's (or parameter table's) keys."""
    rows = ["| key | type | default | meaning | constraints |", "|---|---|---|---|---|"]
    for name, field in model.model_fields.items():
        meaning = (field.description or "").replace("|", "/")
        rows.append(f"| `{name}` | {type_name(field.annotation)} | {_default(field)} | {meaning} | "
                    f"{constraints(field)} |")
    return "\n".join(rows)


def _section_of(annotation: Any) -> type[Section] | None:
    """The section model a field holds (itself, in a list, or optional), or None."""
    if isinstance(annotation, type) and issubclass(annotation, Section):
        return annotation
    return next((s for s in map(_section_of, get_args(annotation)) if s is not None), None)


def _sections(model: type[Section] = World, prefix: str = "") -> list[tuple[str, type[Section]]]:
    """Every section of a world file, nested ones (robots.deploy) included, in file order."""
    out = []
    for name, field in model.model_fields.items():
        section = _section_of(field.annotation)
        if section is not None:
            out += [(prefix + name, section), *_sections(section, f"{prefix}{name}.")]
    return out


def _by_name(heading: str, registry, title: str) -> list[str]:
    """A heading, then the parameter table of each class a registry holds, titled `title` with its name."""
    parts = [heading]
    for name in registry.names():
        params = registry.get(name).Params
        parts.append(f"### `{title.format(name)}`\n\n" + (section_table(params) if params.model_fields
                                                          else "No parameters of its own."))
    return parts


def reference() -> str:
    """The whole world-file reference as Markdown."""
    CONTROLLERS, MODELS, TASKS = registries()
    parts = ["## Sections"]
    for name, model in _sections():
        field = World.model_fields.get(name)
        table = f"[[{name}]]" if field is not None and get_origin(field.annotation) is list else f"[{name}]"
        doc = inspect.getdoc(model) or ""
        parts += [f"### `{table}`", doc.split("\n\n")[0], section_table(model)]
    parts += _by_name("## Controller parameters\n\nThe keys of `[controller]` beside `name`, by controller. "
                      "Each law validates them as strictly as the sections above (its `Params`).",
                      CONTROLLERS, 'name = "{}"')
    parts += _by_name("## Robot model parameters\n\nThe keys of a robot model's own table, `[robots.MODEL]` "
                      "(e.g. `[robots.diff_drive] slow_while_turning = true`), by model.",
                      MODELS, "[robots.{}]")
    parts += _by_name("## Task parameters\n\nThe keys of `[task]` beside the common ones, by `kind`.",
                      TASKS, 'kind = "{}"')
    return "\n\n".join(parts) + "\n"
