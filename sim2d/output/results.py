"""A run directory: `summary.json` and `trajectory.npz` (docs/architecture.md, "Run folders")."""

from __future__ import annotations

import json
import math
import os
import platform
import zipfile
import zlib
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from sim2d.sim.simulation import RunResult
from sim2d.types import Trajectory
from sim2d.world.loading import validate_world
from sim2d.world.schema import World

PACKAGES = ("sim2d", "numpy", "scipy", "pymunk", "shapely", "pydantic")


def versions() -> dict[str, str]:
    """Versions of Python and of the packages a run's numbers depend on."""
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "unknown"
    return out


def json_ready(value: Any) -> Any:
    """`value` with every non-finite float written as the string "nan", "inf" or "-inf" (strict JSON)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {k: json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    return value


def summary(result: RunResult) -> dict[str, Any]:
    """The JSON-ready summary of a run."""
    world = result.world
    return {
        "world": world.name,
        "source": world.source,
        "status": result.status,
        "error": result.error,
        "seed": world.run.seed,
        "controller": {"name": world.controller.name, **world.controller.params},
        "robot_model": world.model_label,
        "task": world.task.kind,
        "plugins": list(world.plugins),
        "robot_count": world.team_size,
        "periods": world.run.periods,
        "control_period": world.run.control_period,
        **result.info,
        "wall_time": result.wall_time,
        "versions": versions(),
        "metrics": result.metrics,
        "world_config": world.model_dump(mode="json", exclude={"name", "source", "plugins"}),
    }


def atomic_write(path: Path, write: Any) -> None:
    """`write(tmp)` to a temporary name beside `path`, then rename it to `path`: the file is whole or
    absent. On any failure the temporary is removed, and an OSError names `path`."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError) and exc.filename is None:  # a write to an open file names none
            raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from exc
        raise


