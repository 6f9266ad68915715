"""Particles of a solid at rest: a cell-centred lattice, optionally jittered.

Particle a of the lattice sits at x_a = lo + (i_a + 1/2) dx on every axis, dx = L_0 / nx;
its volume is V = m / rho = dx**dim (SPEC section 1). Jitter moves each coordinate by a
seeded uniform offset in [-jitter, jitter) * dx, so a particle never leaves its cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SpecError
from .spec import Problem


@dataclass(frozen=True)
class Particles:
    """Real particles: positions (N, dim), volumes (N,), spacing and lattice shape."""

    x: np.ndarray
    volume: np.ndarray
    dx: float
    shape: tuple[int, ...]


def lattice_shape(problem: Problem, nx: int) -> tuple[float, tuple[int, ...]]:
    """dx = L_0 / nx and the particle count per axis; every side must be a multiple of dx."""
    lengths = problem.lengths
    dx = lengths[0] / nx
    counts = np.rint(lengths / dx).astype(int)
    if np.any(np.abs(counts * dx - lengths) > 1e-9 * lengths):
        raise SpecError("nx", f"dx = {dx:g} (from nx = {nx}) must divide every side of the "
                              f"domain, lengths {lengths.tolist()}")
    return dx, tuple(int(c) for c in counts)


def lattice_points(lo: np.ndarray, dx: float, index_ranges) -> np.ndarray:
    """Points lo + (i + 1/2) dx for the Cartesian product of integer ranges, C order."""
    axes = [lo[a] + (np.arange(start, stop) + 0.5) * dx for a, (start, stop) in enumerate(index_ranges)]
    grids = np.meshgrid(*axes, indexing="ij")
    return np.stack([g.ravel() for g in grids], axis=1)


def make_particles(problem: Problem, nx: int, jitter: float = 0.0, seed: int = 0) -> Particles:
    """The lattice of ``problem``'s box at resolution ``nx``, jittered by ``jitter`` * dx."""
    dx, shape = lattice_shape(problem, nx)
    lo = np.array([lo for lo, _ in problem.domain])
    x = lattice_points(lo, dx, [(0, n) for n in shape])
    if jitter > 0:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
    volume = np.full(len(x), dx ** problem.dim)
    return Particles(x=x, volume=volume, dx=dx, shape=shape)
