"""The disk graph of a large team by a cell list, compiled: O(n) a period, rows sorted as CSR wants.

The plane is cut into square cells of side h > R (R the radius; h is larger
only where the team's extent would need more than about 4 n cells), the
robots are sorted by cell (a counting sort), and each robot is compared with
the robots of its own cell and the eight around it (each pair of robots
once): every robot within R of it is among them. A pair is linked when dx^2 + dy^2 <= R^2, the test a
cKDTree pair search makes, so both find the same graph
(tests/sim/test_network.py). Each row's columns are sorted, so the CSR
arrays are those a sort of the tree's pairs gives.

The degrees are counted in cell order, where both ends of a link lie near in
memory; so are the places each row is written to as the links are found, and
only the writes of the links themselves go to robots far apart in memory (at
10^6 robots at random the graph takes 0.31-0.33 s, against 0.36-0.40 s
counting and writing by robot number: benchmarks/README.md, "A million
robots' graph in cell order, their points mixed in one pass").

A leaf module (numpy and numba): the engine's disk graphs and deployment
(`sim2d.sim`), the live view's links, and the swept separation's pairs
(`sim2d.measure.separation`: the robots sorted by cell, `by_cell`, then
`nearest_in_cells` and `least_gap_in_cells`). Every kernel that scans
neighbouring cells is in this file: numba's cache of a kernel is made
afresh only when the kernel's own file changes, so a scan compiled into
another file's kernel could keep an older cell layout.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit


@njit(cache=True)
def _bounds(position: np.ndarray) -> tuple[float, float, float, float, int]:
    """(x_min, y_min, x_max, y_max, bad) of positions (n >= 1, 2) in one pass; bad is the first robot
    with a coordinate that is not finite, or -1."""
    x0 = x1 = position[0, 0]
    y0 = y1 = position[0, 1]
    for i in range(len(position)):
        x, y = position[i, 0], position[i, 1]
        if not (np.isfinite(x) and np.isfinite(y)):
            return x0, y0, x1, y1, i
        x0, x1 = min(x0, x), max(x1, x)
        y0, y1 = min(y0, y), max(y1, y)
    return x0, y0, x1, y1, -1


@njit(cache=True)
def _cells(position: np.ndarray, x0: float, y0: float, h: float, cx: np.ndarray, cy: np.ndarray
           ) -> tuple[int, int]:
    """Each robot's cell column into `cx` and row into `cy`, both from 1 (a ring of empty cells round
    the team); returns the largest of each."""
    columns = rows = 0
    for i in range(len(position)):
        cx[i] = np.int64(np.floor((position[i, 0] - x0) / h)) + 1
        cy[i] = np.int64(np.floor((position[i, 1] - y0) / h)) + 1
        columns, rows = max(columns, cx[i]), max(rows, cy[i])
    return columns, rows


@njit(cache=True)
def _by_cell(position: np.ndarray, cx: np.ndarray, cy: np.ndarray, ny: int, start: np.ndarray,
             order: np.ndarray, xs: np.ndarray, ys: np.ndarray, cell: np.ndarray) -> None:
    """The robots sorted by cell (numbered cx ny + cy; stable) into `order`, their x, y and cell in
    that order into `xs`, `ys` and `cell`, and where each cell's robots begin into `start` (zeros,
    one more than the cells)."""
    for i in range(len(cx)):
        start[cx[i] * ny + cy[i] + 1] += 1
    for c in range(len(start) - 1):
        start[c + 1] += start[c]
    at = start[:-1].copy()
    for i in range(len(cx)):
        c = cx[i] * ny + cy[i]
        order[at[c]] = i
        xs[at[c]], ys[at[c]], cell[at[c]] = position[i, 0], position[i, 1], c
        at[c] += 1


@njit(cache=True)
def _rows(position: np.ndarray, cx: np.ndarray, cy: np.ndarray, ny: int, start: np.ndarray, order: np.ndarray,
          xs: np.ndarray, ys: np.ndarray, cell: np.ndarray, r2: float, at: np.ndarray, indptr: np.ndarray
          ) -> None:
    """The robots sorted by cell (`_by_cell`), then the rows' starts by robot number into `indptr` and,
    in cell order, where each row's columns go into `at` (`_links` counting, `_row_starts`)."""
    _by_cell(position, cx, cy, ny, start, order, xs, ys, cell)
    _links(xs, ys, cell, start, ny, order, r2, at, np.empty(0, dtype=np.int64), False)
    _row_starts(order, at, indptr)


@njit(cache=True)
def _columns(xs: np.ndarray, ys: np.ndarray, cell: np.ndarray, start: np.ndarray, ny: int, order: np.ndarray,
             r2: float, at: np.ndarray, out: np.ndarray, indptr: np.ndarray) -> None:
    """Every row's columns into `out`, sorted (`_links` filling, `_sort_rows`)."""
    _links(xs, ys, cell, start, ny, order, r2, at, out, True)
    _sort_rows(out, indptr)


