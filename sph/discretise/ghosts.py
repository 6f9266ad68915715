"""Boundary particles: mirror ghosts and the paper's phantom layers.

Each ghost g carries an affine rule u_g = scale_g * u[source_g] + offset_g(t), applied at
every stage, its offset linear in the wall data (offset = G d(t), d the conditions' data at
wall points, which may depend on the point and on t), so ghosts follow the real particles exactly and the boundary can be folded
into the assembled operator (``sph.discretise.assembly``). The treatments are the registry
``GHOSTS`` (``@GHOSTS.register(name, check=...)`` on a build function); the rule of each
side comes from its condition object (``sph.problem.conditions``).

* ``mirror``: the image of a real particle across a side at distance d from it, with the
  condition's ``rule`` (a periodic side: the particle's copy one period along, beyond
  the opposite side) (Dirichlet u = v: antisymmetric image u_g = 2 v - u_s, the
  interpolant through the wall value; Neumann -k du/dn = q: symmetric image with the
  flux term u_g = u_s - 2 d q / k_s; a wall whose flux the nonlinear run solves per ghost,
  ``Condition.solved``, takes that image with the flux as datum, ``Condition.image``).
  Edges and corners come from reflecting the ghosts of earlier axes again (repeated
  reflection), so the rules compose.
* ``phantom``: the lattice continued beyond each side, fixed particles holding the
  wall value at the nearest wall point (paper section III); in a corner, the mean of the
  adjacent walls' values.
* ``wall``: one layer of particles on the wall, about dx apart, holding the datum of a
  dirichlet wall, or on a flux or robin wall the value at the wall point of the quadratic
  MLS fit constrained by the condition there (``sph.discretise.mls.constrained_weights``).

Ghost layers reach as far as the kernel support (``reach`` = support radius) unless the
spec fixes the number of layers (reach = layers * dx).
"""

from __future__ import annotations

import functools
import itertools
import math
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

from sph.discretise.particles import Particles
from sph.problem.errors import SpecError
from sph.problem.geometry import EPS, ON_WALL, box_faces
from sph.problem.lattice import lattice_points
from sph.problem.registry import Entry, Registry
from sph.problem.spec import Problem, sides_of
from sph.problem.validate import shown


@dataclass(frozen=True)
class GhostTreatment(Entry):
    """A registered boundary treatment: ``build(problem, particles, layers, reach, k)`` gives
    its ghosts, ``count`` their number on a lattice without building them."""

    name: str
    description: str
    build: Callable[..., "Ghosts"] = field(repr=False)
    count: Callable[..., int] = field(
        repr=False
    )  # ghosts on a lattice: (problem, counts, layers, reach, dx)
    needs_fixed_value: bool = False  # every side must hold a value (phantom particles)
    box_only: bool = False  # continues a box's lattice: no shapes
    periodic_sides: bool = True  # can wrap a periodic axis round
    covers_support: bool = True  # ghosts fill every wall particle's kernel support
    clearance: float = 0.0  # real particles kept this many spacings from the wall

    def check(self, problem: Problem) -> None:
        """Refuse, before any work, a problem whose conditions this treatment cannot hold."""
        if self.box_only and problem.shape is not None:
            raise SpecError(
                "ghosts",
                f"{self.name} ghosts continue the lattice beyond the faces "
                "of a box; use ghosts: mirror for this domain",
            )
        if not self.periodic_sides and any(c.periodic for c in problem.boundary.values()):
            raise SpecError(
                "ghosts",
                f"{self.name} ghosts stand on walls; a periodic side has none: use ghosts: mirror",
            )
        if self.needs_fixed_value:
            phantom_values(problem)


GHOSTS: Registry[GhostTreatment] = Registry("ghosts", GhostTreatment, "build", group="sph.ghosts")


@dataclass(frozen=True)
class WallData:
    """The wall data the ghosts use: datum j is the condition ``parts[part[j]]`` evaluated at
    ``points[j]`` (an expression of the point and of t), the midpoint of a ghost and its
    image. For an edge or corner ghost that midpoint lies beyond the side's end, where a
    linear datum stays exact; where the datum is not finite there, at ``inside[j]``, the
    nearest point of the side."""

    points: np.ndarray
    inside: np.ndarray
    part: np.ndarray
    conditions: tuple

    def values(self, t: float = 0.0) -> np.ndarray:
        """The data d(t), (n_data,)."""
        out = np.zeros(len(self.points))
        for index, condition in enumerate(self.conditions):
            at = np.flatnonzero(self.part == index)
            if len(at) and condition.datum is not None:
                out[at] = condition.data(self.points[at], t)
                bad = at[~np.isfinite(out[at])]
                if len(bad):
                    out[bad] = condition.data(self.inside[bad], t)
        if not np.all(np.isfinite(out)):
            bad = self.conditions[self.part[np.argmax(~np.isfinite(out))]]
            raise SpecError(
                f"boundary.{bad.datum_key}",
                f"{shown(bad.datum.text)} is not finite on the wall at t = {t:g}",
            )
        return out


@dataclass(frozen=True)
class Reflections:
    """How a box's mirror ghosts were made: ghost g is the image of point ``parent[g]`` (a
    real particle, or n_real + an earlier ghost) across one side, and ``walls[g]`` is the
    bit mask of the sides (bit = index in ``sides_of``) of its chain of reflections."""

    parent: np.ndarray
    walls: np.ndarray


