"""The semi-discrete system of a set of particles: their ghosts, the neighbour pairs, the
operator's weights folded over the ghosts into du/dt = A u + b (eqs. 15-18 with the wall
treatment of ``sph.discretise.ghosts``), and its heat-flow map (``assembly.boundary_flow``).

Particles at rest are assembled once (``sph.solver``); particles carried by a flow at every
stage (``sph.motion.lagrangian``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from sph.discretise.assembly import Forcing, LinearSystem, boundary_flow, fold_ghosts
from sph.discretise.ghosts import GHOSTS, Ghosts, make_ghosts
from sph.discretise.interfaces import box_fold, cell_material, pair_conductivity, pair_rule
from sph.discretise.kernels import KERNELS
from sph.discretise.neighbours import neighbour_lists
from sph.discretise.operators import OPERATORS, Pairs
from sph.discretise.particles import Particles, make_particles
from sph.problem.geometry import norm
from sph.problem.method_keys import Method
from sph.problem.spec import Problem, Regions


def method_particles(problem: Problem, method: Method) -> Particles:
    """The particles a run's method keys make (``nx``, ``jitter``, ``seed``,
    ``particles``, ``resolution``), clear of the walls by the wall treatment's clearance."""
    return make_particles(
        problem,
        method.nx,
        method.jitter,
        method.seed,
        method.particles,
        method.resolution,
        GHOSTS[method.ghosts].clearance,
    )


def assemble(
    problem: Problem, method: Method, particles: Particles
) -> tuple[Ghosts, LinearSystem, int]:
    """The ghosts of ``particles`` (at their current positions), the operator
    du/dt = A u + b over them with its heat-flow map, and the neighbour-pair count."""
    kernel = KERNELS[method.kernel]
    h = method.h_factor * particles.dx
    k, rho, C = problem.material(particles.x)
    ghosts, sources, row, col, h_all = neighbourhood(problem, method, particles, k)
    xij = particles.x[row] - sources[col]
    extend = lambda values: np.concatenate([values, values[ghosts.source]])  # ghosts inherit
    regions = problem.conductivity if isinstance(problem.conductivity, Regions) else None
    if regions is not None and not problem.steady:  # a cut cell holds its contents' mean
        rho, C = cell_material(problem, particles, rho, C, sources, row, col)
    pairs = Pairs(
        row=row,
        col=col,
        xij=xij,
        r=norm(xij),
        n_real=len(particles.x),
        volume=(
            extend(particles.volume)
            if ghosts.volume is None
            else np.concatenate([particles.volume, ghosts.volume])
        ),
        conductivity=extend(k),
        density=extend(rho),
        heat_capacity=extend(C),
        kernel=kernel,
        h=h,
        dim=problem.dim,
        pair_conductivity=pair_conductivity(
            regions,
            sources,
            row,
            col,
            extend(k),
            box_fold(problem) if regions is not None else None,
        )
        if method.pair_conductivity == "harmonic"
        else pair_rule(method.pair_conductivity, extend(k)[row], extend(k)[col])[0],
        tensor=problem.K,
        ghost_source=ghosts.source,
        h_particle=h_all,
        pair_kernel=method.pair_kernel,
    )
    operator = OPERATORS[method.operator]
    n = len(particles.x)
    pairwise = operator.pairwise
    if pairwise:
        w, diag = operator.weights(pairs)
        A, B = fold_ghosts(row, col, w, diag, n, ghosts)
    else:  # a map over the real particles (periodic sides: nothing to fold)
        matrix = operator.weights(pairs)
        assert not isinstance(matrix, tuple)  # not pairwise: a matrix, not pair weights
        A, B = matrix.tocsr(), sp.csr_matrix((n, len(ghosts)))
        A.sort_indices()
        row, col, w = row[:0], col[:0], np.zeros(0)
    capacity = rho * C * particles.volume
    source = lambda t: (
        problem.source_values(particles.x, t) / (rho * C)
    )  # du_i/dt gains s_i / (rho_i C_i)
    forcing = Forcing((B @ ghosts.G).tocsr(), ghosts.data.values, source)
    heating = lambda t: float(problem.source_values(particles.x, t) @ particles.volume)
    flow = boundary_flow(
        row,
        col,
        w,
        n,
        ghosts,
        capacity,
        [name for name, _s, _c in problem.parts()],
        heating,
        pairwise,
    )
    system = LinearSystem(
        A=A,
        b=B @ ghosts.offset + source(0.0),
        flow=flow,
        forcing=forcing if problem.unsteady_data else None,
    )
    return ghosts, system, len(row)


