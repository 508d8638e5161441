"""Golden metrics of the coverage worlds: what the suite checks a controller against.

Regenerate after a change that alters results on purpose (and say why in the
commit): `.venv/bin/python -m tests.goldens [WORLD...]`. Each file records the
environment it was measured in (`environment()`), and a failing comparison
names both environments. Files: tests/golden/WORLD.json, one entry per
"model/weights" configuration.

Which numbers are exact and which follow the CPU's floating point, stated
here and nowhere else (`mismatches` applies it). numpy computes sines,
exponentials and the like with other instructions at another SIMD level,
which round differently in the last bit; measured on one machine at three of
its levels (baseline SSE, X86_V3 with AVX2, X86_V4 with AVX-512, chosen by
NPY_DISABLE_CPU_FEATURES) with the goldens of 2026-12-18:

- a configuration that converges to a fixed formation gives the same
  numbers to 2e-5 relative (`EXACT`; the largest difference seen was 6.2e-6,
  of the turning of sweep_turn's robots in the physics at the baseline
  level), but for what its robots in the physics are left with once formed:
  errors of 1e-8 to 1e-6 m or rad, the floor the contacts leave, which agree
  to `RESIDUAL` absolute;
- in the `CHAOTIC` configurations the last bit steers the path (contacts of
  robots that never come to rest, random Stage B moves among them, or a
  safety layer circulating a crowd round obstacles), and their numbers
  agreed only within the tolerances of `SPREAD` by kind of number, each
  about twice the spread the three levels showed. The comparison still
  catches a law that got worse (tests/tasks/test_coverage.py shows two mutations
  it fails);
- a configuration whose path forks on the last bit at one moment and is
  otherwise exact keeps the numbers of each level where they differ (a
  golden file's `other_levels`, by `numpy_simd`), and must match one of
  its levels' numbers as tightly as above (`compare`). Measured on
  2026-12-25 on a machine with AVX-512 (X86_V4 and AVX512_ICL), every
  coverage world at its three levels: `barrier_obstacle_field` on
  diff_drive, whose turning_mean is 15.4439 at X86_V3 and 15.1461 at the
  baseline and at X86_V4; `blanket_lloyd_office` on ideal robots, whose
  turning_mean is 64.61 at the baseline and X86_V3 and 74.81 at X86_V4
  (turning_worst 279.0 and 418.3: a robot's heading step of about pi goes
  one way or the other), and on diff_drive, whose turning_mean is 26.68 at
  X86_V3 and X86_V4 and 26.30 at the baseline; every other number of theirs
  agreed to `EXACT`, and every other configuration matched its goldens at
  every level. Add a level's numbers with
  `NPY_DISABLE_CPU_FEATURES=... .venv/bin/python -m tests.goldens
  --other-level WORLD`; regenerating a world drops them.
"""

from __future__ import annotations

import importlib.metadata
import json
import sys
from pathlib import Path

from sim2d import Simulation, list_worlds, load_world

GOLDEN_DIR = Path(__file__).with_name("golden")


def coverage_worlds() -> list[str]:
    """The shipped worlds whose task is a formation."""
    return [w for w in list_worlds() if load_world(w).task.kind != "consensus"]


def configurations(name: str) -> list[tuple[str | None, str | None]]:
    """(model, weights) pairs checked for a world: ideal robots with each weighting of a sweep,
    physical robots with the world's own weighting; a mixed team's world as it is (model None: its
    teams' own models)."""
    world = load_world(name)
    if world.team:
        return [(None, None)]
    weights = ["uniform", "boundary"] if world.controller.name == "sweep" else [None]
    own = world.controller.params.get("weights") if world.controller.name == "sweep" else None
    return [("ideal_unicycle", w) for w in weights] + [("diff_drive", own)]


def key(model: str | None, weights: str | None) -> str:
    """The entry name of a configuration in a golden file."""
    return f"{model or 'teams'}/{weights or 'default'}"


def measure(name: str, model: str | None, weights: str | None) -> dict[str, float | int | None]:
    """The golden metrics of one configuration of a world: the task's own, and the closest approaches."""
    sets = ([f"robots.model={model}"] if model else []) + ([f"controller.weights={weights}"] if weights else [])
    sim = Simulation(load_world(name, sets))
    result = sim.run()
    if result.status != "ok":
        raise RuntimeError(f"{name} {key(model, weights)}: {result.error}")
    keys = [*sim.task.metrics(result.trajectory, sim.physical), "min_separation", "min_clearance",
            "obstacle_violations"]
    return {k: result.metrics[k] for k in keys}


EXACT = (2e-5, 1e-9)  # relative, absolute
RESIDUAL = 1e-6  # absolute: the errors formed robots in the physics are left with
RESIDUALS = ("formation_error", "formation_error_mean", "formation_error_before_event", "spacing_error",
             "heading_error", "heading_spread", "sweep_speed_error")
