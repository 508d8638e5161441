"""Sparse arrays of index arrays sim2d built itself, made without scipy's checks (numpy and scipy only).

`scipy.sparse.csr_array((data, indices, indptr), shape=shape)` checks and
converts its arguments in Python every time: 10-20 us however small the
array, the same for 100 robots as for 10,000. A control period makes two
(the disk graph, and the weights of an averaging law), 3-5 % of a period
of 100 robots (benchmarks/README.md, "Sparse arrays without their checks,
and fewer calls a period"). `csr` makes the array scipy's constructor
would, from arrays that are a valid CSR by construction (each built by
one of sim2d's kernels), without the checks: attribute for attribute what
the constructor makes (tests/sim/test_network.py), and the constructor
itself for any other kind of argument.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import csr_array

_MAXPRINT = csr_array((1, 1)).maxprint  # what the constructor gives every array


def csr(data: np.ndarray, indices: np.ndarray, indptr: np.ndarray, shape: tuple[int, int]) -> csr_array:
    """csr_array((data, indices, indptr), shape=shape) for a valid CSR (indptr of shape[0] + 1
    entries from 0 to len(indices) = len(data), every column below shape[1]), the arrays kept as
    they are. Only float64 `data` and int64 `indices` and `indptr` take the short way (the
    constructor keeps them as given, not copied); any other dtype goes through the constructor."""
    if not (data.dtype == np.float64 and indices.dtype == np.int64 and indptr.dtype == np.int64):
        return csr_array((data, indices, indptr), shape=shape)
    out = csr_array.__new__(csr_array)
    out.__dict__.update(_shape=(int(shape[0]), int(shape[1])), maxprint=_MAXPRINT, indices=indices,
                        indptr=indptr, data=data)
    return out
