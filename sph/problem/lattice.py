"""The cell-centred particle lattice of a box: x = lo + (i + 1/2) dx on every axis.

dx = L_0 / nx is the same on every axis (docs/run-spec.md, ``nx``), so every side length
must be a whole number of cells. Pure geometry: used by the particles, the reference
solvers and the benchmarks alike.
"""

from __future__ import annotations

import numpy as np

from sph.problem.errors import SpecError


def lattice_shape(lengths, nx: int) -> tuple[float, tuple[int, ...]]:
    """dx = lengths[0] / nx and the cell count per axis; dx must divide every side."""
    lengths = np.asarray(lengths, dtype=float)
    dx = lengths[0] / nx
    counts = np.rint(lengths / dx).astype(int)
    if np.any(np.abs(counts * dx - lengths) > 1e-9 * lengths):
        raise SpecError(
            "nx",
            f"dx = {dx:g} (from nx = {nx}) must divide every side of the "
            f"domain, lengths {lengths.tolist()}",
        )
    return float(dx), tuple(int(c) for c in counts)


def lattice_points(lo, dx: float, index_ranges) -> np.ndarray:
    """Points lo + (i + 1/2) dx for the Cartesian product of integer ranges, C order
    (the last axis fastest), as an (n, dim) array."""
    lo = np.asarray(lo, dtype=float)
    axes = [
        lo[a] + (np.arange(start, stop) + 0.5) * dx for a, (start, stop) in enumerate(index_ranges)
    ]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def cell_centres(domain, counts) -> tuple[np.ndarray, np.ndarray]:
    """The centres of a grid of ``counts`` cells per axis over the box ``domain`` (cells
    need not be square), and the cell volume."""
    lo = np.array([a for a, _ in domain], dtype=float)
    widths = np.array([(b - a) / n for (a, b), n in zip(domain, counts)])
    axes = [lo[a] + (np.arange(n) + 0.5) * widths[a] for a, n in enumerate(counts)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1), float(np.prod(widths))
