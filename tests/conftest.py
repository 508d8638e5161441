"""Shared helpers for the test suite."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path
from typing import Any

import pytest

from sim2d.world.loading import validate_world, worlds_dir
from sim2d.world.schema import World

WORLDS = worlds_dir()
FAULTY = Path(__file__).parent / "faulty.py"  # controllers that misbehave, named faulty:Class


def shipped_doc(name: str) -> dict[str, Any]:
    """The raw TOML document of a shipped world."""
    return tomllib.loads((WORLDS / f"{name}.toml").read_text())


def make_world(doc: dict[str, Any], name: str = "test") -> World:
    """A validated World from a raw document (source 'test.toml'), which may name `faulty:Class`."""
    return validate_world(copy.deepcopy(doc), "test.toml", name, [FAULTY])


def key_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every key path into a raw document (tables by key, arrays by index), depth first."""
    out = [prefix] if prefix else []
    if isinstance(node, dict):
        for k, v in node.items():
            out += key_paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out += key_paths(v, (*prefix, i))
    return out


SMALL = {
    "run": {"duration": 5.0, "control_period": 0.5},
    "robots": {
        "count": 5, "model": "ideal_unicycle", "comm_range": 1.2, "speed": 0.05,
        "deploy": {"region": [[0, 0], [2, 0], [2, 2], [0, 2]], "heading": [0.0, "pi"],
                   "connected": True},
    },
    "controller": {"name": "consensus"},
}


@pytest.fixture
def small_doc() -> dict[str, Any]:
    """A small, fast consensus world as a raw document (a fresh copy per test)."""
    return copy.deepcopy(SMALL)
