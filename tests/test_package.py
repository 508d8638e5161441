"""What a clone and a wheel hold: no symbolic links, the package alone importable from an editable
install, and a wheel with the shipped worlds and without the test data."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]


def test_the_repository_has_no_symbolic_links():
    entries = subprocess.run(["git", "ls-files", "-s"], cwd=ROOT, capture_output=True, text=True,
                             check=True).stdout.splitlines()
    assert entries and not [e for e in entries if e.startswith("120000")]


def test_the_editable_install_exposes_the_package_alone(tmp_path):
    for name in ("controllers", "robots", "tests", "benchmarks"):
        run = subprocess.run([sys.executable, "-c", f"import {name}"], cwd=tmp_path, capture_output=True,
                             text=True)
        assert run.returncode != 0 and f"No module named '{name}'" in run.stderr, name
    run = subprocess.run([sys.executable, "-c", "import sim2d; print(sim2d.list_worlds()[0])"], cwd=tmp_path,
                         capture_output=True, text=True, check=True)
    assert run.stdout.strip() == "barrier_landmarks"


@pytest.mark.slow
def test_a_wheel_carries_the_worlds_and_no_test_data(tmp_path):
    subprocess.run([sys.executable, "-m", "hatchling", "build", "-t", "wheel", "-d", str(tmp_path)], cwd=ROOT,
                   capture_output=True, text=True, check=True)
    names = zipfile.ZipFile(next(tmp_path.glob("*.whl"))).namelist()
    worlds = sorted(n for n in names if n.startswith("sim2d/_worlds/"))
    shipped = [p for p in (ROOT / "worlds").rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    assert worlds == sorted(f"sim2d/_worlds/{p.relative_to(ROOT / 'worlds').as_posix()}" for p in shipped)
    assert "sim2d/_worlds/maps/office.yaml" in worlds and "sim2d/_worlds/maps/office.pgm" in worlds
    assert "sim2d/controllers/lloyd.py" in names and "sim2d/robots/diff_drive.py" in names
    assert not [n for n in names if "golden" in n or n.startswith("tests/") or "/tests/" in n]
