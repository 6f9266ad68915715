"""Compiled CSR kernels for the time loop: one fused pass per Runge-Kutta stage.

A stage pass evaluates the rate k = A v + b row by row and, in the same sweep, updates
the stage accumulator and the next stage value,

    acc_i <- acc_i + c k_i  (or, on the first stage, acc_i <- u_i + c k_i),
    nxt_i <- u_i + a k_i,

so a step of an s-stage method reads the matrix s times and nothing else: no copies,
the steppers swap buffers. Each row is summed as (A v)_i = (s0 + s1) + (s2 + s3), entry
p of the row (in CSR order) added to s_(p mod 4), and every entry past the last full
group of four to s0 (four partial sums break the add-latency chain of one).

The product is memory-bound, so A is stored in one of four layouts (``KernelMatrix``):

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
  than the lattice layout by enough to pay for their scattered reads);
* ``translation``: runs of at least ``MIN_RUN`` consecutive rows that are translates of
  the run's first row to round-off (the same offsets j - i, values within ``MERGE_RTOL``
  of its largest) are applied as that row's stencil, entry by entry, in a vector loop
  across the run's rows (``_run_rate``: contiguous loads, no per-row lookup; the loop
  numba leaves scalar for a single row); the other rows are kept as ``plain`` CSR rows.
  On a lattice the interior rows along the fastest axis form such runs (2D nx = 1000:
  99.6 % of the rows), whatever the rows near the walls hold (the corrected operator's
  rows there have too many distinct values for ``lattice``). Used where runs hold at least
  ``MIN_RUN_SHARE`` of the rows.

Every position p in the arrays is unsigned (``np.uint64``, stepped by ``U1`` .. ``U4``):
numba wraps a negative signed index around, a compare and a select for every load, and
with them the product would be bound by instructions rather than by memory (the products are
the same; the bench's ``layouts`` rows show the rates).

The first three layouts give bitwise the same products: the same values summed in the
same order. ``translation`` gives bitwise the products of its merged matrix
(``merged_matrix``), whose entries are A's to ``MERGE_RTOL`` relative to the largest of
their row: the round-off of lattice positions (about 1e-13 at nx = 1000), far below any
difference of two stencils that the physics makes.

Each kernel is compiled per layout, serial and threaded (``prange``); ``Stepper`` uses
the threaded build only above the size where threads pay for their start cost
(``THREADED_MIN_NNZ``, set from ``python -m analysis.bench.cases``).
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
MERGE_RTOL = 1e-11  # translation: a row joins a run where its values agree to this, relative
MIN_RUN = 16  # translation: the shortest run of rows applied as one stencil
MIN_RUN_SHARE = 0.5  # translation: the share of rows in runs it needs
BLOCK = 256  # translation: rows per segment, the partial sums (8 kB) in the L1 cache
U1, U2, U3, U4 = (np.uint64(k) for k in range(1, 5))  # steps of an unsigned entry position


@njit(cache=True, inline="always")
def _row_plain(indptr, cols, vals, table, v, i):
    """(A v)_i with four partial sums: breaks the add-latency chain of one accumulator."""
    s0 = s1 = s2 = s3 = 0.0
    p, end = np.uint64(indptr[i]), np.uint64(indptr[i + 1])
    while p + U3 < end:
        s0 += vals[p] * v[cols[p]]
        s1 += vals[p + U1] * v[cols[p + U1]]
        s2 += vals[p + U2] * v[cols[p + U2]]
        s3 += vals[p + U3] * v[cols[p + U3]]
        p += U4
    while p < end:
        s0 += vals[p] * v[cols[p]]
        p += U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _row_lattice(indptr, cols, vals, table, v, i):
    """(A v)_i as ``_row_plain``, with A_ij = table[vals[p]] and j = i + cols[p]."""
    s0 = s1 = s2 = s3 = 0.0
    p, end = np.uint64(indptr[i]), np.uint64(indptr[i + 1])
    while p + U3 < end:
        s0 += table[vals[p]] * v[np.uint64(i + cols[p])]
        s1 += table[vals[p + U1]] * v[np.uint64(i + cols[p + U1])]
        s2 += table[vals[p + U2]] * v[np.uint64(i + cols[p + U2])]
        s3 += table[vals[p + U3]] * v[np.uint64(i + cols[p + U3])]
        p += U4
    while p < end:
        s0 += table[vals[p]] * v[np.uint64(i + cols[p])]
        p += U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _row_stencil(row_pattern, pattern_ptr, offsets, values, v, i):
    """(A v)_i as ``_row_plain``, from row i's pattern q: A_ij = values[p] and
    j = i + offsets[p] for p in pattern_ptr[q] .. pattern_ptr[q + 1]."""
    s0 = s1 = s2 = s3 = 0.0
    q = row_pattern[i]
    p, end = np.uint64(pattern_ptr[q]), np.uint64(pattern_ptr[q + 1])
    while p + U3 < end:
        s0 += values[p] * v[np.uint64(i + offsets[p])]
        s1 += values[p + U1] * v[np.uint64(i + offsets[p + U1])]
        s2 += values[p + U2] * v[np.uint64(i + offsets[p + U2])]
        s3 += values[p + U3] * v[np.uint64(i + offsets[p + U3])]
        p += U4
    while p < end:
        s0 += values[p] * v[np.uint64(i + offsets[p])]
        p += U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _update(u, acc, nxt, a, c, init, write_next, i, k):
    """The stage's updates of row i from its rate k (module docstring)."""
    if init:
        acc[i] = u[i] + c * k
    else:
        acc[i] += c * k
    if write_next:
        nxt[i] = u[i] + a * k


