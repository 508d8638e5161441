"""Worlds from occupancy grids: a ROS map_server map (YAML and image) or an image, as solid polygons.

`[map] file = "floor.yaml"` (or `image = "floor.png"` with `resolution` and
`origin`) makes every occupied cell solid. A cell's occupancy is ROS
map_server's: p = (255 - v) / 255 of its grey value v (v / 255 with
`negate`), occupied above `occupied_thresh`, free below `free_thresh`,
unknown between (occupied by default, `unknown = "free"` otherwise). Row 0
of the image is the top of the map; `origin` is the lower-left corner of
its lower-left cell.

The occupied cells become polygons in three steps, each by a library:
scikit-image's marching squares (`find_contours` at level 0.5, on the grid
padded with free cells, so every contour closes) traces the outlines
between cells; shapely nests them by the even-odd rule (an outline inside
an even number of others bounds an occupied part, inside an odd number a
free part within one) and simplifies the result within `tolerance`,
keeping its topology; its holes (rooms, say) are cut out by splitting along vertical lines through them, until
every piece is a simple polygon, which is what sim2d's obstacles are. An
outline lies within half a cell's diagonal of the cells' edges (marching
squares cuts the corners) and within `tolerance` after simplifying. The
map's extent is also a solid box (`map_obstacles` gives it), so robots stay on the map.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import numpy as np
import shapely
from pydantic import ValidationError

from sim2d.world.schema import MapSpec, WorldCheckError


def _grey(path: Path) -> np.ndarray:
    """The grey values (rows, columns) of an image, 0-255 (colour averaged; alpha ignored)."""
    import imageio.v3 as iio

    image = np.asarray(iio.imread(path))
    if image.ndim == 3:
        image = image[..., :3].mean(axis=-1)
    if image.ndim != 2 or image.size == 0:
        raise ValueError(f"expected a grey or colour image, got an array of shape {image.shape}")
    if image.dtype == np.uint16:
        image = image / 257.0
    return image.astype(float)


def _stamp(path: Path) -> tuple[int, int]:
    info = os.stat(path)
    return info.st_mtime_ns, info.st_size


def image_form(spec: MapSpec) -> tuple[MapSpec, str]:
    """(the map as `image`, `resolution` and `origin`, the key that names it): a `file` map's ROS
    YAML read into that form, or a WorldCheckError naming `map.file`."""
    if spec.file is None:
        return spec, "map.image"
    import yaml

    key, path = "map.file", Path(spec.file)
    try:
        meta = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise WorldCheckError(key, f"{path}: {exc.strerror}") from None
    except (UnicodeDecodeError, yaml.YAMLError) as exc:
        raise WorldCheckError(key, f"{path}: cannot read the map's YAML: {exc}") from None
    if not isinstance(meta, dict) or "image" not in meta or "resolution" not in meta:
        raise WorldCheckError(key, f"{path}: expected a ROS map YAML with image, resolution and origin")
    try:
        image = MapSpec(image=str((path.parent / str(meta["image"])).resolve()),
                        resolution=meta["resolution"], origin=tuple(meta.get("origin", (0.0, 0.0, 0.0))),
                        occupied_thresh=meta.get("occupied_thresh", 0.65),
                        free_thresh=meta.get("free_thresh", 0.196), negate=bool(meta.get("negate", 0)),
                        unknown=spec.unknown, tolerance=spec.tolerance)
    except ValidationError as exc:
        where = ".".join(str(part) for part in exc.errors()[0]["loc"])
        raise WorldCheckError(key, f"{path}: {where}: {exc.errors()[0]['msg']}") from None
    except (ValueError, TypeError) as exc:
        raise WorldCheckError(key, f"{path}: {exc}") from None
    if meta.get("mode", "trinary") != "trinary":
        raise WorldCheckError(key, f"{path}: mode {meta['mode']!r}: only trinary maps are read")
    return image, key


def grid_of(image: MapSpec, key: str) -> tuple[np.ndarray, float, np.ndarray]:
    """(occupied (rows, columns) with row 0 the top, resolution, origin [x, y]) of a map in its
    `image_form`, or a WorldCheckError naming `key`."""
    path = Path(image.image)
    try:
        grey = _grey(path)
    except (OSError, ValueError) as exc:
        raise WorldCheckError(key, f"{path}: cannot read the map's image: {exc}") from None
    occupancy = grey / 255.0 if image.negate else (255.0 - grey) / 255.0
    occupied = occupancy > image.occupied_thresh
    if image.unknown == "occupied":
        occupied |= occupancy >= image.free_thresh
    origin = np.array(image.origin[:2] if image.origin is not None else (0.0, 0.0), dtype=float)
    return occupied, float(image.resolution), origin


def occupied_region(occupied: np.ndarray, resolution: float, origin: np.ndarray,
                    tolerance: float) -> shapely.Geometry:
    """The occupied cells as one (multi)polygon, outlines simplified within `tolerance`."""
    from skimage.measure import find_contours

    rows = occupied.shape[0]
    rings = []
    for c in find_contours(np.pad(occupied, 1).astype(np.uint8), 0.5):  # padded: cell centres at 1, 2, ...
        if len(c) >= 4:
            x = origin[0] + (c[:, 1] - 0.5) * resolution
            y = origin[1] + (rows - c[:, 0] + 0.5) * resolution
            rings.append(shapely.Polygon(np.column_stack([x, y])))
    if not rings:
        return shapely.Polygon()
    # the outlines do not cross: each is an occupied part's outside at an even depth of nesting, the
    # outside of a free part within one at an odd depth (the even-odd rule)
    rings = np.array(rings, dtype=object)
    tree = shapely.STRtree(rings)
    inside, outside = tree.query(shapely.points([r.exterior.coords[0] for r in rings]), predicate="within")
    depth = np.bincount(inside, minlength=len(rings))
    parent = np.full(len(rings), -1)
    for i, o in zip(inside, outside, strict=True):  # the enclosing outline one level up
        if depth[o] == depth[i] - 1:
            parent[i] = o
    parts = [shapely.Polygon(rings[k].exterior, [rings[h].exterior for h in np.flatnonzero(parent == k)])
             for k in np.flatnonzero(depth % 2 == 0)]
    region = shapely.union_all(parts)
    return shapely.simplify(region, tolerance, preserve_topology=True)


def simple_pieces(region: shapely.Geometry) -> list[shapely.Polygon]:
    """`region`'s polygons cut into simple polygons (no holes): each holed part split along a vertical
    line through its first hole, again until none has a hole."""
    from shapely.ops import split

    parts = [g for g in getattr(region, "geoms", [region]) if isinstance(g, shapely.Polygon) and g.area > 0]
    pieces = []
    while parts:
        part = parts.pop()
        if not part.interiors:
            pieces.append(shapely.polygons(part.exterior.coords))
            continue
        x = shapely.Polygon(part.interiors[0]).representative_point().x
        _, low, _, high = part.bounds
        cut = shapely.LineString([(x, low - 1.0), (x, high + 1.0)])
        parts.extend(g for g in split(part, cut).geoms if isinstance(g, shapely.Polygon) and g.area > 0)
    return pieces


@functools.lru_cache(maxsize=16)
def _pieces(image: MapSpec, key: str, stamp: tuple[int, int]) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    occupied, resolution, origin = grid_of(image, key)
    region = occupied_region(occupied, resolution, origin, image.tolerance)
    polygons = tuple(np.asarray(p.exterior.coords[:-1], dtype=float) for p in simple_pieces(region))
    rows, columns = occupied.shape
    box = np.array([origin, origin + resolution * np.array([columns, rows])])
    return polygons, box


def map_obstacles(spec: MapSpec) -> tuple[tuple[np.ndarray, ...], np.ndarray]:
    """(the map's occupied cells as simple polygons (k, 2) each, its extent [[x0, y0], [x1, y1]]),
    read once per version of its image and YAML (a WorldCheckError naming the key if it cannot be)."""
    image, key = image_form(spec)
    try:
        stamp = _stamp(Path(image.image))
    except OSError as exc:
        raise WorldCheckError(key, f"{image.image}: {exc.strerror}") from None
    return _pieces(image, key, stamp)


def free_space(spec: MapSpec) -> shapely.Geometry:
    """The map's free space: its extent minus its occupied cells (polygons, holes where obstacles
    stand inside it), for a task's region drawn from a map."""
    polygons, box = map_obstacles(spec)
    extent = shapely.box(*box[0], *box[1])
    return extent.difference(shapely.union_all([shapely.Polygon(p) for p in polygons]))
