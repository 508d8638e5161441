"""Contacts as they happen: how close robots came to each other and to obstacles and walls, between
the per-period samples, not only at them.

Robots in the physics overlap what they touch by a little (pymunk resolves
a contact after it has happened), and a per-period sample of the positions
misses most of it. `ContactWatch` sits in a physical world's pymunk space
and sees every contact of every physics step (a pre-solve callback, which
changes nothing): per control period it keeps the deepest robot-robot
overlap, the deepest overlap of a robot with an obstacle or a solid wall,
and how many robot-steps overlapped an obstacle or a wall by more than
`VIOLATION_DEPTH` (the trajectory's `contact_*` series). Robots outside the
physics move in a straight line within a period, so their closest
approaches are exact (`sim2d.measure.separation`; a disc sweeping a segment
comes nearest an obstacle where the segment does). The metrics:

- `min_separation`: the least surface distance of two robots (m; < 0: overlap);
- `min_clearance`: the least surface distance of a robot to an obstacle or a
  solid wall (m; < 0: overlap; None in a world without either); a robot
  outside the physics whose centre enters an obstacle reads -radius or less;
- `obstacle_violations`: robot-physics-steps overlapping an obstacle or a
  wall by more than VIOLATION_DEPTH (a robot pressed into two at once counts
  twice; robots outside the physics: counted at the physics steps of
  `run.physics_dt` along their straight paths).

Robots in the physics are measured at their contacts and at their
recorded positions (their paths between samples are not straight, so
nothing is interpolated).
"""

from __future__ import annotations

import functools
import weakref

import numpy as np
import pymunk
import shapely
from llvmlite import ir
from numba import carray, cfunc, types
from numba.extending import intrinsic
from pymunk._chipmunk import ffi, lib

from sim2d.measure.separation import sampled_separation, swept_separation
from sim2d.types import Trajectory
from sim2d.world.geometry import Walls

_STATIC = lib.CP_BODY_TYPE_STATIC
_ANY = int(ffi.cast("uintptr_t", ~0))  # Chipmunk's wildcard collision type
_WATCHES: weakref.WeakKeyDictionary[pymunk.Space, ContactWatch] = weakref.WeakKeyDictionary()
VIOLATION_DEPTH = 0.01
"""Overlap with an obstacle or a wall (m) counted as a violation: a drive pushing into a wall at the
default acceleration settles about 3 mm deep (`sim2d.world.resources`), a disc entering it deeper."""

# the words of a watch's state, which the callback gets as its user data: Chipmunk's functions and
# where cpArbiter holds its bodies (known only at run time), then the period's deepest contacts
(_COUNT_FN, _DEPTH_FN, _TYPE_FN, _BODY_A, _BODY_B, _SEPARATION, _CLEARANCE, _VIOLATIONS) = range(8)


def _address(name: str) -> int:
    return int(ffi.cast("uintptr_t", ffi.addressof(lib, name)))


_BYTE = ir.IntType(8)


def _pointer(builder, address, kind=_BYTE):
    """An address as a pointer to `kind` (LLVM IR)."""
    return builder.inttoptr(address, kind.as_pointer())


@intrinsic
def _as_int(typingctx, pointer):
    """A pointer's address."""
    def codegen(context, builder, sig, args):
        return builder.ptrtoint(args[0], context.get_value_type(types.intp))
    return types.intp(types.voidptr), codegen


@intrinsic
def _words(typingctx, address):
    """The machine words at an address."""
    def codegen(context, builder, sig, args):
        return _pointer(builder, args[0], context.get_value_type(types.intp))
    return types.CPointer(types.intp)(types.intp), codegen


@intrinsic
def _as_doubles(typingctx, words):
    """The same memory as float64."""
    def codegen(context, builder, sig, args):
        return builder.bitcast(args[0], context.get_value_type(sig.return_type))
    return types.CPointer(types.float64)(types.CPointer(types.intp)), codegen


