"""Every example of the ladder runs (in its short mode), from a folder of its own."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("[0-9][0-9]_*.py"))


def test_the_ladder_has_ten_rungs_and_an_index():
    assert [p.name[:2] for p in EXAMPLES] == [f"{i:02d}" for i in range(1, 11)]
    index = (EXAMPLES[0].parent / "README.md").read_text()
    assert all(f"[{p.name}]({p.name})" in index for p in EXAMPLES)


@pytest.mark.slow
@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_every_example_runs(path, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"} | {"SIM2D_EXAMPLES_SHORT": "1"}
    run = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env, capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip()


def test_the_documentation_site_shows_every_example():
    import importlib.util

    hooks = EXAMPLES[0].parent.parent / "docs" / "hooks.py"
    spec = importlib.util.spec_from_file_location("docs_hooks", hooks)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    page = module.on_page_markdown(module.EXAMPLES, None, None, None)
    assert all(f"`examples/{p.name}`" in page for p in EXAMPLES)
