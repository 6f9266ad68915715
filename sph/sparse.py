"""Compiled CSR kernels for the time loop: one fused pass per Runge-Kutta stage.

A stage pass evaluates the rate k = A v + b row by row and, in the same sweep, updates
the stage accumulator and the next stage value,

    acc_i <- acc_i + c k_i  (or, on the first stage, acc_i <- u_i + c k_i),
    nxt_i <- u_i + a k_i,

so a step of an s-stage method reads the matrix s times and nothing else: no copies,
the steppers swap buffers. Each row is summed as (A v)_i = (s0 + s1) + (s2 + s3), entry
p of the row (in CSR order) added to s_(p mod 4), and every entry past the last full
group of four to s0 (four partial sums break the add-latency chain of one).

The product is memory-bound, so A is stored in one of three layouts (``KernelMatrix``):

* ``plain``: column indices (uint32: unsigned indices spare numba's negative-index
  wraparound) and float64 values, 12 bytes per entry;
* ``lattice``: the column as an int16 offset j - i from its row and the value as a uint16
  code into a table of A's distinct values, 4 bytes per entry. On a particle lattice a
  weight is a function of the lattice offset up to the rounding of positions, so A has a
  few hundred distinct values (``MAX_CODES`` at most); jittered particles do not;
* ``stencil``: rows whose sequence of (offset, value) pairs is the same share one stored
  pattern, so each row stores only its pattern's id (uint16), and the distinct patterns
  are stored once, concatenated (``pattern_ptr``, int16 offsets, float64 values). On a
  lattice the interior rows are one translation-invariant stencil up to the rounding of
  positions, which leaves some thousands of patterns for 1e6 rows (2D: 2132 patterns,
  42667 entries for 2.1e7; 3D: 43387, 2.3e6 for 5.6e7): 2 bytes per row instead of 4
  per entry, the patterns read from the cache. Used where there are at most
  ``MAX_PATTERNS`` patterns holding at most 1 / ``MIN_SHARE`` of A's entries (each stored
  entry read by ``MIN_SHARE`` rows on average: below that the patterns are no smaller
  than the lattice layout by enough to pay for their scattered reads).

All layouts give bitwise the same products: the same values summed in the same order.

Each kernel is compiled per layout, serial and threaded (``prange``); ``Stepper`` uses
the threaded build only above the size where threads pay for their start cost
(``THREADED_MIN_NNZ``, set from ``python -m analysis.bench``).
"""

from __future__ import annotations

import types
from dataclasses import dataclass

import numpy as np
from numba import get_num_threads, njit, prange

THREADED_MIN_NNZ = 2_000_000
MAX_CODES = 4096  # distinct values: a table of 32 kB stays in the L1 cache
HASH_BITS = 14  # 2**14 hash slots for MAX_CODES keys: at most a quarter full
MAX_OFFSET = 32767  # |j - i| an int16 offset can hold
MAX_PATTERNS = 65536  # stencil patterns: a uint16 id per row
MIN_SHARE = 8  # stencil: A's entries per stored pattern entry, at least


@njit(cache=True, inline="always")
def _row_plain(indptr, cols, vals, table, v, i):
    """(A v)_i with four partial sums: breaks the add-latency chain of one accumulator."""
    s0 = s1 = s2 = s3 = 0.0
    p, end = indptr[i], indptr[i + 1]
    while p + 3 < end:
        s0 += vals[p] * v[cols[p]]
        s1 += vals[p + 1] * v[cols[p + 1]]
        s2 += vals[p + 2] * v[cols[p + 2]]
        s3 += vals[p + 3] * v[cols[p + 3]]
        p += 4
    while p < end:
        s0 += vals[p] * v[cols[p]]
        p += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _row_lattice(indptr, cols, vals, table, v, i):
    """(A v)_i as ``_row_plain``, with A_ij = table[vals[p]] and j = i + cols[p]."""
    s0 = s1 = s2 = s3 = 0.0
    p, end = indptr[i], indptr[i + 1]
    while p + 3 < end:
        s0 += table[vals[p]] * v[np.uint64(i + cols[p])]
        s1 += table[vals[p + 1]] * v[np.uint64(i + cols[p + 1])]
        s2 += table[vals[p + 2]] * v[np.uint64(i + cols[p + 2])]
        s3 += table[vals[p + 3]] * v[np.uint64(i + cols[p + 3])]
        p += 4
    while p < end:
        s0 += table[vals[p]] * v[np.uint64(i + cols[p])]
        p += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _row_stencil(row_pattern, pattern_ptr, offsets, values, v, i):
    """(A v)_i as ``_row_plain``, from row i's pattern q: A_ij = values[p] and
    j = i + offsets[p] for p in pattern_ptr[q] .. pattern_ptr[q + 1]."""
    s0 = s1 = s2 = s3 = 0.0
    q = row_pattern[i]
    p, end = pattern_ptr[q], pattern_ptr[q + 1]
    while p + 3 < end:
        s0 += values[p] * v[np.uint64(i + offsets[p])]
        s1 += values[p + 1] * v[np.uint64(i + offsets[p + 1])]
        s2 += values[p + 2] * v[np.uint64(i + offsets[p + 2])]
        s3 += values[p + 3] * v[np.uint64(i + offsets[p + 3])]
        p += 4
    while p < end:
        s0 += values[p] * v[np.uint64(i + offsets[p])]
        p += 1
    return (s0 + s1) + (s2 + s3)