def _stage(indptr, cols, vals, table, b, v, u, acc, nxt, a, c, init, write_next):
    for i in prange(len(b)):
        k = _row(indptr, cols, vals, table, v, i) + b[i]  # noqa: F821 (bound per layout by _compile)
        _update(u, acc, nxt, a, c, init, write_next, i, k)


def _rate(indptr, cols, vals, table, b, v, out):
    for i in prange(len(b)):
        out[i] = _row(indptr, cols, vals, table, v, i) + b[i]  # noqa: F821


@njit(cache=True, inline="always")
def _run_rate(pattern_ptr, offsets, values, b, v, q, start, stop, s):
    """s[r, t] = partial sum r of (A v)_i for the rows i = start + t < stop, all of run
    q's pattern: entry p of the pattern added to s_(p mod 4) as in ``_row_plain``, in a
    loop across the rows that LLVM vectorises (contiguous slices of v); returns (A v + b)
    of the rows in s[0]."""
    first, end = pattern_ptr[q], pattern_ptr[q + 1]
    full = (end - first) - (end - first) % 4
    length = stop - start
    s[:, :length] = 0.0
    for p in range(first, end):
        sums = s[(p - first) % 4 if p - first < full else 0]
        weight = values[p]
        column = v[start + offsets[p] : start + offsets[p] + length]
        for t in range(length):
            sums[t] += weight * column[t]
    rate = s[0]
    for t in range(length):
        rate[t] = ((s[0, t] + s[1, t]) + (s[2, t] + s[3, t])) + b[start + t]
    return rate


def _stage_translation(
    row_ptr,
    cols,
    vals,
    pattern_ptr,
    offsets,
    values,
    seg_start,
    seg_pattern,
    b,
    v,
    u,
    acc,
    nxt,
    a,
    c,
    init,
    write_next,
):
    for g in prange(len(seg_pattern)):
        start, stop, q = seg_start[g], seg_start[g + 1], seg_pattern[g]
        if q < 0:
            for i in range(start, stop):
                k = _row_plain(row_ptr, cols, vals, vals, v, i) + b[i]
                _update(u, acc, nxt, a, c, init, write_next, i, k)
        else:
            rate = _run_rate(
                pattern_ptr, offsets, values, b, v, q, start, stop, np.empty((4, BLOCK))
            )
            for t in range(stop - start):
                _update(u, acc, nxt, a, c, init, write_next, start + t, rate[t])


