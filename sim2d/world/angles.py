"""Angles in world files: radians as numbers, or strings such as "pi/2", "-3pi/4", "90deg"."""

from __future__ import annotations

import math
import re

_PI = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+)?)\s*\*?\s*pi\s*(?:/\s*(\d+(?:\.\d*)?))?\s*$")
_DEG = re.compile(r"^\s*([+-]?(?:\d+(?:\.\d*)?|\.\d+))\s*deg\s*$")


def parse_angle(value: object) -> float:
    """Radians from a number or an angle string.

    >>> parse_angle("pi/2") == math.pi / 2
    True
    >>> parse_angle("90deg") == math.pi / 2
    True
    >>> parse_angle(0.5)
    0.5
    """
    if isinstance(value, bool):
        raise ValueError("expected an angle (radians, or a string like 'pi/2' or '90deg')")
    if isinstance(value, int | float):
        return float(value)
    if isinstance(value, str):
        m = _PI.match(value)
        if m:
            factor = m.group(1)
            factor = 1.0 if factor in ("", "+") else -1.0 if factor == "-" else float(factor)
            divisor = float(m.group(2)) if m.group(2) else 1.0
            if divisor == 0.0:
                raise ValueError(f"angle {value!r} divides by zero")
            return factor * math.pi / divisor
        m = _DEG.match(value)
        if m:
            return math.radians(float(m.group(1)))
    raise ValueError(
        f"expected an angle (radians, or a string like 'pi/2' or '90deg'), got {value!r}"
    )
