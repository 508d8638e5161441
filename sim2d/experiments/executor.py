"""Runs of a world file on Dask workers, in chunks of seeds run in lockstep: the one executor of
`sim2d batch`, `sim2d compare` and `sim2d suite`.

A chunk is one configuration (the world file's text, its overrides and a
grid cell's values) and up to `CHUNK` seeds, run by one `Batch(world,
seeds=...)` on a worker (each run equals its single run bit for bit); its
result is one row per seed (`run_chunk`). The workers are a local cluster
of single-threaded processes, one per core by default, or an existing
scheduler's (`connected`). The world file's text travels with each task, so
workers on other machines need no shared files.
"""

from __future__ import annotations

import copy
import logging
import multiprocessing
import os
import re
import shlex
import sys
import tempfile
import time
import tomllib
import warnings
from collections.abc import Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

from sim2d import interrupts
from sim2d.world.loading import apply_override, parse_override, validate_world

CHUNK = 32
"""Seeds run in lockstep at a time, at most: lockstep gains little beyond it
(benchmarks/small_teams.py)."""
CONNECT_SECONDS = 10
ROW_KEYS = {"seed", "status", "wall_time", "chunk_runs", "key"}
"""The keys of a row that are not a metric (a grid cell's values are `grid.KEY` besides)."""


def run_key(cell_key: str, seed: int) -> str:
    """The identity of one run in a batch: its cell's `world_key` and its seed."""
    return f"{cell_key}:{seed}"