CHAOTIC = {  # world: the configurations whose paths follow the CPU's last bits
    "blanket_lattice_square": {"diff_drive/default"},  # spare robots pushing each other off vertices
    "blanket_lattice_region_with_hole": {"diff_drive/default"},
    "blanket_vff": {"ideal_unicycle/default", "diff_drive/default"},  # forces never at rest
    "corridor_obstacles": {"diff_drive/default"},  # the safety layer circulating robots round boxes
}
# by kind of number in a chaotic configuration: (relative, absolute) tolerance; measured spreads at
# the three SIMD levels in brackets
SPREAD = {
    "count": (0.1, 0.0),  # periods to form or cover: [none seen; 15 of 515 on the goldens before]
    "fraction": (0.0, 2e-3),  # covered_fraction [5.6e-4]
    "six_connected": (0.0, 0.5),  # a share of a dozen robots [0.25]
    "smoothness": (0.15, 0.0),  # turning, retreat, largest heading step [6.7 %]
    "length": (0.25, 1e-6),  # errors, costs [13 % of a lattice error of 0.86 m]
    "hole": (0.0, 0.01),  # largest_hole, m^2 [3.9e-3]
    "contact": (0.0, 5e-3),  # min_separation, min_clearance, m [1.0e-3]
}
KINDS = {"periods_to_form": "count", "periods_to_cover": "count", "periods_to_reform": "count",
         "covered_fraction": "fraction", "six_connected": "six_connected", "turning_mean": "smoothness",
         "turning_worst": "smoothness", "max_heading_step": "smoothness", "retreat_mean": "smoothness",
         "retreat_worst": "smoothness", "largest_hole": "hole", "min_separation": "contact",
         "min_clearance": "contact"}


def mismatches(name: str, config: str, got: dict, want: dict) -> list[str]:
    """The golden numbers `got` does not match, each as "metric: got X, golden Y" (none: it matches).

    Integers (counts, violations) and None are exact but in a chaotic configuration's counts;
    floats as the module's docstring says."""
    chaotic = config in CHAOTIC.get(name, set())
    out = []
    if got.keys() != want.keys():
        return [f"metrics {sorted(got.keys() ^ want.keys())} are in one and not the other"]
    for k, v in want.items():
        g = got[k]
        kind = KINDS.get(k, "length")
        if chaotic and kind == "count" and v is not None and g is not None:
            rel, tol = SPREAD["count"][0], 0.0
        elif v is None or g is None or isinstance(v, bool) or isinstance(v, int):
            if g != v:
                out.append(f"{k}: got {g}, golden {v}")
            continue
        elif chaotic:
            rel, tol = SPREAD[kind]
        else:
            rel, tol = EXACT[0], RESIDUAL if k in RESIDUALS else EXACT[1]
        if not abs(g - v) <= tol + rel * abs(v):
            out.append(f"{k}: got {g!r}, golden {v!r} (within {rel:g} x golden + {tol:g})")
    return out


def environment() -> dict[str, str]:
    """What the last digits of a run depend on beyond the code: the numeric libraries' versions and
    the SIMD level numpy dispatches to on this CPU (its vectorised functions may round differently
    from one level or version to another, and the long chaotic runs of some worlds grow a last-bit
    difference into the sixth digit)."""
    from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    versions = {name: importlib.metadata.version(name) for name in ("numpy", "scipy", "shapely", "pymunk")}
    return versions | {"numpy_simd": " ".join(t for t in __cpu_dispatch__ if __cpu_features__.get(t)) or "baseline"}


def compare(name: str, config: str, got: dict, stored: dict) -> list[str]:
    """`mismatches` of `got` against a configuration's goldens (`load(name)`): none when it matches
    the numbers of one of the levels they were measured at, else those against the main ones."""
    levels = [stored[config]] + [other[config] for other in stored.get("other_levels", {}).values()
                                 if config in other]
    found = [mismatches(name, config, got, want) for want in levels]
    return [] if not all(found) else found[0]


def load(name: str) -> dict[str, dict]:
    """The stored goldens of a world: one entry per configuration, and the `environment` they were
    measured in."""
    return json.loads((GOLDEN_DIR / f"{name}.json").read_text())


def main(names: list[str], other_level: bool = False) -> None:
    """Measure and write the goldens of the named coverage worlds (all of them if none); with
    `other_level`, keep a world's goldens and add this SIMD level's numbers of the configurations
    that match none of its levels."""
    GOLDEN_DIR.mkdir(exist_ok=True)
    for name in names or coverage_worlds():
        path = Path(GOLDEN_DIR / f"{name}.json")
        entries = {key(m, w): measure(name, m, w) for m, w in configurations(name)}
        if other_level:
            stored = load(name)
            differ = {config: got for config, got in entries.items() if compare(name, config, got, stored)}
            if differ:
                stored.setdefault("other_levels", {}).setdefault(environment()["numpy_simd"], {}).update(differ)
            entries = stored
        else:
            entries["environment"] = environment()
        path.write_text(json.dumps(entries, indent=2, sort_keys=True) + "\n")
        print(path)


if __name__ == "__main__":
    main([a for a in sys.argv[1:] if a != "--other-level"], "--other-level" in sys.argv[1:])
