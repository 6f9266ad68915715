"""Particles of a solid at rest: a cell-centred lattice (clipped to a shape), optionally jittered.

Particle a of the lattice sits at x_a = lo + (i_a + 1/2) dx on every axis, dx = L_0 / nx;
its volume is V = m / rho = dx**dim (``sph.lattice``; docs/run-spec.md, ``nx``). Jitter moves each coordinate by a
seeded uniform offset in [-jitter, jitter) * dx, so a particle never leaves its cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SpecError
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
    """The lattice of ``problem``'s box at resolution ``nx``, jittered by ``jitter`` * dx.
    For a shape (``problem.shape``), the lattice of its bounding box clipped to it: the
    cell centres inside, a jittered particle that would leave kept at its centre, each
    volume measure / N so that the volumes sum to the shape's measure."""
    dx, shape = problem.lattice(nx)
    lo = np.array([lo for lo, _ in problem.domain])
    x = lattice_points(lo, dx, [(0, n) for n in shape])
    if problem.shape is not None:
        x = x[problem.shape.contains(x)]
        if len(x) == 0:
            raise SpecError("nx", f"no lattice point of spacing {dx:g} lies inside the domain")
    if jitter > 0:
        rng = np.random.default_rng(seed)
        moved = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
        if problem.shape is not None:
            moved = np.where(problem.shape.contains(moved)[:, None], moved, x)
        x = moved
    cell = dx ** problem.dim if problem.shape is None else problem.shape.measure / len(x)
    volume = np.full(len(x), cell)
    return Particles(x=x, volume=volume, dx=dx, shape=shape)
