"""Finite elements with scikit-fem: Lagrange P1/Q1 or P2/Q2 on a uniform box mesh, BDF2.

Weak form (e.g. Thomee 2006, ch. 1): find u_h(t) in V_h with u_h = g on the dirichlet sides
such that for every v in V_h vanishing there

    (rho C du_h/dt, v) + (k grad u_h, grad v) = -<q, v>_neumann,

k, rho and C evaluated at the quadrature points, the flux q = -k du/dn as a facet form. With
the mass and stiffness matrices M and K and the flux load f, BDF2 at a constant step dt,

    (3 M + 2 dt K) u^{n+1} = M (4 u^n - u^{n-1}) + 2 dt f,

started by backward Euler extrapolated (Richardson; Lawson & Morris 1978),
u^1 = 2 E_{dt/2}^2 u^0 - E_dt u^0 with E_h u = (M + h K)^{-1} (M u + h f): second order and,
like BDF2 (Hairer & Wanner 1996, V.1), L-stable, so the jump of the paper's plate (u0 = 1,
walls 0) is damped, not ringing as under Crank-Nicolson. Dirichlet DOFs are condensed out and
each of the three matrices is LU-factorised once.
u^0 is the nodal interpolant of u0 with the wall values on the dirichlet DOFs (a DOF on two
dirichlet sides takes the later one in x-, x+, y-, ... order). Values at ``points`` by
``basis.probes``; a time between steps by cubic Lagrange interpolation of the four nearest
steps (error O(dt^4), below the scheme's O(dt^2)).

The step: ``dt="auto"`` is t_max / 1000, at most a twentieth of the first positive output
time, at least t_max / 20000.
"""

from __future__ import annotations

import math

import numpy as np
import skfem
from scipy.sparse.linalg import splu
from skfem.helpers import dot, grad

from sph.errors import SpecError
from sph.spec import AXES, Problem
from sph.validate import choice, integer, number

from .common import Solution

N = {1: 64, 2: 40, 3: 6}
CELLS = {1: ("line",), 2: ("quad", "tri"), 3: ("hex", "tet")}
MESHES = {"line": skfem.MeshLine, "quad": skfem.MeshQuad, "tri": skfem.MeshTri,
          "hex": skfem.MeshHex, "tet": skfem.MeshTet}
ELEMENTS = {
    ("line", 1): skfem.ElementLineP1, ("line", 2): skfem.ElementLineP2,
    ("quad", 1): skfem.ElementQuad1, ("quad", 2): skfem.ElementQuad2,
    ("tri", 1): skfem.ElementTriP1, ("tri", 2): skfem.ElementTriP2,
    ("hex", 1): skfem.ElementHex1, ("hex", 2): skfem.ElementHex2,
    ("tet", 1): skfem.ElementTetP1, ("tet", 2): skfem.ElementTetP2,
}


def defaults(problem: Problem) -> dict:
    return {"n": N[problem.dim], "order": 2, "cells": CELLS[problem.dim][0], "dt": "auto"}


def _mesh(problem: Problem, n: int, cells: str) -> skfem.Mesh:
    lengths = problem.lengths
    nodes = [np.linspace(lo, hi, max(1, round(n * (hi - lo) / lengths[0])) + 1)
             for lo, hi in problem.domain]
    return MESHES[cells].init_tensor(*nodes)


def _material(problem: Problem, x: np.ndarray) -> tuple[np.ndarray, ...]:
    """k, rho, C at the quadrature points x (dim, elements, points)."""
    return tuple(v.reshape(x.shape[1:]) for v in problem.material(x.reshape(len(x), -1).T))


def _side(mesh: skfem.Mesh, problem: Problem, side: str) -> np.ndarray:
    a = AXES.index(side[0])
    wall = problem.domain[a][0 if side[1] == "-" else 1]
    tol = 1e-9 * problem.lengths[a]
    return mesh.facets_satisfying(lambda x: np.abs(x[a] - wall) < tol)


class SideTerms:
    """What a boundary condition may add on one side (``Condition.fem_terms``): an
    essential value on the side's DOFs, the natural term -int q v ds of a flux q, or the
    Robin terms int h u v ds (stiffness) and int h T v ds (load)."""

    def __init__(self, mesh, basis, facets, wall: np.ndarray, fixed: np.ndarray):
        self.mesh, self.basis, self.facets = mesh, basis, facets
        self.wall, self.fixed = wall, fixed
        self.load = np.zeros(basis.N)
        self.stiffness = None

    def _facet_basis(self):
        return skfem.FacetBasis(self.mesh, self.basis.elem, facets=self.facets)

    def robin(self, h: float, T: float) -> None:
        facets = self._facet_basis()
        self.stiffness = skfem.BilinearForm(lambda u, v, w: h * u * v).assemble(facets)
        self.load += skfem.LinearForm(lambda v, w: h * T * v).assemble(facets)

    def fix(self, value: float) -> None:
        dofs = self.basis.get_dofs(self.facets).all()
        self.wall[dofs], self.fixed[dofs] = value, True

    def flux(self, q: float) -> None:
        self.load += skfem.LinearForm(lambda v, w: -q * v).assemble(self._facet_basis())


