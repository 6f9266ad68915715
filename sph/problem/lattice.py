"""The cell-centred particle lattice of a box: x = lo + (i + 1/2) dx on every axis.

dx = L_0 / nx is the same on every axis (docs/run-spec.md, ``nx``), so every side length
must be a whole number of cells. Pure geometry: used by the particles, the reference
solvers and the benchmarks alike.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from sph.problem.errors import SpecError

RESOLUTION = 2.0**-36  # dx at least this fraction of the largest coordinate of the domain
MAX_CELLS = 2**62  # cells along an axis at most (counts are int64)


def spacing(lengths, nx: int, domain=None) -> float:
    """dx = lengths[0] / nx, refused (key ``nx``) where floating point cannot hold the
    lattice: a spacing that is not a normal number, or below RESOLUTION of the largest
    coordinate of ``domain`` (positions lo + (i + 1/2) dx would then be rounded by more
    than 2**-16 dx, and neighbours would coincide), or more than MAX_CELLS cells along an
    axis."""
    lengths = np.asarray(lengths, dtype=float)
    dx = float(lengths[0] / nx)
    biggest = max((abs(v) for pair in domain for v in pair), default=0.0) if domain else 0.0
    if not (math.isfinite(dx) and dx >= sys.float_info.min and dx >= RESOLUTION * biggest):
        raise SpecError(
            "nx",
            f"the spacing dx = {dx:g} (nx = {nx}) is too fine for floating point at "
            f"coordinates up to {biggest:g}; lower nx, or move the domain near the origin",
        )
    with np.errstate(over="ignore"):
        cells = lengths / dx
    for axis, count in zip("xyz", cells):
        if not count < MAX_CELLS:
            raise SpecError(
                "nx",
                f"the domain is {count:.3g} spacings dx = {dx:g} long on axis {axis}, "
                "beyond any run; lower nx or shrink the domain",
            )
    return dx


def lattice_shape(lengths, nx: int, domain=None) -> tuple[float, tuple[int, ...]]:
    """dx = lengths[0] / nx and the cell count per axis; dx must divide every side (and
    floating point hold the lattice, ``spacing``)."""
    lengths = np.asarray(lengths, dtype=float)
    dx = spacing(lengths, nx, domain)
    counts = np.rint(lengths / dx).astype(np.int64)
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
