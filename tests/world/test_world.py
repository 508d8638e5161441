"""World files: good ones load, each kind of bad input gets its message, no traceback ever."""

from __future__ import annotations

import copy
import math
import tomllib
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from sim2d.sim.simulation import initial_poses, run_rngs
from sim2d.world.angles import parse_angle
from sim2d.world.loading import (
    WorldError,
    apply_override,
    list_worlds,
    load_world,
    parse_override,
    validate_world,
)
from tests.conftest import WORLDS, key_paths, make_world, shipped_doc


def deployment(world):
    """The start poses a run of `world` would use."""
    return initial_poses(world, run_rngs(world)[0])


def error_of(doc: dict[str, Any]) -> str:
    with pytest.raises(WorldError) as info:
        w = make_world(doc)
        deployment(w)
    return str(info.value)


@pytest.mark.parametrize("name", list_worlds())
def test_shipped_worlds_load(name):
    world = load_world(name)
    assert world.name == name
    assert deployment(world).shape == (world.team_size, 3)


def test_world_by_path_and_by_name_agree():
    assert load_world(WORLDS / "consensus_random_66.toml") == load_world("consensus_random_66")


def test_unknown_world_lists_the_shipped_ones():
    with pytest.raises(WorldError, match="consensus_random_66"):
        load_world("no_such_world")


@pytest.mark.parametrize(("mutate", "expected"), [
    (lambda d: d["robots"].update(colour="red"), "test.toml: robots.colour: unknown key"),
    (lambda d: d["robots"].update(count="six"), "test.toml: robots.count: Input should be a valid integer"),
    (lambda d: d["robots"].update(comm_range=-1.0), "test.toml: robots.comm_range: Input should be greater than or equal to 0"),
    (lambda d: d["robots"].update(boundary_range=-0.5), "test.toml: robots.boundary_range: Input should be greater than or equal to 0"),
    (lambda d: d.update(obstacle=[{"polygon": [[0, 0], [1, 1], [1, 0], [0, 1]]}]),
     "test.toml: obstacle[0].polygon: polygon must be a simple polygon"),
    (lambda d: d["robots"]["deploy"].update(region=[[0, 0], [0.3, 0], [0.3, 0.3], [0, 0.3]]),
     "test.toml: robots.deploy.region: no room for 5 robots"),
    (lambda d: d.update(network={"kind": "fixed", "adjacency": [[0, 1], [1, 0], [0, 0]]}),
     "test.toml: network.adjacency: expected a square matrix"),
    (lambda d: d.update(network={"kind": "fixed", "adjacency": [[0, 1, 0, 0, 0], [0, 0, 1, 0, 0],
                                                                [0, 1, 0, 0, 0], [0, 0, 0, 0, 0],
                                                                [0, 0, 0, 0, 0]]}),
     "test.toml: network.adjacency: expected a symmetric matrix"),
    (lambda d: d.update(network={"kind": "fixed", "adjacency": [[0, 1], [1, 0]]}),
     "test.toml: network.adjacency: expected 5 x 5 (robots.count = 5)"),
    (lambda d: d["run"].update(duration=5.2), "test.toml: run: duration must be a whole number"),
    (lambda d: d["run"].update(frame_period=0.3), "test.toml: run: frame_period 0.3 s shorter than "
     "control_period must divide it into a whole number of frames"),
    (lambda d: d["run"].update(frame_period=0.125, physics_dt=0.5 / 30),
     "test.toml: run: frame_period 0.125 s shorter than control_period must divide it into a whole "
     "number of frames, each a whole number of physics steps (30 per period)"),
    (lambda d: d["controller"].update(name="nope"), "test.toml: controller.name: unknown controller 'nope'"),
    (lambda d: d["controller"].update(gain=2), "test.toml: controller.gain: unknown parameter of 'consensus'"),
    (lambda d: d["controller"].update(rule="mean"),
     "test.toml: controller.rule: Input should be 'jadbabaie' or 'vicsek' (got 'mean')"),
    (lambda d: d["robots"].update(model="tank"), "test.toml: robots.model: unknown robot model 'tank'"),
    (lambda d: d.update(event=[{"at": 1.0, "fail": [7]}]), "test.toml: event[0].fail: expected robot indices in 0..4"),
    (lambda d: d.update(event=[{"at": 1.0, "join": [[1, 1, 0]]}, {"at": 2.0, "fail": [6]}]),
     "test.toml: event[1].fail: expected robot indices in 0..5, got [6]"),
    (lambda d: d["robots"]["deploy"].update(region=[[0, 0], [1.4e154, 0], [0, 1]]),
     "test.toml: robots.deploy.region[1][0]: Input should be less than or equal to 1000000000"),
    (lambda d: d.update(event=[{"at": 1.0}]),
     "test.toml: event[0]: give fail = [robot indices], join = [[x, y, theta], ...] or move = "
     "[{robot = i, to = [x, y, theta]}, ...]"),
    (lambda d: d.update(event=[{"at": 1.0, "join": [[1, 1]]}]), "test.toml: event[0].join[0]"),
    (lambda d: d.update(network={"kind": "fixed", "adjacency": [[0, 1, 0, 0, 1], [1, 0, 1, 0, 0],
                                 [0, 1, 0, 1, 0], [0, 0, 1, 0, 1], [1, 0, 0, 1, 0]]},
                        event=[{"at": 1.0, "join": [[1, 1, 0]]}]),
     "test.toml: event[0].join: a fixed topology has no row for a joining robot"),
    (lambda d: d["robots"]["deploy"].update(heading=[0, "half a turn"]), "test.toml: robots.deploy.heading[1]: expected an angle"),
    (lambda d: d["robots"].pop("comm_range"), "test.toml: robots.comm_range: missing required key"),
    (lambda d: d["robots"].update(comm_range=0.01),
     "test.toml: robots.deploy.connected: no connected deployment"),
    (lambda d: d["robots"]["deploy"].update(poses=[[0, 0, 0]]),
     "test.toml: robots.deploy: Value error, give exactly one of region and poses"),
])
def test_bad_input_names_file_key_and_expectation(small_doc, mutate, expected):
    mutate(small_doc)
    message = error_of(small_doc)
    assert message.startswith(expected.replace(": Value error,", ":")), message
    assert "\n" not in message


