"""Worlds from occupancy grids (`[map]`, sim2d.world.maps): small maps built here, cells to polygons
within the stated tolerance, free/occupied/unknown/negate/origin/resolution honoured, robots never
placed in a wall, errors naming the key, and the shipped maps drawn again byte for byte."""

from __future__ import annotations

import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest
import shapely

from sim2d.sim.deploy import deploy
from sim2d.sim.simulation import run_rngs
from sim2d.world.geometry import world_walls
from sim2d.world.loading import WorldError, load_world
from sim2d.world.maps import free_space, map_obstacles
from sim2d.world.schema import MapSpec
from tests.conftest import WORLDS, make_world

RES = 0.1


def grid(rows: int = 30, columns: int = 40) -> np.ndarray:
    """A free map with a walled border, a 1 m x 0.6 m block and a ring (a room with a hole in its wall
    plan: occupied around a free inside)."""
    g = np.full((rows, columns), 254, dtype=np.uint8)
    g[0, :] = g[-1, :] = g[:, 0] = g[:, -1] = 0
    g[5:11, 5:15] = 0  # the block: rows 5-10 (y from 1.9 to 2.5 m), columns 5-14 (x from 0.5 to 1.5 m)
    g[15:25, 20:35] = 0
    g[17:23, 22:33] = 254  # the ring's inside
    return g


def cells_region(occupied: np.ndarray, origin=(0.0, 0.0)) -> shapely.Geometry:
    """The union of the occupied cells' squares, exactly."""
    rows = occupied.shape[0]
    boxes = [shapely.box(origin[0] + c * RES, origin[1] + (rows - r - 1) * RES,
                         origin[0] + (c + 1) * RES, origin[1] + (rows - r) * RES)
             for r, c in zip(*np.nonzero(occupied), strict=True)]
    return shapely.union_all(boxes)


def spec_of(tmp_path, image: np.ndarray, **keys) -> MapSpec:
    path = tmp_path / "map.png"
    iio.imwrite(path, image)
    return MapSpec(image=str(path), resolution=RES, **keys)


def pieces_region(spec: MapSpec) -> shapely.Geometry:
    polygons, _ = map_obstacles(spec)
    assert all(shapely.Polygon(p).is_valid and not shapely.Polygon(p).interiors for p in polygons)
    return shapely.union_all([shapely.Polygon(p) for p in polygons])


@pytest.mark.parametrize("tolerance", [0.01, 0.05, 0.2])
def test_the_cells_become_polygons_within_the_stated_tolerance(tmp_path, tolerance):
    g = grid()
    got = pieces_region(spec_of(tmp_path, g, tolerance=tolerance))
    exact = cells_region(g == 0)
    # marching squares cuts each corner by half a cell's diagonal at most, simplifying moves an
    # outline by the tolerance at most
    assert got.hausdorff_distance(exact) <= tolerance + RES * np.sqrt(2) / 2 + 1e-9
    # and so the area by at most the outline's length times the tolerance, and an eighth of a cell
    # at each corner
    corners = shapely.get_num_coordinates(exact.simplify(0))
    assert abs(got.area - exact.area) <= exact.length * tolerance + corners * RES ** 2 / 8
    inside = shapely.Point(2.75, 1.0)  # the ring's free inside stays free
    assert not got.contains(inside) and exact.covers(shapely.Point(0.55, 2.45))


def test_origin_and_resolution_place_the_map(tmp_path):
    g = grid()
    at_origin = pieces_region(spec_of(tmp_path, g))
    moved = pieces_region(spec_of(tmp_path, g, origin=(3.0, -2.0)))
    assert moved.equals_exact(shapely.affinity.translate(at_origin, 3.0, -2.0), 1e-9) or \
        moved.symmetric_difference(shapely.affinity.translate(at_origin, 3.0, -2.0)).area < 1e-9
    _, box = map_obstacles(spec_of(tmp_path, g, origin=(3.0, -2.0)))
    assert box.tolist() == [[3.0, -2.0], [3.0 + 40 * RES, -2.0 + 30 * RES]]


def test_free_occupied_unknown_and_negate(tmp_path):
    g = np.full((20, 20), 254, dtype=np.uint8)
    g[2:6, 2:6] = 0  # occupied
    g[10:14, 10:14] = 205  # unknown (ROS map_saver's grey)
    g[15:18, 2:5] = 100  # occupancy 0.61: between the thresholds, unknown too
    occupied = pieces_region(spec_of(tmp_path, g, tolerance=0.01))
    assert occupied.area == pytest.approx((16 + 16 + 9 - 12 / 8) * RES ** 2)  # each corner cut by 1/8 cell
    free_unknown = pieces_region(spec_of(tmp_path, g, unknown="free", tolerance=0.01))
    assert free_unknown.area == pytest.approx((16 - 4 / 8) * RES ** 2)
    negated = pieces_region(spec_of(tmp_path, 255 - g, negate=True, tolerance=0.01))
    assert negated.symmetric_difference(occupied).area < 1e-9


def test_a_ros_map_yaml_is_read_relative_to_its_world(tmp_path):
    iio.imwrite(tmp_path / "floor.pgm", grid())
    (tmp_path / "floor.yaml").write_text("image: floor.pgm\nresolution: 0.1\norigin: [1.0, 2.0, 0.0]\n"
                                         "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n")
    world_file = tmp_path / "w.toml"
    world_file.write_text(WORLD.format(map='file = "floor.yaml"'))
    world = load_world(world_file)
    walls = world_walls(world)
    assert "map" in walls.keys and walls.polygon_key(0) == "map (piece 0)"
    assert world.map.file == str(tmp_path / "floor.yaml")  # absolute: a run folder's world finds it
    assert pieces_region(world.map).bounds[:2] == pytest.approx((1.0, 2.0))


