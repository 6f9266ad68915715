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

* ``translation``: the ``stencil`` layout with the patterns that are translates of one
  stencil to round-off merged into it (same offsets, values within ``MERGE_RTOL`` of the
  pattern's largest), and the rows cut into segments: a run of at least ``MIN_RUN``
  consecutive rows of one pattern is applied as that stencil, entry by entry, in a vector
  loop across its rows (``_run_rate``: contiguous loads, no per-row lookup; the loop numba
  leaves scalar for a single row), the other rows row by row. On a lattice the interior
  rows along the fastest axis form such runs (2D nx = 1000: 99 % of the rows). Used where
  runs hold at least ``MIN_RUN_SHARE`` of the rows, from at most ``MAX_PATTERNS``
  patterns before merging, however many entries they hold (a wide kernel's rows near the
  walls: the quintic spline's plate at nx = 160 has too many for ``stencil``, 5x faster
  here than in ``lattice``).

The first three layouts give bitwise the same products: the same values summed in the
same order. ``translation`` gives bitwise the products of its merged matrix
(``merged_matrix``), whose entries are A's to ``MERGE_RTOL`` relative to the largest of
their row: the round-off of lattice positions (about 1e-13 at nx = 1000), far below any
difference of two stencils that the physics makes.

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
MERGE_RTOL = 1e-11  # translation: patterns merged where values agree to this, relative
MIN_RUN = 16  # translation: the shortest run of rows applied as one stencil
MIN_RUN_SHARE = 0.5  # translation: the share of rows in runs it needs
BLOCK = 256  # translation: rows per segment, the partial sums (8 kB) in the L1 cache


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


@njit(cache=True, inline="always")
def _update(u, acc, nxt, a, c, init, write_next, i, k):
    """The stage's updates of row i from its rate k (module docstring)."""
    if init:
        acc[i] = u[i] + c * k
    else:
        acc[i] += c * k
    if write_next:
        nxt[i] = u[i] + a * k


@njit(cache=True, inline="always")
def _run_rate(pattern_ptr, offsets, values, b, v, q, start, stop, s):
    """s[r, t] = partial sum r of (A v)_i for the rows i = start + t < stop, all of
    pattern q: entry p of the pattern added to s_(p mod 4) as in ``_row_plain``, in a
    loop across the rows that LLVM vectorises (contiguous slices of v); returns (A v + b)
    of the rows in s[0]."""
    first, end = pattern_ptr[q], pattern_ptr[q + 1]
    full = (end - first) - (end - first) % 4
    length = stop - start
    s[:, :length] = 0.0
    for p in range(first, end):
        sums = s[(p - first) % 4 if p - first < full else 0]
        weight = values[p]
        column = v[start + offsets[p]:start + offsets[p] + length]
        for t in range(length):
            sums[t] += weight * column[t]
    rate = s[0]
    for t in range(length):
        rate[t] = ((s[0, t] + s[1, t]) + (s[2, t] + s[3, t])) + b[start + t]
    return rate


def _stage_translation(row_pattern, pattern_ptr, offsets, values, seg_start, seg_pattern,
                       b, v, u, acc, nxt, a, c, init, write_next):
    for g in prange(len(seg_pattern)):
        start, stop, q = seg_start[g], seg_start[g + 1], seg_pattern[g]
        if q < 0:
            for i in range(start, stop):
                k = _row_stencil(row_pattern, pattern_ptr, offsets, values, v, i) + b[i]
                _update(u, acc, nxt, a, c, init, write_next, i, k)
        else:
            rate = _run_rate(pattern_ptr, offsets, values, b, v, q, start, stop, np.empty((4, BLOCK)))
            for t in range(stop - start):
                _update(u, acc, nxt, a, c, init, write_next, start + t, rate[t])


def _rate_translation(row_pattern, pattern_ptr, offsets, values, seg_start, seg_pattern, b, v, out):
    for g in prange(len(seg_pattern)):
        start, stop, q = seg_start[g], seg_start[g + 1], seg_pattern[g]
        if q < 0:
            for i in range(start, stop):
                out[i] = _row_stencil(row_pattern, pattern_ptr, offsets, values, v, i) + b[i]
        else:
            out[start:stop] = _run_rate(pattern_ptr, offsets, values, b, v, q, start, stop,
                                        np.empty((4, BLOCK)))[:stop - start]


ROWS = {"plain": _row_plain, "lattice": _row_lattice, "stencil": _row_stencil}
SEGMENTED = {"translation": (_stage_translation, _rate_translation)}
LAYOUTS = (*ROWS, *SEGMENTED)


def _compile(func, layout: str, parallel: bool):
    """A cached dispatcher of ``func`` reading the ``layout`` (its ``_row``, or the
    layout's own kernel); each (layout, serial/threaded) build has its own name and so
    its own cache file."""
    if layout in SEGMENTED:
        func = SEGMENTED[layout][func is _rate]
    name = f"{func.__name__}_{layout}_{'threaded' if parallel else 'serial'}"
    clone = types.FunctionType(func.__code__, {**func.__globals__, "_row": ROWS.get(layout)}, name)
    clone.__qualname__ = name
    return njit(cache=True, parallel=parallel, fastmath=False)(clone)


STAGE = {(layout, parallel): _compile(_stage, layout, parallel) for layout in LAYOUTS for parallel in (False, True)}
RATE = {(layout, parallel): _compile(_rate, layout, parallel) for layout in LAYOUTS for parallel in (False, True)}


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


@njit(cache=True, inline="always")
def _close(pattern_ptr, offsets, values, q, r, rtol):
    """Whether pattern q is pattern r to ``rtol``: the same offsets, values within rtol of
    r's largest |value|."""
    a, b, c = pattern_ptr[q], pattern_ptr[q + 1], pattern_ptr[r]
    if pattern_ptr[r + 1] - c != b - a:
        return False
    scale = 0.0
    for k in range(b - a):
        if offsets[a + k] != offsets[c + k]:
            return False
        scale = max(scale, abs(values[c + k]))
    for k in range(b - a):
        if abs(values[a + k] - values[c + k]) > rtol * scale:
            return False
    return True


@njit(cache=True)
def _merged_patterns(pattern_ptr, offsets, values, rtol):
    """The representative of each pattern: the first pattern it is ``_close`` to (an
    open-addressing hash of the offsets, then a chain of representatives per offsets)."""
    count = len(pattern_ptr) - 1
    bits = 4
    while (1 << bits) < 2 * count:
        bits += 1
    size = 1 << bits
    slot = np.full(size, -1, np.int64)  # the first representative of some offsets
    chain = np.full(count, -1, np.int64)  # the next representative of the same offsets
    representative = np.empty(count, np.int64)
    for q in range(count):
        key = np.int64(pattern_ptr[q + 1] - pattern_ptr[q])
        for p in range(pattern_ptr[q], pattern_ptr[q + 1]):
            key = (key ^ np.int64(offsets[p])) * np.int64(1099511628211)
        s = ((key * -7046029254386353131) >> (64 - bits)) & (size - 1)
        while True:
            head = slot[s]
            if head < 0:
                slot[s], representative[q] = q, q
                break
            if _close(pattern_ptr, offsets, values, q, head, np.inf):  # the same offsets
                r = head
                while r >= 0 and not _close(pattern_ptr, offsets, values, q, r, rtol):
                    r = chain[r]
                if r < 0:
                    chain[q], chain[head], r = chain[head], q, q
                representative[q] = r
                break
            s = (s + 1) & (size - 1)
    return representative


@njit(cache=True)
def _segments(row_pattern, min_run, block):
    """(seg_start, seg_pattern): the rows cut into segments of at most ``block`` rows,
    each either in a run of at least ``min_run`` rows of one pattern (its id) or not (-1)."""
    n = len(row_pattern)
    starts, patterns = [0], [-1]
    starts.clear()
    patterns.clear()
    i = 0
    while i < n:
        j = i
        while j < n and row_pattern[j] == row_pattern[i]:
            j += 1
        q = np.int64(row_pattern[i]) if j - i >= min_run else np.int64(-1)
        while i < j:
            if q < 0 and patterns and patterns[-1] < 0 and i - starts[-1] < block:
                step = min(j - i, block - (i - starts[-1]))  # extend the open row segment
            else:
                starts.append(i)
                patterns.append(q)
                step = min(j - i, block)
            i += step
    seg_start = np.empty(len(starts) + 1, np.int64)
    seg_pattern = np.empty(len(patterns), np.int64)
    for g in range(len(starts)):
        seg_start[g], seg_pattern[g] = starts[g], patterns[g]
    seg_start[len(starts)] = n
    return seg_start, seg_pattern


@dataclass(frozen=True)
class KernelMatrix:
    """A CSR matrix in the layout the kernels read: ``arrays`` = (indptr, cols, vals,
    table) for ``plain`` and ``lattice``, (row_pattern, pattern_ptr, offsets, values) for
    ``stencil``, and these with (seg_start, seg_pattern) for ``translation``."""

    layout: str
    arrays: tuple
    nnz: int

    @property
    def pattern_entries(self) -> int:
        """The entries of the stored patterns of a ``stencil`` layout."""
        return len(self.arrays[2])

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


def stencil_matrix(lattice: KernelMatrix, min_share: float = MIN_SHARE) -> KernelMatrix | None:
    """The ``stencil`` layout of a matrix in the ``lattice`` layout, or None where it has
    more than ``MAX_PATTERNS`` patterns or these more than 1 / ``min_share`` of its entries."""
    indptr, offsets, codes, table = lattice.arrays
    arrays = _stencil_arrays(indptr, offsets, codes, table, MAX_PATTERNS, int(lattice.nnz // min_share))
    if len(arrays[0]) != len(indptr) - 1:
        return None
    return KernelMatrix("stencil", arrays, lattice.nnz)


def translation_matrix(stencil: KernelMatrix) -> KernelMatrix | None:
    """The ``translation`` layout of a matrix in the ``stencil`` layout, or None where
    runs of at least ``MIN_RUN`` rows hold less than ``MIN_RUN_SHARE`` of its rows."""
    row_pattern, pattern_ptr, offsets, values = stencil.arrays
    representative = _merged_patterns(pattern_ptr, offsets, values, MERGE_RTOL)
    kept = np.unique(representative)
    new_id = np.empty(len(representative), np.int64)
    new_id[kept] = np.arange(len(kept))
    rows = new_id[representative][row_pattern].astype(np.uint16)
    seg_start, seg_pattern = _segments(rows, MIN_RUN, BLOCK)
    in_runs = np.diff(seg_start)[seg_pattern >= 0].sum()
    if in_runs < MIN_RUN_SHARE * len(rows):
        return None
    entries, ptr = _ranges(pattern_ptr[kept], np.diff(pattern_ptr)[kept])
    return KernelMatrix("translation", (rows, ptr, offsets[entries], values[entries], seg_start, seg_pattern),
                        stencil.nnz)


def merged_matrix(matrix: KernelMatrix):
    """The CSR matrix whose products a ``translation`` layout gives bitwise."""
    import scipy.sparse as sp

    rows, ptr, offsets, values = matrix.arrays[:4]
    lengths = np.diff(ptr)[rows]
    entry, indptr = _ranges(ptr[rows], lengths)
    cols = np.repeat(np.arange(len(rows)), lengths) + offsets[entry]
    return sp.csr_matrix((values[entry], cols, indptr), shape=(len(rows), len(rows)))


def _ranges(starts, lengths):
    """The indices starts[g] .. starts[g] + lengths[g] - 1 of every g, concatenated, and
    their pointer array (0, then the cumulative lengths)."""
    ptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    return np.repeat(starts - ptr[:-1], lengths) + np.arange(ptr[-1]), ptr


def kernel_matrix(A) -> KernelMatrix:
    """The ``translation`` layout of a CSR matrix where it holds, else ``stencil``, else
    ``lattice``, else ``plain`` (module docstring)."""
    lattice = lattice_matrix(A)
    if lattice is None:
        return plain_matrix(A)
    patterns = stencil_matrix(lattice, min_share=1)  # merging may leave few where there are many
    if patterns is None:
        return lattice
    translation = translation_matrix(patterns)
    if translation is not None:
        return translation
    return patterns if patterns.pattern_entries * MIN_SHARE <= lattice.nnz else lattice


SIGN_CLEARED = np.uint64(0x7FFFFFFFFFFFFFFF)
INF_BITS = np.uint64(0x7FF0000000000000)  # |x| at or above it: inf or nan


@njit(cache=True)
def max_abs(u):
    """max |u_i|, or inf if any u_i is not finite (u contiguous): the largest bit pattern
    of |u_i|, its sign bit cleared; for non-negative floats the integer order is the
    float order, with inf and nan above every finite value (a loop with no branch)."""
    m = np.uint64(0)
    for bits in u.view(np.uint64):
        m = max(m, bits & SIGN_CLEARED)
    if m >= INF_BITS:
        return np.inf
    return np.array([m]).view(np.float64)[0]


def threaded(nnz: int) -> bool:
    """Whether a product with ``nnz`` entries should run threaded: at least
    ``THREADED_MIN_NNZ`` entries and more than one numba thread."""
    return nnz >= THREADED_MIN_NNZ and get_num_threads() > 1
