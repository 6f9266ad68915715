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
from sph.problem.resolution import (
    Resolution,
    axis_centres,
    axis_uniform,
    graded_axes,
    wall_planes,
)
from sph.problem.spec import Problem


@dataclass(frozen=True)
class Particles:
    """Real particles: positions (N, dim), volumes (N,), spacing and lattice shape, and
    each particle's cell, over which a cut cell's material is averaged
    (sph.discretise.interfaces): the box about ``centres`` of widths ``cell_widths`` (N,
    dim) on a graded lattice (the box between the particle's cell edges), else the cube
    of side ``cell_side`` about ``centres`` (a relaxed particle's cube of its volume about
    itself). A jittered particle's cell is the lattice cell it was jittered in.

    ``dx`` is the coarsest spacing (the uniform lattice's); on a graded lattice
    (``resolution``) ``spacing`` is each particle's local spacing, the largest width of
    its cell, and ``edges`` the cell edges of each axis; both None on a uniform lattice."""

    x: np.ndarray
    volume: np.ndarray
    dx: float
    shape: tuple[int, ...]
    spacing: np.ndarray | None = None
    edges: tuple[np.ndarray, ...] | None = None
    centres: np.ndarray | None = None  # None: the positions x
    cell_side: float | None = None  # None: dx
    cell_widths: np.ndarray | None = None  # None: cubes of side cell_side

    @property
    def graded(self) -> bool:
        return self.spacing is not None

    def h(self, h_factor: float) -> float | np.ndarray:
        """The smoothing length: h_factor dx, or per particle h_i = h_factor s_i when graded."""
        return h_factor * self.dx if self.spacing is None else h_factor * self.spacing

    @property
    def finest(self) -> float:
        """The smallest local spacing (dx on a uniform lattice)."""
        return self.dx if self.spacing is None else float(self.spacing.min())

    @property
    def cells(self) -> tuple[np.ndarray, np.ndarray]:
        """The cell centres (N, dim) and the cells' widths along each axis (N, dim)."""
        centres = self.x if self.centres is None else self.centres
        if self.cell_widths is not None:
            return centres, self.cell_widths
        side = self.dx if self.cell_side is None else self.cell_side
        return centres, np.full(centres.shape, side)


def make_particles(
    problem: Problem,
    nx: int,
    jitter: float = 0.0,
    seed: int = 0,
    distribution: str = "lattice",
    resolution: Resolution | None = None,
    clearance: float = 0.0,
) -> Particles:
    """The lattice of ``problem``'s box at resolution ``nx``, jittered by ``jitter`` * dx.
    For a shape (``problem.shape``), the lattice of its bounding box clipped to it: the
    cell centres inside, ``relaxed`` to a uniform wall-conforming distribution if asked,
    a jittered particle that would leave kept where it was, each volume measure / N so
    that the volumes sum to the shape's measure. With ``resolution`` (a box, or a union or
    difference of boxes), the graded lattice (``graded_particles``). Last, every particle is kept ``clearance`` spacings
    from the wall (``keep_clear``; the wall treatment's, ``sph.discretise.ghosts``)."""
    if resolution is not None:
        return graded_particles(problem, nx, resolution, jitter, seed, clearance)
    dx, shape = problem.lattice(nx)
    x = clipped_lattice(problem, nx)
    if problem.shape is not None and distribution == "relaxed":
        x = relax(problem.shape, x, dx)
    centres = x
    if jitter > 0:
        rng = np.random.default_rng(seed)
        moved = x + rng.uniform(-jitter, jitter, size=x.shape) * dx
        if problem.shape is not None:
            moved = np.where(problem.shape.contains(moved)[:, None], moved, x)
        x = moved
    x = keep_clear(problem, x, clearance * dx)
    cell = dx**problem.dim if problem.shape is None else problem.shape.measure / len(x)
    volume = np.full(len(x), cell)
    relaxed = problem.shape is not None and distribution == "relaxed"
    return Particles(
        x=x,
        volume=volume,
        dx=dx,
        shape=shape,
        centres=centres,
        cell_side=cell ** (1 / problem.dim) if relaxed else dx,
    )