WORLD = """
[run]
duration = 5.0
[map]
{map}
[robots]
count = 6
model = "diff_drive"
radius = 0.12
comm_range = 2.0
deploy = {{ region = [[0.2, 0.2], [3.8, 0.2], [3.8, 2.8], [0.2, 2.8]] }}
[controller]
name = "consensus"
"""


def test_robots_placed_in_free_space_never_start_in_a_wall():
    """50 draws of the office floor's start, and the same team spread over the whole map: every disc
    is clear of every piece of the map."""
    world = load_world("blanket_lloyd_office", ["robots.deploy.region=[[0.5, 0.5], [19.5, 0.5], "
                                                "[19.5, 11.5], [0.5, 11.5]]", "robots.count=40"])
    solid = shapely.union_all([shapely.Polygon(p) for p in world_walls(world).polygons])
    for seed in range(50):
        poses = deploy(world.with_seed(seed), run_rngs(world.with_seed(seed))[0])
        gap = shapely.distance(solid, shapely.points(poses[:, :2]))
        assert gap.min() >= world.robots.radius - 1e-9, seed


@pytest.mark.parametrize(("table", "key", "said"), [
    ('file = "nowhere.yaml"', "map.file", "nowhere.yaml: No such file"),
    ('image = "nowhere.png"\nresolution = 0.1', "map.image", "nowhere.png"),
    ('image = "m.png"', "map", "an image needs its resolution"),
    ('image = "m.png"\nfile = "f.yaml"\nresolution = 0.1', "map", "exactly one of file"),
    ('image = "m.png"\nresolution = 0.1\norigin = [0.0, 0.0, 0.5]', "map", "rotated map"),
    ('image = "m.png"\nresolution = -0.1', "map.resolution", "greater than 0"),
    ('file = "bad.yaml"', "map.file", "expected a ROS map YAML"),
    ('file = "f.yaml"\nresolution = 0.1', "map", "set in the map's YAML file"),
])
def test_a_bad_map_is_one_line_naming_the_key(tmp_path, table, key, said):
    iio.imwrite(tmp_path / "m.png", grid())
    (tmp_path / "bad.yaml").write_text("just: text\n")
    (tmp_path / "f.yaml").write_text("image: m.png\nresolution: 0.1\n")
    world_file = tmp_path / "w.toml"
    world_file.write_text(WORLD.format(map=table))
    with pytest.raises(WorldError) as err:
        load_world(world_file)
    assert err.value.path == key and said in err.value.message and "\n" not in str(err.value)


def test_a_map_and_polygons_combine():
    doc = {"run": {"duration": 5.0}, "map": {"file": str(WORLDS / "maps" / "warehouse.yaml")},
           "obstacle": [{"polygon": [[22.0, 12.0], [23.0, 12.0], [23.0, 13.0]]}],
           "robots": {"count": 2, "comm_range": 2.0, "deploy": {"poses": [[1.0, 1.0, 0.0], [2.0, 1.0, 0.0]]}},
           "controller": {"name": "consensus"}}
    walls = world_walls(make_world(doc))
    assert walls.polygon_key(0) == "obstacle[0]" and walls.polygon_key(1) == "map (piece 0)"
    doc["robots"]["deploy"]["poses"][1] = [5.0, 2.5, 0.0]  # on the first rack
    with pytest.raises(WorldError, match=r"robots.deploy.poses\[1\].*overlaps map \(piece"):
        make_world(doc)


def test_the_office_free_space_is_the_blanket_worlds_region():
    world = load_world("blanket_lloyd_office")
    space = free_space(world.map)
    region = shapely.Polygon(world.task.params["region"], world.task.params["holes"])
    assert region.symmetric_difference(max(space.geoms, key=lambda g: g.area) if hasattr(space, "geoms")
                                       else space).area < 0.02 * region.area


def test_the_shipped_maps_and_their_worlds_are_what_the_script_draws(tmp_path):
    """worlds/maps/draw_maps.py, run again, writes the committed files byte for byte."""
    names = ["maps/office.pgm", "maps/office.yaml", "maps/warehouse.png", "maps/warehouse.yaml",
             "blanket_lloyd_office.toml", "corridor_warehouse_aisle.toml"]
    before = {name: (WORLDS / name).read_bytes() for name in names}
    subprocess.run([sys.executable, str(WORLDS / "maps" / "draw_maps.py")], check=True)
    assert {name: (WORLDS / name).read_bytes() for name in names} == before


def test_a_map_is_read_again_when_the_image_behind_its_yaml_changes(tmp_path):
    from sim2d.world.schema import MapSpec

    iio.imwrite(tmp_path / "m.png", grid())
    (tmp_path / "f.yaml").write_text("image: m.png\nresolution: 0.1\n")
    spec = MapSpec(file=str(tmp_path / "f.yaml"))
    before, _ = map_obstacles(spec)
    changed = grid()
    changed[5:11, 5:15] = 254  # the block taken away; the YAML as it was
    iio.imwrite(tmp_path / "m.png", changed)
    after, _ = map_obstacles(spec)
    assert len(after) == len(before) - 1
