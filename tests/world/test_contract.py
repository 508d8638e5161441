"""The error contract as a property: every mutation of every shipped world is valid, or exits 2 in one line.

Mutations (keys removed, renamed, retyped; values pushed to NaN, inf, zero,
negative, huge, tiny; arrays of the wrong shape) go through `sim2d check`
and, when it passes, a short `sim2d run`. Each case ends valid and runs (exit
0, or 1 for a run fault with its results kept), or exits 2 with one line
naming the file and a key; never a traceback, never longer than
`CASE_SECONDS`. The fast tier runs `SIM2D_CONTRACT_EXAMPLES` cases (default
200) in the suite; the long tier is the same test with more, e.g.
`SIM2D_CONTRACT_EXAMPLES=2000 .venv/bin/python -m pytest tests/world/test_contract.py`.
"""

from __future__ import annotations

import copy
import json
import os
import signal
import tomllib

import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sim2d import list_worlds
from sim2d.cli import main
from tests.conftest import key_paths, shipped_doc

EXAMPLES = int(os.environ.get("SIM2D_CONTRACT_EXAMPLES", "200"))
CASE_SECONDS = 60
EXTREMES = [float("nan"), float("inf"), float("-inf"), 0, 0.0, -1, -1e-9, 1e300, 1e-300, 10**12,
            True, "6", "", [], [[]], [1.0], [1, 2, 3], {"x": 1}]


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(list_worlds()))
    doc = shipped_doc(name)
    for _ in range(draw(st.integers(1, 3))):
        path = draw(st.sampled_from(key_paths(doc)))
        parent = doc
        for part in path[:-1]:
            parent = parent[part]
        key = path[-1]
        action = draw(st.sampled_from(["remove", "rename", "value", "value", "value"]))
        if action == "remove" and isinstance(parent, dict):
            del parent[key]
        elif action == "rename" and isinstance(parent, dict):
            parent[f"{key}x"] = parent.pop(key)
        else:
            parent[key] = copy.deepcopy(draw(st.sampled_from(EXTREMES)))
    return name, doc


class Hang(Exception):
    """A case ran past its time limit."""


def _alarm(signum, frame):
    raise Hang(f"more than {CASE_SECONDS} s")


def one_line_naming_a_key(err: str, path: str) -> bool:
    lines = err.strip().splitlines()
    return len(lines) == 1 and lines[0].startswith(f"sim2d: {path}: ")


@pytest.mark.filterwarnings("error::RuntimeWarning")
@settings(max_examples=EXAMPLES, deadline=None, derandomize=EXAMPLES <= 200,  # the long tier explores
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(mutated())
def test_every_mutation_is_valid_or_one_line(tmp_path, capsys, case):
    name, doc = case
    path = tmp_path / f"{name}.toml"
    path.write_text(tomli_w.dumps(doc))
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(CASE_SECONDS)
    try:
        code = main(["check", str(path)])
        err = capsys.readouterr().err
        assert code in (0, 2), err
        event(f"check exits {code}")
        if code == 2:
            assert one_line_naming_a_key(err, str(path)), err
            return
        checked = tomllib.loads(path.read_text())
        period = checked.get("run", {}).get("control_period", 1.0)
        out = tmp_path / "run"
        code = main(["run", str(path), "--quiet", "--no-plot", "--out", str(out),
                     "--set", f"run.duration={3 * period!r}"])
        err = capsys.readouterr().err
        assert code in (0, 1, 2), err
        event(f"run exits {code}")
        if code == 2:  # three periods of a valid world can be a bad world (a frame period, an event)
            assert one_line_naming_a_key(err, str(path)), err
        else:
            assert json.loads((out / "summary.json").read_text())["status"] in ("ok", "error")
    except Hang:
        pytest.fail(f"{name}: a case hung: {doc}")
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
