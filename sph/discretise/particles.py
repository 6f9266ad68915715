"""Particles of a solid at rest: a cell-centred lattice (clipped to a shape, or relaxed in
it), optionally jittered.

Particle a of the lattice sits at x_a = lo + (i_a + 1/2) dx on every axis, dx = L_0 / nx;
its volume is V = m / rho = dx**dim (``sph.problem.lattice``; docs/run-spec.md, ``nx``). Jitter moves each coordinate by a
seeded uniform offset in [-jitter, jitter) * dx, so a particle never leaves its cell.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.geometry import ON_WALL, norm
from sph.problem.lattice import lattice_points
from sph.problem.spec import Problem


@dataclass(frozen=True)
class Particles:
    """Real particles: positions (N, dim), volumes (N,), spacing and lattice shape."""

    x: np.ndarray
    volume: np.ndarray
    dx: float
    shape: tuple[int, ...]


def make_particles(
    problem: Problem, nx: int, jitter: float = 0.0, seed: int = 0, distribution: str = "lattice"
) -> Particles:
    """The lattice of ``problem``'s box at resolution ``nx``, jittered by ``jitter`` * dx.
    For a shape (``problem.shape``), the lattice of its bounding box clipped to it: the
    cell centres inside, ``relaxed`` to a uniform wall-conforming distribution if asked,
    a jittered particle that would leave kept where it was, each volume measure / N so
    that the volumes sum to the shape's measure."""
    dx, shape = problem.lattice(nx)
    x = clipped_lattice(problem, nx)
    if problem.shape is not None and distribution == "relaxed":
        x = relax(problem.shape, x, dx)
    if jitter > 0:
        rng = np.random.default_rng(seed)
        moved = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
        if problem.shape is not None:
            moved = np.where(problem.shape.contains(moved)[:, None], moved, x)
        x = moved
    cell = dx**problem.dim if problem.shape is None else problem.shape.measure / len(x)
    volume = np.full(len(x), cell)
    return Particles(x=x, volume=volume, dx=dx, shape=shape)


def clipped_lattice(problem: Problem, nx: int) -> np.ndarray:
    """The cell centres of the lattice of ``problem``'s bounding box at resolution ``nx``
    that lie inside its shape (a point on the wall is a ghost, sph.discretise.ghosts). A domain,
    or a member of a union, that holds none is thinner than the spacing: a SpecError."""
    dx, shape = problem.lattice(nx)
    lo = np.array([lo for lo, _ in problem.domain])
    x = lattice_points(lo, dx, [(0, n) for n in shape])
    if problem.shape is None:
        return x
    problem.shape.prepare(dx / 4)
    x = x[problem.shape.inside(x, ON_WALL * dx)]
    for key, member in problem.shape.members("domain"):
        if not np.any(member.contains(x)):
            raise SpecError(
                key,
                f"is empty or thinner than the particle spacing dx = "
                f"{dx:g} (nx = {nx}): no particle lies inside it; raise nx",
            )
    return x


RELAX_STEPS = (
    100  # relaxation iterations (the spread of neighbour distances: 4 % of dx at 25, 3 % at 100)
)
RELAX_H = 1.3  # the relaxation kernel's smoothing length, in dx (Wendland C2, support 2h)
RELAX_RATE = 0.1  # a step moves by RELAX_RATE h^2 times the kernel-sum gradient, capped at
RELAX_CAP = 0.1  # this fraction of dx


def relax(shape, x: np.ndarray, dx: float) -> np.ndarray:
    """Particles relaxed to a uniform, wall-conforming distribution (particle shifting,
    Lind et al. 2012; as SPHinXsys relaxes particles in complex geometry): each step moves
    every particle down the gradient of the kernel sum C_i = sum_j V W(x_i - x_j, h),

        delta x_i = -RELAX_RATE h^2 grad C_i,  |delta x_i| <= RELAX_CAP dx,

    the sum over the particles and their mirror images through the nearest wall point (the
    wall then acts as a symmetry plane: particles settle about dx / 2 from it); a particle
    that would leave the shape is put back half a spacing inside its nearest wall point.
    Deterministic: the same shape and dx give bitwise the same particles."""
    from sph.discretise.kernels import KERNELS
    from sph.discretise.neighbours import neighbour_lists

    kernel = KERNELS["wendland_c2"]
    h, dim = RELAX_H * dx, x.shape[1]
    radius = kernel.support * h
    volume = dx**dim
    shape.prepare(dx / 4)
    for _ in range(RELAX_STEPS):
        near = np.flatnonzero(shape.sdf_within(x, radius) > -radius)
        wall, _normal, _part = shape.project(x[near])
        sources = np.vstack([x, 2 * wall - x[near]])
        indptr, col = neighbour_lists(x, sources, radius)
        row = np.repeat(np.arange(len(x)), np.diff(indptr))
        xij = x[row] - sources[col]
        r = norm(xij)
        grad = (volume * kernel.dw(r, h, dim) / np.where(r > 0, r, 1))[:, None] * xij
        gradient = np.column_stack([np.bincount(row, grad[:, a], len(x)) for a in range(dim)])
        step = -RELAX_RATE * h**2 * gradient
        length = np.sqrt((step**2).sum(axis=1))
        step *= np.minimum(1, RELAX_CAP * dx / np.where(length > 0, length, 1))[:, None]
        x = x + step
        outside = np.flatnonzero(shape.sdf_within(x, dx / 2) > -dx / 4)
        if len(outside):
            wall, normal, _part = shape.project(x[outside])
            x[outside] = wall - dx / 2 * normal
    return x
