"""`sim2d generate` and `sim2d.generate`: deterministic per seed, every world passes `sim2d check`
without a warning, obstacles apart, and the TOML written is the world drawn."""

from __future__ import annotations

import tomllib

import numpy as np
import pytest
import shapely

import sim2d
from sim2d import Simulation
from sim2d.cli import main
from sim2d.types import task_warnings
from sim2d.world.generate import KINDS, draw
from sim2d.world.geometry import world_walls
from sim2d.world.loading import build_task, model_class, validate_world

PARAMS = {"barrier": {"obstacles": 3}, "sweep": {"obstacles": 2}}


@pytest.mark.parametrize("kind", KINDS)
def test_a_seed_always_draws_the_same_world_and_seeds_differ(kind):
    assert draw(kind, 7, **PARAMS.get(kind, {})) == draw(kind, 7, **PARAMS.get(kind, {}))
    assert draw(kind, 7) != draw(kind, 8)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("seed", range(4))
def test_every_generated_world_passes_check_without_a_warning(kind, seed):
    world = sim2d.generate(kind, seed, **PARAMS.get(kind, {}))
    physical = bool(model_class(world).physical)
    assert task_warnings(build_task(world), physical) == []
    assert world.run.seed == seed and f"--seed {seed}" in world.description
    sim = Simulation(world)
    sim.reset()  # period 0 builds: what sim2d check does
    sim.step()
    assert sim.error is None
    shapes = [shapely.Polygon(p) for p in world_walls(world).polygons]
    for i, a in enumerate(shapes):  # the obstacles keep their clearance from each other
        assert all(a.distance(b) > 0.5 for b in shapes[i + 1:])


def test_generate_writes_the_world_it_drew(tmp_path, capsys):
    out = tmp_path / "barrier.toml"
    assert main(["generate", "barrier", "--seed", "3", "--param", "obstacles=2", "--set", "robots.model=diff_drive",
                 "--out", str(out)]) == 0
    written = tomllib.loads(out.read_text())
    drawn = draw("barrier", 3, obstacles=2)
    drawn["robots"]["model"] = "diff_drive"
    assert validate_world(written, "a", "b") == validate_world(drawn, "a", "b")
    assert "barrier seed 3: 6 robots" in capsys.readouterr().out
    assert sim2d.load_world(out).robots.model == "diff_drive"


@pytest.mark.parametrize(("argv", "said"), [
    (["generate", "maze", "--seed", "1"], "unknown kind 'maze'"),
    (["generate", "barrier", "--seed", "1", "--param", "robots=0"], "robots"),
    (["generate", "barrier", "--seed", "1", "--param", "colour=3"], "colour"),
    (["generate", "barrier", "--seed", "-1"], "seed"),
])
def test_a_bad_request_is_one_line(argv, said, tmp_path, capsys):
    assert main([*argv, "--out", str(tmp_path / "w.toml")]) == 2
    err = capsys.readouterr().err
    assert said in err and err.count("\n") == 1
    assert not (tmp_path / "w.toml").exists()


def test_the_blanket_kind_draws_densities_and_holes():
    docs = [draw("blanket", s) for s in range(20)]
    assert all(len(d["task"]["density"]) == 2 for d in docs)
    holed = sum("holes" in d["task"] for d in docs)
    assert 3 <= holed <= 17  # half of them, roughly
    turns = [len(draw("sweep", s)["boundary"][0]["points"]) - 2 for s in range(20)]
    assert set(turns) == {1, 2, 3}
    assert np.all([abs(p[0]) < 1e-9 for p in draw("sweep", 0)["boundary"][0]["points"][:2]])
