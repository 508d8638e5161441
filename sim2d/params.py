"""Strict parameter types, shared by the world schema and by every law, robot model and task that
validates its own parameters (pydantic only, so controllers may use it).

A boolean or a string is never taken for a number, nor a string for a
boolean; numbers are finite, and lengths within the world's coordinate
bound. A `Parameters` table forbids unknown keys and is frozen. `describe_error`
turns a validation error into one line naming the key and listing every
error.
"""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, Strict, StrictBool, StrictInt, ValidationError

Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
Int = StrictInt
Bool = StrictBool
MAX_COORDINATE = 1e9  # m: beyond this, squared distances in the neighbour search lose all precision
Coordinate = Annotated[Finite, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
Point = tuple[Coordinate, Coordinate]
PositiveFinite = Annotated[Finite, Field(gt=0)]
NonNegativeFinite = Annotated[Finite, Field(ge=0)]
Length = Annotated[Finite, Field(gt=0, le=MAX_COORDINATE)]  # m
Range = Annotated[Finite, Field(ge=0, le=MAX_COORDINATE)]  # m
MAX_GAIN = 1e6  # a dimensionless weight or gain of a law: beyond this a step overflows before it is taken
Gain = Annotated[Finite, Field(ge=0, le=MAX_GAIN)]


class Parameters(BaseModel):
    """A table of parameters: frozen, unknown keys forbidden."""

    model_config = ConfigDict(extra="forbid", frozen=True)


def key_path(loc: tuple[Any, ...]) -> str:
    """A pydantic error location as a world-file key path, e.g. `robots.deploy.region[2]`."""
    path = ""
    for part in loc:
        if isinstance(part, int):
            path += f"[{part}]"
        else:
            path += f".{part}" if path else str(part)
    return path


def _one(e: dict[str, Any]) -> tuple[str, str]:
    """(key path, message) of one pydantic error."""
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
    return key_path(loc), msg


def describe_error(err: ValidationError, prefix: str = "") -> tuple[str, str]:
    """A validation's errors as (the first one's key path under `prefix`, a message): the first
    error's message, then every other error's key and message."""
    errors = [_one(e) for e in err.errors(include_url=False)]
    under = (lambda path: f"{prefix}.{path}" if path else prefix) if prefix else (lambda path: path)
    path, msg = errors[0]
    others = [f"{under(p)}: {m}" for p, m in errors[1:]]
    if others:
        msg += f" (and {len(others)} more: {'; '.join(others)})"
    return under(path), msg
