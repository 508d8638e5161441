"""`sim2d suite`: the shipped laws over generated worlds on a local cluster, the tables, and a law of
your own beside them."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim2d.cli import main
from sim2d.experiments.suite import LAWS, interval, run_one, summarise, tables

HASTY = '''
from sim2d.controllers import Barrier


class Hasty(Barrier):
    """The barrier rule jumping to the midpoint (gain 1): it swaps the order and rarely forms."""

    def __init__(self, **params):
        super().__init__(gain=1.0)
'''


@pytest.mark.slow
def test_the_suite_runs_every_law_of_its_kinds_and_yours_beside_them(tmp_path, capsys):
    (tmp_path / "hasty.py").write_text(HASTY)
    out = tmp_path / "suite"
    assert main(["suite", "--kinds", "barrier,corridor", "--seeds", "0:3", "--workers", "1", "--quiet",
                 "--plugin", str(tmp_path / "hasty.py"), "--law", "hasty",
                 "--set", "controller.name=hasty:Hasty", "--out", str(out)]) == 0
    rows = json.loads(out.with_suffix(".json").read_text())
    assert sorted({(r["kind"], r["law"]) for r in rows}) == [
        ("barrier", "barrier"), ("barrier", "hasty"), ("corridor", "corridor"), ("corridor", "hasty")]
    assert all(r["status"] == "ok" for r in rows if r["law"] != "hasty" or r["kind"] == "barrier")
    barrier = {r["seed"]: r for r in rows if r["law"] == "barrier"}
    assert all(barrier[s]["converged"] is not None for s in range(3))  # the shipped rule forms
    corridor_hasty = [r for r in rows if (r["kind"], r["law"]) == ("corridor", "hasty")]
    assert all(r["status"] == "error" for r in corridor_hasty)  # a barrier law has no corridor's landmarks
    text = out.with_suffix(".md").read_text()
    assert "### barrier" in text and "| barrier | 3 | 3 | 1 [1, 1] |" in text
    assert "Not converged, hasty:" in text


def test_one_run_and_its_summary():
    row = run_one("corridor", 0, "corridor", [], [])
    assert row["status"] == "ok" and row["converged"] is not None and row["final_error"] < 1e-6
    bad = run_one("corridor", 0, "broken", ["controller.gain=7"], [])
    assert bad["status"] == "error" and "gain" in bad["error"]
    summary = summarise([row, bad])
    assert [(s["law"], s["worlds"], s["converged"]) for s in summary] == [("corridor", 1, 1), ("broken", 1, 0)]
    assert "Not converged, broken: 0 (ValidationError" in tables(summary) or "Not converged, broken: 0 (" in tables(summary)


def test_the_bootstrap_interval_holds_the_statistic():
    value, low, high = interval([1.0, 2.0, 3.0, 4.0, 10.0], np.mean)  # a numpy reduction, as the suite passes
    assert value == 4.0 and low < value < high
    assert interval([], min) == (None, None, None)
    assert set(LAWS) == {"consensus", "formation", "barrier", "sweep", "corridor", "blanket"}
