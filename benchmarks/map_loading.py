"""Loading a large occupancy map: a 2,000 x 2,000-cell floor plan at 5 cm (100 m x 100 m).

Scenario: a floor with outer walls, ten rows of rooms (walls 40 cm thick every 10 m, five 3 m doors
in each), seven corridors' walls across them with six doors each, and 200 furniture blocks of 25 cm
to 2 m, written as a PNG and its ROS map YAML. Timed: reading the map into sim2d's obstacles
(`sim2d.world.maps.map_obstacles`, its caches cleared: the image read, marching squares, nesting,
simplifying at 5 cm, cutting the holes out), median of 3 after one warm-up; counted: the polygons
and their vertices.
Targets (issue 33): under 2 s, and fewer than 5,000 vertices at 5 cm tolerance.
Run: python -m benchmarks.map_loading
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import imageio.v3 as iio
import numpy as np

from benchmarks.common import median_times, report
from sim2d.world import maps
from sim2d.world.schema import MapSpec

CELLS, RESOLUTION, TOLERANCE = 2000, 0.05, 0.05


def floor() -> np.ndarray:
    """The floor plan's grey image (254 free, 0 occupied)."""
    rng = np.random.default_rng(0)
    occupied = np.zeros((CELLS, CELLS), dtype=bool)
    occupied[:8] = occupied[-8:] = True
    occupied[:, :8] = occupied[:, -8:] = True
    for row in range(200, CELLS, 200):
        occupied[row:row + 8] = True
        for door in rng.integers(20, CELLS - 80, 5):
            occupied[row:row + 8, door:door + 60] = False
    for column in range(250, CELLS, 250):
        occupied[:, column:column + 8] = True
        for door in rng.integers(20, CELLS - 80, 6):
            occupied[door:door + 60, column:column + 8] = False
    for _ in range(200):
        x, y = rng.integers(30, CELLS - 60, 2)
        occupied[y:y + rng.integers(5, 40), x:x + rng.integers(5, 40)] = True
    return np.where(occupied, 0, 254).astype(np.uint8)


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        image = Path(folder) / "floor.png"
        iio.imwrite(image, floor())
        (Path(folder) / "floor.yaml").write_text(f"image: floor.png\nresolution: {RESOLUTION}\n"
                                                 "origin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                                 "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
        spec = MapSpec(file=str(Path(folder) / "floor.yaml"), tolerance=TOLERANCE)

        def load() -> float:
            maps._pieces.cache_clear()
            started = time.perf_counter()
            maps.map_obstacles(spec)
            return time.perf_counter() - started

        (seconds,) = median_times([load])
        polygons, _ = maps.map_obstacles(spec)
    vertices = sum(len(p) for p in polygons)
    report("map_loading", __doc__.split("\n\n")[1].replace("\n", " "),
           ["cells", "tolerance (m)", "load (s)", "polygons", "vertices"],
           [[f"{CELLS} x {CELLS}", TOLERANCE, seconds, len(polygons), vertices]])
    print(f"load {seconds:.2f} s: {'meets' if seconds < 2.0 else 'MISSES'} the target of 2 s; "
          f"{vertices} vertices: {'meets' if vertices < 5000 else 'MISSES'} the target of 5,000")


if __name__ == "__main__":
    main()