@intrinsic
def _call_int(typingctx, function, address):
    """`int function(void *)` at the address `function`."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.IntType(32), [_BYTE.as_pointer()])
        return builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1])])
    return types.int32(types.intp, types.intp), codegen


@intrinsic
def _call_double(typingctx, function, address, i):
    """`double function(void *, int)` at the address `function`."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.DoubleType(), [_BYTE.as_pointer(), ir.IntType(32)])
        return builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1]), args[2]])
    return types.float64(types.intp, types.intp, types.int32), codegen


def _pre_solve(arbiter, space, state):
    """Chipmunk's pre-solve callback: one contact into the watch's state (compiled by
    `_pre_solve_address`)."""
    words = carray(state, (8,))
    arb = _as_int(arbiter)
    count = _call_int(words[_COUNT_FN], arb)
    if count == 0:
        return
    depth = _call_double(words[_DEPTH_FN], arb, 0)
    if count == 2:
        other = _call_double(words[_DEPTH_FN], arb, 1)
        if other < depth:
            depth = other
    bodies = carray(_words(arb), (words[_BODY_B] + 1,))
    deepest = carray(_as_doubles(state), (8,))
    if (_call_int(words[_TYPE_FN], bodies[words[_BODY_A]]) == _STATIC
            or _call_int(words[_TYPE_FN], bodies[words[_BODY_B]]) == _STATIC):
        if depth < deepest[_CLEARANCE]:
            deepest[_CLEARANCE] = depth
        if depth < -VIOLATION_DEPTH:
            words[_VIOLATIONS] += 1
    elif depth < deepest[_SEPARATION]:
        deepest[_SEPARATION] = depth


@functools.cache
def _pre_solve_address() -> int:
    """The compiled callback's address, compiled (or loaded from numba's cache) at the first
    physical run of the process, not at import."""
    return cfunc(types.void(types.voidptr, types.voidptr, types.CPointer(types.intp)),
                 cache=True)(_pre_solve).address