@njit(cache=True, inline="always")
def _neighbour_runs(s: int, start: np.ndarray, cell: np.ndarray, ny: int
                   ) -> tuple[tuple[int, int], tuple[int, int]]:
    """The two runs (first, last) of robots in cell order that robot s (in cell order) is compared
    with so that each pair of robots in neighbouring cells is met once: those after it in its own
    cell and the cell above (c + 1), and those in the three cells of the next column (c + ny - 1 ..
    c + ny + 1)."""
    c = cell[s]
    return (s + 1, start[c + 2]), (start[c + ny - 1], start[c + ny + 2])


@njit(cache=True)
def _links(xs: np.ndarray, ys: np.ndarray, cell: np.ndarray, start: np.ndarray, ny: int, order: np.ndarray,
           r2: float, at: np.ndarray, out: np.ndarray, fill: bool) -> None:
    """Every link once, in cell order (`xs`, `ys`, `cell` and `at` are in that order, so both ends
    of a link are near in memory; `order` maps it back to robot numbers): count both ends' links into
    `at` (fill False; zeros), or write each end's robot number into the other's row of `out` at the
    places `at` holds (fill True; rows left unsorted). Each robot is compared with the two runs of
    robots `_neighbour_runs` gives."""
    for s in range(len(xs)):
        for first, last in _neighbour_runs(s, start, cell, ny):
            for t in range(first, last):
                dx = xs[s] - xs[t]
                dy = ys[s] - ys[t]
                if dx * dx + dy * dy <= r2:
                    if fill:
                        out[at[s]] = order[t]
                        out[at[t]] = order[s]
                    at[s] += 1
                    at[t] += 1


@njit(cache=True)
def _row_starts(order: np.ndarray, at: np.ndarray, indptr: np.ndarray) -> None:
    """From each robot's link count in cell order (`at`), the rows' starts by robot number into
    `indptr` (n + 1; zeros) and, in cell order, back into `at`."""
    for s in range(len(order)):
        indptr[order[s] + 1] = at[s]
    for i in range(len(order)):
        indptr[i + 1] += indptr[i]
    for s in range(len(order)):
        at[s] = indptr[order[s]]


@njit(cache=True)
def _sort_rows(out: np.ndarray, indptr: np.ndarray) -> None:
    """Each row's columns in increasing order (insertion sort: a row holds a handful)."""
    for i in range(len(indptr) - 1):
        for a in range(indptr[i] + 1, indptr[i + 1]):
            v = out[a]
            b = a - 1
            while b >= indptr[i] and out[b] > v:
                out[b + 1] = out[b]
                b -= 1
            out[b + 1] = v


def upper_links(indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """(links, 2) int32 [i, j], i < j, of a symmetric CSR graph: its upper triangle, row by row."""
    out = np.empty((_upper_count(indptr, indices), 2), dtype=np.int32)
    _upper(indptr, indices, out)
    return out


@njit(cache=True)
def _upper_count(indptr: np.ndarray, indices: np.ndarray) -> int:
    """The entries above the diagonal."""
    count = 0
    for i in range(len(indptr) - 1):
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] > i:
                count += 1
    return count


@njit(cache=True)
def _upper(indptr: np.ndarray, indices: np.ndarray, out: np.ndarray) -> None:
    """`upper_links` into `out`."""
    at = 0
    for i in range(len(indptr) - 1):
        for k in range(indptr[i], indptr[i + 1]):
            if indices[k] > i:
                out[at, 0] = i
                out[at, 1] = indices[k]
                at += 1


class Cells(NamedTuple):
    """Robots sorted by square cells of side h (numbered cx ny + cy; a ring of empty cells round the
    team): in cell order their robot numbers, x, y and cells, and where each cell's robots begin."""

    order: np.ndarray
    xs: np.ndarray
    ys: np.ndarray
    cell: np.ndarray
    start: np.ndarray
    ny: int


def by_cell(position: np.ndarray, radius: float) -> Cells:
    """The robots at `position` (n >= 1, 2) sorted by cells a hair wider than `radius` (wider only
    where the team's extent would need more than about 4 n cells): every robot within `radius` of
    one is in its cell or the eight around it."""
    (order, xs, ys, cell, start, ny), cx, cy = _unsorted(position, radius)
    _by_cell(position, cx, cy, ny, start, order, xs, ys, cell)
    return Cells(order, xs, ys, cell, start, ny)


