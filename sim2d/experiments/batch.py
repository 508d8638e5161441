"""Seed sweeps and parameter grids on Dask (`dask.distributed`): one machine or a cluster.

Every combination of grid values times every seed is one run. Runs go to
Dask workers (a local cluster with one single-threaded worker per core by
default, or an existing scheduler's address) in chunks: a chunk is one grid
cell and up to `chunk` seeds, run in lockstep by one `Simulation(world,
seeds=...)` (each row equals its single run bit for bit). A worker that dies
has its chunks retried by Dask. A chunk's rows are appended to
`DIR/rows.jsonl` the moment it arrives, so an interrupted batch (Ctrl-C, a
killed process) keeps every finished row, and running the same command again
skips them. At the end (also after Ctrl-C) `DIR/results.parquet` (and
`results.csv` on request) and `DIR/summary.json` are written from those rows.

A run's row depends only on the world, its grid values and its seed: the
world file's text travels with each task, so workers on other machines need
no shared files.
"""

from __future__ import annotations

import copy
import itertools
import json
import logging
import os
import re
import signal
import threading
import time
import tomllib
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim2d.experiments.compare import CHUNK, paired
from sim2d.experiments.stats import percentiles
from sim2d.tasks import converged_metrics, headline_metrics
from sim2d.world.loading import WorldError, apply_override, parse_override, resolve_world, validate_world

