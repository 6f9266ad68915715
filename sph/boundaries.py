"""Boundary particles: mirror ghosts and the paper's phantom layers.

Each ghost g carries an affine rule u_g = scale_g * u[source_g] + offset_g, applied at
every stage, so ghosts follow the real particles exactly and the boundary can be folded
into the assembled operator (``sph.assembly``). The treatments are the registry
``GHOSTS`` (``@GHOSTS.register(name, check=...)`` on a build function); the rule of each
side comes from its condition object (``sph.conditions``).

* ``mirror``: the image of a real particle across a side at distance d from it, with the
  condition's ``mirror_rule`` (a periodic side: the particle's copy one period along, beyond
  the opposite side) (Dirichlet u = v: antisymmetric image u_g = 2 v - u_s, the
  interpolant through the wall value; Neumann -k du/dn = q: symmetric image with the
  flux term u_g = u_s - 2 d q / k_s). Edges and corners come from reflecting the ghosts
  of earlier axes again (repeated reflection), so the rules compose.
* ``phantom``: the lattice continued beyond each side, fixed particles holding the
  condition's ``phantom_value`` (paper section III); in a corner, the mean of the
  adjacent walls' values.

Ghost layers reach as far as the kernel support (``reach`` = support radius) unless the
spec fixes the number of layers (reach = layers * dx).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from .errors import SpecError
from .lattice import lattice_points
from .particles import Particles
from .registry import Entry, Registry
from .spec import Problem, sides_of


@dataclass(frozen=True)
class GhostTreatment(Entry):
    """A registered boundary treatment: ``build(problem, particles, layers, reach, k)`` gives
    its ghosts, ``count`` their number on a lattice without building them."""

    name: str
    description: str
    build: Callable[..., "Ghosts"] = field(repr=False)
    count: Callable[..., int] = field(repr=False)  # ghosts on a lattice: (counts, layers, reach, dx)
    needs_fixed_value: bool = False  # every side must hold a value (phantom particles)

    def check(self, problem: Problem) -> None:
        """Refuse, before any work, a problem whose conditions this treatment cannot hold."""
        if self.needs_fixed_value:
            phantom_values(problem)


GHOSTS: Registry[GhostTreatment] = Registry("ghosts", GhostTreatment, "build")


@dataclass(frozen=True)
class Ghosts:
    """Ghost positions, their affine rule u_g = scale * u[source] + offset, and the side
    (index into ``sides_of(dim)``) whose wall each one stands beyond (an edge or corner
    ghost: the side of its last reflection)."""

    x: np.ndarray
    source: np.ndarray
    scale: np.ndarray
    offset: np.ndarray
    side: np.ndarray

    def values(self, u: np.ndarray) -> np.ndarray:
        return self.scale * u[self.source] + self.offset

    def __len__(self) -> int:
        return len(self.x)


def mirror_ghosts(problem: Problem, particles: Particles, reach: float,
                  conductivity: np.ndarray) -> Ghosts:
    """Images of the particles within ``reach`` of each side, by repeated reflection."""
    x, source = particles.x, np.arange(len(particles.x))
    scale, offset = np.ones(len(x)), np.zeros(len(x))
    side_of = np.full(len(x), -1)
    n_real = len(x)
    for axis, (lo, hi) in enumerate(problem.domain):
        if reach > hi - lo:
            raise SpecError("nx", f"the kernel support ({reach:g}) is wider than the domain "
                                  f"along {'xyz'[axis]} ({hi - lo:g}); refine nx or lower h_factor")
        new = []
        for index, wall, sign in ((2 * axis, lo, 1.0), (2 * axis + 1, hi, -1.0)):
            side = sides_of(problem.dim)[index]
            d = sign * (x[:, axis] - wall)
            near = np.flatnonzero((d >= 0) & (d < reach))
            image = x[near].copy()
            if problem.boundary[side].periodic:  # the copy beyond the opposite wall
                image[:, axis] += sign * (hi - lo)
            else:
                image[:, axis] = 2 * wall - image[:, axis]
            rule = problem.boundary[side].mirror_rule(scale[near], offset[near], d[near],
                                                      conductivity[source[near]])
            beyond = index ^ 1 if problem.boundary[side].periodic else index  # the side it is past
            new.append((image, source[near], *rule, np.full(len(near), beyond)))
        for image, src, s, o, which in new:
            x, source = np.vstack([x, image]), np.concatenate([source, src])
            scale, offset = np.concatenate([scale, s]), np.concatenate([offset, o])
            side_of = np.concatenate([side_of, which])
    return Ghosts(x=x[n_real:], source=source[n_real:], scale=scale[n_real:],
                  offset=offset[n_real:], side=side_of[n_real:])


def phantom_values(problem: Problem) -> dict[str, float]:
    """The value the phantoms beyond each side hold; a SpecError for a side without one."""
    return {side: problem.boundary[side].phantom_value(side) for side in sides_of(problem.dim)}


def phantom_ghosts(problem: Problem, particles: Particles, layers: int) -> Ghosts:
    """Fixed lattice particles in ``layers`` rows beyond every side, holding the wall value."""
    shape, dx = particles.shape, particles.dx
    lo = np.array([lo for lo, _ in problem.domain])
    index = lattice_points(np.zeros(problem.dim), 1.0, [(-layers, n + layers) for n in shape]) - 0.5
    below, above = index < 0, index >= np.array(shape)
    outside = np.any(below | above, axis=1)
    index, below, above = index[outside], below[outside], above[outside]
    sides = sides_of(problem.dim)
    wall = phantom_values(problem)
    value_sum = np.zeros(len(index))
    for axis in range(problem.dim):
        value_sum += below[:, axis] * wall[sides[2 * axis]]
        value_sum += above[:, axis] * wall[sides[2 * axis + 1]]
    n_walls = (below | above).sum(axis=1)
    nearest = np.clip(index, 0, np.array(shape) - 1).astype(np.int64)
    source = np.ravel_multi_index(tuple(nearest.T), shape)
    beyond = np.column_stack([below[:, a // 2] if a % 2 == 0 else above[:, a // 2]
                              for a in range(2 * problem.dim)])
    return Ghosts(x=lo + (index + 0.5) * dx, source=source, scale=np.zeros(len(index)),
                  offset=value_sum / n_walls, side=np.argmax(beyond, axis=1))


def auto_layers(support_radius: float, dx: float) -> int:
    """Ghost layers that cover the kernel support: ceil(support radius / dx)."""
    return int(np.ceil(support_radius / dx - 1e-12))


def _mirror_count(counts, layers: int, reach: float, dx: float) -> int:
    """Images of the particles within reach of each side, by repeated reflection (which
    needs the support narrower than the domain)."""
    reach = min(layers * dx, reach)
    if reach > min(counts) * dx:
        raise SpecError("h_factor", f"the kernel support ({reach:g}) is wider than the domain "
                                    f"({min(counts) * dx:g}); refine nx or lower h_factor")
    rows = min(layers, int(np.ceil(reach / dx - 0.5)))
    return math.prod(c + 2 * min(rows, c) for c in counts) - math.prod(counts)


def _phantom_count(counts, layers: int, reach: float, dx: float) -> int:
    return math.prod(c + 2 * layers for c in counts) - math.prod(counts)


@GHOSTS.register("mirror", count=_mirror_count)
def mirror(problem: Problem, particles: Particles, layers: int, reach: float,
           conductivity: np.ndarray) -> Ghosts:
    """Images across each side with the condition's rule; corners by repeated reflection."""
    return mirror_ghosts(problem, particles, min(layers * particles.dx, reach), conductivity)


@GHOSTS.register("phantom", count=_phantom_count, needs_fixed_value=True)
def phantom(problem: Problem, particles: Particles, layers: int, reach: float,
            conductivity: np.ndarray) -> Ghosts:
    """The paper's fixed lattice layers beyond each side, holding the wall value."""
    return phantom_ghosts(problem, particles, layers)


def make_ghosts(problem: Problem, particles: Particles, kind: str, support_radius: float,
                layers: int | None, conductivity: np.ndarray) -> Ghosts:
    """The ghosts of treatment ``kind`` covering ``support_radius``, or ``layers`` layers."""
    if layers is None:
        layers = auto_layers(support_radius, particles.dx)
    return GHOSTS[kind].build(problem, particles, layers, support_radius, conductivity)