def _rate_translation(
    row_ptr, cols, vals, pattern_ptr, offsets, values, seg_start, seg_pattern, b, v, out
):
    for g in prange(len(seg_pattern)):
        start, stop, q = seg_start[g], seg_start[g + 1], seg_pattern[g]
        if q < 0:
            for i in range(start, stop):
                out[i] = _row_plain(row_ptr, cols, vals, vals, v, i) + b[i]
        else:
            out[start:stop] = _run_rate(
                pattern_ptr, offsets, values, b, v, q, start, stop, np.empty((4, BLOCK))
            )[: stop - start]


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


STAGE = {
    (layout, parallel): _compile(_stage, layout, parallel)
    for layout in LAYOUTS
    for parallel in (False, True)
}
RATE = {
    (layout, parallel): _compile(_rate, layout, parallel)
    for layout in LAYOUTS
    for parallel in (False, True)
}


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
            key = (key ^ ((np.int64(offsets[p]) << 16) | np.int64(codes[p]))) * np.int64(
                1099511628211
            )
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


@njit(cache=True)
def _runs(indptr, indices, data, rtol, min_run):
    """The runs (first rows, ends) of at least ``min_run`` consecutive rows that are
    translates of the run's first row: the same offsets j - i, values within ``rtol`` of
    the first row's largest |value| (each row compared with the first, so no drift)."""
    n = len(indptr) - 1
    firsts, ends = [0], [0]
    firsts.clear()
    ends.clear()
    i = 0
    while i < n:
        a, b = indptr[i], indptr[i + 1]
        scale = 0.0
        for p in range(a, b):
            scale = max(scale, abs(data[p]))
        j = i + 1
        while j < n and indptr[j + 1] - indptr[j] == b - a:
            c = indptr[j]
            same = True
            for k in range(b - a):
                if (
                    indices[c + k] - j != indices[a + k] - i
                    or abs(data[c + k] - data[a + k]) > rtol * scale
                ):
                    same = False
                    break
            if not same:
                break
            j += 1
        if j - i >= min_run:
            firsts.append(i)
            ends.append(j)
        i = j
    first, end = np.empty(len(firsts), np.int64), np.empty(len(ends), np.int64)
    for g in range(len(firsts)):
        first[g], end[g] = firsts[g], ends[g]
    return first, end


@njit(cache=True)
def _segments(n, first, end, block):
    """(seg_start, seg_pattern): rows 0..n-1 cut into segments of at most ``block`` rows,
    each within run g (``first[g]`` to ``end[g]``: pattern g) or between runs (-1)."""
    starts, patterns = [0], [0]
    starts.clear()
    patterns.clear()
    i = 0
    for g in range(len(first) + 1):
        stop = first[g] if g < len(first) else n
        while i < stop:  # rows between runs
            starts.append(i)
            patterns.append(-1)
            i = min(stop, i + block)
        if g < len(first):
            while i < end[g]:
                starts.append(i)
                patterns.append(g)
                i = min(end[g], i + block)
    seg_start = np.empty(len(starts) + 1, np.int64)
    seg_pattern = np.empty(len(patterns), np.int64)
    for k in range(len(starts)):
        seg_start[k], seg_pattern[k] = starts[k], patterns[k]
    seg_start[len(starts)] = n
    return seg_start, seg_pattern


@dataclass(frozen=True)
class KernelMatrix:
    """A CSR matrix in the layout the kernels read: ``arrays`` = (indptr, cols, vals,
    table) for ``plain`` and ``lattice``, (row_pattern, pattern_ptr, offsets, values) for
    ``stencil``, (row_ptr, cols, vals: the rows outside the runs; pattern_ptr, offsets,
    values: each run's pattern; seg_start, seg_pattern) for ``translation``."""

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