class ContactWatch:
    """The deepest overlaps of a space's robots during the current control period.

    `separation` is the least robot-robot contact distance seen (negative:
    overlap; inf when no robots touched), `clearance` the same against
    obstacles and solid walls, `violations` the robot-steps whose overlap
    with an obstacle or wall exceeded VIOLATION_DEPTH. `take()` returns the
    three and starts the next period.

    The watch is a compiled callback (a numba `cfunc`, cached like the
    drive law's kernels) on the space's handler for any two collision
    types, which is what pymunk's `Space.on_collision()` with no types
    installs, without the Python pymunk runs around every contact (an
    `Arbiter`, a handler lookup, the callback itself): a crowd meets about
    80 contacts per physics step at N = 1000 (benchmarks/README.md,
    2026-12-17). It calls Chipmunk's own functions through their addresses:
    `cpArbiterGetCount`, `cpArbiterGetDepth` (the depth pymunk's batch API
    reports as DISTANCE_1 and DISTANCE_2; `Arbiter.contact_point_set`
    computes the same distance in another order, which rounds differently
    by about 1e-15 m) and `cpBodyGetType`. It relies on pymunk's `Space._space` and
    its cffi declarations of `cpArbiter` and `cpCollisionHandler`, pinned by
    pyproject.toml's pymunk range as sim2d/robots/bulk.py is. The watch's state
    (those addresses, where cpArbiter keeps its bodies, and the deepest
    contacts) is one array of machine words the callback gets as its user
    data; the space keeps the watch, and so that array, alive.
    """

    def __init__(self, space: pymunk.Space) -> None:
        self._state = np.zeros(8, dtype=np.intp)
        self._state[[_COUNT_FN, _DEPTH_FN, _TYPE_FN]] = [
            _address("cpArbiterGetCount"), _address("cpArbiterGetDepth"), _address("cpBodyGetType")]
        word = self._state.itemsize
        self._state[[_BODY_A, _BODY_B]] = [ffi.offsetof("cpArbiter", "body_a") // word,
                                           ffi.offsetof("cpArbiter", "body_b") // word]
        self._deepest = self._state.view(np.float64)
        self.take()
        _WATCHES[space] = self
        handler = lib.cpSpaceAddCollisionHandler(space._space, _ANY, _ANY)
        handler.preSolveFunc = ffi.cast("cpCollisionPreSolveFunc", _pre_solve_address())
        handler.userData = ffi.cast("void *", self._state.ctypes.data)

    def take(self) -> tuple[float, float, int]:
        """(separation, clearance, violations) of the period now ended; the watch starts afresh."""
        state, deepest = self._state, self._deepest
        seen = (float(deepest[_SEPARATION]), float(deepest[_CLEARANCE]), int(state[_VIOLATIONS]))
        deepest[_SEPARATION] = deepest[_CLEARANCE] = np.inf
        state[_VIOLATIONS] = 0
        return seen


class Clearance:
    """Surface distances of robot discs to a world's obstacles and solid walls."""

    def __init__(self, walls: Walls, radius: float) -> None:
        self.shapes = [(geom, thickness) for _, geom, thickness in walls.shapes()]
        self.radius = radius

    def of(self, geometry: np.ndarray) -> np.ndarray:
        """Least surface distance of a disc swept along each geometry (points or segments)."""
        gaps = [shapely.distance(geom, geometry) - thickness for geom, thickness in self.shapes]
        return np.min(gaps, axis=0) - self.radius

    def swept(self, position: np.ndarray, alive: np.ndarray, substeps: int) -> tuple[float, int]:
        """(min_clearance, obstacle_violations) of alive robots moving straight between recorded
        positions, violations counted at `substeps` points per period."""
        start, end = position[:-1], position[1:]
        active = alive[:-1] if len(position) > 1 else alive
        if len(position) == 1:
            start = end = position
        k, i = np.nonzero(active)
        if not len(k):
            return np.inf, 0
        a, b = start[k, i], end[k, i]
        moved = np.hypot(*(b - a).T) > 1e-9  # GEOS divides by the length: a shorter path is its point
        paths = np.where(moved, shapely.linestrings(np.stack([a, b], axis=1)), shapely.points(a))
        nearest = self.of(paths)
        violations = 0
        for p in np.flatnonzero(nearest < -VIOLATION_DEPTH):  # count the physics steps inside
            t = np.arange(1, substeps + 1)[:, None] / substeps
            violations += int((self.of(shapely.points(a[p] + t * (b[p] - a[p]))) < -VIOLATION_DEPTH).sum())
        return float(nearest.min()), violations

    def sampled(self, position: np.ndarray, alive: np.ndarray) -> float:
        """Least clearance of the alive robots at the recorded positions."""
        k, i = np.nonzero(alive)
        return float(self.of(shapely.points(position[k, i])).min()) if len(k) else np.inf


def _metric(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def contact_metrics(traj: Trajectory, walls: Walls, radius: float, physical: bool, substeps: int
                    ) -> dict[str, float | int | None]:
    """min_separation, min_clearance and obstacle_violations of a run (see the module's text)."""
    clear = Clearance(walls, radius)
    if not physical:
        nearest, violations = (clear.swept(traj.position, traj.alive, substeps) if clear.shapes
                               else (np.inf, 0))
        return {"min_separation": swept_separation(traj.position, radius),
                "min_clearance": _metric(nearest), "obstacle_violations": violations}
    separation = sampled_separation(traj.position, radius)
    nearest = clear.sampled(traj.position, traj.alive) if clear.shapes else np.inf
    violations = 0
    if traj.contact_separation is not None and len(traj.contact_separation):
        touched = float(traj.contact_separation.min())
        separation = touched if separation is None else min(separation, touched)
        nearest = min(nearest, float(traj.contact_clearance.min()))
        violations = int(traj.contact_violations.sum())
    return {"min_separation": _metric(separation) if separation is not None else None,
            "min_clearance": _metric(nearest), "obstacle_violations": violations}
