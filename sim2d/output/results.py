"""A run directory: `summary.json` and `trajectory.npz` (docs/architecture.md, "Run folders")."""

from __future__ import annotations

import json
import math
import os
import platform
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
        "robot_model": world.robots.model,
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


def read_trajectory(run_dir: str | Path) -> Trajectory:
    """The Trajectory stored in a run directory."""
    with np.load(Path(run_dir) / "trajectory.npz") as data:
        fields = {k: data[k] for k in data.files}
    names = Trajectory.__dataclass_fields__
    return Trajectory(**{k: fields.get(k) for k in names})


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
