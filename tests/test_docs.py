"""Every Python example in the README and docs/ runs, and so do the docstring examples."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import sim2d

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
BLOCK = re.compile(r"^```python\n(.*?)^```", re.M | re.S)


def blocks(path: Path) -> list[str]:
    return BLOCK.findall(path.read_text(encoding="utf-8"))


def test_the_readme_and_the_architecture_have_examples():
    assert len(blocks(ROOT / "README.md")) >= 2
    assert len(blocks(ROOT / "docs" / "architecture.md")) >= 2


@pytest.mark.parametrize("path", [p for p in DOCUMENTS if blocks(p)], ids=lambda p: p.name)
def test_every_python_block_runs(path, tmp_path):
    """The blocks of one document in order, in one fresh interpreter, in an empty folder."""
    code = "\n\n".join(blocks(path))
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr[-2000:]


def test_the_readme_python_example_writes_its_run(tmp_path):
    code = blocks(ROOT / "README.md")[0]
    subprocess.run([sys.executable, "-c", code], cwd=tmp_path, check=True, capture_output=True)
    assert (tmp_path / "renders" / "my_run" / "summary.json").is_file()


def modules_with_examples() -> list[str]:
    out = []
    for info in pkgutil.walk_packages(sim2d.__path__, "sim2d."):
        module = importlib.import_module(info.name)
        if doctest.DocTestFinder().find(module):
            if any(t.examples for t in doctest.DocTestFinder().find(module)):
                out.append(info.name)
    return ["sim2d", *out]


@pytest.mark.parametrize("name", modules_with_examples())
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name))
    assert result.failed == 0


REFERENCE = re.compile(r'docs/(\w+)\.md(?:, "([^"]+)"| \(("[^)]+)\))?')


def test_every_reference_to_the_docs_points_into_the_repository():
    """A docs file cited anywhere (with a section: `, "Section"`) exists, and so does the heading."""
    files = [p for p in ROOT.rglob("*") if p.suffix in (".py", ".md", ".toml") and p.is_file()
             and not any(part.startswith(".venv") or part in (".git", "renders")
                         for part in p.relative_to(ROOT).parts)]
    cited = 0
    for path in files:
        for name, section, several in REFERENCE.findall(path.read_text(encoding="utf-8")):
            doc = ROOT / "docs" / f"{name}.md"
            assert doc.is_file(), f"{path}: cites docs/{name}.md"
            headings = set(re.findall(r"^#+ (.+)$", doc.read_text(encoding="utf-8"), re.M))
            for s in [section] if section else re.findall(r'"([^"]+)"', several):
                assert s in headings, f"{path}: cites docs/{name}.md, {s!r}"
            cited += 1
    assert cited > 20


TOML = re.compile(r"^```toml\n(.*?)^```", re.M | re.S)


def test_every_world_file_example_is_a_valid_world():
    import tomllib

    from sim2d.world.loading import validate_world

    examples = [(p, block) for p in DOCUMENTS for block in TOML.findall(p.read_text(encoding="utf-8"))]
    assert len(examples) >= 2
    for path, block in examples:
        validate_world(tomllib.loads(block), str(path))


def test_the_world_reference_names_every_key_of_every_section():
    from sim2d.tasks import TASKS
    from sim2d.world.reference import _sections, reference

    text = reference()
    models = [model for _, model in _sections()] + [TASKS.get(n).Params for n in TASKS.names()]
    assert len(models) >= 14
    for model in models:
        for name in model.model_fields:
            assert f"| `{name}` |" in text, (model.__name__, name)
    assert "| `radius` | number | `0.15` | disc radius, m | strict, finite, > 0, <= 1e+09 |" in text
