"""Everything sim2d does below pymunk's public API, in one place: bulk body I/O and the compiled contact
watch, both calling Chipmunk (pymunk's C library) directly.

Checked against pymunk 7.4 (`CHECKED`; pyproject.toml pins the same range,
and importing this module on another version raises at once: a test makes
the same check). What it relies on:

- `Space._space` (the cffi handle of a space's `cpSpace`), `Buffer._float_arr`
  and `Buffer._int_arr` (the cffi arrays behind `pymunk.batch.Buffer`), and
  pymunk's C helpers `pmSpaceBodyGetIteratorFuncBatched` and
  `pmSpaceBodySetIteratorFuncBatched`, called as `pymunk.batch` calls them;
- Chipmunk's `cpSpaceEachBody`, `cpSpaceStep`, `cpSpaceAddCollisionHandler`,
  `cpArbiterGetCount`, `cpArbiterGetDepth` and `cpBodyGetType`, and where
  pymunk's cffi declarations say `cpArbiter` keeps `body_a` and `body_b`.

**Bulk I/O** (`SpaceIO`). `pymunk.batch.get_space_bodies` and
`set_space_bodies` build a cffi struct on every call, and `Space.step`
checks the bodies added since the last step and the shapes waiting to be
added. For a world of 6 robots that Python work costs more than the C work
it wraps: a read, a write and a step through the public calls took 4.3 us,
through `SpaceIO` 1.5 us (`.venv/bin/python -m benchmarks space_io`,
benchmarks/README.md), and a lockstep batch pays it once per world per
physics step. `SpaceIO` builds each space's structs once and calls the same
C functions. It relies on what the robot models guarantee: no body or shape
is added or removed once the run has started, collision callbacks only read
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



def _struct(fields: batch.BodyFields, buffer: batch.Buffer):
    data = ffi.new("pmBatchedData *")
    data.fields = fields.value
    data.floatArray = buffer._float_arr
    data.intArray = buffer._int_arr
    return data


def _address_of(pointer) -> int:
    return int(ffi.cast("uintptr_t", pointer))


class SpaceIO:
    """Bulk reads into `read_slabs[b]` and writes from `write_slabs[b]` of each space b's bodies, and
    the spaces' steps, every space in one compiled loop of the C calls.

    A slab is a (records, stride) float64 array the caller owns (views into
    larger arrays are fine); a read fills the first records of its space's
    read slab in pymunk's body order, which needs one spare record (pymunk
    reallocates a buffer a read fills to the last float). Bodies and shapes
    must not be added or removed once SpaceIO steps the spaces: pymunk's own
    `Space.step` handles such changes, SpaceIO does not.
    """

    def __init__(self, spaces: list[pymunk.Space], read_fields: batch.BodyFields,
                 read_slabs: list[np.ndarray], write_fields: batch.BodyFields,
                 write_slabs: list[np.ndarray]) -> None:
        if any(space.threaded for space in spaces):
            raise ValueError("SpaceIO: a threaded space must be stepped by pymunk")
        self._spaces = list(spaces)  # the cffi handles live as long as the pymunk Spaces
        self._buffers, self._structs = [], []  # kept alive: the structs point into the buffers
        for read_slab, write_slab in zip(read_slabs, write_slabs, strict=True):
            reader, writer = batch.Buffer(), batch.Buffer()
            reader.set_float_buf(read_slab.reshape(-1))
            writer.set_float_buf(write_slab.reshape(-1))
            self._buffers += [reader, writer]
            self._structs += [_struct(read_fields, reader), _struct(write_fields, writer)]
        # per space: its cpSpace, its read and write structs, and where each struct counts its floats
        self._table = np.array([[_address_of(space._space), _address_of(read), _address_of(write),
                                 _address_of(read.floatArray), _address_of(write.floatArray)]
                                for space, read, write in zip(self._spaces, self._structs[::2],
                                                              self._structs[1::2], strict=True)],
                               dtype=np.intp).reshape(-1, 5)

    def read(self) -> None:
        """Every space's bodies' read fields into its read slab."""
        _each_read(_FUNCTIONS, self._table)

    def write_and_step(self, dt: float) -> None:
        """Every space's bodies' write fields from its write slab, then one step of dt of each."""
        _each_write_and_step(_FUNCTIONS, self._table, dt)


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
def _call_each(typingctx, function, space, iterator, data):
    """`void function(void *, void *, void *)` at the address `function` (cpSpaceEachBody)."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.VoidType(), [_BYTE.as_pointer()] * 3)
        builder.call(_pointer(builder, args[0], kind), [_pointer(builder, a) for a in args[1:]])
        return context.get_dummy_value()
    return types.void(types.intp, types.intp, types.intp, types.intp), codegen