def write_run(result: RunResult, out: str | Path) -> None:
    """Write `trajectory.npz` then `summary.json` into `out` (created if needed)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    arrays = result.trajectory.arrays()

    def save_npz(tmp: Path) -> None:
        with tmp.open("wb") as fh:
            np.savez_compressed(fh, **arrays)

    atomic_write(out / "trajectory.npz", save_npz)
    text = json.dumps(json_ready(summary(result)), indent=2, allow_nan=False)
    atomic_write(out / "summary.json", lambda tmp: tmp.write_text(text + "\n", encoding="utf-8"))


class RunFolderError(ValueError):
    """A run folder (or a batch's results table) that is damaged; the message names the file and what
    is wrong with it."""


# the shape of each array a trajectory must hold, in K (periods run), n (robots)
REQUIRED = {"t": ("K+1",), "position": ("K+1", "n", 2), "heading": ("K+1", "n"), "speed": ("K+1", "n"),
            "turn_rate": ("K+1", "n"), "alive": ("K+1", "n"), "neighbour_count": ("K+1", "n"),
            "command_speed": ("K", "n")}
OPTIONAL = {"coordination": ("K+1", "n"), "command_heading": ("K", "n"), "command_turn_rate": ("K", "n"),
            "target": ("K+1", "n", 2), "link_offsets": ("K+2",), "frame_position": ("F", "n", 2),
            "frame_heading": ("F", "n"), "frame_alive": ("F", "n"), "frame_t": ("F",), "period": ("K+1",)}


def _headers(path: Path) -> dict[str, tuple[tuple[int, ...], np.dtype]]:
    """Each array's (shape, dtype) as its .npy header states it, checked against the bytes the archive
    holds for it (so a damaged header cannot make the reader allocate what is not there)."""
    headers = {}
    try:
        with zipfile.ZipFile(path) as archive:
            for info in archive.infolist():
                with archive.open(info) as fh:
                    version = np.lib.format.read_magic(fh)
                    if version not in ((1, 0), (2, 0)):
                        raise RunFolderError(f"{path}: {info.filename} is in .npy format {version}, "
                                             "which sim2d does not write")
                    read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                            else np.lib.format.read_array_header_2_0)
                    shape, _, dtype = read(fh)
                    start = fh.tell()
                if dtype.hasobject:
                    raise RunFolderError(f"{path}: {info.filename} holds Python objects, not numbers")
                size = math.prod(shape) * dtype.itemsize
                held = info.file_size - start
                if size != held:
                    raise RunFolderError(f"{path}: {info.filename} is damaged: its header claims "
                                         f"{size:,} bytes of data, the archive holds {held:,}")
                headers[info.filename.removesuffix(".npy")] = (shape, dtype)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as exc:
        if isinstance(exc, RunFolderError):
            raise
        raise RunFolderError(f"{path}: not a readable trajectory archive "
                             f"({type(exc).__name__}: {exc})") from None
    return headers


def _check_shapes(path: Path, headers: dict[str, tuple[tuple[int, ...], np.dtype]]) -> None:
    """Every required array present, and every array's shape the one its periods and robots imply."""
    missing = [name for name in REQUIRED if name not in headers]
    if missing:
        raise RunFolderError(f"{path}: no {', '.join(missing)} (not a sim2d trajectory, or damaged)")
    position = headers["position"][0]
    if len(position) != 3 or position[2] != 2 or position[0] < 1:
        raise RunFolderError(f"{path}: position has shape {position}, expected (periods + 1, robots, 2)")
    sizes = {"K+1": position[0], "K": position[0] - 1, "K+2": position[0] + 1, "n": position[1], 2: 2,
             "F": headers.get("frame_t", ((0,),))[0][0]}
    for name, want in (REQUIRED | OPTIONAL).items():
        expected = tuple(sizes[d] for d in want)
        if name in headers and headers[name][0] != expected:
            raise RunFolderError(f"{path}: {name} has shape {headers[name][0]}, expected {expected} for "
                                 f"{sizes['K']} periods of {sizes['n']} robots")


def read_trajectory(run_dir: str | Path) -> Trajectory:
    """The Trajectory stored in a run directory, checked: a damaged file is a RunFolderError naming
    it (not an archive, an array missing or of the wrong shape, a header that claims more than the
    file holds, or positions of alive robots that are not finite)."""
    path = Path(run_dir) / "trajectory.npz"
    headers = _headers(path)
    _check_shapes(path, headers)
    try:
        with np.load(path, allow_pickle=False) as data:
            fields = {k: data[k] for k in data.files}
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError) as exc:
        raise RunFolderError(f"{path}: damaged ({type(exc).__name__}: {exc})") from None
    bad = fields["alive"].astype(bool) & ~np.isfinite(fields["position"]).all(axis=2)
    if bad.any():
        k, i = (int(v[0]) for v in np.nonzero(bad))
        raise RunFolderError(f"{path}: the position of robot {i}, alive, is not finite at period {k}")
    names = Trajectory.__dataclass_fields__
    return Trajectory(**{k: fields.get(k) for k in names})


def read_results(batch_dir: str | Path) -> list[dict[str, Any]]:
    """The rows of a batch's `results.parquet`; a damaged table is a RunFolderError naming it."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(batch_dir) / "results.parquet"
    try:
        table = pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        raise RunFolderError(f"{path}: not a readable Parquet table ({exc})") from None
    if "status" not in table.column_names:
        raise RunFolderError(f"{path}: no status column (not a sim2d batch table)")
    if table.num_rows == 0:
        raise RunFolderError(f"{path}: holds no rows")
    return table.to_pylist()


def read_world(run_dir: str | Path) -> World:
    """The world a run directory was made from, validated from its summary as data.

    Nothing the world names (controller, robot model, task, plugin files) is
    loaded or instantiated: a run folder from someone else runs no code.
    """
    data = read_summary(run_dir)
    return validate_world(data["world_config"], data.get("source") or str(run_dir), data["world"],
                          resolve_names=False)


def read_summary(run_dir: str | Path) -> dict[str, Any]:
    """The summary stored in a run directory."""
    return json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))
