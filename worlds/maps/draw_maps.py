"""Draw the two shipped occupancy maps and write the worlds on them (run from anywhere):

    python worlds/maps/draw_maps.py

- office.pgm / office.yaml: a 20 m x 12 m office floor at 5 cm per cell, in
  ROS map_server's format (254 free, 0 occupied, 205 unknown): outer walls,
  a corridor between two rows of rooms with doors onto it, tables, and a
  store room whose inside is unknown. World `blanket_lloyd_office`: Lloyd
  blanket coverage of its free space (the region written into the world is
  the free space sim2d reads from the map, simplified).
- warehouse.png / warehouse.yaml: a 24 m x 14 m warehouse with four racks
  and the aisles between them. World `corridor_warehouse_aisle`: a corridor
  sweep along the aisle between the first two racks.

tests/world/test_maps.py checks that this script reproduces the committed
files byte for byte.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v3 as iio
import numpy as np

HERE = Path(__file__).resolve().parent
RESOLUTION = 0.05
FREE, OCCUPIED, UNKNOWN = 254, 0, 205


class Floor:
    """A grey image of `width` x `height` metres, drawn with rectangles in metres (y up)."""

    def __init__(self, width: float, height: float) -> None:
        self.grid = np.full((round(height / RESOLUTION), round(width / RESOLUTION)), FREE, dtype=np.uint8)

    def fill(self, x0: float, y0: float, x1: float, y1: float, value: int = OCCUPIED) -> None:
        rows = self.grid.shape[0]
        c0, c1 = round(x0 / RESOLUTION), round(x1 / RESOLUTION)
        r0, r1 = rows - round(y1 / RESOLUTION), rows - round(y0 / RESOLUTION)
        self.grid[r0:r1, c0:c1] = value

    def walls(self, thickness: float = 0.2) -> None:
        h, w = self.grid.shape[0] * RESOLUTION, self.grid.shape[1] * RESOLUTION
        for box in ((0, 0, w, thickness), (0, h - thickness, w, h), (0, 0, thickness, h),
                    (w - thickness, 0, w, h)):
            self.fill(*box)


def office() -> np.ndarray:
    floor = Floor(20.0, 12.0)
    floor.walls()
    floor.fill(0.0, 5.0, 20.0, 5.15)  # the corridor's south wall ...
    floor.fill(0.0, 7.0, 20.0, 7.15)  # ... and its north wall
    for x in (5.0, 10.0, 15.0):  # rooms to the north
        floor.fill(x, 7.0, x + 0.15, 12.0)
    for x in (7.0, 14.0):  # rooms to the south
        floor.fill(x, 0.0, x + 0.15, 5.0)
    for x in (2.0, 7.0, 12.0, 17.0):  # doors onto the corridor, 1.2 m wide
        floor.fill(x, 7.0, x + 1.2, 7.15, FREE)
    for x in (3.0, 10.0, 16.5):
        floor.fill(x, 5.0, x + 1.2, 5.15, FREE)
    for x, y in ((2.0, 9.5), (7.5, 9.0), (12.0, 10.0), (3.0, 2.0), (10.0, 2.5), (16.0, 1.5)):  # tables
        floor.fill(x, y, x + 1.2, y + 0.8)
    floor.fill(17.5, 9.5, 19.8, 11.8)  # the store room's walls, and its inside unknown
    floor.fill(17.7, 9.7, 19.8, 11.8, UNKNOWN)
    return floor.grid


def warehouse() -> np.ndarray:
    floor = Floor(24.0, 14.0)
    floor.walls()
    for y in (2.0, 5.0, 8.0, 11.0):  # racks 1 m deep, 18 m long, aisles 2 m wide between them
        floor.fill(3.0, y, 21.0, y + 1.0)
    return floor.grid


def yaml_text(image: str, negate: int = 0) -> str:
    return (f"image: {image}\nresolution: {RESOLUTION}\norigin: [0.0, 0.0, 0.0]\nnegate: {negate}\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n")


def region_lines(name: str, polygon) -> list[str]:
    """A TOML key holding a polygon's vertices, rounded to the millimetre."""
    points = ", ".join(f"[{x:.3f}, {y:.3f}]" for x, y in polygon)
    return [f"{name} = [{points}]"]


