"""Everything sim2d does below pymunk's public API, in one place: bulk body I/O and the compiled contact
watch, both calling Chipmunk (pymunk's C library) directly.

Checked against pymunk 7.4 (`CHECKED`; pyproject.toml pins the same range,
and importing this module on another version raises at once: a test makes
the same check). What it relies on:

- `Space._space` and `Body._body` (the cffi handles of a space's `cpSpace`
  and a body's `cpBody`), and `pymunk.batch`'s body order and record layout
  (`get_space_bodies` with BODY_ID, `get_body_layout`);
- Chipmunk's `cpSpaceStep`, its body getters and setters (`cpBodyGetPosition`
  .. `cpBodySetTorque`, a `cpVect` passed and returned as its two doubles,
  as the System V x86-64 and the AArch64 C calling conventions do: SpaceIO
  refuses other platforms, `check_calling_convention`), `cpSpaceAddCollisionHandler`,
  `cpArbiterGetCount`, `cpArbiterGetDepth` and `cpBodyGetType`, and where
  pymunk's cffi declarations say `cpArbiter` keeps `body_a` and `body_b`.

**Bulk I/O** (`SpaceIO`). `pymunk.batch.get_space_bodies` and
`set_space_bodies` build a cffi struct on every call, and `Space.step`
checks the bodies added since the last step and the shapes waiting to be
added. For a world of 6 robots that Python work costs more than the C work
it wraps: a read, a write and a step through the public calls took 4.3 us,
through `SpaceIO` 1.5 us (`.venv/bin/python -m benchmarks space_io`,
benchmarks/README.md), and a lockstep batch pays it once per world per
physics step. `SpaceIO` finds each space's bodies in pymunk's order once and
calls Chipmunk's own getter or setter of each field of each body, and
`cpSpaceStep`, from one compiled loop (pymunk's batch iterator, which
`cpSpaceEachBody` calls for every body and which appends to a buffer that
grows, is slower: benchmarks/README.md, "SpaceIO's own accessors, a batch's
recording page by page"). It relies on what the robot models guarantee: no
body or shape is added or removed once the run has started, collision
callbacks only read
(as the contact watch does: nothing is added, removed or scheduled after
the step) and the space is not threaded. tests/robots/test_physics.py checks it
against pymunk's public calls.

**The contact watch** (`ContactWatch`): the deepest overlaps of a space's
robots in each control period, seen at every contact of every physics step
by a compiled pre-solve callback (a numba `cfunc`, cached like the drive
law's kernels) on the space's handler for any two collision types (what
pymunk's `Space.on_collision()` with no types installs), without the Python
pymunk runs around every contact (an `Arbiter`, a handler lookup, the
callback itself): a crowd meets about 80 contacts per physics step at N =
1000 (benchmarks/README.md). The depth is `cpArbiterGetDepth`'s, the one
pymunk's batch API reports as DISTANCE_1 and DISTANCE_2
(`Arbiter.contact_point_set` computes the same distance in another order,
which rounds differently by about 1e-15 m); tests/measure/test_contacts.py checks
it against the batch API bit for bit. The measures made of what it sees
are `sim2d.measure.contacts`'s.
"""

from __future__ import annotations

import functools
import platform
import sys
import weakref
from importlib import metadata

import numpy as np
import pymunk
from llvmlite import ir
from numba import carray, cfunc, njit, types
from numba.extending import intrinsic
from pymunk import batch
from pymunk._chipmunk import ffi, lib

from sim2d.types import VIOLATION_DEPTH

CHECKED = ((7, 4), (7, 5))  # pymunk versions this module was checked against: 7.4 <= version < 7.5


def _release(version: str) -> tuple[int, ...]:
    return tuple(int(part) for part in version.split(".")[:2] if part.isdigit())


def check_pymunk(version: str) -> None:
    """Raise RuntimeError unless pymunk `version` is in the range this module was checked against."""
    low, high = CHECKED
    if not low <= _release(version) < high:
        raise RuntimeError(f"sim2d.chipmunk reaches below pymunk's public API and was checked against "
                           f"pymunk {low[0]}.{low[1]} (>= {low[0]}.{low[1]}, < {high[0]}.{high[1]}); "
                           f"pymunk {version} is installed: install the range pyproject.toml pins")