def _stage(indptr, cols, vals, table, b, v, u, acc, nxt, a, c, init, write_next):
    for i in prange(len(b)):
        k = _row(indptr, cols, vals, table, v, i) + b[i]  # noqa: F821 (bound per layout by _compile)
        if init:
            acc[i] = u[i] + c * k
        else:
            acc[i] += c * k
        if write_next:
            nxt[i] = u[i] + a * k


def _rate(indptr, cols, vals, table, b, v, out):
    for i in prange(len(b)):
        out[i] = _row(indptr, cols, vals, table, v, i) + b[i]  # noqa: F821


ROWS = {"plain": _row_plain, "lattice": _row_lattice, "stencil": _row_stencil}


def _compile(func, layout: str, parallel: bool):
    """A cached dispatcher of ``func`` reading the ``layout`` (its ``_row``); each
    (layout, serial/threaded) build has its own name and so its own cache file."""
    name = f"{func.__name__}_{layout}_{'threaded' if parallel else 'serial'}"
    clone = types.FunctionType(func.__code__, {**func.__globals__, "_row": ROWS[layout]}, name)
    clone.__qualname__ = name
    return njit(cache=True, parallel=parallel, fastmath=False)(clone)


STAGE = {(layout, parallel): _compile(_stage, layout, parallel) for layout in ROWS for parallel in (False, True)}
RATE = {(layout, parallel): _compile(_rate, layout, parallel) for layout in ROWS for parallel in (False, True)}


@njit(cache=True)
def _lattice_arrays(indptr, indices, data):
    """(offsets, codes, table) of the ``lattice`` layout, with data == table[codes]
    bitwise (an open-addressing hash of the bit patterns), or three empty arrays when A
    has more than ``MAX_CODES`` distinct values or an offset beyond ``MAX_OFFSET``."""
    bits = data.view(np.int64)
    size = 1 << HASH_BITS
    slot_key = np.zeros(size, np.int64)
    slot_code = np.full(size, -1, np.int64)
    table = np.empty(MAX_CODES)
    codes = np.empty(len(data), np.uint16)
    offsets = np.empty(len(data), np.int16)
    none = (offsets[:0], codes[:0], table[:0])
    n = 0
    for i in range(len(indptr) - 1):
        for p in range(indptr[i], indptr[i + 1]):
            offset = np.int64(indices[p]) - i
            if abs(offset) > MAX_OFFSET:
                return none
            offsets[p] = offset
            key = bits[p]
            s = ((key * -7046029254386353131) >> (64 - HASH_BITS)) & (size - 1)  # top bits
            while slot_code[s] >= 0 and slot_key[s] != key:
                s = (s + 1) & (size - 1)
            if slot_code[s] < 0:
                if n == MAX_CODES:
                    return none
                slot_key[s], slot_code[s] = key, n
                table[n] = data[p]
                n += 1
            codes[p] = slot_code[s]
    return offsets, codes, table[:n]


@njit(cache=True, inline="always")
def _same_row(offsets, codes, a, b, c):
    """Whether the entries a..b and c..c + b - a hold the same (offset, code) pairs."""
    for k in range(b - a):
        if offsets[a + k] != offsets[c + k] or codes[a + k] != codes[c + k]:
            return False
    return True