def test_explicit_poses_must_match_count(small_doc):
    small_doc["robots"]["deploy"] = {"poses": [[0, 0, 0], [1, 0, "pi/2"]]}
    assert error_of(small_doc).startswith("test.toml: robots.deploy.poses: expected 5 poses")
    small_doc["robots"]["count"] = 2
    assert make_world(small_doc).robots.deploy.poses[1][2] == pytest.approx(math.pi / 2)
    small_doc["robots"]["deploy"] = {"poses": [[0, 0], [1, 0, 0.5]], "heading": [1.0, 2.0]}
    poses = deployment(make_world(small_doc))
    assert 1.0 <= poses[0, 2] <= 2.0 and poses[1, 2] == 0.5  # [x, y] draws a heading


def test_angles_accept_numbers_and_strings():
    assert parse_angle("pi") == math.pi
    assert parse_angle("-3pi/4") == -3 * math.pi / 4
    assert parse_angle("2*pi/3") == 2 * math.pi / 3
    assert parse_angle("45deg") == math.pi / 4
    assert parse_angle(1) == 1.0
    for bad in ("pie", "pi/0", True, "deg"):
        with pytest.raises(ValueError):
            parse_angle(bad)


def test_overrides_use_the_same_validation():
    world = load_world("consensus_random_66", ["robots.count=12", "controller.rule=vicsek",
                                               "run.seed=4"])
    assert (world.robots.count, world.controller.params["rule"], world.run.seed) == (12, "vicsek", 4)
    with pytest.raises(WorldError, match=r"robots\.comm_range: Input should be greater"):
        load_world("consensus_random_66", ["robots.comm_range=-2"])
    with pytest.raises(WorldError, match=r"robots\.colour: unknown key"):
        load_world("consensus_random_66", ["robots.colour=red"])
    with pytest.raises(WorldError, match="expected key=value"):
        parse_override("robots.count")
    doc = {"boundary": [{"side": "left"}]}
    apply_override(doc, "boundary.0.side", "right")
    assert doc == {"boundary": [{"side": "right"}]}
    with pytest.raises(WorldError, match=r"boundary\.3: expected an index below 1"):
        apply_override(doc, "boundary.3.side", "right")


def test_worlds_are_immutable():
    world = load_world("consensus_random_66")
    with pytest.raises(Exception, match="frozen"):
        world.robots.count = 3


toml_scalars = st.one_of(
    st.integers(-5, 100), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
    st.text(max_size=8), st.sampled_from(["pi", "pi/2", "90deg", "uniform", "vicsek", "fixed"]),
)
toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(st.text(max_size=6), inner, max_size=4)),
    max_leaves=12,
)
keys = st.sampled_from(["run", "robots", "network", "controller", "task", "arena", "boundary",
                        "event", "obstacle", "landmark", "deploy", "count", "comm_range",
                        "duration", "region", "poses", "adjacency", "name", "x"])


def _assert_clean(doc: Any) -> None:
    try:
        world = validate_world(doc, "fuzz.toml")
        deployment(world)
    except WorldError as exc:
        assert str(exc).startswith("fuzz.toml")


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(keys, toml_values, max_size=6))
def test_fuzz_random_documents_give_clean_errors(doc):
    _assert_clean(doc)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(list_worlds()), st.data())
def test_fuzz_mutated_shipped_worlds_give_clean_errors(name, data):
    doc = shipped_doc(name)
    for _ in range(data.draw(st.integers(1, 3))):
        paths = key_paths(doc)
        path = data.draw(st.sampled_from(paths))
        parent = doc
        for part in path[:-1]:
            parent = parent[part]
        if data.draw(st.booleans()) and isinstance(parent, dict):
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(toml_values)
    _assert_clean(copy.deepcopy(doc))


def test_every_shipped_world_parses_as_toml():
    for path in WORLDS.glob("*.toml"):
        assert isinstance(tomllib.loads(path.read_text()), dict)


def test_the_links_of_a_period_are_estimated_from_the_deployment_s_density():
    from sim2d import Simulation
    from sim2d.world.resources import expected_links

    world = load_world("consensus_random_66", ["robots.count=600", "robots.radius=0.01",
                                               "robots.deploy.region=[[0, 0], [8, 0], [8, 8], [0, 8]]"])
    links = Simulation(world).reset().perception.neighbours.nnz / 2
    assert links <= expected_links(world) <= 1.3 * links  # the disk's share near the edges is less