check_pymunk(metadata.version("pymunk"))



class SpaceIO:
    """Bulk reads into `read_slabs[b]` and writes from `write_slabs[b]` of each space b's bodies, and
    the spaces' steps, every space in one compiled loop of the C calls.

    A slab is a C-contiguous (records, stride) float64 array the caller owns
    (views into larger arrays are fine), laid out as `pymunk.batch.get_body_layout`
    says for its fields, one record per body in pymunk's body order (what
    `pymunk.batch.get_space_bodies` returns), static bodies included. Bodies
    and shapes must not be added or removed once SpaceIO steps the spaces:
    pymunk's own `Space.step` handles such changes, SpaceIO does not.
    """

    def __init__(self, spaces: list[pymunk.Space], read_fields: batch.BodyFields,
                 read_slabs: list[np.ndarray], write_fields: batch.BodyFields,
                 write_slabs: list[np.ndarray]) -> None:
        check_calling_convention(sys.platform, platform.machine())
        if any(space.threaded for space in spaces):
            raise ValueError("SpaceIO: a threaded space must be stepped by pymunk")
        self._spaces = list(spaces)  # the cffi handles live as long as the pymunk Spaces
        self._read_slabs, self._write_slabs = list(read_slabs), list(write_slabs)  # kept alive
        self._read_mask = read_fields
        self._read_fields, self._read_stride = _fields(read_fields)
        self._write_fields, self._write_stride = _fields(write_fields)
        bodies = [_in_order(space) for space in self._spaces]
        for slabs, stride in ((self._read_slabs, self._read_stride), (self._write_slabs, self._write_stride)):
            for slab, team in zip(slabs, bodies, strict=True):
                if not (slab.dtype == np.float64 and slab.flags.c_contiguous and slab.ndim == 2
                        and slab.shape[0] >= len(team) and slab.shape[1] == stride):
                    raise ValueError(f"SpaceIO: a slab must be a C-contiguous float64 array of at least "
                                     f"{len(team)} records of {stride} floats, not {slab.dtype} {slab.shape}")
        # per body, in each space's order: its cpBody, where its read and write records are, and its
        # space's cpSpace if it is that space's last body (which steps it), else 0; a space without
        # bodies is one row of no body that steps it
        plan = []
        for space, read, write, team in zip(self._spaces, self._read_slabs, self._write_slabs, bodies,
                                            strict=True):
            rows = [[_address_of(body._body), read.ctypes.data + k * read.strides[0],
                     write.ctypes.data + k * write.strides[0], 0] for k, body in enumerate(team)]
            plan += rows or [[0] * 4]
            plan[-1][_LAST_OF] = _address_of(space._space)
        self._plan = np.array(plan, dtype=np.intp).reshape(-1, 4)
        self._bodies = bodies  # the bodies the plan points to, kept alive with it

    def read(self, fields: np.ndarray | None = None) -> None:
        """Every space's bodies' read fields into its read slab (only some of them: `fields`, what
        `reading` returns)."""
        _each_read(self._plan, self._read_fields if fields is None else fields)

    def reading(self, fields: batch.BodyFields) -> np.ndarray:
        """What `read` takes to read only `fields`, some of the read fields, each into its place in
        the records (the others left as they are)."""
        layout = batch.get_body_layout(self._read_mask)
        if fields & ~self._read_mask:
            raise ValueError(f"SpaceIO: {fields!r} are not all among the read fields {self._read_mask!r}")
        return np.ascontiguousarray(self._read_fields[[k for k, field in enumerate(layout.fields)
                                                       if field & fields]])

    def write_and_step(self, dt: float) -> None:
        """Every space's bodies' write fields from its write slab, then one step of dt of each."""
        _each_write_and_step(self._plan, self._write_fields, _STEP_FUNCTION, dt)


def _address_of(pointer) -> int:
    return int(ffi.cast("uintptr_t", pointer))


