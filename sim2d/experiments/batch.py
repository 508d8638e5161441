"""Seed sweeps and parameter grids on Dask (`dask.distributed`): one machine or a cluster.

Every combination of grid values times every seed is one run. Runs go to
Dask workers (a local cluster with one single-threaded worker per core by
default, or an existing scheduler's address) in chunks: a chunk is one grid
cell and up to `chunk` seeds, run in lockstep by one `Batch(world,
seeds=...)` (each row equals its single run bit for bit). A worker that dies
has its chunks retried by Dask. A chunk's rows are appended to
`DIR/rows.jsonl` the moment it arrives, so an interrupted batch (Ctrl-C, a
killed process) keeps every finished row, and running the same command again
skips them. At the end (also after Ctrl-C) `DIR/results.parquet` (and
`results.csv` on request) and `DIR/summary.json` are written from those rows.

A run's row depends only on the resolved world of its grid cell (the world
file with the overrides and grid values applied, validated), its seed, the
plugin files it loads and sim2d's version: its key is a hash of those
(`cell_key`), so a row is reused only for the same run. `DIR/batch.json`
records the hash of the batch's world; a folder made from another world (or
an edited one) is refused in one line, and `fresh` starts it again. A lock
on `DIR/.lock` keeps a second batch out of a folder while one runs. The world
file's text travels with each task, so workers on other machines need no
shared files.
"""

from __future__ import annotations

import fcntl
import hashlib
import itertools
import json
import shutil
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from pathlib import Path
from typing import Any

from sim2d import __version__, interrupts
from sim2d.experiments.compare import paired
from sim2d.experiments.executor import auto_chunk, cell_world, connected, run_chunk, run_key
from sim2d.experiments.stats import percentiles
from sim2d.tasks import converged_metrics, headline_metrics
from sim2d.world.loading import WorldError, parse_override, resolve_world
from sim2d.world.schema import World

ROWS = "rows.jsonl"
IDENTITY = "batch.json"  # which world the folder's rows are of
LOCK = ".lock"


class BatchFolderError(ValueError):
    """A batch folder that holds another world's rows, or one another batch is writing (exit 2)."""


def parse_grid(items: list[str]) -> dict[str, list[Any]]:
    """`key=v1,v2,...` items -> {key: [values]}, each value read as TOML (else a string)."""
    grid: dict[str, list[Any]] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip() or not raw.strip():
            raise WorldError("--grid", item, "expected key=value1,value2,...")
        grid[key.strip()] = [parse_override(f"{key}={v}")[1] for v in raw.split(",")]
    return grid


def world_key(world: World) -> str:
    """A hash of what a world's runs depend on but the seed: the resolved world, the contents of the
    plugin files it loads and sim2d's version."""
    data = world.model_dump(mode="json", exclude={"name": True, "source": True, "plugins": True,
                                                  "run": {"seed"}})
    digest = hashlib.sha256(json.dumps([data, __version__], sort_keys=True, default=str).encode())
    for plugin in world.plugins:
        digest.update(Path(plugin).read_bytes())
    return digest.hexdigest()[:20]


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
    """results.parquet (and results.csv) from the rows, one column per key, each written whole
    (to a temporary name, then renamed)."""
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from sim2d.output.results import atomic_write

    columns = sorted({k for r in rows for k in r} - {"key"})
    table = pa.Table.from_pylist([{c: r.get(c) for c in columns} for r in rows])
    atomic_write(out / "results.parquet", lambda tmp: pq.write_table(table, tmp))
    if csv:
        atomic_write(out / "results.csv", lambda tmp: pacsv.write_csv(table, tmp))


@contextmanager
def _folder(out: Path, key: str, name: str, fresh: bool) -> Iterator[None]:
    """Hold the batch folder `out` for a batch of world `name` (hash `key`): lock it against a second
    batch, refuse it when it holds another world's rows (unless `fresh`, which clears it first),
    and record the world it is for."""
    out.mkdir(parents=True, exist_ok=True)
    with (out / LOCK).open("w") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise BatchFolderError(f"{out}: another batch is running in this folder (wait for it, or "
                                   "use another --out)") from None
        identity = out / IDENTITY
        made = json.loads(identity.read_text()) if identity.is_file() else None
        has_rows = (out / ROWS).is_file() and (out / ROWS).stat().st_size > 0
        if fresh:
            for old in (ROWS, "results.parquet", "results.csv", "summary.json"):
                (out / old).unlink(missing_ok=True)
            shutil.rmtree(out / "runs", ignore_errors=True)
        elif has_rows and (made is None or made.get("key") != key):
            what = (f"a batch of {made.get('world')!r} made from another world or another version of "
                    "it" if made else "rows of an older sim2d")
            raise BatchFolderError(f"{out}: holds {what} (this batch is {name!r}); use another --out, "
                                   "or --fresh to start this folder again")
        identity.write_text(json.dumps({"world": name, "key": key, "sim2d": __version__}, indent=2) + "\n")
        yield


