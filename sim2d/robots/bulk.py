"""Reading, writing and stepping many small pymunk spaces with none of pymunk's per-call Python work.

`pymunk.batch.get_space_bodies` and `set_space_bodies` build a cffi struct
on every call, and `Space.step` checks the bodies added since the last
step and the shapes waiting to be added. For a world of 6 robots that
Python work costs several times the C work it wraps (about 7 us of 9 per
world-step, measured with cProfile on 64 worlds of `sweep_line`), and a
lockstep batch pays it once per world per physics step. `SpaceIO` builds
each space's structs once and calls the same C functions pymunk's wrappers
call (pymunk 7.4's `pmSpaceBodyGetIteratorFuncBatched`,
`pmSpaceBodySetIteratorFuncBatched` and `cpSpaceStep`).

It relies on pymunk internals (`Space._space`, `Buffer._float_arr`),
pinned by the version range in pyproject.toml, and on what the robot
models guarantee: no body or shape is added or removed once the run has
started, collision callbacks only read (as `sim2d.sim.contacts.ContactWatch`
does: nothing is added, removed or scheduled after the step) and the space
is not threaded.
tests/test_physics.py checks it against pymunk's public calls.
"""

from __future__ import annotations

import numpy as np
import pymunk
from pymunk import batch
from pymunk._chipmunk import ffi, lib

_GET = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
_SET = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")


def _struct(fields: batch.BodyFields, buffer: batch.Buffer):
    data = ffi.new("pmBatchedData *")
    data.fields = fields.value
    data.floatArray = buffer._float_arr
    data.intArray = buffer._int_arr
    return data


class SpaceIO:
    """Bulk reads into `read_slab` and writes from `write_slab` of one space's bodies, and its step.

    The slabs are (records, stride) float64 arrays the caller owns (views
    into larger arrays are fine); a read fills the first records of
    `read_slab` in pymunk's body order, which needs one spare record (pymunk
    reallocates a buffer a read fills to the last float). Bodies and shapes
    must not be added or removed once SpaceIO steps the space: pymunk's own
    `Space.step` handles such changes, SpaceIO does not.
    """

    def __init__(self, space: pymunk.Space, read_fields: batch.BodyFields, read_slab: np.ndarray,
                 write_fields: batch.BodyFields, write_slab: np.ndarray) -> None:
        if space.threaded:
            raise ValueError("SpaceIO: a threaded space must be stepped by pymunk")
        self._space = space._space
        self._buffers = (batch.Buffer(), batch.Buffer())  # kept alive: the structs point into them
        reader, writer = self._buffers
        reader.set_float_buf(read_slab.reshape(-1))
        writer.set_float_buf(write_slab.reshape(-1))
        self._read = _struct(read_fields, reader)
        self._write = _struct(write_fields, writer)
        self._space_ref = space  # the cffi handle lives as long as the pymunk Space

    def read(self) -> None:
        """Every body's read fields into the read slab."""
        self._read.floatArray.num = 0
        lib.cpSpaceEachBody(self._space, _GET, self._read)

    def write_and_step(self, dt: float) -> None:
        """Every body's write fields from the write slab, then one step of dt."""
        self._write.floatArray.num = 0
        lib.cpSpaceEachBody(self._space, _SET, self._write)
        lib.cpSpaceStep(self._space, dt)