def auto_chunk(runs_per_cell: int, workers: int) -> int:
    """Seeds per chunk: enough chunks for every worker to take about four of each cell's runs
    (so rows keep arriving and the load stays even), at most `CHUNK`."""
    return max(1, min(CHUNK, -(-runs_per_cell // (4 * workers))))


def cell_world(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
               seed: int, plugins: tuple[str, ...]):
    """The world of one grid cell and seed, from the world file's text."""
    doc = tomllib.loads(text)
    for item in overrides:
        apply_override(doc, *parse_override(item))
    for key, value in cell.items():
        apply_override(doc, key, copy.deepcopy(value))
    apply_override(doc, "run.seed", seed)
    return validate_world(doc, source, name, plugins)


def _row(cell: dict[str, Any], seed: int, cell_key: str, result: Any, error: str | None,
         keep: str | None, wall_time: float, runs: int = 1) -> dict[str, Any]:
    """The results-table row of one run (`error` for a run that raised before it had a result):
    `wall_time` is its share of the wall time of the `runs` runs (`chunk_runs`) that ran together."""
    from sim2d.output.results import write_run

    row: dict[str, Any] = {f"grid.{k}": v for k, v in cell.items()}
    row |= {"seed": seed, "status": "ok"}  # "ok", or the error message
    if error is not None:
        row["status"] = error
    else:
        if result.status != "ok":
            row["status"] = result.error
        row |= result.metrics
    if keep is not None and result is not None:
        try:
            write_run(result, Path(keep) / folder_name(cell, seed))
        except OSError as exc:  # the row stands; the run folder could not be kept
            row["status"] = f"{row['status']}; could not keep the run folder: {exc.strerror or exc}"
    row["wall_time"], row["chunk_runs"] = wall_time, runs
    row["key"] = run_key(cell_key, seed)
    return row


def run_one(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
            seed: int, keep: str | None, plugins: tuple[str, ...], cell_key: str) -> dict[str, Any]:
    """Run one grid cell and seed; the row of the results table (never raises)."""
    from sim2d.sim.simulation import simulate

    started = time.perf_counter()
    result, error = None, None
    try:
        result = simulate(cell_world(text, source, name, overrides, cell, seed, plugins))
    except Exception as exc:  # a run that raises is a row, and the batch goes on
        error = f"{type(exc).__name__}: {exc}"
    return _row(cell, seed, cell_key, result, error, keep, time.perf_counter() - started)


def run_chunk(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
              seeds: list[int], keep: str | None, plugins: tuple[str, ...], cell_key: str
              ) -> list[dict[str, Any]]:
    """Run one grid cell for several seeds in lockstep; their rows (never raises).

    Each row equals `run_one`'s for its seed apart from `wall_time`: the
    chunk's wall time divided by its seeds (the runs of a chunk share every
    period, so no run has a time of its own). A chunk that cannot start (a
    seed whose deployment or controller fails at reset) is run one seed at
    a time, so that only the failing seeds' rows say so.
    """
    from sim2d.sim.simulation import Batch

    if len(seeds) == 1:
        return [run_one(text, source, name, overrides, cell, seeds[0], keep, plugins, cell_key)]
    started = time.perf_counter()
    try:
        world = cell_world(text, source, name, overrides, cell, seeds[0], plugins)
        results = Batch(world, seeds=seeds).run()
    except Exception:  # some seed cannot start: find which, one at a time
        return [run_one(text, source, name, overrides, cell, s, keep, plugins, cell_key) for s in seeds]
    share = (time.perf_counter() - started) / len(seeds)
    return [_row(cell, s, cell_key, r, None, keep, share, len(seeds))
            for s, r in zip(seeds, results, strict=True)]


def folder_name(cell: dict[str, Any], seed: int) -> str:
    """The name of a kept run's folder: the grid values made safe for a file name, and the seed."""
    tag = "_".join(f"{k}={v}" for k, v in cell.items())
    tag = re.sub(r"[^A-Za-z0-9_.=+-]+", "_", tag).replace("..", "_").strip("._")[:120]
    return f"{tag}_seed{seed}" if tag else f"seed{seed}"


@contextmanager
def _workers_ignore_ctrl_c() -> Iterator[None]:
    """Worker processes spawned meanwhile start Python with Ctrl-C ignored, by a launcher script
    (`trap "" INT`: an ignored signal stays ignored across exec, and Python then installs no
    KeyboardInterrupt), so that a Ctrl-C at the terminal, which reaches every process of the
    group, is handled by the batch process alone, once: the workers print no tracebacks (they used
    to print 70 lines). The batch process itself handles it throughout."""
    with tempfile.TemporaryDirectory(prefix="sim2d-workers-") as folder:
        launcher = Path(folder) / "python"
        launcher.write_text(f'#!/bin/sh\ntrap "" INT\nexec {shlex.quote(sys.executable)} "$@"\n')
        launcher.chmod(0o700)
        previous = multiprocessing.spawn.get_executable()
        multiprocessing.set_executable(str(launcher))
        try:
            yield
        finally:
            multiprocessing.set_executable(previous)


@contextmanager
def local_cluster(workers: int) -> Iterator[Any]:
    """A local cluster of single-threaded worker processes that leave Ctrl-C to this process, closed
    at the end.

    A Ctrl-C or SIGTERM while it starts waits until it has started (so that it
    can be closed whole: a half-started cluster printed 28-47 lines of
    traceback as Python exited) and is raised then. The workers' logs below
    CRITICAL are silenced (a worker still busy when the scheduler closes logs
    a failed heartbeat at ERROR, seen once in a full test run under load; a
    run that fails reaches its row and the client anyway). Dask's four-line
    warning that another cluster holds its HTTP port (two batches at once)
    is silenced too: the cluster simply takes another port.
    """
    from distributed import LocalCluster

    cluster = None
    with _workers_ignore_ctrl_c():
        try:
            with interrupts.held(), warnings.catch_warnings():
                warnings.filterwarnings("ignore", r"Port \d+ is already in use", UserWarning)
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                       dashboard_address=None, silence_logs=logging.CRITICAL)
            yield cluster
        finally:
            if cluster is not None:
                with interrupts.held():
                    cluster.close()


def connected(stack: ExitStack, client: Any, workers: int | None) -> Any:
    """A `distributed.Client` held by `stack`: `client` itself when it is one (left open), one to the
    scheduler at `client` when it is an address, else one to a local cluster of `workers`
    single-threaded workers (default: one per core)."""
    from distributed import Client

    if client is None:
        cluster = stack.enter_context(local_cluster(workers or os.cpu_count() or 1))
        return stack.enter_context(Client(cluster))
    if isinstance(client, str):  # closed with the stack; a caller's client is left open
        try:
            return stack.enter_context(Client(client, timeout=CONNECT_SECONDS))
        except OSError as exc:
            raise ConnectionError(f"cannot reach the Dask scheduler at {client} within "
                                  f"{CONNECT_SECONDS} s ({exc})") from None
    return client