@njit(cache=True)
def _stencil_arrays(indptr, offsets, codes, table, max_patterns, max_entries):
    """(row_pattern, pattern_ptr, pattern offsets, pattern values) of the ``stencil``
    layout from the ``lattice`` one (rows equal where their (offset, code) pairs are: an
    open-addressing hash of each row's pairs, a match confirmed entry by entry), or four
    empty arrays when the rows have more than ``max_patterns`` patterns or these more
    than ``max_entries`` entries."""
    n = len(indptr) - 1
    bits = 4
    while (1 << bits) < 2 * max_patterns:
        bits += 1
    size = 1 << bits
    slot = np.full(size, -1, np.int64)
    first = np.empty(max_patterns, np.int64)  # each pattern's first row
    row_pattern = np.empty(n, np.uint16)
    count = entries = 0
    for i in range(n):
        a, b = indptr[i], indptr[i + 1]
        key = np.int64(b - a)
        for p in range(a, b):  # FNV-1a over the row's (offset, code) pairs
            key = (key ^ ((np.int64(offsets[p]) << 16) | np.int64(codes[p]))) * np.int64(1099511628211)
        s = ((key * -7046029254386353131) >> (64 - bits)) & (size - 1)
        while True:
            q = slot[s]
            if q < 0:
                if count == max_patterns or entries + b - a > max_entries:
                    return row_pattern[:0], np.zeros(1, np.int64), offsets[:0], table[:0]
                slot[s], first[count], row_pattern[i] = count, i, count
                count += 1
                entries += b - a
                break
            r = first[q]
            if indptr[r + 1] - indptr[r] == b - a and _same_row(offsets, codes, a, b, indptr[r]):
                row_pattern[i] = q
                break
            s = (s + 1) & (size - 1)
    pattern_ptr = np.empty(count + 1, np.int64)
    pattern_offsets = np.empty(entries, np.int16)
    values = np.empty(entries)
    pattern_ptr[0] = 0
    for q in range(count):
        a, b = indptr[first[q]], indptr[first[q] + 1]
        start = pattern_ptr[q]
        for k in range(b - a):
            pattern_offsets[start + k] = offsets[a + k]
            values[start + k] = table[codes[a + k]]
        pattern_ptr[q + 1] = start + b - a
    return row_pattern, pattern_ptr, pattern_offsets, values


@dataclass(frozen=True)
class KernelMatrix:
    """A CSR matrix in the layout the kernels read: ``arrays`` = (indptr, cols, vals,
    table) for ``plain`` and ``lattice``, (row_pattern, pattern_ptr, offsets, values) for
    ``stencil``."""

    layout: str
    arrays: tuple
    nnz: int

    @property
    def nbytes(self) -> int:
        """The bytes the layout stores (for ``stencil``, mostly the cached patterns)."""
        return sum(a.nbytes for a in self.arrays)


def plain_matrix(A) -> KernelMatrix:
    """The ``plain`` layout of a CSR matrix (always possible)."""
    return KernelMatrix("plain", (A.indptr, A.indices.astype(np.uint32), A.data, A.data[:0]), A.nnz)


def lattice_matrix(A) -> KernelMatrix | None:
    """The ``lattice`` layout of a CSR matrix, or None where it does not hold."""
    offsets, codes, table = _lattice_arrays(A.indptr, A.indices, A.data)
    if len(table) or not A.nnz:
        return KernelMatrix("lattice", (A.indptr, offsets, codes, table), A.nnz)
    return None


def stencil_matrix(lattice: KernelMatrix) -> KernelMatrix | None:
    """The ``stencil`` layout of a matrix in the ``lattice`` layout, or None where it has
    more than ``MAX_PATTERNS`` patterns or these more than 1 / ``MIN_SHARE`` of its entries."""
    indptr, offsets, codes, table = lattice.arrays
    arrays = _stencil_arrays(indptr, offsets, codes, table, MAX_PATTERNS, lattice.nnz // MIN_SHARE)
    if len(arrays[0]) != len(indptr) - 1:
        return None
    return KernelMatrix("stencil", arrays, lattice.nnz)


def kernel_matrix(A) -> KernelMatrix:
    """The ``stencil`` layout of a CSR matrix where it holds, else ``lattice``, else
    ``plain``."""
    lattice = lattice_matrix(A)
    if lattice is None:
        return plain_matrix(A)
    return stencil_matrix(lattice) or lattice


@njit(cache=True)
def max_abs(u):
    """max |u_i|, or inf if any u_i is not finite."""
    m = 0.0
    for x in u:
        if not np.isfinite(x):
            return np.inf
        m = max(m, abs(x))
    return m


def threaded(nnz: int) -> bool:
    """Whether a product with ``nnz`` entries should run threaded: at least
    ``THREADED_MIN_NNZ`` entries and more than one numba thread."""
    return nnz >= THREADED_MIN_NNZ and get_num_threads() > 1