def neighbourhood(
    problem: Problem, method: Method, particles: Particles, k: np.ndarray
) -> tuple[Ghosts, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
    """The ghosts of ``particles`` (their rules built with the conductivity ``k`` of the
    real particles), the positions of real then ghost particles, the neighbour pairs
    (row i real, col j real or ghost) and, on graded particles, h of each (else None)."""
    kernel = KERNELS[method.kernel]
    h = method.h_factor * particles.dx
    h_all = None  # h per particle, real then ghost: graded particles only
    radius = kernel.support * h
    if particles.graded:  # the ghosts cover the largest support; each keeps its source's h
        h_real = particles.h(method.h_factor)
        assert isinstance(h_real, np.ndarray)
        ghosts = make_ghosts(
            problem, particles, method.ghosts, kernel.support * h_real.max(), None, k
        )
        h_ghost = (  # a graded shape's ghost is a cell of its own (ghosts.graded_shape_ghosts)
            h_real[ghosts.source] if ghosts.spacing is None else method.h_factor * ghosts.spacing
        )
        h_all = np.concatenate([h_real, h_ghost])
        sources = np.vstack([particles.x, ghosts.x])
        indptr, col = neighbour_lists(
            particles.x,
            sources,
            kernel.support * h_real,
            source_radius=kernel.support * h_all,
        )
    else:
        ghosts = make_ghosts(problem, particles, method.ghosts, radius, method.ghost_layers, k)
        sources = np.vstack([particles.x, ghosts.x])
        indptr, col = neighbour_lists(particles.x, sources, radius)
    row = np.repeat(np.arange(len(particles.x)), np.diff(indptr))
    return ghosts, sources, row, col, h_all


@dataclass(frozen=True)
class PairGeometry:
    """The fixed part of a pairwise operator on particles at rest: du_i/dt =
    (1 / (rho_i C_i)) sum_j k_ij g_ij (u_j - u_i), the pairs (row i real, col j real or
    ghost, ``n`` real particles), their geometric weights ``g`` (the operator's weights for
    k_ij = rho = C = 1), the ghosts and the positions of real then ghost particles."""

    ghosts: Ghosts
    x: np.ndarray
    row: np.ndarray
    col: np.ndarray
    g: np.ndarray
    n: int
    volume: np.ndarray  # V_i of the real particles


def pair_geometry(
    problem: Problem, method: Method, particles: Particles, conductivity: np.ndarray | None = None
) -> PairGeometry:
    """The geometric weights of the pairwise operator ``method.operator``: its weights with a
    unit material, which scale by k_ij / (rho_i C_i) (each pairwise operator is linear in
    k_ij and divides by rho_i C_i). The ghosts' rules take the particles' ``conductivity``
    (a material independent of T, whose flux and convective walls' rules divide by k), or
    k = 1 for a material of T, whose flux and convective walls the run solves per ghost
    (``sph.nonlinear.walls``)."""
    n = len(particles.x)
    k = np.ones(n) if conductivity is None else conductivity
    ghosts, sources, row, col, h_all = neighbourhood(problem, method, particles, k)
    xij = particles.x[row] - sources[col]
    ones = np.ones(len(sources))
    pairs = Pairs(
        row=row,
        col=col,
        xij=xij,
        r=norm(xij),
        n_real=n,
        volume=np.concatenate([particles.volume, particles.volume[ghosts.source]]),
        conductivity=ones,
        density=ones,
        heat_capacity=ones,
        kernel=KERNELS[method.kernel],
        h=method.h_factor * particles.dx,
        dim=problem.dim,
        pair_conductivity=np.ones(len(row)),
        ghost_source=ghosts.source,
        h_particle=h_all,
        pair_kernel=method.pair_kernel,
    )
    operator = OPERATORS[method.operator]
    assert operator.pairwise  # sph.method refuses the others for a material of T
    w, _diag = operator.weights(pairs)
    return PairGeometry(ghosts, sources, row, col, np.asarray(w), n, particles.volume)