def graded_particles(
    problem: Problem,
    nx: int,
    resolution: Resolution,
    jitter: float = 0.0,
    seed: int = 0,
    clearance: float = 0.0,
) -> Particles:
    """The tensor-product graded lattice of a box (``sph.problem.resolution``): particle a at
    the centre of its cell, volume V_a = prod_axes w_axis (the cell's widths, so the volumes
    add up to the box's measure to round-off), local spacing s_a = max_axes w_axis (so the
    support h_factor x support x s_a spans as many cells along every axis as on the uniform
    lattice); jitter moves each coordinate by [-jitter, jitter) times its cell's width on
    that axis. Each particle's cell (``Particles.cells``) is the box of its cell's widths
    about its cell's centre, where it was before the jitter; a particle is kept
    ``clearance`` times its cell's width from each face (``keep_clear``). A uniform field
    gives the uniform lattice's positions and volumes bit for bit.

    A union or difference of boxes (``problem.shape``) takes the lattice of its bounding
    box with a cell face at every face coordinate of its member boxes
    (``sph.problem.resolution.wall_planes``), clipped to the cells whose centres lie
    inside: each cell is inside or outside whole, so the volumes add up to the shape's
    measure and every wall is a face of the cells beside it."""
    dx, counts = problem.lattice(nx)
    if problem.shape is not None:
        resolution = wall_planes(resolution, problem.shape, problem.domain)
    edges = graded_axes(problem.domain, dx, counts, resolution)
    flat = [axis_uniform(resolution, a, lo, hi) for a, (lo, hi) in enumerate(problem.domain)]
    centres = [axis_centres(e, lo, dx, u) for e, (lo, _), u in zip(edges, problem.domain, flat)]
    widths = [np.full(len(e) - 1, dx) if u else np.diff(e) for e, u in zip(edges, flat)]
    grid = lambda axes: [g.ravel() for g in np.meshgrid(*axes, indexing="ij")]
    x = np.stack(grid(centres), axis=1)
    w = np.stack(grid(widths), axis=1)
    if problem.shape is not None:  # no centre lies on a wall: each is a cell's midpoint
        problem.shape.prepare(dx / 4)  # its wall samples, as for the uniform lattice
        inside = problem.shape.contains(x)
        x, w = x[inside], w[inside]
    cells = x
    if jitter > 0:
        rng = np.random.default_rng(seed)
        x = x + rng.uniform(-jitter, jitter, size=x.shape) * w
    if clearance > 0 and problem.shape is not None:  # each wall is a face of the cells beside it
        x = np.clip(x, cells - (0.5 - clearance) * w, cells + (0.5 - clearance) * w)
    elif clearance > 0:
        lo, hi = (np.array(ends) for ends in zip(*problem.domain))
        x = np.clip(x, lo + clearance * w, hi - clearance * w)
    volume = np.prod(w, axis=1) if problem.dim > 1 else w[:, 0].copy()
    return Particles(
        x=x,
        volume=volume,
        dx=dx,
        shape=tuple(len(c) for c in centres),
        spacing=w.max(axis=1),
        edges=tuple(edges),
        centres=cells,
        cell_widths=w,
    )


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


def keep_clear(problem: Problem, x: np.ndarray, gap: float) -> np.ndarray:
    """The particles x with each one nearer the wall than ``gap`` moved to ``gap`` inside its
    nearest wall point, x_w - gap n (n the outward normal there), up to dim times (a point
    near two walls, at an edge or corner, then clears both); a box's, by clipping each
    coordinate to [lo + gap, hi - gap]. Wall particles ask for it (``GhostTreatment.clearance``;
    why: ``sph.discretise.ghosts.wall``)."""
    if gap <= 0:
        return x
    if problem.shape is None:
        lo, hi = (np.array(ends) for ends in zip(*problem.domain))
        return np.clip(x, lo + gap, hi - gap)
    for _ in range(problem.dim):
        near = np.flatnonzero(problem.shape.sdf_within(x, 2 * gap) > -gap * (1 - 1e-9))
        if not len(near):
            break
        wall, normal, _part = problem.shape.project(x[near])
        x = x.copy()
        x[near] = wall - gap * normal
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
