"""Fixed-radius neighbour search with cell-linked lists (Hockney & Eastwood 1988).

Sources are binned into cubic cells of side >= radius by a counting sort and copied in
cell order, so each target scans the 3**dim cells around its own as 3**(dim-1) contiguous
runs. Cost O(N) for a bounded density; the result is a
CSR structure (indptr, indices) in a deterministic order (cell order, then source index).
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def _cell_of(p, lo, inv_size, ncell):
    """The (x, y, z) cell of point p, clipped to the grid (a tuple: no allocation)."""
    return (
        min(max(int((p[0] - lo[0]) * inv_size), 0), ncell[0] - 1),
        min(max(int((p[1] - lo[1]) * inv_size), 0), ncell[1] - 1),
        min(max(int((p[2] - lo[2]) * inv_size), 0), ncell[2] - 1),
    )


@njit(cache=True, parallel=True)
def _cells(sources, lo, inv_size, ncell):
    """The linear cell index of every source."""
    cell = np.empty(sources.shape[0], np.int64)
    for j in prange(sources.shape[0]):
        c = _cell_of(sources[j], lo, inv_size, ncell)
        cell[j] = (c[0] * ncell[1] + c[1]) * ncell[2] + c[2]
    return cell


@njit(cache=True)
def _bin(cell, ncell):
    """Counting sort of sources by their cell: (cell_start, order)."""
    n = cell.shape[0]
    total = ncell[0] * ncell[1] * ncell[2]
    start = np.zeros(total + 1, np.int64)
    for j in range(n):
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
def _scan(
    targets,
    sorted_sources,
    lo,
    inv_size,
    ncell,
    reach,
    start,
    order,
    r2max,
    exclude_self,
    indptr,
    indices,
    count_only,
):
    """Count (count_only) or list the neighbours of each target; sources are read in cell
    order from ``sorted_sources`` (contiguous per cell) and named by ``order``."""
    for i in prange(targets.shape[0]):
        c = _cell_of(targets[i], lo, inv_size, ncell)
        t0, t1, t2 = targets[i, 0], targets[i, 1], targets[i, 2]
        k = 0 if count_only else indptr[i]
        for cx in range(max(c[0] - reach, 0), min(c[0] + reach + 1, ncell[0])):
            for cy in range(max(c[1] - reach, 0), min(c[1] + reach + 1, ncell[1])):
                base = (cx * ncell[1] + cy) * ncell[2]
                # the z-neighbour cells of one (x, y) column are adjacent in cell order
                first = start[base + max(c[2] - reach, 0)]
                last = start[base + min(c[2] + reach + 1, ncell[2])]
                for s in range(first, last):
                    d0 = t0 - sorted_sources[s, 0]
                    d1 = t1 - sorted_sources[s, 1]
                    d2 = t2 - sorted_sources[s, 2]
                    inside = d0 * d0 + d1 * d1 + d2 * d2 < r2max
                    if count_only:
                        k += inside  # branch-free
                    elif inside:
                        j = order[s]
                        if exclude_self and j == i:
                            continue
                        indices[k] = j
                        k += 1
        if count_only:  # target i is source i, at distance 0: counted once above
            indptr[i + 1] = k - exclude_self


@njit(cache=True, parallel=True)
def _scan_variable(
    targets,
    sorted_sources,
    lo,
    inv_size,
    ncell,
    reach,
    start,
    order,
    target_radius,
    source_radius,
    exclude_self,
    indptr,
    indices,
    count_only,
):
    """``_scan`` with a radius per point: source j is a neighbour of target i when
    |x_i - x_j| < max(R_i, R_j) (the larger support of the pair); the cells are sized by
    the largest radius, so every candidate lies in the scanned cells."""
    for i in prange(targets.shape[0]):
        c = _cell_of(targets[i], lo, inv_size, ncell)
        t0, t1, t2 = targets[i, 0], targets[i, 1], targets[i, 2]
        ri = target_radius[i]
        k = 0 if count_only else indptr[i]
        for cx in range(max(c[0] - reach, 0), min(c[0] + reach + 1, ncell[0])):
            for cy in range(max(c[1] - reach, 0), min(c[1] + reach + 1, ncell[1])):
                base = (cx * ncell[1] + cy) * ncell[2]
                first = start[base + max(c[2] - reach, 0)]
                last = start[base + min(c[2] + reach + 1, ncell[2])]
                for s in range(first, last):
                    d0 = t0 - sorted_sources[s, 0]
                    d1 = t1 - sorted_sources[s, 1]
                    d2 = t2 - sorted_sources[s, 2]
                    j = order[s]
                    r = max(ri, source_radius[j])
                    if d0 * d0 + d1 * d1 + d2 * d2 < r * r:
                        if exclude_self and j == i:
                            continue
                        if not count_only:
                            indices[k] = j
                        k += 1
        if count_only:
            indptr[i + 1] = k


SUBCELLS = 2


@njit(cache=True)
def _bounds(points):
    """Per-axis minimum and maximum of (n, 3) points in one pass."""
    lo, hi = points[0].copy(), points[0].copy()
    for j in range(1, points.shape[0]):
        for a in range(3):
            lo[a] = min(lo[a], points[j, a])
            hi[a] = max(hi[a], points[j, a])
    return lo, hi


def _as3d(points: np.ndarray) -> np.ndarray:
    out = np.zeros((len(points), 3))
    out[:, : points.shape[1]] = points
    return out


def neighbour_lists(
    targets: np.ndarray,
    sources: np.ndarray,
    radius: float | np.ndarray,
    exclude_self: bool = True,
    reach: int = SUBCELLS,
    source_radius: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """CSR lists of the sources within ``radius`` (strictly) of each target.

    A radius per point (``radius`` per target and ``source_radius`` per source, graded
    particles): the sources closer than the larger of the pair's two radii, in the same
    order as a fixed radius (the largest) lists them.

    With ``exclude_self``, target i is not its own neighbour (targets are the first
    sources). Returns ``indptr`` (n_targets + 1,) and ``indices`` into ``sources`` (int32
    below 2**31 sources: half the memory to write). Cells are ``radius / reach`` wide and
    each target scans ``reach`` cells each way: reach 2 scans 2.2x (3D: 1.7x) less volume
    than cells of the radius.
    """
    variable = source_radius is not None
    if variable:
        assert source_radius is not None and np.ndim(radius) == 1
        target_radius = np.asarray(radius, dtype=float)
        source_radius = np.asarray(source_radius, dtype=float)
        radius = float(max(target_radius.max(initial=0.0), source_radius.max(initial=0.0)))
    radius = float(radius)  # type: ignore[arg-type]  # the largest, when variable
    if not (radius > 0 and np.isfinite(radius)):
        raise ValueError(f"neighbour radius must be positive and finite, got {radius}")
    if not np.isfinite(sources).all():
        raise ValueError("neighbour search: source positions must be finite")
    if exclude_self and not np.array_equal(targets, sources[: len(targets)]):
        raise ValueError("exclude_self needs the targets to be the first sources")
    s3 = _as3d(sources)
    t3 = s3[: len(targets)] if exclude_self else _as3d(targets)
    dim = targets.shape[1]
    lo, hi = _bounds(s3)
    span = hi - lo
    ncell = np.ones(3, np.int64)
    cell = radius / reach
    ncell[:dim] = np.maximum(1, np.floor(span[:dim] / cell).astype(np.int64))
    ncell[:dim] = np.minimum(ncell[:dim], max(1, int(round(len(sources) ** (1 / dim))) * 2))
    size = np.max(np.where(np.arange(3) < dim, span / ncell, 0.0))
    inv_size = 1.0 / max(size, cell)
    start, order = _bin(_cells(s3, lo, inv_size, ncell), ncell)
    sorted_sources = s3[order]
    indptr = np.zeros(len(targets) + 1, np.int64)
    if variable:
        vargs = (t3, sorted_sources, lo, inv_size, ncell, reach, start, order)
        vargs += (target_radius, source_radius, exclude_self, indptr)
        _scan_variable(*vargs, np.empty(0, np.int32), True)
        np.cumsum(indptr, out=indptr)
        indices = np.empty(indptr[-1], np.int32 if len(sources) < 2**31 else np.int64)
        _scan_variable(*vargs, indices, False)
        return indptr, indices
    args = (
        t3,
        sorted_sources,
        lo,
        inv_size,
        ncell,
        reach,
        start,
        order,
        radius * radius,
        exclude_self,
        indptr,
    )
    _scan(*args, np.empty(0, np.int32), True)
    np.cumsum(indptr, out=indptr)
    indices = np.empty(indptr[-1], np.int32 if len(sources) < 2**31 else np.int64)
    _scan(*args, indices, False)
    return indptr, indices