def cell_list_graph(position: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(indptr, indices) of the disk graph of radius `radius` on `position` (n, 2), every row's
    columns sorted (int64)."""
    n = len(position)
    if not n:
        return np.zeros(1, dtype=np.int64), np.empty(0, dtype=np.int64)
    (order, xs, ys, cell, start, ny), cx, cy = _unsorted(position, radius)
    indptr, at = np.zeros(n + 1, dtype=np.int64), np.zeros(n, dtype=np.int64)
    r2 = radius * radius
    _rows(position, cx, cy, ny, start, order, xs, ys, cell, r2, at, indptr)
    out = np.empty(indptr[-1], dtype=np.int64)
    _columns(xs, ys, cell, start, ny, order, r2, at, out, indptr)
    return indptr, out


def _unsorted(position: np.ndarray, radius: float) -> tuple[Cells, np.ndarray, np.ndarray]:
    """`by_cell`'s arrays before the robots are sorted into them (`start` zeros, the others
    unwritten), and each robot's cell column and row (from 1). They are numpy's, not a kernel's:
    numpy asks for 2 MiB pages for a large array, and a kernel's 4 KiB pages made a graph of 10^6
    robots 4-9 % slower (benchmarks/README.md, "The ideal unicycle and the cell list in fewer
    calls, a period's recorded state compiled")."""
    n = len(position)
    cx, cy = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
    columns, rows, bad = _grid(position, radius, cx, cy)
    if bad >= 0:  # a cell of no number would index outside the grid
        raise ValueError(f"robot {bad}'s position {position[bad].tolist()} is not finite")
    ny = rows + 2
    start = np.zeros((columns + 2) * ny + 1, dtype=np.int64)
    order, xs, ys, cell = np.empty(n, dtype=np.int64), np.empty(n), np.empty(n), np.empty(n, dtype=np.int64)
    return Cells(order, xs, ys, cell, start, ny), cx, cy


@njit(cache=True)
def _grid(position: np.ndarray, radius: float, cx: np.ndarray, cy: np.ndarray) -> tuple[int, int, int]:
    """Each robot's cell column into `cx` and row into `cy` (`_cells`), the cells a hair wider than
    `radius` (wider where the team's extent would need more than about 4 n cells); returns the
    largest column and row and the first robot with a coordinate that is not finite (-1 for none;
    then nothing is written)."""
    n = len(position)
    x0, y0, x1, y1, bad = _bounds(position)
    if bad >= 0:
        return 0, 0, bad
    span = max(x1 - x0, y1 - y0)
    # a hair wider than R, so that rounding the quotients cannot put two robots R apart two cells apart
    h = max(radius * (1.0 + 1e-9), span / max(1.0, np.sqrt(4.0 * n)))
    columns, rows = _cells(position, x0, y0, h, cx, cy)
    return columns, rows, -1


def nearest_in_cells(cells: Cells) -> float:
    """The least squared distance of two robots in neighbouring cells (inf when no two are)."""
    return _nearest_in_cells(cells.xs, cells.ys, cells.cell, cells.start, cells.ny)


def least_gap_in_cells(cells: Cells, end: np.ndarray, radius: np.ndarray, travel: np.ndarray,
                       near: float) -> float:
    """The least over the pairs of robots in neighbouring cells at most `near` plus their two
    `travel`s apart at the start (the cells' positions) of their closest approach moving straight
    to `end` (by robot number, as `radius` and `travel`) less their radii: the closest point of
    their relative motion, its parameter clipped to [0, 1] (a NaN, once met, the least, as np.min
    has it)."""
    return _least_gap_in_cells(cells.order, cells.xs, cells.ys, cells.cell, cells.start, cells.ny, end,
                               radius, travel, near)


@njit(cache=True)
def _nearest_in_cells(xs: np.ndarray, ys: np.ndarray, cell: np.ndarray, start: np.ndarray, ny: int) -> float:
    best = np.inf
    for s in range(len(xs)):
        for first, last in _neighbour_runs(s, start, cell, ny):
            for t in range(first, last):
                dx, dy = xs[s] - xs[t], ys[s] - ys[t]
                best = min(best, dx * dx + dy * dy)
    return best


@njit(cache=True)
def _least_gap_in_cells(order: np.ndarray, xs: np.ndarray, ys: np.ndarray, cell: np.ndarray,
                        start: np.ndarray, ny: int, end: np.ndarray, radius: np.ndarray, travel: np.ndarray,
                        near: float) -> float:
    best = np.inf
    for s in range(len(xs)):
        i = order[s]
        for first, last in _neighbour_runs(s, start, cell, ny):
            for t in range(first, last):
                j = order[t]
                rx, ry = xs[s] - xs[t], ys[s] - ys[t]
                reach = near + travel[i] + travel[j]
                if rx * rx + ry * ry > reach * reach:
                    continue
                dx, dy = (end[i, 0] - end[j, 0]) - rx, (end[i, 1] - end[j, 1]) - ry
                speed2 = dx * dx + dy * dy
                u = -(rx * dx + ry * dy) / (speed2 if speed2 > 0 else 1.0)
                u = u if u != u or u > 0.0 else 0.0  # np.clip(u, 0, 1)
                u = u if u != u or u < 1.0 else 1.0
                gap = np.hypot(rx + u * dx, ry + u * dy) - (radius[i] + radius[j])
                if gap < best or gap != gap:
                    best = gap
    return best
