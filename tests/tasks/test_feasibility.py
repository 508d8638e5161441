"""What a task cannot do in its world is an error naming the key; what it may find hard, a warning."""

from __future__ import annotations

import pytest
import tomli_w

from sim2d import list_worlds, load_world
from sim2d.cli import main
from sim2d.types import task_warnings
from sim2d.world.loading import WorldError, build_task
from tests.conftest import make_world, shipped_doc


def barrier(obstacle):
    doc = shipped_doc("barrier_landmarks")
    doc["obstacle"] = [{"polygon": obstacle}]
    return doc


def line():
    """The barrier's landmarks and the team size of barrier_landmarks."""
    doc = shipped_doc("barrier_landmarks")
    (x0, y0), (x1, y1) = doc["landmark"][0]["at"], doc["landmark"][1]["at"]
    return (x0, y0), (x1, y1), doc["robots"]["count"]


def square(x, y, half):
    return [[x - half, y - half], [x + half, y - half], [x + half, y + half], [x - half, y + half]]


def test_a_barrier_through_an_obstacle_on_its_targets_is_an_error():
    (x0, y0), (x1, y1), n = line()
    first = (x0 + (x1 - x0) / (n + 1), y0 + (y1 - y0) / (n + 1))  # robot 1's target
    with pytest.raises(WorldError, match=r"landmark\[1\]\.at: the barrier from landmark\[0\] to landmark\[1\] runs "
                                         r"through obstacle\[0\]: the targets of robots 1 \(of the team's"):
        make_world(barrier(square(*first, 0.1)))


def test_a_landmark_inside_an_obstacle_is_an_error():
    (x0, y0), _, _ = line()
    with pytest.raises(WorldError, match=r"landmark\[0\]\.at: \(.*\) is inside obstacle\[0\]: the barrier "
                                         "cannot end there"):
        make_world(barrier(square(x0, y0, 0.3)))


def test_a_barrier_crossing_an_obstacle_between_targets_is_a_warning(tmp_path, capsys):
    (x0, y0), (x1, y1), n = line()
    between = (x0 + 1.5 * (x1 - x0) / (n + 1), y0 + 1.5 * (y1 - y0) / (n + 1))  # between targets 1 and 2
    gap = ((x1 - x0) ** 2 + (y1 - y0) ** 2) ** 0.5 / (n + 1)
    path = tmp_path / "crossing.toml"
    path.write_text(tomli_w.dumps(barrier(square(*between, 0.1 * gap))))
    assert main(["check", str(path)]) == 0
    assert (f"warning: {path}: landmark[1].at: the barrier from landmark[0] to landmark[1] crosses "
            "obstacle[0] between two targets: robots moving along it must go around") in capsys.readouterr().err


def test_a_corridor_too_narrow_for_the_team_is_an_error():
    doc = shipped_doc("corridor_sweep")
    doc["corridor"]["width"] = 1.2
    with pytest.raises(WorldError, match=r"corridor\.width: 1\.2 m is too narrow for the team's \d+ robots of "
                                         r"radius .* it needs at least"):
        make_world(doc)


def test_the_shipped_worlds_are_feasible():
    """Only the world made to sweep past an obstacle is told it may be hard."""
    said = {name: task_warnings(build_task(load_world(name)), True) for name in list_worlds()}
    assert {name for name, lines in said.items() if lines} == {"sweep_obstacle"}


def test_a_region_closed_off_from_the_start_is_a_warning_for_robots_in_the_physics():
    doc = shipped_doc("blanket_lloyd")
    doc["arena"] = {"min": [-0.5, -0.5], "max": [8.5, 8.5]}
    doc["obstacle"] = [{"polygon": [[5.0, 5.0], [8.5, 5.0], [8.5, 5.4], [5.4, 5.4], [5.4, 8.5], [5.0, 8.5]]}]
    task = build_task(make_world(doc))  # an L-shaped wall to the arena's walls, round the far corner ...
    assert task_warnings(task, physical=False) == []  # ... which ideal robots pass through
    (line,) = task_warnings(task, physical=True)
    shut = (8.0 - 5.4 - doc["robots"]["radius"]) ** 2  # the corner beyond the wall's reach, in the region
    assert line.startswith(f"task.region: {shut:.3g} m^2 of it (around (") and line.endswith(
        "is closed off from the robots' start by obstacles and walls: robots in the physics cannot reach it")
    doc["obstacle"][0]["polygon"] = [[5.0, 5.0], [7.0, 5.0], [7.0, 5.4], [5.4, 5.4], [5.4, 7.0], [5.0, 7.0]]
    assert task_warnings(build_task(make_world(doc)), physical=True) == []  # gaps to the corner: reachable