def _in_order(space: pymunk.Space) -> list[pymunk.Body]:
    """The space's bodies in pymunk's body order (Chipmunk's `cpSpaceEachBody`), static ones included."""
    ids = batch.Buffer()
    batch.get_space_bodies(space, batch.BodyFields.BODY_ID, ids)
    known = {body.id: body for body in space.bodies}
    order = []
    for i in np.frombuffer(ids.int_buf(), dtype=np.uintp).tolist():
        if i not in known:  # the space's own static body, asked for only now: pymunk makes it when
            known[space.static_body.id] = space.static_body  # first asked, one more body to iterate
        if i not in known:
            raise RuntimeError(f"SpaceIO: Chipmunk iterates a body (id {i}) that is none of the space's")
        order.append(known[i])
    return order


def check_calling_convention(system: str, machine: str) -> None:
    """Raise RuntimeError unless the C calling convention of `system` (sys.platform) on `machine`
    (platform.machine()) passes and returns a cpVect as its two doubles, as SpaceIO calls Chipmunk."""
    if system == "win32" or machine.lower() not in {"x86_64", "amd64", "aarch64", "arm64"}:
        raise RuntimeError(f"sim2d.chipmunk.SpaceIO passes Chipmunk's cpVect as two doubles, as the System V "
                           f"x86-64 and the AArch64 C calling conventions do; {system} on {machine} is not "
                           "a platform known to pass it so (Windows passes it by reference), so sim2d's "
                           "robots in the physics cannot run here")


# each field's Chipmunk getter and setter (a cpVect for two floats, a cpFloat for one)
_ACCESSORS = {batch.BodyFields.POSITION: "Position", batch.BodyFields.ANGLE: "Angle",
              batch.BodyFields.VELOCITY: "Velocity", batch.BodyFields.ANGULAR_VELOCITY: "AngularVelocity",
              batch.BodyFields.FORCE: "Force", batch.BodyFields.TORQUE: "Torque"}
_GET, _SET, _AT, _SIZE = range(4)  # the columns of a fields table


def _fields(fields: batch.BodyFields) -> tuple[np.ndarray, int]:
    """A (fields, 4) table of each field's getter, setter, offset in a record and size, and the
    record's stride, as `pymunk.batch.get_body_layout` lays the fields out."""
    if fields & batch.BodyFields.BODY_ID:
        raise ValueError("SpaceIO reads and writes floats: BODY_ID is not one of its fields")
    layout = batch.get_body_layout(fields)
    rows = [[_address(f"cpBodyGet{name}"), _address(f"cpBodySet{name}"), *layout[field]]
            for field, name in ((field, _ACCESSORS[field]) for field in layout.fields)]
    return np.array(rows, dtype=np.intp).reshape(-1, 4), layout.float_stride


_STATIC = lib.CP_BODY_TYPE_STATIC
_ANY = int(ffi.cast("uintptr_t", ~0))  # Chipmunk's wildcard collision type
_WATCHES: weakref.WeakKeyDictionary[pymunk.Space, ContactWatch] = weakref.WeakKeyDictionary()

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


@intrinsic
def _call_get_double(typingctx, function, address):
    """`double function(void *)` at the address `function` (a cpBody getter of a cpFloat)."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.DoubleType(), [_BYTE.as_pointer()])
        return builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1])])
    return types.float64(types.intp, types.intp), codegen


@intrinsic
def _call_get_vect(typingctx, function, address):
    """`cpVect function(void *)` at the address `function` (a cpBody getter of a cpVect, which C
    returns as the two doubles of the struct, as LLVM's {double, double})."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.LiteralStructType([ir.DoubleType()] * 2), [_BYTE.as_pointer()])
        vect = builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1])])
        return context.make_tuple(builder, sig.return_type,
                                  [builder.extract_value(vect, 0), builder.extract_value(vect, 1)])
    return types.UniTuple(types.float64, 2)(types.intp, types.intp), codegen