def run_batch(world: str | Path, seeds: list[int], grid: dict[str, list[Any]] | None = None,
              out: str | Path = "renders/batch", overrides: list[str] = (),
              client: Any = None, workers: int | None = None, csv: bool = False,
              keep_trajectories: bool = False,
              progress: Callable[[int, int, int], None] | None = None,
              plugins: tuple[str, ...] | list[str] = (), chunk: int | None = None,
              fresh: bool = False) -> list[dict[str, Any]]:
    """Run every grid cell x seed on Dask; the rows of the results table, in grid-then-seed order.

    `client`: a `distributed.Client` (or a scheduler address); None starts a
    local cluster with `workers` single-threaded workers (default: one per
    core). `chunk`: seeds per task (default `auto_chunk`). `progress(done,
    failed, total)` is called as rows arrive.
    `plugins` are .py files the world may name classes from (each worker
    loads them). Every cell's world is validated before anything runs (a
    WorldError names the cell); a folder holding another world's rows is a
    BatchFolderError, unless `fresh`.
    """
    path = resolve_world(world)
    plugins = tuple(str(Path(p).resolve()) for p in plugins)
    text = path.read_text(encoding="utf-8")
    grid = dict(grid or {})
    out = Path(out)
    cells = [dict(zip(grid, v, strict=True)) for v in itertools.product(*grid.values())] or [{}]
    overrides = list(overrides)
    base = cell_world(text, str(path), path.stem, overrides, {}, 0, plugins)
    cell_keys = [_checked_cell(text, str(path), path.stem, overrides, cell, plugins) for cell in cells]
    with _folder(out, world_key(base), path.stem, fresh), ExitStack() as stack:
        return _run(stack, path, text, seeds, grid, cells, cell_keys, out, overrides, client, workers, csv,
                    keep_trajectories, progress, plugins, chunk)


def _checked_cell(text: str, source: str, name: str, overrides: list[str], cell: dict[str, Any],
                  plugins: tuple[str, ...]) -> str:
    """The `world_key` of a grid cell's world, validated; a WorldError names the cell's values."""
    try:
        return world_key(cell_world(text, source, name, overrides, cell, 0, plugins))
    except WorldError as exc:
        label = " ".join(f"{k}={v}" for k, v in cell.items())
        raise WorldError(f"--grid {label}", exc.path, exc.message) from None


def _run(stack: ExitStack, path: Path, text: str, seeds: list[int], grid: dict[str, list[Any]],
         cells: list[dict[str, Any]], cell_keys: list[str], out: Path, overrides: list[str], client: Any,
         workers: int | None, csv: bool, keep_trajectories: bool,
         progress: Callable[[int, int, int], None] | None, plugins: tuple[str, ...], chunk: int | None
         ) -> list[dict[str, Any]]:
    """`run_batch` in a held folder: the rows it has, the runs it lacks on Dask, the tables."""
    from distributed import as_completed

    keys = {(i, s): run_key(cell_keys[i], s) for i in range(len(cells)) for s in seeds}
    wanted = [(i, cell, seed) for i, cell in enumerate(cells) for seed in seeds]
    rows = _done_rows(out)
    todo = [(i, cell, [s for s in seeds if keys[i, s] not in rows]) for i, cell in enumerate(cells)]
    keep = str(out / "runs") if keep_trajectories else None
    failed = sum(rows[keys[i, s]]["status"] != "ok" for i, _, s in wanted if keys[i, s] in rows)
    done = len(wanted) - sum(len(left) for _, _, left in todo)
    if progress is not None:
        progress(done, failed, len(wanted))
    try:
        client = connected(stack, client, workers)
        size = chunk or auto_chunk(len(seeds), len(client.scheduler_info()["workers"]) or 1)
        chunks = [(i, cell, left[j:j + size]) for i, cell, left in todo for j in range(0, len(left), size)]
        futures = [client.submit(run_chunk, text, str(path), path.stem, overrides, c, ss, keep, plugins,
                                 cell_keys[i], pure=False, retries=2) for i, c, ss in chunks]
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
            with interrupts.held():
                write_tables(ordered, out, csv)
                summary = {"world": path.stem, "seeds": list(seeds), "grid": grid,
                           "overrides": overrides, "rows": len(ordered),
                           "cells": summarise_cells(ordered, grid)}
                (out / "summary.json").write_text(json.dumps(summary, indent=2, default=float) + "\n")
    return ordered