def _steps(times: np.ndarray, option) -> tuple[float, int]:
    t_max = float(times.max())
    if t_max == 0:
        return 0.0, 0
    if option == "auto":
        positive = times[times > 0]
        target = max(min(t_max / 1000, positive.min() / 20), t_max / 20000)
    else:
        target = number("dt", option, positive=True)
    count = max(1, math.ceil(t_max / target - 1e-9))
    return t_max / count, count


def _stencils(times: np.ndarray, dt: float, count: int) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per time, the steps and weights that give it: one step, or cubic Lagrange over four."""
    out = []
    for t in times:
        tau = t / dt if dt else 0.0
        if abs(tau - round(tau)) < 1e-9 or count < 3:
            out.append((np.array([min(round(tau), count)]), np.ones(1)))
            continue
        first = int(np.clip(math.floor(tau) - 1, 0, count - 3))
        nodes = np.arange(first, first + 4)
        weights = np.array([np.prod([(tau - m) / (j - m) for m in nodes if m != j]) for j in nodes])
        out.append((nodes, weights))
    return out


def solve(problem: Problem, points: np.ndarray, times: np.ndarray, options: dict) -> Solution:
    """u at ``points`` for each of ``times``; see the module docstring."""
    n = integer("n", options["n"], minimum=1)
    order = integer("order", options["order"])
    if order not in (1, 2):
        raise SpecError("order", f"must be 1 or 2, got {order}")
    cells = choice("cells", options["cells"], CELLS[problem.dim])
    mesh = _mesh(problem, n, cells)
    basis = skfem.Basis(mesh, ELEMENTS[cells, order]())

    @skfem.BilinearForm
    def mass(u, v, w):
        _, rho, capacity = _material(problem, w.x)
        return rho * capacity * u * v

    @skfem.BilinearForm
    def stiffness(u, v, w):
        k, _, _ = _material(problem, w.x)
        return k * dot(grad(u), grad(v))

    M, K = mass.assemble(basis), stiffness.assemble(basis)
    load = np.zeros(basis.N)
    if problem.source is not None:  # (s, v)
        load += skfem.LinearForm(lambda v, w: problem.source_values(
            w.x.reshape(len(w.x), -1).T).reshape(w.x.shape[1:]) * v).assemble(basis)
    wall = np.zeros(basis.N)
    fixed = np.zeros(basis.N, bool)
    for side, condition in problem.boundary.items():
        terms = SideTerms(mesh, basis, _side(mesh, problem, side), wall, fixed)
        condition.fem_terms(terms)
        load += terms.load
        if terms.stiffness is not None:
            K = K + terms.stiffness
    free = np.flatnonzero(~fixed)

    dt, count = _steps(times, options["dt"]) if not problem.steady else (0.0, 0)
    stencils = _stencils(times, dt, count)
    wanted = {int(j) for nodes, _ in stencils for j in nodes}
    probes = basis.probes(points.T)
    u0 = np.where(fixed, wall, problem.initial_values(basis.doflocs.T))
    values = {0: probes @ u0} if 0 in wanted else {}

    def stepper(matrix):
        """u^{n+1} from the right-hand side: dirichlet DOFs fixed, the rest by one LU."""
        lu = splu(matrix[free][:, free].tocsc())
        lifted = matrix[free][:, fixed] @ wall[fixed]

        def step(rhs):
            out = wall.copy()
            out[free] = lu.solve(rhs[free] - lifted)
            return out

        return step

    if problem.steady:  # K u = load with the wall values: one solve
        u = stepper(K)(load)
        meta = {"method": "fem", "element": type(basis.elem).__name__, "cells": cells,
                "mesh": [len(np.unique(mesh.p[a])) - 1 for a in range(problem.dim)],
                "dofs": int(basis.N), "scheme": "steady: K u = f, SuperLU"}
        return Solution(u=np.array([basis.probes(points.T) @ u]), times=times, points=points,
                        meta=meta)
    previous, u = None, u0
    if count:
        half, euler, bdf2 = (stepper(M + dt / 2 * K), stepper(M + dt * K),
                             stepper(3 * M + 2 * dt * K))
    for step in range(1, count + 1):
        if step == 1:
            twice = half(M @ half(M @ u + dt / 2 * load) + dt / 2 * load)
            previous, u = u, 2 * twice - euler(M @ u + dt * load)
        else:
            previous, u = u, bdf2(M @ (4 * u - previous) + 2 * dt * load)
        if step in wanted:
            values[step] = probes @ u
    result = np.array([sum(w * values[int(j)] for j, w in zip(nodes, weights))
                       for nodes, weights in stencils])
    if not np.all(np.isfinite(result)):
        raise RuntimeError("fem: non-finite values")
    meta = {
        "method": "fem", "element": type(basis.elem).__name__, "cells": cells,
        "mesh": [len(np.unique(mesh.p[a])) - 1 for a in range(problem.dim)],
        "dofs": int(basis.N), "scheme": "BDF2, started by extrapolated backward Euler",
        "dt": dt, "steps": count,
        "notes": "t = 0 is the nodal interpolant of u0 with the dirichlet values; times between "
                 "steps by cubic Lagrange interpolation",
    }
    return Solution(u=result, times=times, points=points, meta=meta)