@intrinsic
def _call_with_double(typingctx, function, address, value):
    """`void function(void *, double)` at the address `function` (cpSpaceStep, a cpBody setter of a
    cpFloat)."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.VoidType(), [_BYTE.as_pointer(), ir.DoubleType()])
        builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1]), args[2]])
        return context.get_dummy_value()
    return types.void(types.intp, types.intp, types.float64), codegen


@intrinsic
def _call_with_vect(typingctx, function, address, x, y):
    """`void function(void *, cpVect)` at the address `function` (a cpBody setter of a cpVect, which
    C passes as the struct's two doubles)."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.VoidType(), [_BYTE.as_pointer(), ir.DoubleType(), ir.DoubleType()])
        builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1]), args[2], args[3]])
        return context.get_dummy_value()
    return types.void(types.intp, types.intp, types.float64, types.float64), codegen


_STEP_FUNCTION = _address("cpSpaceStep")
_BODY, _READ_RECORD, _WRITE_RECORD, _LAST_OF = range(4)  # the columns of SpaceIO's plan


@njit(cache=True)
def _each_read(plan, fields):
    """Each body's fields, read by Chipmunk's getters into its read record."""
    for row in range(plan.shape[0]):
        body = plan[row, _BODY]
        record = _as_doubles(_words(plan[row, _READ_RECORD]))
        for f in range(fields.shape[0] if body else 0):
            at = fields[f, _AT]
            if fields[f, _SIZE] == 2:
                record[at], record[at + 1] = _call_get_vect(fields[f, _GET], body)
            else:
                record[at] = _call_get_double(fields[f, _GET], body)


@njit(cache=True)
def _each_write_and_step(plan, fields, step, dt):
    """Each body's fields, written by Chipmunk's setters from its write record; each space stepped
    once its last body is written."""
    for row in range(plan.shape[0]):
        body = plan[row, _BODY]
        record = _as_doubles(_words(plan[row, _WRITE_RECORD]))
        for f in range(fields.shape[0] if body else 0):
            at = fields[f, _AT]
            if fields[f, _SIZE] == 2:
                _call_with_vect(fields[f, _SET], body, record[at], record[at + 1])
            else:
                _call_with_double(fields[f, _SET], body, record[at])
        if plan[row, _LAST_OF]:
            _call_with_double(step, plan[row, _LAST_OF], dt)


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
    """The deepest overlaps of each space's robots during the current control period.

    `separation` is the least robot-robot contact distance seen (negative:
    overlap; inf when no robots touched), `clearance` the same against
    obstacles and solid walls, `violations` the robot-steps whose overlap
    with an obstacle or wall exceeded VIOLATION_DEPTH. `take()` returns the
    three, one value per space, and starts the next period. Its state is one
    row of machine words per space (Chipmunk's functions' addresses, where
    cpArbiter keeps its bodies, and the deepest contacts), which that space's
    callback gets as its user data; the spaces keep the watch, and so those
    rows, alive.
    """

    def __init__(self, spaces: list[pymunk.Space]) -> None:
        self._state = np.zeros((len(spaces), 8), dtype=np.intp)
        self._state[:, [_COUNT_FN, _DEPTH_FN, _TYPE_FN]] = [
            _address("cpArbiterGetCount"), _address("cpArbiterGetDepth"), _address("cpBodyGetType")]
        word = self._state.itemsize
        self._state[:, [_BODY_A, _BODY_B]] = [ffi.offsetof("cpArbiter", "body_a") // word,
                                              ffi.offsetof("cpArbiter", "body_b") // word]
        # a period's start in the last three words (no contact seen: inf and inf, as their bits; no
        # violation: 0.0's bits are 0), which `take` copies out and sets back in one step each
        self._fresh = np.array([np.inf, np.inf, 0.0]).view(np.intp)
        self.take()
        for space, row in zip(spaces, self._state, strict=True):
            _WATCHES[space] = self
            handler = lib.cpSpaceAddCollisionHandler(space._space, _ANY, _ANY)
            handler.preSolveFunc = ffi.cast("cpCollisionPreSolveFunc", _pre_solve_address())
            handler.userData = ffi.cast("void *", row.ctypes.data)

    def take(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(separation, clearance, violations) of each space in the period now ended; the watch
        starts afresh."""
        seen = self._state[:, _SEPARATION:].copy()
        self._state[:, _SEPARATION:] = self._fresh
        deepest = seen.view(np.float64)
        return deepest[:, 0], deepest[:, 1], seen[:, 2]
