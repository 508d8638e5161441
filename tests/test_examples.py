"""Every example of the ladder runs (in its short mode), from a folder of its own."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("[0-9][0-9]_*.py"))
TRAINING = EXAMPLES[0].parent / "11_training_a_policy.py"  # needs the train extra


def test_the_ladder_has_thirteen_rungs_and_an_index():
    assert [p.name[:2] for p in EXAMPLES] == [f"{i:02d}" for i in range(1, 14)]
    index = (EXAMPLES[0].parent / "README.md").read_text()
    assert all(f"[{p.name}]({p.name})" in index for p in EXAMPLES)


def run_example(path: Path, folder: Path) -> str:
    """Run one example in its short mode from `folder`; what it printed."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"SIM2D_EXAMPLES_SHORT": "1"}
    run = subprocess.run([sys.executable, str(path)], cwd=folder, env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip()
    return run.stdout


@pytest.mark.slow
@pytest.mark.parametrize("path", [p for p in EXAMPLES if p != TRAINING], ids=lambda p: p.stem)
def test_every_example_runs(path, tmp_path):
    run_example(path, tmp_path)


@pytest.mark.train
def test_the_training_example_runs(tmp_path):
    """PPO trains (a few thousand steps in the short mode), and the table scores three policies over
    the evaluation seeds: the world's law agrees (spread 0) and beats random actions."""
    pytest.importorskip("stable_baselines3", reason="the train extra: .ci/run runs this in .venv-train")
    out = run_example(TRAINING, tmp_path)
    rows = {line.split(" | ")[0].strip("| "): line.split(" | ")[1:] for line in out.splitlines()
            if line.startswith("| ") and not line.startswith("| policy")}
    assert set(rows) == {"learned (PPO)", "random actions", "the world's law"}
    law, random = (float(rows[k][0].split(" +- ")[0]) for k in ("the world's law", "random actions"))
    assert law > random
    assert float(rows["the world's law"][1].strip(" |")) < 1e-6
    assert (tmp_path / "renders" / "11_training_curve.png").stat().st_size > 10_000


def test_the_documentation_site_shows_every_example():
    import importlib.util

    hooks = EXAMPLES[0].parent.parent / "docs" / "hooks.py"
    spec = importlib.util.spec_from_file_location("docs_hooks", hooks)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = module.on_page_markdown(module.EXAMPLES, None, None, None)
    assert all(f"`examples/{p.name}`" in page for p in EXAMPLES)
