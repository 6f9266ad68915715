"""Particles of a solid at rest: a cell-centred lattice, optionally jittered.

Particle a of the lattice sits at x_a = lo + (i_a + 1/2) dx on every axis, dx = L_0 / nx;
its volume is V = m / rho = dx**dim (``sph.lattice``; docs/run-spec.md, ``nx``). Jitter moves each coordinate by a
seeded uniform offset in [-jitter, jitter) * dx, so a particle never leaves its cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lattice import lattice_points
from .spec import Problem


@dataclass(frozen=True)
class Particles:
    """Real particles: positions (N, dim), volumes (N,), spacing and lattice shape."""

    x: np.ndarray
    volume: np.ndarray
    dx: float
    shape: tuple[int, ...]


def make_particles(problem: Problem, nx: int, jitter: float = 0.0, seed: int = 0) -> Particles:
    """The lattice of ``problem``'s box at resolution ``nx``, jittered by ``jitter`` * dx."""
    dx, shape = problem.lattice(nx)
    lo = np.array([lo for lo, _ in problem.domain])
    x = lattice_points(lo, dx, [(0, n) for n in shape])
    if jitter > 0:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
    volume = np.full(len(x), dx ** problem.dim)
    return Particles(x=x, volume=volume, dx=dx, shape=shape)
