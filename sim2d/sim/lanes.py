"""A batch's worlds side by side: rows b n .. (b + 1) n of every stacked array are world b's.

`stack` joins B worlds' arrays, states, views, messages or commands into one
of B n rows; `part` takes world b's rows of such a one, `span` some
worlds' rows side by side. Dataclasses (`RobotState`, `BoundaryView`, `Messages`,
`Command`) go field by field; None stays None. A batch's graph is
block-diagonal, world b's robots linked only among themselves:
`block_diagonal` joins B worlds' graphs (`block_rows` their CSR index arrays),
`blocks` takes some worlds' out, `link_ends` finds each world's links among its upper links.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np
from scipy.sparse import csr_array

from sim2d.sparse import csr
from sim2d.types import Command


def stack(parts: Sequence[Any]) -> Any:
    """B worlds' values, world after world (None when the first is None)."""
    first = parts[0]
    if first is None:
        return None
    if is_dataclass(first):
        return type(first)(**{f.name: stack([getattr(p, f.name) for p in parts]) for f in fields(first)})
    return np.concatenate(parts)


def part(whole: Any, b: int, n: int) -> Any:
    """World b's rows of a stacked value (views of arrays)."""
    return span(whole, slice(b * n, (b + 1) * n))


def span(whole: Any, rows: slice) -> Any:
    """Those rows of a stacked value (views of arrays): some worlds' side by side."""
    if whole is None:
        return None
    if is_dataclass(whole):
        return type(whole)(**{f.name: span(getattr(whole, f.name), rows) for f in fields(whole)})
    return whole[rows]


def command_part(command: Any, b: int, n: int) -> Any:
    """World b's rows of a stacked `Command` (as `part`, without looking the fields up; anything
    but a Command is given back, for the engine's check to name)."""
    if not isinstance(command, Command):
        return command
    rows = slice(b * n, (b + 1) * n)
    heading, turn_rate = command.heading, command.turn_rate
    return Command(command.speed[rows], heading=None if heading is None else heading[rows],
                   turn_rate=None if turn_rate is None else turn_rate[rows])


def block_rows(parts: Sequence[tuple[np.ndarray, np.ndarray]], n: int) -> tuple[np.ndarray, np.ndarray]:
    """The CSR (indptr, indices) of B worlds' (indptr, indices) of n rows each as one block-diagonal
    pattern: world b's rows after the worlds before it, its columns shifted by b n (one world's as
    they are)."""
    if len(parts) == 1:
        return parts[0]
    starts = np.cumsum([0] + [indptr[-1] for indptr, _ in parts[:-1]])
    indptr = np.concatenate([[0], *(ptr[1:] + start for (ptr, _), start in zip(parts, starts, strict=True))])
    indices = np.concatenate([cols + b * n for b, (_, cols) in enumerate(parts)])
    return indptr, indices


def link_ends(links: np.ndarray, n: int, worlds: int) -> np.ndarray:
    """Where each of `worlds` worlds' links begin among a block-diagonal graph's upper links ((links,
    2), in row order; world b's are links[ends[b]:ends[b + 1]]). The rows are sought in the links'
    own dtype: numpy would otherwise convert the links to the rows' (a copy of them all: 0.09-0.12 s
    of a period of 10^6 robots in cProfile, benchmarks/README.md, "SpaceIO's own accessors, a
    batch's recording page by page")."""
    if worlds == 1:
        return np.array([0, len(links)])
    return np.searchsorted(links[:, 0], np.arange(worlds + 1, dtype=links.dtype) * n)


def block_diagonal(graphs: Sequence[csr_array]) -> csr_array:
    """B worlds' graphs of n robots each as one (B n, B n) graph; world b's robots are rows
    b n .. (b + 1) n."""
    n = graphs[0].shape[0]
    indptr, indices = block_rows([(g.indptr, g.indices) for g in graphs], n)
    data = np.concatenate([g.data for g in graphs])
    return csr(data, indices, indptr, (len(graphs) * n, len(graphs) * n))


def blocks(graph: csr_array, n: int, worlds: Sequence[int]) -> csr_array:
    """The block-diagonal graph of `worlds` (their blocks of n robots in a block-diagonal `graph`, in
    the order given), every row's entries as they were."""
    indptr, indices, data = graph.indptr, graph.indices, graph.data
    spans = [(indptr[b * n], indptr[(b + 1) * n]) for b in worlds]
    counts = np.concatenate([[0], *(np.diff(indptr[b * n:(b + 1) * n + 1]) for b in worlds)])
    out = len(worlds) * n
    return csr(np.concatenate([data[lo:hi] for lo, hi in spans]),
               np.concatenate([indices[lo:hi] - (b - j) * n for j, (b, (lo, hi)) in
                               enumerate(zip(worlds, spans, strict=True))]),
               np.cumsum(counts), (out, out))