def office_world() -> str:
    import shapely

    from sim2d.world.maps import free_space
    from sim2d.world.schema import MapSpec

    space = free_space(MapSpec(file=str(HERE / "office.yaml")))
    part = max(getattr(space, "geoms", [space]), key=lambda g: g.area)
    part = shapely.simplify(part, 0.02)
    outline = list(part.exterior.coords)[:-1]
    holes = [list(h.coords)[:-1] for h in part.interiors]
    hole_text = ", ".join("[" + ", ".join(f"[{x:.3f}, {y:.3f}]" for x, y in h) + "]" for h in holes)
    return "\n".join([
        '# written by worlds/maps/draw_maps.py: edit that script, then run it again',
        'description = """',
        "Lloyd blanket coverage of an office floor read from its occupancy map",
        "(worlds/maps/office.yaml, ROS map_server's format, 5 cm cells): 10",
        "diff_drive robots start in the corridor's west end and spread over the",
        "free space of the rooms and the corridor, each toward the centroid of its",
        "Voronoi cell within that free space (the task's region: the map's free",
        "space, holes where the tables stand), the walls solid, the [safety]",
        "layer keeping them off the walls. The rooms are not convex: a cell's",
        "centroid may lie behind a wall, where the robot waits at the wall.",
        '"""',
        "",
        "[run]", "duration = 300.0", "control_period = 1.0", "seed = 0",
        "",
        "[map]", 'file = "maps/office.yaml"',
        "",
        "[robots]", "count = 10", 'model = "diff_drive"', "radius = 0.15", "v_max = 0.5", "w_max = 1.5",
        "comm_range = 25.0", "sensing_range = 1.5",
        "",
        "[robots.diff_drive]", "slow_while_turning = true",
        "",
        "[robots.deploy]", "region = [[0.6, 5.5], [4.5, 5.5], [4.5, 6.6], [0.6, 6.6]]",
        'heading = [0.0, "2pi"]',
        "",
        "[controller]", 'name = "lloyd"',
        "",
        "[safety]", "clearance = 0.05",
        "",
        "[task]", 'kind = "blanket"', *region_lines("region", outline), f"holes = [{hole_text}]",
        "tolerance = 1e-3", "physical_tolerance = 0.05",
        ""])


def warehouse_world() -> str:
    return "\n".join([
        '# written by worlds/maps/draw_maps.py: edit that script, then run it again',
        'description = """',
        "A corridor sweep along a warehouse aisle read from its occupancy map",
        "(worlds/maps/warehouse.yaml, 5 cm cells): 3 diff_drive robots form a",
        "barrier across the 2 m aisle between the first two racks, evenly spaced",
        "from rack to rack, and sweep along it at 0.05 m/s; the racks are solid",
        "(the map), and so are the corridor's walls along their faces.",
        '"""',
        "",
        "[run]", "duration = 300.0", "control_period = 1.0", "seed = 0",
        "",
        "[map]", 'file = "maps/warehouse.yaml"',
        "",
        "[corridor]", "axis = [[3.0, 4.0], [21.0, 4.0]]", "width = 2.0",
        "",
        "[robots]", "count = 3", 'model = "diff_drive"', "radius = 0.15", "v_max = 0.5", "w_max = 1.5",
        "comm_range = 2.0",
        "",
        "[robots.diff_drive]", "slow_while_turning = true",
        "",
        "[robots.deploy]", "region = [[3.3, 3.3], [5.0, 3.3], [5.0, 4.7], [3.3, 4.7]]",
        'heading = [0.0, "2pi"]', "connected = true",
        "",
        "[controller]", 'name = "corridor"', "gain = 0.5",
        "",
        "[safety]", "clearance = 0.05",
        "",
        "[task]", 'kind = "corridor"', "sweep_speed = 0.05", "tolerance = 1e-6", "physical_tolerance = 0.05",
        ""])


def main() -> None:
    iio.imwrite(HERE / "office.pgm", office())
    (HERE / "office.yaml").write_text(yaml_text("office.pgm"), encoding="utf-8")
    iio.imwrite(HERE / "warehouse.png", warehouse())
    (HERE / "warehouse.yaml").write_text(yaml_text("warehouse.png"), encoding="utf-8")
    worlds = HERE.parent
    (worlds / "blanket_lloyd_office.toml").write_text(office_world(), encoding="utf-8")
    (worlds / "corridor_warehouse_aisle.toml").write_text(warehouse_world(), encoding="utf-8")


if __name__ == "__main__":
    main()