@dataclass(frozen=True)
class Jumps:
    """The jumps u(x_k-1) - u(x_k) = S u + G d of the chains of reflections of a shape's
    edge and corner ghosts (``_compose_edges``), each across the face of ``part``, but the
    last of each chain (the ghost's own ``side``): ``ghost`` is the ghost of each jump.
    The heat a pair sends to the ghost is booked jump by jump to the faces' parts
    (``sph.discretise.assembly.boundary_flow``), so that an insulated face gets none."""

    ghost: np.ndarray
    part: np.ndarray
    S: sp.csr_matrix
    G: sp.csr_matrix


@dataclass(frozen=True)
class Ghosts:
    """Ghost positions, their affine rule u_g = scale * u[source] + offset(t) with the offsets
    G d(t) linear in the wall data (``WallData``), and the boundary part (index into
    ``Problem.parts()``) whose wall each one stands beyond (an edge or corner ghost: the
    part of its last reflection). A box's mirror ghosts also have their ``reflections``,
    by which a corner ghost's heat flow is split among the walls it was reflected across
    (``sph.discretise.assembly.boundary_flow``)."""

    x: np.ndarray
    source: np.ndarray  # the real particle each ghost takes its material from
    scale: np.ndarray
    G: sp.csr_matrix
    data: WallData
    side: np.ndarray
    n_real: int  # the real particles' count (the width of ``rule``)
    S: sp.csr_matrix | None = None  # a rule over several particles (a shape's ghosts)
    reflections: "Reflections | None" = None
    # a graded shape's ghosts are cells of the graded lattice continued beyond the wall:
    # each one's own volume and local spacing (None: its source's, as for an image)
    volume: np.ndarray | None = None
    spacing: np.ndarray | None = None
    # the ghosts beyond a convex edge or corner of a union of boxes, reflected across each
    # of its faces in turn (``_compose_edges``): the jumps of their chains but the last
    jumps: "Jumps | None" = None

    @functools.cached_property
    def rule(self) -> sp.csr_matrix:
        """S with u_ghost = S u + offsets: scale at (g, source[g]), unless given."""
        if self.S is not None:
            return self.S
        S = sp.csr_matrix(
            (self.scale, (np.arange(len(self.x)), self.source)), shape=(len(self.x), self.n_real)
        )
        S.eliminate_zeros()
        return S

    def offsets(self, t: float = 0.0) -> np.ndarray:
        return self.G @ self.data.values(t)

    @functools.cached_property
    def offset(self) -> np.ndarray:
        """The offsets at t = 0 (at every t for data constant in time)."""
        return self.offsets(0.0)

    def values(self, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        return self.rule @ u + self.offsets(t)

    def __len__(self) -> int:
        return len(self.x)


def _wall_point(points: np.ndarray, axis: int, wall: float, domain=None) -> np.ndarray:
    """The points projected on the plane ``x_axis = wall`` (and, given the box ``domain``,
    clipped to it: the nearest point of the side)."""
    out = (
        points.copy()
        if domain is None
        else np.clip(points, [lo for lo, _ in domain], [hi for _, hi in domain])
    )
    out[:, axis] = wall
    return out


def _part_starts(problem: Problem) -> dict[str, int]:
    """The index into ``problem.parts()`` of the first part of each side."""
    starts = {}
    for index, (_name, side, _condition) in enumerate(problem.parts()):
        starts.setdefault(side, index)
    return starts


def _wall_data(problem: Problem, points: list, inside: list, parts: list) -> WallData:
    stack = lambda arrays: np.vstack(arrays) if arrays else np.zeros((0, problem.dim))
    return WallData(
        points=stack(points),
        inside=stack(inside),
        part=np.concatenate(parts).astype(np.int64) if parts else np.zeros(0, np.int64),
        conditions=tuple(c for _n, _s, c in problem.parts()),
    )


def _ghost_rows(counts, cols, vals, near, factor, coefficient, n_data):
    """G's rows of the ghosts of the points ``near``, factor_r (G row near_r) plus
    coefficient_r at the ghost's own datum n_data + r, from G's rows so far (``counts``
    entries per point, ``cols``, ``vals``): (counts, cols, vals) of the new rows, each
    in column order (its source's columns come before its own), without zeros."""
    start = np.concatenate([[0], np.cumsum(counts)])[near]
    length = counts[near]
    at = np.repeat(start - np.cumsum(length) + length, length) + np.arange(length.sum())
    row = np.concatenate([np.repeat(np.arange(len(near)), length), np.arange(len(near))])
    col = np.concatenate([cols[at], n_data + np.arange(len(near))])
    val = np.concatenate([np.repeat(factor, length) * vals[at], coefficient])
    keep = np.flatnonzero(val != 0)
    keep = keep[np.argsort(row[keep], kind="stable")]
    return np.bincount(row[keep], minlength=len(near)), col[keep], val[keep]


def mirror_ghosts(
    problem: Problem, particles: Particles, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """Images of the particles within ``reach`` of each side, by repeated reflection: a
    ghost of a point with u = s u_src + G_row d takes factor (s, G_row) plus coefficient
    times its own datum, the condition's ``rule`` at the wall point between them. G is
    kept as CSR arrays over every point so far (a real particle's row is empty)."""
    n_real, dim = len(particles.x), problem.dim
    x, source = particles.x, np.arange(n_real)
    scale, part_of = np.ones(n_real), np.full(n_real, -1)
    parent, walls = np.full(n_real, -1), np.zeros(n_real, np.int64)  # of each point so far
    counts, cols, vals = np.zeros(n_real, np.int64), np.zeros(0, np.int64), np.zeros(0)
    starts, points, inside, parts = _part_starts(problem), [], [], []
    n_data = 0
    for axis, (lo, hi) in enumerate(problem.domain):
        if reach > hi - lo:
            raise SpecError(
                "nx",
                f"the kernel support ({reach:g}) is wider than the domain "
                f"along {'xyz'[axis]} ({hi - lo:g}); refine nx or lower h_factor",
            )
        new = []
        for index, wall, sign in ((2 * axis, lo, 1.0), (2 * axis + 1, hi, -1.0)):
            side = sides_of(dim)[index]
            condition = problem.boundary[side]
            d = sign * (x[:, axis] - wall)
            near = np.flatnonzero((d >= 0) & (d < reach))
            image = x[near].copy()
            if condition.periodic:  # the copy beyond the opposite wall
                image[:, axis] += sign * (hi - lo)
            else:
                image[:, axis] = 2 * wall - image[:, axis]
            foot = _wall_point(x[near], axis, wall, problem.domain)
            patch = condition.select(foot)
            factor, coefficient = np.empty(len(near)), np.empty(len(near))
            for p, part in enumerate(condition.patches):
                at = patch == p
                rule = part.image if part.solved(problem.nonlinear) else part.rule
                factor[at], coefficient[at] = rule(d[near][at], conductivity[source[near]][at])
            rows = _ghost_rows(counts, cols, vals, near, factor, coefficient, n_data)
            points.append(_wall_point(x[near], axis, wall))
            inside.append(foot)
            parts.append(starts[side] + patch)
            n_data += len(near)
            beyond = (
                np.full(len(near), starts[sides_of(dim)[index ^ 1]])
                if condition.periodic
                else starts[side] + patch
            )
            chain = (near, walls[near] | (1 << index))
            new.append((image, source[near], factor * scale[near], rows, beyond, chain))
        for image, src, s, (c, j, v), which, (of, mask) in new:
            x, source = np.vstack([x, image]), np.concatenate([source, src])
            scale, part_of = np.concatenate([scale, s]), np.concatenate([part_of, which])
            parent, walls = np.concatenate([parent, of]), np.concatenate([walls, mask])
            counts, cols, vals = (
                np.concatenate([counts, c]),
                np.concatenate([cols, j]),
                np.concatenate([vals, v]),
            )
    indptr = np.concatenate([[0], np.cumsum(counts[n_real:])])
    G = sp.csr_matrix((vals, cols, indptr), shape=(len(x) - n_real, n_data))
    return Ghosts(
        x=x[n_real:],
        source=source[n_real:],
        scale=scale[n_real:],
        G=G,
        data=_wall_data(problem, points, inside, parts),
        side=part_of[n_real:],
        n_real=n_real,
        reflections=Reflections(parent[n_real:], walls[n_real:]),
    )


MLS_KERNEL = "wendland_c2"  # the weight of the image points' fit; its support is the reach


@dataclass(frozen=True)
class WallRule:
    """Points x beyond a shape's wall, their nearest wall points, and the rule of the
    generalised mirror: u(x) = factor u_I + coefficient g(wall, t), u_I = fit u the MLS fit
    of the real particles at the image 2 wall - x (rows of ``fit``)."""

    x: np.ndarray
    wall: np.ndarray
    fit: sp.csr_matrix
    factor: np.ndarray
    coefficient: np.ndarray
    part: np.ndarray  # index into Problem.parts()
    source: np.ndarray  # the real particle nearest the image (its material)

    def data(self, problem: Problem) -> WallData:
        return WallData(
            points=self.wall,
            inside=self.wall,
            part=self.part,
            conditions=tuple(c for _n, _s, c in problem.parts()),
        )

    def surface(self) -> tuple[sp.csr_matrix, np.ndarray]:
        """(P, c) of the surface value the condition implies at the wall points, the mean
        (u_x + u_I) / 2 of each point x and its image: u_wall = P u + c g(wall, t)."""
        return (sp.diags(0.5 * (1 + self.factor)) @ self.fit).tocsr(), 0.5 * self.coefficient


def surface_rule(
    problem: Problem,
    particles: Particles,
    wall: np.ndarray,
    normal: np.ndarray,
    reach: float,
    conductivity: np.ndarray,
    shape=None,
) -> WallRule:
    """The generalised mirror of points half a spacing beyond the wall points ``wall``
    (outward ``normal``), whose ``surface`` is the wall value that the condition implies.
    On graded particles the half spacing is that of the particle nearest each wall point,
    half its cell's width along the normal (the distance of the particles beside a wall
    that is a cell face)."""
    half: float | np.ndarray = particles.dx / 2
    if particles.graded and len(wall):
        from scipy.spatial import cKDTree

        nearest = cKDTree(particles.x).query(wall)[1]
        half = (particles.cells[1][nearest] * np.abs(normal)).sum(axis=1)[:, None] / 2
    return wall_rule(problem, particles, wall + half * normal, reach, conductivity, shape)


def _value_junctions(
    problem: Problem, shape, wall: np.ndarray, part: np.ndarray, delta: float | np.ndarray
):
    """``part`` (the side of each wall point) with a wall point where a wall that fixes the
    value meets one that does not, at an edge or corner, given to the former. A point
    outside a convex edge or corner has the edge as its nearest wall point, and
    ``project`` names one face of it; on the face of a flux or robin wall its ghost would
    take the symmetric image, u_g ~ u_I, where the antisymmetric one through the edge's
    value, u_g = 2 g - u_I, holds to O(d^2) in every direction (u(p - s) + u(p + s) =
    2 u(p) + O(|s|^2)). The walls at a point p are found as the parts of the nearest wall
    points of p + delta v, v each vector of {-1, 0, 1}^dim but 0, that lie within
    2 sqrt(dim) delta of p: at a box's edge or corner each face that meets there (the
    probes in the faces' planes), elsewhere the parts of the wall within about delta
    (``delta`` one, or one per point)."""
    conditions = [problem.boundary[side] for side in problem.sides]
    fixes = [[piece.fixes_value for piece in c.patches] for c in conditions]
    if not any(any(f) for f in fixes) or all(all(f) for f in fixes):
        return part
    flux = np.array([not all(f) for f in fixes])
    part = part.copy()
    at = np.flatnonzero(flux[part])
    steps = np.array(list(itertools.product((-1.0, 0.0, 1.0), repeat=problem.dim)))
    delta = np.broadcast_to(np.asarray(delta, dtype=float), (len(wall),))[at][:, None]
    reach = 2 * delta[:, 0] * np.sqrt(problem.dim)
    for step in steps[np.any(steps != 0, axis=1)]:
        near, _normal, side = shape.project(wall[at] + delta * step)
        close = ((near - wall[at]) ** 2).sum(axis=1) <= reach**2
        for index, condition in enumerate(conditions):
            mine = np.flatnonzero(close & (side == index))
            if not len(mine):
                continue
            patch = condition.select(near[mine])
            value = np.array([condition.patches[k].fixes_value for k in patch], dtype=bool)
            part[at[mine[value]]] = index
    return part


def wall_rule(
    problem: Problem,
    particles: Particles,
    x: np.ndarray,
    reach: float | np.ndarray,
    conductivity: np.ndarray,
    shape=None,
) -> WallRule:
    """The generalised mirror (``WallRule``) of the points x outside ``shape`` (default
    ``problem.shape``), the fit of each image over ``reach`` (one, or one per point: on
    graded particles, each point's own support)."""
    from scipy.spatial import cKDTree

    from sph.discretise.kernels import KERNELS
    from sph.discretise.mls import mls_weights

    shape = shape or problem.shape
    wall, _normal, part = shape.project(x)
    image = 2 * wall - x
    source = cKDTree(particles.x).query(image)[1]
    spacing = particles.dx if particles.spacing is None else particles.spacing[source]
    part = _value_junctions(problem, shape, wall, part, spacing / 8)
    d = np.sqrt(((x - wall) ** 2).sum(axis=1))
    kernel = KERNELS[MLS_KERNEL]
    factor, coefficient, part_of = np.empty(len(x)), np.empty(len(x)), np.empty(len(x), np.int64)
    fixed = np.zeros(len(x), dtype=bool)
    starts = _part_starts(problem)
    for index, side in enumerate(problem.sides):
        mine = np.flatnonzero(part == index)
        condition = problem.boundary[side]
        patch = condition.select(wall[mine])
        for p, piece in enumerate(condition.patches):
            at = mine[patch == p]
            factor[at], coefficient[at] = piece.rule(d[at], conductivity[source[at]])
            fixed[at] = piece.fixes_value
        part_of[mine] = starts[side] + patch
    # a wall value: the antisymmetric continuation is O(d^2) whatever the fit, take the
    # linear one; a flux: the continuation is O(d^3), take the quadratic fit
    # in a composite, fit only the particles of the image's own material (the field has a
    # kink at an interface, and a fit across a jump of k mixes the two slopes)
    # without a wall value the linear fit is not used, and the quadratic one refuses the
    # same points: its fallback fits the linear one where the quadratic has too few
    # sources, and its moment matrix holds the linear one's (a condition at least as large)
    h = reach / kernel.support
    groups = (
        None if np.all(conductivity == conductivity[0]) else (conductivity[source], conductivity)
    )
    linear = (
        mls_weights(image, particles.x, kernel, h, key="nx", groups=groups)
        if fixed.any()
        else sp.csr_matrix((len(x), len(particles.x)))
    )
    fit = sp.diags(fixed.astype(float)) @ linear
    if not fixed.all():
        fit = fit + sp.diags((~fixed).astype(float)) @ mls_weights(
            image, particles.x, kernel, h, key="nx", groups=groups, degree=2, fallback=True
        )
    return WallRule(x, wall, fit.tocsr(), factor, coefficient, part_of, source)


def shape_mirror_ghosts(
    problem: Problem, particles: Particles, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """Ghosts of a shape's curved or slanted walls (generalised mirror): the lattice points
    outside the shape within ``reach`` of its wall; ghost g at distance d beyond its
    nearest wall point p_w has the image x_I = 2 p_w - x_g, where the MLS fit of the real
    particles gives u_I = sum_j phi_j u_j (``sph.discretise.mls``: linear for a wall value, quadratic
    for a flux or robin wall, linear where too few particles surround the image), and
    takes u_g = factor u_I + coefficient g(p_w, t) by the condition's ``rule`` at d."""
    rule = wall_rule(
        problem, particles, _outside_lattice(problem, particles.dx, reach), reach, conductivity
    )
    return _shape_ghosts(problem, particles, rule, conductivity)


EDGE_STEP = 1e-5  # along a face from its edge (of the shape's scale): a point of that face


def _edge_steps(problem, shape, rule, conductivity, multi, beyond, delta):
    """The reflections of the points ``multi`` (beyond two faces or more) across each of
    their faces in ascending order of axis (``_compose_edges``): a list, by step k, of
    (the points' rows in ``multi`` that take a k-th step, factor, coefficient, part,
    datum point); and whether each point has a face that fixes the value."""
    x, wall = rule.x, rule.wall
    count = beyond[multi].sum(axis=1)
    axes = np.argsort(~beyond[multi], axis=1, kind="stable")  # each point's axes, ascending
    starts = _part_starts(problem)
    steps = []
    fixed = np.zeros(len(multi), dtype=bool)
    current = x[multi].copy()
    k_image = conductivity[rule.source[multi]]
    for k in range(int(count.max(initial=0))):
        at = np.flatnonzero(count > k)
        axis = axes[at, k]
        rows = np.arange(len(at))
        on_face = wall[multi[at]].copy()  # a point of the face of ``axis`` beside the edge
        others = beyond[multi[at]].copy()
        others[rows, axis] = False
        on_face -= EDGE_STEP * shape.scale * np.sign(delta[multi[at]]) * others
        face = shape.project(on_face)[2]
        d = np.abs(delta[multi[at], axis])
        midpoint = current[at].copy()
        midpoint[rows, axis] = wall[multi[at], axis]
        factor, coefficient, part = np.empty(len(at)), np.empty(len(at)), np.empty(len(at), int)
        for index in np.unique(face):
            side = problem.sides[index]
            condition = problem.boundary[side]
            mine = np.flatnonzero(face == index)
            patch = condition.select(on_face[mine])
            for p, piece in enumerate(condition.patches):
                sel = mine[patch == p]
                factor[sel], coefficient[sel] = piece.rule(d[sel], k_image[at[sel]])
                fixed[at[sel]] |= piece.fixes_value
            part[mine] = starts[side] + patch
        steps.append((at, factor, coefficient, part, midpoint))
        current[at, axis] = 2 * wall[multi[at], axis] - current[at, axis]
    return steps, fixed


def _compose_edges(
    problem: Problem, shape, rule: WallRule, conductivity: np.ndarray
) -> tuple[sp.csr_matrix, sp.csr_matrix, WallData, np.ndarray, Jumps]:
    """The rules of the generalised mirror of a union or difference of boxes with its edge
    and corner ghosts reflected across each face in turn, as a box's mirror ghosts are:
    (S, G, data, side, jumps) of the ghosts u = S u_real + G d.

    A ghost x beyond a convex edge or corner has the edge for its nearest wall point p,
    and x - p has m >= 2 components a_1 < ... < a_m. The reflections across the planes
    x_a = p_a of those faces in that order take x = x_0 to x_1, ..., x_m = 2 p - x, the
    image whose fit u_I the rule already has; each is the face's own rule at its own
    distance d_k = |x - p|_a_k, u(x_k-1) = f_k u(x_k) + c_k g_k(w_k), its datum at the
    midpoint w_k of x_k-1 and x_k (beyond the face's end, where a linear datum stays
    exact; at p where the datum is not finite), f_k, c_k with the conductivity of the
    image's particle. The chain is exact for a field linear near the edge that satisfies
    each face's condition, where the one rule of the face ``project`` names, at the
    distance |x - p| along the diagonal, is not (a slab's 1D field, u linear across it,
    is then off at every edge of an insulated side). An edge where a face fixes the value
    keeps the antisymmetric image through p that ``_value_junctions`` gives it, u_g =
    2 g(p) - u_I, exact for a linear field already and with its datum on the wall (a
    datum beyond a side's end may cross a branch cut of the wall's expression). The
    other ghosts keep the rule."""
    x, wall = rule.x, rule.wall
    n, dim = x.shape
    delta = x - wall
    beyond = np.abs(delta) > EPS * shape.scale
    count = beyond.sum(axis=1)
    multi = np.flatnonzero(count >= 2)
    steps, fixed = _edge_steps(problem, shape, rule, conductivity, multi, beyond, delta)
    if fixed.any():  # an edge with a value wall keeps the antisymmetric image through it
        multi = multi[~fixed]
        steps, _fixed = _edge_steps(problem, shape, rule, conductivity, multi, beyond, delta)
    single = np.setdiff1d(np.arange(n), multi)
    count = np.where(np.isin(np.arange(n), multi), count, 1)
    # the data: the single points' own (their wall points), then one per step
    n_data = len(single) + sum(len(at) for at, *_ in steps)
    points = np.zeros((n_data, dim))
    inside = np.zeros((n_data, dim))
    data_part = np.zeros(n_data, np.int64)
    points[: len(single)] = inside[: len(single)] = wall[single]
    data_part[: len(single)] = rule.part[single]
    columns = []
    start = len(single)
    for at, _f, _c, part, midpoint in steps:
        columns.append(start + np.arange(len(at)))
        points[columns[-1]] = midpoint
        inside[columns[-1]] = wall[multi[at]]
        data_part[columns[-1]] = part
        start += len(at)
    # u(x_k) = a u_I + V d for each multi point, from u(x_m) = u_I back to u(x_0) = u_g
    fit = rule.fit[multi]
    a, V = np.ones(len(multi)), sp.csr_matrix((len(multi), n_data))
    side = rule.part.copy()
    jump_ghost, jump_part, jump_S, jump_G = [], [], [], []
    for k in range(len(steps) - 1, -1, -1):
        at, factor, coefficient, part, _midpoint = steps[k]
        own = sp.csr_matrix((coefficient, (at, columns[k])), shape=(len(multi), n_data))
        last = count[multi[at]] == k + 1  # the chain's last step: the ghost's side
        side[multi[at[last]]] = part[last]
        inner = np.flatnonzero(~last)
        if len(inner):  # u(x_k-1) - u(x_k) = (f_k - 1) u(x_k) + c_k g_k
            rows = at[inner]
            jump_ghost.append(multi[rows])
            jump_part.append(part[inner])
            jump_S.append(sp.diags((factor[inner] - 1) * a[rows]) @ fit[rows])
            jump_G.append(sp.diags(factor[inner] - 1) @ V[rows] + own[rows])
        scale = np.ones(len(multi))
        scale[at] = factor
        V = (sp.diags(scale) @ V + own).tocsr()
        a = a * scale
    G = sp.vstack([sp.csr_matrix((len(single), n_data)), V]).tocsr()
    G = G + sp.csr_matrix(
        (rule.coefficient[single], (np.arange(len(single)), np.arange(len(single)))),
        shape=(n, n_data),
    )
    S = sp.vstack([sp.diags(rule.factor[single]) @ rule.fit[single], sp.diags(a) @ fit]).tocsr()
    back = np.argsort(np.concatenate([single, multi]))
    S, G = S[back], G[back]
    S.eliminate_zeros()
    stack = lambda blocks, width: sp.vstack(blocks).tocsr() if blocks else sp.csr_matrix((0, width))
    jumps = Jumps(
        ghost=np.concatenate(jump_ghost) if jump_ghost else np.zeros(0, np.int64),
        part=np.concatenate(jump_part) if jump_part else np.zeros(0, np.int64),
        S=stack(jump_S, rule.fit.shape[1]),
        G=stack(jump_G, n_data),
    )
    data = WallData(
        points=points,
        inside=inside,
        part=data_part,
        conditions=tuple(c for _n, _s, c in problem.parts()),
    )
    return S, G.tocsr(), data, side, jumps


def _shape_ghosts(
    problem: Problem, particles: Particles, rule: WallRule, conductivity: np.ndarray, **cells
) -> Ghosts:
    """The ghosts of a shape's generalised mirror ``rule``; a union or difference of boxes'
    with its edge and corner ghosts reflected across each face (``_compose_edges``)."""
    if box_faces(problem.shape) is not None:
        S, G, data, side, jumps = _compose_edges(problem, problem.shape, rule, conductivity)
        return Ghosts(
            x=rule.x,
            source=rule.source,
            scale=np.zeros(len(rule.x)),
            G=G,
            data=data,
            side=side,
            n_real=len(particles.x),
            S=S,
            jumps=jumps,
            **cells,
        )
    S = (sp.diags(rule.factor) @ rule.fit).tocsr()
    S.eliminate_zeros()
    return Ghosts(
        x=rule.x,
        source=rule.source,
        scale=np.zeros(len(rule.x)),
        G=sp.diags(rule.coefficient).tocsr(),
        data=rule.data(problem),
        side=rule.part,
        n_real=len(particles.x),
        S=S,
        **cells,
    )


def graded_shape_ghosts(
    problem: Problem, particles: Particles, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """The generalised mirror on the graded lattice of a union or difference of boxes:
    the ghosts are the cells of the lattice continued beyond the wall (``graded_outside``),
    each with its own cell's volume and local spacing, and the rule of
    ``shape_mirror_ghosts`` with the image's fit over the ghost's own support. ``reach``
    is the largest support, that of the particle of the largest spacing: each cell's
    support is the same multiple of its own spacing."""
    assert particles.spacing is not None
    per_spacing = reach / float(particles.spacing.max())
    x, widths = graded_outside(problem, particles, per_spacing)
    spacing = widths.max(axis=1)
    rule = wall_rule(problem, particles, x, per_spacing * spacing, conductivity)
    return _shape_ghosts(
        problem, particles, rule, conductivity, volume=np.prod(widths, axis=1), spacing=spacing
    )


def _continued(widths: np.ndarray, reach: float, dx: float) -> np.ndarray:
    """The widths of the cells beyond one end of an axis, outwards, whose first is
    ``widths[0]``: the axis's cells mirrored about its end, then cells of dx, until they
    span ``reach``."""
    total = np.cumsum(widths)
    if total[-1] >= reach:
        return widths[: int(np.searchsorted(total, reach)) + 1]
    return np.concatenate([widths, np.full(int(math.ceil((reach - total[-1]) / dx)), dx)])


def graded_outside(
    problem: Problem, particles: Particles, per_spacing: float
) -> tuple[np.ndarray, np.ndarray]:
    """The cells of a shape's graded lattice (``particles.edges``, continued beyond the
    bounding box by ``_continued``) whose centres lie outside the shape and within the
    support of a real particle, support = ``per_spacing`` x the larger of the two cells'
    spacings (their largest widths), as the pairs of the run take it: their centres and
    their widths (n, dim). A cell of the lattice is inside or outside whole (every wall is
    a cell face), so no centre lies on the wall."""
    from sph.discretise.neighbours import neighbour_lists

    assert particles.edges is not None and particles.spacing is not None
    reach = per_spacing * float(particles.spacing.max())
    centres, sizes = [], []
    for edges in particles.edges:
        w = np.diff(edges)
        below = _continued(w, reach, particles.dx)
        above = _continued(w[::-1], reach, particles.dx)
        e = np.concatenate([edges[0] - np.cumsum(below)[::-1], edges, edges[-1] + np.cumsum(above)])
        centres.append((e[1:] + e[:-1]) / 2)
        sizes.append(np.diff(e))
    grid = lambda axes: np.stack([g.ravel() for g in np.meshgrid(*axes, indexing="ij")], axis=1)
    x, widths = grid(centres), grid(sizes)
    distance = problem.shape.sdf_within(x, 2 * reach)
    near = np.flatnonzero((distance > 0) & (distance < reach))
    x, widths = x[near], widths[near]
    wall = problem.shape.project(x)[0]
    near = np.flatnonzero(((x - wall) ** 2).sum(axis=1) < reach**2)
    x, widths = x[near], widths[near]
    if not len(x):
        return x, widths
    indptr, _col = neighbour_lists(
        x,
        particles.x,
        per_spacing * widths.max(axis=1),
        exclude_self=False,
        source_radius=per_spacing * particles.spacing,
    )
    used = np.flatnonzero(np.diff(indptr) > 0)
    return x[used], widths[used]


def phantom_values(problem: Problem) -> None:
    """Refuse phantoms beyond a side (or patch) that does not fix the wall value."""
    for side in sides_of(problem.dim):
        problem.boundary[side].phantom_value(side)


def phantom_ghosts(problem: Problem, particles: Particles, layers: int) -> Ghosts:
    """Fixed lattice particles in ``layers`` rows beyond every side, holding the wall value
    at the nearest wall point (in an edge or corner, the mean over the adjacent walls)."""
    phantom_values(problem)
    shape, dx, dim = particles.shape, particles.dx, problem.dim
    lo = np.array([lo for lo, _ in problem.domain])
    index = lattice_points(np.zeros(dim), 1.0, [(-layers, n + layers) for n in shape]) - 0.5
    below, above = index < 0, index >= np.array(shape)
    outside = np.any(below | above, axis=1)
    index, below, above = index[outside], below[outside], above[outside]
    x = lo + (index + 0.5) * dx
    sides, starts = sides_of(dim), _part_starts(problem)
    n_walls = (below | above).sum(axis=1)
    rows, points, parts, cols = [], [], [], []
    part_of = np.full(len(x), -1)
    for a in range(2 * dim):
        beyond = np.flatnonzero(below[:, a // 2] if a % 2 == 0 else above[:, a // 2])
        foot = _wall_point(x[beyond], a // 2, problem.domain[a // 2][a % 2], problem.domain)
        patch = problem.boundary[sides[a]].select(foot)
        cols.append(sum(len(r) for r in rows) + np.arange(len(beyond)))
        rows.append(beyond)
        points.append(foot)
        parts.append(starts[sides[a]] + patch)
        part_of[beyond] = np.where(part_of[beyond] < 0, starts[sides[a]] + patch, part_of[beyond])
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    G = sp.csr_matrix((1.0 / n_walls[rows], (rows, cols)), shape=(len(x), len(cols)))
    nearest = np.clip(index, 0, np.array(shape) - 1).astype(np.int64)
    source = np.ravel_multi_index(tuple(nearest.T), shape)
    return Ghosts(
        x=x,
        source=source,
        scale=np.zeros(len(x)),
        G=G,
        data=_wall_data(problem, points, points, parts),
        side=part_of,
        n_real=len(particles.x),
    )


def _outside_lattice(problem: Problem, dx: float, reach: float) -> np.ndarray:
    """The lattice points outside a shape closer than ``reach`` to its wall, those on the
    wall included (within ON_WALL dx: not particles, ``sph.discretise.particles``; a ghost at d = 0 is
    its own image, so it holds the wall value of a dirichlet wall and the fitted one of a
    flux wall). The signed distance of a composite is a lower bound of the distance
    outside, so the candidates it selects are checked against their nearest wall point."""
    layers = auto_layers(reach, dx)
    counts = problem.lattice(round(problem.lengths[0] / dx))[1]
    lo = np.array([a for a, _ in problem.domain])
    points = lattice_points(lo, dx, [(-layers, n + layers) for n in counts])
    distance = problem.shape.sdf_within(points, 2 * reach)
    problem.shape.prepare(dx / 4)
    points = points[(distance >= -ON_WALL * dx) & (distance < reach)]
    points = points[~problem.shape.inside(points, ON_WALL * dx)]
    wall = problem.shape.project(points)[0]
    return points[((points - wall) ** 2).sum(axis=1) < reach**2]


def auto_layers(support_radius: float, dx: float) -> int:
    """Ghost layers that cover the kernel support: ceil(support radius / dx)."""
    return int(np.ceil(support_radius / dx - 1e-12))


def _mirror_count(problem: Problem, counts, layers: int, reach: float, dx: float) -> int:
    """Images of the particles within reach of each side, by repeated reflection (which
    needs the support narrower than the domain); a shape's, counted on its lattice."""
    reach = min(layers * dx, reach)
    if problem.shape is not None:
        return len(_outside_lattice(problem, dx, reach))
    if reach > min(counts) * dx:
        raise SpecError(
            "h_factor",
            f"the kernel support ({reach:g}) is wider than the domain "
            f"({min(counts) * dx:g}); refine nx or lower h_factor",
        )
    rows = min(layers, int(np.ceil(reach / dx - 0.5)))
    return math.prod(c + 2 * min(rows, c) for c in counts) - math.prod(counts)


def _phantom_count(problem: Problem, counts, layers: int, reach: float, dx: float) -> int:
    return math.prod(c + 2 * layers for c in counts) - math.prod(counts)


@GHOSTS.register("mirror", count=_mirror_count)
def mirror(
    problem: Problem, particles: Particles, layers: int, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """Images through the wall with the condition's rule: a box's by reflection (corners
    by repeated reflection), a shape's through the nearest wall point."""
    if problem.shape is not None and particles.graded:
        return graded_shape_ghosts(problem, particles, reach, conductivity)
    if problem.shape is not None:
        return shape_mirror_ghosts(
            problem, particles, min(layers * particles.dx, reach), conductivity
        )
    return mirror_ghosts(problem, particles, min(layers * particles.dx, reach), conductivity)


@GHOSTS.register("phantom", count=_phantom_count, needs_fixed_value=True, box_only=True)
def phantom(
    problem: Problem, particles: Particles, layers: int, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """The paper's fixed lattice layers beyond each side, holding the wall value."""
    return phantom_ghosts(problem, particles, layers)


def wall_points(problem: Problem, dx: float) -> tuple[np.ndarray, np.ndarray]:
    """Points on the wall about dx apart (a box's faces or a shape's parts, each point
    once), and the outward normals there."""
    from sph.problem.geometry import Box

    shape = problem.shape or Box(problem.domain)
    points, normals, _part = shape.sample(dx)
    _, first = np.unique(np.round(points / dx, 6), axis=0, return_index=True)
    first = np.sort(first)
    return points[first], normals[first]


def _wall_count(problem: Problem, counts, layers: int, reach: float, dx: float) -> int:
    return len(wall_points(problem, dx)[0])


WALL_CLEARANCE = 0.25  # no real particle nearer a wall of wall particles (in dx): wall()


@GHOSTS.register(
    "wall",
    count=_wall_count,
    periodic_sides=False,
    covers_support=False,
    clearance=WALL_CLEARANCE,
)
def wall(
    problem: Problem, particles: Particles, layers: int, reach: float, conductivity: np.ndarray
) -> Ghosts:
    """One layer of particles on the wall, about dx apart, holding the wall value that the
    condition implies: the datum on a dirichlet wall; on a flux or robin wall the value
    p(x_w) of the quadratic MLS fit of the real particles constrained by the condition at
    the wall point, alpha p + beta dp/dn = g (``sph.discretise.mls.constrained_weights``),
    O(h^3) for a smooth field. The mean (u_g + u_I) / 2 of a ghost half a spacing beyond
    the wall and its image, its value before, is off by (dx / 2)^2 / 2 d2u/dn2, an O(1)
    error in the Laplacian of the particles next to the wall that left those walls first
    order; it remains where too few particles surround a wall point for the quadratic.

    The real particles keep ``WALL_CLEARANCE`` dx from the wall (one nearer is moved there
    along its wall normal, ``sph.discretise.particles.keep_clear``). A particle at
    d << dx from the wall, between two wall particles, has a one-sided support whose
    second-moment matrix M_i of ``corrected`` is ill-conditioned (on the unit disk's clipped
    lattice, d = 0.047 to 0.094 dx: condition numbers 30 to 2e4, against 2.5 inside and at
    most 12 beyond 0.25 dx); the fitted weights to the two wall particles are then large
    and negative (-13.8 and -9.4 / dx^2 at d = 0.047 dx, nx = 32), the row's weights sum
    below zero, and A_ii = -sum_j w_ij > 0 (+26 to +47 / dx^2 at nx = 32, +7.7e3 / dx^2
    at nx = 48): a growing mode carried by that particle alone (each of the six at nx = 32
    has more than 99.96 % of its norm there).
    Moved to 0.25 dx, no mode grows at any nx from 12 to 128 on the disk's lattice, with a
    dirichlet or a robin wall, nor jittered by 0.1 dx (docs/run-spec.md, Domains)."""
    from sph.discretise.kernels import KERNELS
    from sph.discretise.mls import constrained_weights
    from sph.problem.geometry import Box

    shape = problem.shape or Box(problem.domain)
    shape.prepare(particles.dx / 4)
    x, normal = wall_points(problem, particles.dx)
    rule = surface_rule(problem, particles, x, normal, reach, conductivity, shape)
    S, coefficient = rule.surface()
    conditions = [c for _n, _s, c in problem.parts()]
    flux = np.flatnonzero([not conditions[p].fixes_value for p in rule.part])
    if len(flux):
        k = conductivity[rule.source[flux]]
        alpha, beta, scale = np.empty(len(flux)), np.empty(len(flux)), np.empty(len(flux))
        for index in np.unique(rule.part[flux]):
            at = rule.part[flux] == index
            alpha[at], beta[at], scale[at] = conditions[index].at_wall(k[at])
        kernel = KERNELS[MLS_KERNEL]
        groups = (
            None
            if np.all(conductivity == conductivity[0])
            else (conductivity[rule.source[flux]], conductivity)
        )
        W, gamma, bad = constrained_weights(
            x[flux],
            normal[flux],
            alpha,
            beta,
            particles.x,
            kernel,
            (reach + particles.dx / 2) / kernel.support,  # one-sided: half a spacing wider
            groups,
        )
        flux, W, gamma, scale = flux[~bad], W[~bad], gamma[~bad], scale[~bad]
        keep = np.ones(len(x))
        keep[flux] = 0.0
        S = (
            sp.diags(keep) @ S
            + sp.csr_matrix(
                (np.ones(len(flux)), (flux, np.arange(len(flux)))), shape=(len(x), len(flux))
            )
            @ W
        ).tocsr()
        coefficient = coefficient.copy()
        coefficient[flux] = gamma * scale
    S.eliminate_zeros()
    return Ghosts(
        x=x,
        source=rule.source,
        scale=np.zeros(len(x)),
        G=sp.diags(coefficient).tocsr(),
        data=rule.data(problem),
        side=rule.part,
        n_real=len(particles.x),
        S=S,
    )


def make_ghosts(
    problem: Problem,
    particles: Particles,
    kind: str,
    support_radius: float,
    layers: int | None,
    conductivity: np.ndarray,
) -> Ghosts:
    """The ghosts of treatment ``kind`` covering ``support_radius``, or ``layers`` layers."""
    if layers is None:
        layers = auto_layers(support_radius, particles.dx)
    return GHOSTS[kind].build(problem, particles, layers, support_radius, conductivity)