@intrinsic
def _call_step(typingctx, function, space, dt):
    """`void function(void *, double)` at the address `function` (cpSpaceStep)."""
    def codegen(context, builder, sig, args):
        kind = ir.FunctionType(ir.VoidType(), [_BYTE.as_pointer(), ir.DoubleType()])
        builder.call(_pointer(builder, args[0], kind), [_pointer(builder, args[1]), args[2]])
        return context.get_dummy_value()
    return types.void(types.intp, types.intp, types.float64), codegen


@intrinsic
def _int32s(typingctx, address):
    """The 32-bit integers at an address."""
    def codegen(context, builder, sig, args):
        return _pointer(builder, args[0], ir.IntType(32))
    return types.CPointer(types.int32)(types.intp), codegen


# the C functions SpaceIO calls, and the columns of its table of each space's handles
_FUNCTIONS = np.array([_address(name) for name in ("cpSpaceEachBody", "cpSpaceStep",
                                                   "pmSpaceBodyGetIteratorFuncBatched",
                                                   "pmSpaceBodySetIteratorFuncBatched")], dtype=np.intp)
_EACH, _STEP, _GETTER, _SETTER = range(4)
_SPACE, _READ_DATA, _WRITE_DATA, _READ_COUNT, _WRITE_COUNT = range(5)


@njit(cache=True)
def _each_read(functions, table):
    """Each space's bulk read (its float count set to 0 first, as pymunk.batch's clear does)."""
    for b in range(table.shape[0]):
        carray(_int32s(table[b, _READ_COUNT]), (1,))[0] = 0
        _call_each(functions[_EACH], table[b, _SPACE], functions[_GETTER], table[b, _READ_DATA])


@njit(cache=True)
def _each_write_and_step(functions, table, dt):
    """Each space's bulk write, then its step."""
    for b in range(table.shape[0]):
        carray(_int32s(table[b, _WRITE_COUNT]), (1,))[0] = 0
        _call_each(functions[_EACH], table[b, _SPACE], functions[_SETTER], table[b, _WRITE_DATA])
        _call_step(functions[_STEP], table[b, _SPACE], dt)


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
        self._deepest = self._state.view(np.float64)
        self.take()
        for space, row in zip(spaces, self._state, strict=True):
            _WATCHES[space] = self
            handler = lib.cpSpaceAddCollisionHandler(space._space, _ANY, _ANY)
            handler.preSolveFunc = ffi.cast("cpCollisionPreSolveFunc", _pre_solve_address())
            handler.userData = ffi.cast("void *", row.ctypes.data)

    def take(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(separation, clearance, violations) of each space in the period now ended; the watch
        starts afresh."""
        state, deepest = self._state, self._deepest
        seen = (deepest[:, _SEPARATION].copy(), deepest[:, _CLEARANCE].copy(), state[:, _VIOLATIONS].copy())
        deepest[:, _SEPARATION] = deepest[:, _CLEARANCE] = np.inf
        state[:, _VIOLATIONS] = 0
        return seen