ROWS = "rows.jsonl"
CONNECT_SECONDS = 10


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    """`key=v1,v2,...` items -> {key: [values]}, each value read as TOML (else a string)."""
    grid: dict[str, list[Any]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip() or not raw.strip():
            raise WorldError("--grid", item, "expected key=value1,value2,...")
        grid[key.strip()] = [parse_override(f"{key}={v}")[1] for v in raw.split(",")]
    return grid


def run_key(cell: dict[str, Any], seed: int, overrides: list[str]) -> str:
    """The identity of one run in a batch: its grid values, seed and the batch's overrides."""
    return json.dumps({"grid": cell, "seed": seed, "set": list(overrides)}, sort_keys=True)


def auto_chunk(runs_per_cell: int, workers: int) -> int:
    """Seeds per chunk: enough chunks for every worker to take about four of each cell's runs
    (so rows keep arriving and the load stays even), at most `compare.CHUNK`."""
    return max(1, min(CHUNK, -(-runs_per_cell // (4 * workers))))


def _cell_world(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
                seed: int, plugins: tuple[str, ...]):
    """The world of one grid cell and seed, from the world file's text."""
    doc = tomllib.loads(text)
    for item in overrides:
        apply_override(doc, *parse_override(item))
    for key, value in cell.items():
        apply_override(doc, key, copy.deepcopy(value))
    apply_override(doc, "run.seed", seed)
    return validate_world(doc, source, name, plugins)


def _row(cell: dict[str, Any], seed: int, overrides: list[str], result: Any, error: str | None,
         keep: str | None, wall_time: float) -> dict[str, Any]:
    """The results-table row of one run (`error` for a run that raised before it had a result)."""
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
    row["wall_time"] = wall_time
    row["key"] = run_key(cell, seed, overrides)
    return row


def run_one(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
            seed: int, keep: str | None, plugins: tuple[str, ...] = ()) -> dict[str, Any]:
    """Run one grid cell and seed; the row of the results table (never raises)."""
    from sim2d.sim.simulation import simulate

    started = time.perf_counter()
    result, error = None, None
    try:
        result = simulate(_cell_world(text, source, name, overrides, cell, seed, plugins))
    except Exception as exc:  # a run that raises is a row, and the batch goes on
        error = f"{type(exc).__name__}: {exc}"
    return _row(cell, seed, overrides, result, error, keep, time.perf_counter() - started)


def run_chunk(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
              seeds: list[int], keep: str | None, plugins: tuple[str, ...] = ()) -> list[dict[str, Any]]:
    """Run one grid cell for several seeds in lockstep; their rows (never raises).

    Each row equals `run_one`'s for its seed apart from `wall_time` (the
    chunk's, shared out). A chunk that cannot start (a seed whose deployment
    or controller fails at reset) is run one seed at a time, so that only
    the failing seeds' rows say so.
    """
    from sim2d.sim.simulation import Simulation

    if len(seeds) == 1:
        return [run_one(text, source, name, overrides, cell, seeds[0], keep, plugins)]
    started = time.perf_counter()
    try:
        world = _cell_world(text, source, name, overrides, cell, seeds[0], plugins)
        results = Simulation(world, seeds=seeds).run()
    except Exception:  # some seed cannot start: find which, one at a time
        return [run_one(text, source, name, overrides, cell, s, keep, plugins) for s in seeds]
    share = (time.perf_counter() - started) / len(seeds)
    return [_row(cell, s, overrides, r, None, keep, share) for s, r in zip(seeds, results, strict=True)]


def _done_rows(out: Path) -> dict[str, dict[str, Any]]:
    """The finished rows of a batch folder; a last line cut short by a kill is removed (it is redone)."""
    path = out / ROWS
    if not path.exists():
        return {}
    data = path.read_bytes()
    if data and not data.endswith(b"\n"):  # torn by a kill mid-write: cut it off, so no row is glued to it
        data = data[: data.rfind(b"\n") + 1]
        with path.open("r+b") as fh:
            fh.truncate(len(data))
    rows = {}
    for line in data.decode("utf-8", errors="replace").splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:  # a damaged line (never one of ours in full): the run is redone
            continue
        if isinstance(row, dict) and "key" in row:
            rows[row["key"]] = row
    return rows


def cell_id(cell: dict[str, Any]) -> str:
    """A grid cell as text: equal for equal values, NaN included (NaN never equals NaN)."""
    return json.dumps(cell, sort_keys=True, default=str)


def folder_name(cell: dict[str, Any], seed: int) -> str:
    """The name of a kept run's folder: the grid values made safe for a file name, and the seed."""
    tag = "_".join(f"{k}={v}" for k, v in cell.items())
    tag = re.sub(r"[^A-Za-z0-9_.=+-]+", "_", tag).replace("..", "_").strip("._")[:120]
    return f"{tag}_seed{seed}" if tag else f"seed{seed}"


def summarise_cells(rows: list[dict[str, Any]], grid: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """Per grid cell: runs, failed runs, converged runs, the spread of the tasks' headline metrics, and
    for every cell after the first the paired comparison with the first (`compare.paired`, by seed)."""
    cells: list[dict[str, Any]] = []
    first: list[dict[str, Any]] = []  # the first cell's finished runs
    for values in itertools.product(*grid.values()) if grid else [()]:
        cell = dict(zip(grid, values, strict=True))
        mine = [r for r in rows if cell_id({k: r.get(f"grid.{k}") for k in cell}) == cell_id(cell)]
        ok = [r for r in mine if r["status"] == "ok"]
        entry: dict[str, Any] = {"cell": cell, "runs": len(mine), "failed": len(mine) - len(ok)}
        for metric in headline_metrics():
            if any(metric in r for r in ok):
                got = [r[metric] for r in ok if r.get(metric) is not None]
                if metric in converged_metrics():
                    entry[f"converged ({metric})"] = len(got)
                entry[metric] = percentiles(got)
        if cells:  # paired with the first cell by seed: wins, ratio and its interval, Wilcoxon
            pairs = {metric: _by_seed(ok, first, metric) for metric in converged_metrics()
                     if any(metric in r for r in ok)}
            entry["against_first_cell"] = {m: paired(*ab) for m, ab in pairs.items() if ab[0]}
        else:
            first = ok
        cells.append(entry)
    return cells


def _by_seed(rows: list[dict[str, Any]], first: list[dict[str, Any]], metric: str
             ) -> tuple[list[Any], list[Any]]:
    """A metric of the seeds both cells ran: (this cell's values, the first cell's values)."""
    mine = {r["seed"]: r.get(metric) for r in rows}
    theirs = {r["seed"]: r.get(metric) for r in first}
    seeds = sorted(mine.keys() & theirs.keys())
    return [mine[s] for s in seeds], [theirs[s] for s in seeds]


def write_tables(rows: list[dict[str, Any]], out: Path, csv: bool) -> None:
    """results.parquet (and results.csv) from the rows, one column per key."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    columns = sorted({k for r in rows for k in r} - {"key"})
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    pq.write_table(table, out / "results.parquet")
    if csv:
        pacsv.write_csv(table, out / "results.csv")


def _local_cluster(workers: int):
    """A local cluster of single-threaded worker processes that leave Ctrl-C to this process.

    The workers start with SIGINT ignored (an ignored signal stays ignored in
    a child), so a Ctrl-C at the terminal interrupts the batch here, once,
    and the workers print no tracebacks; their logs below CRITICAL are
    silenced (a worker still busy when the scheduler closes logs a failed
    heartbeat at ERROR, seen once in a full test run under load; a run that
    fails reaches its row and the client anyway).
    Dask's four-line warning that another cluster holds its HTTP port (two
    batches at once) is silenced too: the cluster simply takes another port.
    """
    from distributed import LocalCluster

    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", r"Port \d+ is already in use", UserWarning)
            return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                dashboard_address=None, silence_logs=logging.CRITICAL)
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)


def run_batch(world: str | Path, seeds: list[int], grid: dict[str, list[Any]] | None = None,
              out: str | Path = "renders/batch", overrides: list[str] = (),
              client: Any = None, workers: int | None = None, csv: bool = False,
              keep_trajectories: bool = False,
              progress: Callable[[int, int, int], None] | None = None,
              plugins: tuple[str, ...] | list[str] = (), chunk: int | None = None
              ) -> list[dict[str, Any]]:
    """Run every grid cell x seed on Dask; the rows of the results table, in grid-then-seed order.

    `client`: a `distributed.Client` (or a scheduler address); None starts a
    local cluster with `workers` single-threaded workers (default: one per
    core). `chunk`: seeds per task (default `auto_chunk`). `progress(done,
    failed, total)` is called as rows arrive.
    `plugins` are .py files the world may name classes from (each worker
    loads them).
    """
    from distributed import Client, as_completed

    path = resolve_world(world)
    plugins = tuple(str(Path(p).resolve()) for p in plugins)
    text = path.read_text(encoding="utf-8")
    grid = dict(grid or {})
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cells = [dict(zip(grid, v, strict=True)) for v in itertools.product(*grid.values())] or [{}]
    overrides = list(overrides)
    keys = {(i, s): run_key(cell, s, overrides) for i, cell in enumerate(cells) for s in seeds}
    wanted = [(i, cell, seed) for i, cell in enumerate(cells) for seed in seeds]
    rows = _done_rows(out)
    todo = [(cell, [s for s in seeds if keys[i, s] not in rows]) for i, cell in enumerate(cells)]
    keep = str(out / "runs") if keep_trajectories else None
    failed = sum(rows[keys[i, s]]["status"] != "ok" for i, _, s in wanted if keys[i, s] in rows)
    done = len(wanted) - sum(len(left) for _, left in todo)
    if progress is not None:
        progress(done, failed, len(wanted))
    own_cluster = None
    own_client = client is None or isinstance(client, str)  # closed here; a caller's is left open
    if client is None:
        own_cluster = _local_cluster(workers or os.cpu_count() or 1)
        client = Client(own_cluster)
    elif isinstance(client, str):
        try:
            client = Client(client, timeout=CONNECT_SECONDS)
        except OSError as exc:
            raise ConnectionError(f"cannot reach the Dask scheduler at {client} within "
                                  f"{CONNECT_SECONDS} s ({exc})") from None
    try:
        size = chunk or auto_chunk(len(seeds), len(client.scheduler_info()["workers"]) or 1)
        chunks = [(cell, left[i:i + size]) for cell, left in todo for i in range(0, len(left), size)]
        futures = [client.submit(run_chunk, text, str(path), path.stem, overrides, c, ss, keep,
                                 plugins, pure=False, retries=2) for c, ss in chunks]
        with (out / ROWS).open("a", encoding="utf-8") as log:
            for future in as_completed(futures):
                for row in future.result():
                    log.write(json.dumps(row, default=float) + "\n")
                    rows[row["key"]] = row
                    done += 1
                    failed += row["status"] != "ok"
                log.flush()
                if progress is not None:
                    progress(done, failed, len(wanted))
    finally:
        ordered = [rows[keys[i, s]] for i, _, s in wanted if keys[i, s] in rows]
        if ordered:
            write_tables(ordered, out, csv)
            summary = {"world": path.stem, "seeds": list(seeds), "grid": grid,
                       "overrides": overrides, "rows": len(ordered),
                       "cells": summarise_cells(ordered, grid)}
            (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
        if own_client:
            client.close()
        if own_cluster is not None:
            own_cluster.close()
    return ordered
