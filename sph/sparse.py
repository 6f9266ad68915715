"""Compiled CSR kernels for the time loop: one fused pass per Runge-Kutta stage.

A stage pass evaluates the rate k = A v + b row by row and, in the same sweep, updates
the stage accumulator and the next stage value,

    acc_i <- acc_i + c k_i  (or, on the first stage, acc_i <- u_i + c k_i),
    nxt_i <- u_i + a k_i,

so a step of an s-stage method reads the matrix s times and nothing else: no copies,
the steppers swap buffers. Column indices
are unsigned (``csr_arrays``), which spares numba's negative-index wraparound per entry. Each kernel is
compiled twice, serial and threaded (``prange``); ``pick(nnz)`` returns the threaded one
only above the size where threads pay for their start cost (``THREADED_MIN_NNZ``, set from
``python -m analysis.bench``).
"""

from __future__ import annotations

import types

import numpy as np
from numba import njit, prange

THREADED_MIN_NNZ = 2_000_000


@njit(cache=True, inline="always")
def _row(indptr, indices, data, v, i):
    """(A v)_i with four partial sums: breaks the add-latency chain of one accumulator."""
    s0 = s1 = s2 = s3 = 0.0
    p, end = indptr[i], indptr[i + 1]
    while p + 3 < end:
        s0 += data[p] * v[indices[p]]
        s1 += data[p + 1] * v[indices[p + 1]]
        s2 += data[p + 2] * v[indices[p + 2]]
        s3 += data[p + 3] * v[indices[p + 3]]
        p += 4
    while p < end:
        s0 += data[p] * v[indices[p]]
        p += 1
    return (s0 + s1) + (s2 + s3)


def _stage(indptr, indices, data, b, v, u, acc, nxt, a, c, init, write_next):
    for i in prange(len(b)):
        k = _row(indptr, indices, data, v, i) + b[i]
        if init:
            acc[i] = u[i] + c * k
        else:
            acc[i] += c * k
        if write_next:
            nxt[i] = u[i] + a * k


def _rate(indptr, indices, data, b, v, out):
    for i in prange(len(b)):
        out[i] = _row(indptr, indices, data, v, i) + b[i]


def _compile(func, parallel: bool):
    """A cached dispatcher of ``func``; serial and threaded builds get their own cache files."""
    suffix = "_threaded" if parallel else "_serial"
    clone = types.FunctionType(func.__code__, func.__globals__, func.__name__ + suffix)
    clone.__qualname__ = func.__qualname__ + suffix
    return njit(cache=True, parallel=parallel, fastmath=False)(clone)


STAGE = {False: _compile(_stage, False), True: _compile(_stage, True)}
RATE = {False: _compile(_rate, False), True: _compile(_rate, True)}


@njit(cache=True)
def max_abs(u):
    """max |u_i|, or inf if any u_i is not finite."""
    m = 0.0
    for x in u:
        if not np.isfinite(x):
            return np.inf
        m = max(m, abs(x))
    return m


def csr_arrays(A) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(indptr, indices as uint32, data) of a CSR matrix for the kernels above."""
    return A.indptr, A.indices.astype(np.uint32), A.data


def threaded(nnz: int) -> bool:
    return nnz >= THREADED_MIN_NNZ
