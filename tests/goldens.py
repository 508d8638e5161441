"""Golden metrics of the coverage worlds: what the suite checks a controller against.

Regenerate after a change that alters results on purpose (and say why in the
commit): `.venv/bin/python -m tests.goldens [WORLD...]`. Each file records the
environment it was measured in (`environment()`): on another CPU's SIMD level
or other numeric libraries the chaotic worlds (lattice, Lloyd, virtual forces,
contacts with obstacles) differ from the sixth digit on, and a failing
comparison names both environments. Files: worlds/golden/WORLD.json,
one entry per "model/weights" configuration.
"""

from __future__ import annotations

import importlib.metadata
import json
import sys
from pathlib import Path

from sim2d import Simulation, list_worlds, load_world
from sim2d.world.loading import worlds_dir

GOLDEN_DIR = worlds_dir() / "golden"


def coverage_worlds() -> list[str]:
    """The shipped worlds whose task is a formation."""
    return [w for w in list_worlds() if load_world(w).task.kind != "consensus"]


def configurations(name: str) -> list[tuple[str, str | None]]:
    """(model, weights) pairs checked for a world: ideal robots with each weighting of a sweep,
    physical robots with the world's own weighting."""
    world = load_world(name)
    weights = ["uniform", "boundary"] if world.controller.name == "sweep" else [None]
    own = world.controller.params.get("weights") if world.controller.name == "sweep" else None
    return [("ideal_unicycle", w) for w in weights] + [("diff_drive", own)]


def key(model: str, weights: str | None) -> str:
    """The entry name of a configuration in a golden file."""
    return f"{model}/{weights or 'default'}"


def measure(name: str, model: str, weights: str | None) -> dict[str, float | int | None]:
    """The golden metrics of one configuration of a world: the task's own, and the closest approaches."""
    sets = [f"robots.model={model}"] + ([f"controller.weights={weights}"] if weights else [])
    sim = Simulation(load_world(name, sets))
    result = sim.run()
    if result.status != "ok":
        raise RuntimeError(f"{name} {key(model, weights)}: {result.error}")
    keys = [*sim.task.metrics(result.trajectory, sim.physical), "min_separation", "min_clearance",
            "obstacle_violations"]
    return {k: result.metrics[k] for k in keys}


def environment() -> dict[str, str]:
    """What the last digits of a run depend on beyond the code: the numeric libraries' versions and
    the SIMD level numpy dispatches to on this CPU (its vectorised functions may round differently
    from one level or version to another, and the long chaotic runs of some worlds grow a last-bit
    difference into the sixth digit)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    versions = {name: importlib.metadata.version(name) for name in ("numpy", "scipy", "shapely", "pymunk")}
    return versions | {"numpy_simd": " ".join(t for t in __cpu_dispatch__ if __cpu_features__.get(t)) or "baseline"}


def load(name: str) -> dict[str, dict]:
    """The stored goldens of a world: one entry per configuration, and the `environment` they were
    measured in."""
    return json.loads((GOLDEN_DIR / f"{name}.json").read_text())


def main(names: list[str]) -> None:
    """Measure and write the goldens of the named coverage worlds (all of them if none)."""
    GOLDEN_DIR.mkdir(exist_ok=True)
    for name in names or coverage_worlds():
        entries = {key(m, w): measure(name, m, w) for m, w in configurations(name)}
        entries["environment"] = environment()
        path = Path(GOLDEN_DIR / f"{name}.json")
        path.write_text(json.dumps(entries, indent=2, sort_keys=True) + "\n")
        print(path)


if __name__ == "__main__":
    main(sys.argv[1:])