def translation_matrix(A) -> KernelMatrix | None:
    """The ``translation`` layout of a CSR matrix (sorted columns), or None where runs of
    at least ``MIN_RUN`` rows hold less than ``MIN_RUN_SHARE`` of its rows."""
    n = A.shape[0]
    first, end = _runs(A.indptr, A.indices, A.data, MERGE_RTOL, MIN_RUN)
    if (end - first).sum() < MIN_RUN_SHARE * n:
        return None
    in_run = np.zeros(n + 1, np.int64)
    np.add.at(in_run, first, 1)
    np.add.at(in_run, end, -1)
    in_run = np.cumsum(in_run[:-1]) > 0
    lengths = np.diff(A.indptr)
    kept = ~np.repeat(in_run, lengths)  # the entries of rows outside the runs
    row_ptr = np.concatenate([[0], np.cumsum(np.where(in_run, 0, lengths))]).astype(np.int64)
    entries, pattern_ptr = _ranges(A.indptr[first], lengths[first])
    offsets = A.indices[entries].astype(np.int64) - np.repeat(first, lengths[first])
    seg_start, seg_pattern = _segments(n, first, end, BLOCK)
    return KernelMatrix(
        "translation",
        (
            row_ptr,
            A.indices[kept].astype(np.uint32),
            A.data[kept],
            pattern_ptr,
            offsets,
            A.data[entries],
            seg_start,
            seg_pattern,
        ),
        A.nnz,
    )


def merged_matrix(matrix: KernelMatrix):
    """The CSR matrix whose products a ``translation`` layout gives bitwise: each run's
    rows with its first row's values."""
    import scipy.sparse as sp

    row_ptr, cols, vals, pattern_ptr, offsets, values, seg_start, seg_pattern = matrix.arrays
    n = len(row_ptr) - 1
    run = np.full(n, -1)
    for g in np.flatnonzero(seg_pattern >= 0):
        run[seg_start[g] : seg_start[g + 1]] = seg_pattern[g]
    in_run = run >= 0
    lengths = np.where(in_run, np.diff(pattern_ptr)[run], np.diff(row_ptr))
    starts = np.where(in_run, pattern_ptr[run], row_ptr[:-1])
    entry, indptr = _ranges(starts, lengths)
    from_run = np.repeat(in_run, lengths)
    rows = np.repeat(np.arange(n), lengths)
    col, data = np.empty(len(entry), np.int64), np.empty(len(entry))
    col[from_run] = rows[from_run] + offsets[entry[from_run]]
    data[from_run] = values[entry[from_run]]
    col[~from_run], data[~from_run] = cols[entry[~from_run]], vals[entry[~from_run]]
    return sp.csr_matrix((data, col, indptr), shape=(n, n))


def _ranges(starts, lengths):
    """The indices starts[g] .. starts[g] + lengths[g] - 1 of every g, concatenated, and
    their pointer array (0, then the cumulative lengths)."""
    ptr = np.concatenate([[0], np.cumsum(lengths)]).astype(np.int64)
    return np.repeat(starts - ptr[:-1], lengths) + np.arange(ptr[-1]), ptr


def kernel_matrix(A) -> KernelMatrix:
    """The ``translation`` layout of a CSR matrix where it holds, else ``stencil``, else
    ``lattice``, else ``plain`` (module docstring)."""
    translation = translation_matrix(A)
    if translation is not None:
        return translation
    lattice = lattice_matrix(A)
    if lattice is None:
        return plain_matrix(A)
    return stencil_matrix(lattice) or lattice


def load_serial_kernels() -> None:
    """Call every layout's serial stage and rate kernel once, on a small second-difference
    matrix in that layout, so that a process loads (or compiles) them all now
    (``analysis.workflow.compile``)."""
    import scipy.sparse as sp

    A = sp.diags([1.0, -2.0, 1.0], [-1, 0, 1], shape=(64, 64), format="csr")
    lattice = lattice_matrix(A)
    matrices = (plain_matrix(A), lattice, stencil_matrix(lattice), translation_matrix(A))
    v, out = np.ones(64), np.empty(64)
    for matrix in matrices:
        STAGE[matrix.layout, False](*matrix.arrays, out, v, v, out, out, 0.0, 0.0, True, False)
        RATE[matrix.layout, False](*matrix.arrays, out, v, out)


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
