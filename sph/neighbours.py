"""Fixed-radius neighbour search with cell-linked lists (Hockney & Eastwood 1988).

Sources are binned into cubic cells of side >= radius by a counting sort and copied in
cell order, so each target scans the 3**dim cells around its own as 3**(dim-1) contiguous
runs. Cost O(N) for a bounded density; the result is a
CSR structure (indptr, indices) in a deterministic order (cell order, then source index).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True)
def _cell_of(p, lo, inv_size, ncell):
    c = np.empty(3, np.int64)
    for a in range(3):
        k = int((p[a] - lo[a]) * inv_size)
        c[a] = min(max(k, 0), ncell[a] - 1)
    return c


@njit(cache=True)
def _bin(sources, lo, inv_size, ncell):
    """Counting sort of sources by cell: (cell_start, order)."""
    n = sources.shape[0]
    total = ncell[0] * ncell[1] * ncell[2]
    cell = np.empty(n, np.int64)
    start = np.zeros(total + 1, np.int64)
    for j in range(n):
        c = _cell_of(sources[j], lo, inv_size, ncell)
        cell[j] = (c[0] * ncell[1] + c[1]) * ncell[2] + c[2]
        start[cell[j] + 1] += 1
    for k in range(total):
        start[k + 1] += start[k]
    fill = start[:-1].copy()
    order = np.empty(n, np.int64)
    for j in range(n):
        order[fill[cell[j]]] = j
        fill[cell[j]] += 1
    return start, order


@njit(cache=True, parallel=True)
def _scan(targets, sorted_sources, lo, inv_size, ncell, start, order, r2max, exclude_self,
          indptr, indices, count_only):
    """Count (count_only) or list the neighbours of each target; sources are read in cell
    order from ``sorted_sources`` (contiguous per cell) and named by ``order``."""
    for i in prange(targets.shape[0]):
        c = _cell_of(targets[i], lo, inv_size, ncell)
        t0, t1, t2 = targets[i, 0], targets[i, 1], targets[i, 2]
        k = 0 if count_only else indptr[i]
        for cx in range(max(c[0] - 1, 0), min(c[0] + 2, ncell[0])):
            for cy in range(max(c[1] - 1, 0), min(c[1] + 2, ncell[1])):
                base = (cx * ncell[1] + cy) * ncell[2]
                # the z-neighbour cells of one (x, y) column are adjacent in cell order
                first = start[base + max(c[2] - 1, 0)]
                last = start[base + min(c[2] + 2, ncell[2])]
                for s in range(first, last):
                    d0 = t0 - sorted_sources[s, 0]
                    d1 = t1 - sorted_sources[s, 1]
                    d2 = t2 - sorted_sources[s, 2]
                    if d0 * d0 + d1 * d1 + d2 * d2 < r2max:
                        j = order[s]
                        if exclude_self and j == i:
                            continue
                        if not count_only:
                            indices[k] = j
                        k += 1
        if count_only:
            indptr[i + 1] = k


def _as3d(points: np.ndarray) -> np.ndarray:
    out = np.zeros((len(points), 3))
    out[:, : points.shape[1]] = points
    return out


def neighbour_lists(targets: np.ndarray, sources: np.ndarray, radius: float,
                    exclude_self: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of the sources within ``radius`` (strictly) of each target.

    With ``exclude_self``, target i is not its own neighbour (targets are the first
    sources). Returns ``indptr`` (n_targets + 1,) and ``indices`` into ``sources``.
    """
    t3, s3 = _as3d(targets), _as3d(sources)
    dim = targets.shape[1]
    lo = s3.min(axis=0)
    span = s3.max(axis=0) - lo
    ncell = np.ones(3, np.int64)
    ncell[:dim] = np.maximum(1, np.floor(span[:dim] / radius).astype(np.int64))
    ncell[:dim] = np.minimum(ncell[:dim], max(1, int(round(len(sources) ** (1 / dim))) * 2))
    size = np.max(np.where(np.arange(3) < dim, span / ncell, 0.0))
    inv_size = 1.0 / max(size, radius)
    start, order = _bin(s3, lo, inv_size, ncell)
    sorted_sources = s3[order]
    indptr = np.zeros(len(targets) + 1, np.int64)
    args = (t3, sorted_sources, lo, inv_size, ncell, start, order, radius * radius, exclude_self, indptr)
    _scan(*args, np.empty(0, np.int64), True)
    np.cumsum(indptr, out=indptr)
    indices = np.empty(indptr[-1], np.int64)
    _scan(*args, indices, False)
    return indptr, indices
