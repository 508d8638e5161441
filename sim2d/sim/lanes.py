"""A batch's worlds side by side: rows b n .. (b + 1) n of every stacked array are world b's.

`stack` joins B worlds' arrays, states, views, messages or commands into one
of B n rows; `split` takes such a one apart again, and `part` takes world
b's rows alone. Dataclasses (`RobotState`, `BoundaryView`, `Messages`,
`Command`) go field by field; None stays None.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np


def stack(parts: Sequence[Any]) -> Any:
    """B worlds' values, world after world (None when the first is None)."""
    first = parts[0]
    if first is None:
        return None
    if is_dataclass(first):
        return type(first)(**{f.name: stack([getattr(p, f.name) for p in parts]) for f in fields(first)})
    return np.concatenate(parts)


def part(whole: Any, b: int, n: int) -> Any:
    """World b's rows of a stacked value (views of arrays)."""
    if whole is None:
        return None
    if is_dataclass(whole):
        return type(whole)(**{f.name: part(getattr(whole, f.name), b, n) for f in fields(whole)})
    return whole[b * n:(b + 1) * n]


def split(whole: Any, worlds: int, n: int) -> list[Any]:
    """Every world's rows of a stacked value."""
    return [part(whole, b, n) for b in range(worlds)]
