"""Finite elements with scikit-fem: Lagrange P1/Q1 or P2/Q2 on a uniform box mesh (or P1/P2
on a gmsh mesh of any other domain, below), BDF2.

Weak form (e.g. Thomee 2006, ch. 1): find u_h(t) in V_h with u_h = g(t) on the dirichlet
DOFs such that for every v in V_h vanishing there

    (rho C du_h/dt, v) + (k grad u_h, grad v) + <h u_h, v>_robin
        = (s(t), v) - <q(t), v>_neumann + <h T_inf(t), v>_robin,

k, rho and C evaluated at the quadrature points, the flux q = -k du/dn and the Robin terms
as facet forms. The data are expressions of the point and of t: g is taken at the DOF
locations (its nodal interpolant), q, T_inf and the source s at the quadrature points of
the facets and cells. A side of patches hands each patch the facets whose midpoint its
``where`` holds at (the first patch that holds wins; a facet none holds at is refused, as
``Patches.select`` refuses a wall point). With the mass and stiffness
matrices M and K (the Robin matrix included) and the load f(t), BDF2 at a constant step dt,

    (3 M + 2 dt K) u^{n+1} = M (4 u^n - u^{n-1}) + 2 dt f(t_{n+1}),  u^{n+1} = g(t_{n+1}) on
                                                                      the dirichlet DOFs,

started by backward Euler extrapolated (Richardson; Lawson & Morris 1978),
u^1 = 2 E_{dt/2, dt/2} E_{0, dt/2} u^0 - E_{0, dt} u^0 with the backward Euler step
E_{t, h} u = (M + h K)^{-1} (M u + h f(t + h)), wall values g(t + h): second order and,
like BDF2 (Hairer & Wanner 1996, V.1), L-stable, so the jump of the paper's plate (u0 = 1,
walls 0) is damped, not ringing as under Crank-Nicolson. Dirichlet DOFs are condensed out
(the lift -A_free,fixed g(t_{n+1}) at each step) and each of the three matrices is
LU-factorised once; a large symmetric steady system is solved by multigrid-preconditioned
conjugate gradients instead (``_steady``). k, rho and C are evaluated once at the quadrature
points. Data that do not depend on t are assembled once; a datum that does is
evaluated again at each stage time at the same quadrature points and summed by the
quadrature matrix P of the basis, (f, v)_i = sum_p P_ip f(x_p).
u^0 is the nodal interpolant of u0 with the wall values g(0) on the dirichlet DOFs (a DOF
on two dirichlet sides or patches takes the later one in x-, x+, y-, ... order). Values at
``points`` by ``basis.probes``; a time between steps by cubic Lagrange interpolation of
the four nearest steps (error O(dt^4), below the scheme's O(dt^2)).

A moving material (``velocity``, a flow steady in time, divergence-free and tangential to
every wall, ``sph.problem.flows``) adds the Galerkin convection term (rho C v . grad u_h, v)
to the left-hand side, v and rho C at the quadrature points: K above becomes K + C, no
longer symmetric, assembled once, and the time stepping is the same (BDF2 is A-stable,
so the imaginary eigenvalues of convection need no step limit; its O(dt^2) error is a
lag of the phase). No boundary term arises (v . n = 0 on the walls), and for div v = 0
the form is skew, (v . grad u, u) = 0, so convection neither makes nor destroys heat or
the L2 norm. No stabilisation is added (no SUPG): Galerkin is of the element's order
(2 for P1, 3 for P2) where the solution is resolved, but once the mesh Peclet number
Pe_h = max|v| h / (2 lambda) exceeds 1 a layer thinner than an element rings (undershoots
below the data's minimum, wiggles that travel upstream), and nothing damps them; a
steeper problem needs a finer mesh. ``meta["mesh_peclet"]`` records Pe_h. Periodic sides
are not posed, and a flow that depends on t is refused (the matrix is assembled once):
those go to method 'fd' or, on a periodic box, 'spectral'.

The step: ``dt="auto"`` is t_max / 1000, at most a twentieth of the first positive output
time, at least t_max / 20000.

A graded mesh (``resolution``, the mapping of the SPH method key of that name:
``sph.problem.resolution``, docs/graded-resolution.md): the size field

    s(d) = min(h, f + alpha max(d - band, 0)),   f = finest h,   alpha = (g - 1) / (g + 1),

h = L_0 / n the uniform mesh's element size and g the ``grading``. On a box d is the
distance along each axis to that axis's feature coordinates, and the nodes of an axis with
a feature are the SPH graded lattice's cell edges at dx = h (``axis_edges``: they
equidistribute 1 / s; Thompson, Warsi & Mastin 1985, ch. 8), the other axes uniform: a
graded SPH run at nx and a graded FEM run at n = nx share one size field. A shape's gmsh
mesh takes s of the Euclidean distance to the nearest point and bounding-box side plane
as its background size (``reference.meshing``).

A domain other than a box (``problem.shape``, 2D and 3D) is meshed by gmsh
(``reference.meshing``) into triangles or tetrahedra of size h = (the bounding box's width
along axis 0) / n; for order 2 the mesh is of second order (MeshTri2 / MeshTet2: the edge
nodes of the boundary on the curved walls, isoparametric P2, walls to O(h^3)), for order 1
straight-sided (walls to O(h^2)). The weak form, the data and the time stepping are the
ones above. Each boundary facet goes to the wall part nearest its midpoint
(``Shape.project``, whose part index is into ``problem.sides``) and carries that nearest wall
point, where a patch's ``where`` is tested; a DOF on two parts takes the later one in
``problem.sides`` order. Materials are evaluated at the quadrature points, so an interface
that does not follow mesh lines cuts elements and converges at a reduced order (about 1 in
the max norm). Values at points by the element whose reference coordinates (Newton's method
on a curved element) lie least outside the reference simplex, among the nearest centroids:
a point of the shape just outside the curved mesh (by O(h^3)) is evaluated by continuing
that element's polynomial. ``meta["heat"]`` is int rho C u_h dx at each time (1^T M u).

A material of T (``Problem.nonlinear``) or a radiation wall, -k du/dn = e sigma (u^4 -
T_inf^4), is solved on the same mesh, basis, side facets and probes by Newton's method
(``reference.fem_nonlinear``: the steady state, or BDF2 in the enthalpy with the same
extrapolated start); every other problem takes the linear path above, unchanged.
``meta["heat_gained"]`` is then (1, E(u_h) - E(u_h^0)), E the enthalpy.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sparse
import skfem
from scipy.sparse.linalg import splu
from skfem.helpers import dot, grad

from reference.common import PATCHES, Refusal, Solution, finite_solution, pose
from sph.problem.errors import SpecError
from sph.problem.resolution import (
    Resolution,
    axis_edges,
    axis_uniform,
    check_resolution,
    parse_resolution,
)
from sph.problem.spec import AXES, Problem
from sph.problem.validate import choice, integer, number

N = {1: 64, 2: 40, 3: 6}
MOVING = True  # poses a problem with a steady velocity (reference.field)
CELLS = {1: ("line",), 2: ("quad", "tri"), 3: ("hex", "tet")}
# Steady systems of at least AMG_MIN_DOFS free DOFs take multigrid-preconditioned CG
# (``_steady``); below it SuperLU is as fast and needs no stopping rule.
AMG_MIN_DOFS = 20000
STEADY_TOL = 1e-12
STEADY_MAXITER = 500
SIMPLICES = {2: "tri", 3: "tet"}  # the cells of a mesh of a domain other than a box
MESHES = {
    "line": skfem.MeshLine,
    "quad": skfem.MeshQuad,
    "tri": skfem.MeshTri,
    "hex": skfem.MeshHex,
    "tet": skfem.MeshTet,
}
ELEMENTS = {
    ("line", 1): skfem.ElementLineP1,
    ("line", 2): skfem.ElementLineP2,
    ("quad", 1): skfem.ElementQuad1,
    ("quad", 2): skfem.ElementQuad2,
    ("tri", 1): skfem.ElementTriP1,
    ("tri", 2): skfem.ElementTriP2,
    ("hex", 1): skfem.ElementHex1,
    ("hex", 2): skfem.ElementHex2,
    ("tet", 1): skfem.ElementTetP1,
    ("tet", 2): skfem.ElementTetP2,
}


def defaults(problem: Problem) -> dict:
    cells = CELLS[problem.dim][0] if problem.shape is None else SIMPLICES.get(problem.dim)
    return {"n": N[problem.dim], "order": 2, "cells": cells, "dt": "auto", "resolution": None}


def graded(problem: Problem, value) -> Resolution | None:
    """The ``resolution`` option parsed (``parse_resolution``: a SpecError names the entry,
    ``resolution.finest``) and checked against the (bounding) box: sides of its dimension,
    points inside it; None for none, or for a field that is h everywhere (``finest: 1``)."""
    if value is None:
        return None
    resolution = parse_resolution("resolution", value)
    check_resolution(resolution, problem.dim, problem.domain, {})
    return None if resolution.uniform else resolution


def box_nodes(problem: Problem, n: int, resolution: Resolution | None) -> list[np.ndarray]:
    """The nodes of each axis of a box's tensor mesh: round(n L_a / L_0) elements of the
    axis, uniform; an axis with a feature of ``resolution`` the SPH graded lattice's cell
    edges at dx = L_0 / n (module docstring)."""
    lengths = problem.lengths
    out = []
    for axis, (lo, hi) in enumerate(problem.domain):
        count = max(1, round(n * (hi - lo) / lengths[0]))
        if resolution is None or axis_uniform(resolution, axis, lo, hi):
            out.append(np.linspace(lo, hi, count + 1))
        else:
            out.append(axis_edges(lo, hi, float(lengths[0] / n), count, resolution, axis))
    return out


def _mesh(
    problem: Problem, n: int, cells: str, order: int, resolution: Resolution | None
) -> skfem.Mesh:
    if problem.shape is not None:  # gmsh, curved walls to second order (reference.meshing)
        from reference.meshing import mesh_shape

        h = float(problem.lengths[0] / n)
        return mesh_shape(problem.shape, h, order, resolution, problem.domain)
    return MESHES[cells].init_tensor(*box_nodes(problem, n, resolution))


def _material(problem: Problem, x: np.ndarray) -> tuple[np.ndarray, ...]:
    """k, rho, C at the quadrature points x (dim, elements, points)."""
    return tuple(v.reshape(x.shape[1:]) for v in problem.material(x.reshape(len(x), -1).T))


def _steady(
    K, load: np.ndarray, wall: np.ndarray, free: np.ndarray, fixed: np.ndarray
) -> tuple[np.ndarray, str]:
    """u with K_ff u_f = load_f - K_fd g on the free DOFs, u = g on the dirichlet ones.

    K_ff symmetric (a symmetric conductivity, Robin terms): conjugate gradients
    preconditioned with smoothed-aggregation multigrid (pyamg), to |r|_2 <= STEADY_TOL
    |rhs|_2, checked on the true residual; SuperLU otherwise, and for any K_ff whose
    iteration stops short of that (at 4e5 DOFs, P2 in 3D, SuperLU's fill took 117 s
    against seconds for the multigrid iteration)."""
    rows = K.tocsr()[free]
    inner = rows[:, free]
    rhs = load[free] - rows[:, fixed] @ wall[fixed]
    u = wall.copy()
    if len(free) >= AMG_MIN_DOFS and _is_symmetric(inner):
        import pyamg

        # the prolongation smoother weighted row by row (Gershgorin), not by a spectral
        # radius estimate from a random start: the same solution bit for bit on every run
        solver = pyamg.smoothed_aggregation_solver(
            inner,
            symmetry="symmetric",
            smooth=("jacobi", {"omega": 4.0 / 3.0, "weighting": "local"}),
        )
        x = solver.solve(rhs, tol=STEADY_TOL, accel="cg", maxiter=STEADY_MAXITER)
        scale = np.linalg.norm(rhs)
        if np.linalg.norm(rhs - inner @ x) <= STEADY_TOL * scale or scale == 0.0:
            u[free] = x
            return u, f"CG with smoothed-aggregation AMG (pyamg), |r| <= {STEADY_TOL:g} |f|"
    u[free] = splu(inner.tocsc()).solve(rhs)
    return u, "SuperLU"


def _is_symmetric(matrix) -> bool:
    """|A - A^T| <= 1e-12 max|A|, entry-wise (the references do not import the solver's
    ``sph.integrate.stability.symmetric``: they stay independent of its numerics)."""
    difference = abs(matrix - matrix.T)
    return difference.nnz == 0 or difference.max() <= 1e-12 * abs(matrix).max()


def _side(mesh: skfem.Mesh, problem: Problem, side: str) -> np.ndarray:
    a = AXES.index(side[0])
    wall = problem.domain[a][0 if side[1] == "-" else 1]
    tol = 1e-9 * problem.lengths[a]
    return mesh.facets_satisfying(lambda x: np.abs(x[a] - wall) < tol)


def _shape_sides(mesh: skfem.Mesh, problem: Problem, h: float) -> dict:
    """side -> (facets, wall points) of a shape's mesh: each boundary facet goes to the part
    of the wall nearest its midpoint (``Shape.project``: the part index into
    ``problem.sides``), and carries that nearest wall point."""
    facets = mesh.boundary_facets()
    middle = mesh.p[:, mesh.facets[:, facets]].mean(axis=1).T
    problem.shape.prepare(min(h / 4, problem.shape.scale / 400))
    wall, _normal, part = problem.shape.project(middle)
    return {side: (facets[part == i], wall[part == i]) for i, side in enumerate(problem.sides)}


def _shape_probes(basis, points: np.ndarray) -> sparse.coo_matrix:
    """The matrix of the values of ``basis``'s functions at ``points`` on a shape's mesh.

    The element of a point: among the elements of the nearest centroids (k-d tree), the
    two whose straight (vertex) simplices it lies least outside of, in barycentric terms;
    on a curved mesh then the one of those two whose own reference coordinates X (the
    inverse of its map by Newton's method, unclipped, from the barycentric ones) lie least
    outside the reference simplex. A point of the shape just outside the curved mesh (a wall
    point where the quadratic wall lies inside the true one, O(h^3) off) is so evaluated by
    its element's polynomial continued beyond it (skfem's ``probes`` refuses such points)."""
    from scipy.spatial import cKDTree

    mesh, mapping, dim = basis.mesh, basis.mapping, basis.mesh.dim()
    count = min(8 if dim == 2 else 16, mesh.t.shape[1])
    _d, candidates = cKDTree(mesh.p[:, mesh.t].mean(axis=1).T).query(points, count)
    candidates = candidates.reshape(len(points), count)
    straight = skfem.MappingAffine(mesh)
    x = points.T[:, :, None]

    def outside(X):
        """How far reference coordinates X (dim, n) lie outside the reference simplex."""
        out = np.max(np.vstack([-X, X.sum(axis=0, keepdims=True) - 1]), axis=0)
        return np.where(np.isfinite(out), out, np.inf)

    barycentric = np.array(
        [outside(straight.invF(x, tind=candidates[:, j])[:, :, 0]) for j in range(count)]
    ).T  # (n, count)
    rows = np.arange(len(points))
    nearest = candidates[rows[:, None], np.argsort(barycentric, axis=1)[:, :2]]
    if isinstance(mapping, skfem.MappingAffine):
        cells = nearest[:, 0]
        X = mapping.invF(x, tind=cells)
        best = outside(X[:, :, 0])
    else:
        best, cells, X = np.full(len(points), np.inf), nearest[:, 0].copy(), None
        for j in range(nearest.shape[1]):
            tried = nearest[:, j]
            Y = straight.invF(x, tind=tried)
            with np.errstate(all="ignore"):
                for _ in range(20):
                    step = np.einsum(
                        "ijkl,jkl->ikl", mapping.invDF(Y, tried), x - mapping.F(Y, tried)
                    )
                    Y = Y + step
                    if np.nanmax(np.abs(step)) < 1e-13:
                        break
            away = outside(Y[:, :, 0])
            better = away < best
            best[better], cells[better] = away[better], tried[better]
            X = Y if X is None else np.where(better[None, :, None], Y, X)
    if best.max() > 0.25:
        raise RuntimeError(
            f"fem: the point {points[np.argmax(best)].tolist()} is in no element of the mesh"
        )
    phis = np.array(
        [basis.elem.gbasis(mapping, X, k, tind=cells)[0] for k in range(basis.Nbfun)]
    ).reshape(basis.Nbfun, len(points))
    columns = basis.element_dofs[:, cells].ravel()
    return sparse.coo_matrix(
        (phis.ravel(), (np.tile(rows, basis.Nbfun), columns)), shape=(len(points), basis.N)
    )


def _values(field) -> np.ndarray:
    """The values of a scikit-fem DiscreteField (an array itself in recent versions,
    ``.value`` in older ones)."""
    return np.array(field) if isinstance(field, np.ndarray) else field.value


def _quadrature(basis) -> tuple[sparse.csr_matrix, np.ndarray]:
    """(P, x): the load vector (f, v)_i of values f at the quadrature points x (n, dim) of
    ``basis`` (a cell or a facet basis) is P @ f, so a datum that depends on t is evaluated
    there at each step without assembling again."""
    coordinates = _values(basis.global_coordinates())  # (dim, elements, points)
    elements, points = coordinates.shape[1:]
    columns = np.arange(elements * points).reshape(elements, points)
    rows, values = [], []
    for i, dofs in enumerate(basis.element_dofs):
        rows.append(np.broadcast_to(dofs[:, None], (elements, points)).ravel())
        values.append((_values(basis.basis[i][0]) * basis.dx).ravel())
    matrix = sparse.coo_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.tile(columns.ravel(), len(rows)))),
        shape=(basis.N, elements * points),
    ).tocsr()
    return matrix, coordinates.reshape(len(coordinates), -1).T


class Data:
    """The data of the weak form as functions of t: the load f(t) (source, fluxes, Robin
    loads) and the wall values g(t) on the dirichlet DOFs. What depends on no t is summed
    (or set) once; a datum that depends on t is kept with its points and evaluated again at
    each time asked for."""

    def __init__(self, size: int):
        self.load = np.zeros(size)  # the part that does not depend on t
        self.timed = []  # (P, points, f): f(points, t) at the quadrature points, load P @ f
        self.wall = np.zeros(size)
        self.fixed = np.zeros(size, bool)
        self.fixes = []  # (dofs, points, g) in side order: a later side wins on a shared DOF
        self.stiffness = []  # Robin matrices, added to K in side order
        self.radiating = []  # radiating parts (reference.fem_nonlinear.Radiating)

    def add(self, basis, function, uses_time: bool) -> None:
        """The load (f, v) of ``function(points, t)`` on the quadrature points of ``basis``."""
        matrix, points = _quadrature(basis)
        if uses_time:
            self.timed.append((matrix, points, function))
        else:
            self.load += matrix @ function(points, 0.0)

    def fix(self, dofs: np.ndarray, points: np.ndarray, g) -> None:
        self.fixes.append((dofs, points, g))
        self.wall[dofs], self.fixed[dofs] = g(points, 0.0), True

    def load_at(self, t: float) -> np.ndarray:
        if not self.timed:
            return self.load
        return self.load + sum(
            matrix @ function(points, t) for matrix, points, function in self.timed
        )

    def wall_at(self, t: float) -> np.ndarray:
        if not any(g.uses_time for _, _, g in self.fixes):
            return self.wall
        wall = self.wall.copy()
        for dofs, points, g in self.fixes:  # all again, in order, so the later side wins
            wall[dofs] = g(points, t)
        return wall


class SideTerms:
    """What a boundary condition may add on (a part of) one side (its adapter in
    ``FEM_TERMS``): an essential value g(x, t) on its DOFs, the natural term -int q(x, t) v ds
    of a flux q, or the Robin terms int h u v ds (stiffness) and int h T(x, t) v ds (load).
    ``part`` is the part of a patch."""

    def __init__(self, data: Data, mesh, basis, facets: np.ndarray, wall=None):
        self.data, self.mesh, self.basis, self.facets = data, mesh, basis, facets
        self.wall = wall  # the facets' points on the wall (n, dim), or None: their midpoints
        self.claimed = np.zeros(len(facets), bool)
        self.parted = False  # whether patches took parts of it

    def _facet_basis(self):
        return skfem.FacetBasis(self.mesh, self.basis.elem, facets=self.facets)

    def part(self, where) -> "SideTerms":
        """The facets not yet claimed by an earlier patch where ``where`` holds at the facet
        midpoint (``where`` None: all that remain); they are claimed by this part."""
        midpoints = self.midpoints()
        hit = ~self.claimed
        if where is not None:
            hit &= where(midpoints) != 0
        self.claimed |= hit
        self.parted = True
        return SideTerms(
            self.data,
            self.mesh,
            self.basis,
            self.facets[hit],
            None if self.wall is None else self.wall[hit],
        )

    def midpoints(self) -> np.ndarray:
        """The facets' midpoints (n, dim): the mean of their vertices, or on a curved wall
        that mean's nearest wall point (``Shape.project``)."""
        if self.wall is not None:
            return self.wall
        return self.mesh.p[:, self.mesh.facets[:, self.facets]].mean(axis=1).T

    def robin(self, h: float, T) -> None:
        if not len(self.facets):
            return
        facets = self._facet_basis()
        self.data.stiffness.append(skfem.BilinearForm(lambda u, v, w: h * u * v).assemble(facets))
        if T.constant is not None:
            value = T.constant
            self.data.load += skfem.LinearForm(lambda v, w: h * value * v).assemble(facets)
        else:
            self.data.add(facets, lambda x, t: h * T(x, t), T.uses_time)

    def radiation(self, condition, side: str) -> None:
        """The flux e sigma (u^4 - T_inf^4) out of these facets (``reference.fem_nonlinear``)."""
        if not len(self.facets):
            return
        from reference.fem_nonlinear import Radiating

        part = Radiating(self._facet_basis(), condition.emissivity, condition, f"boundary.{side}")
        self.data.radiating.append(part)

    def fix(self, g) -> None:
        if not len(self.facets):
            return
        dofs = self.basis.get_dofs(self.facets).all()
        self.data.fix(dofs, self.basis.doflocs[:, dofs].T, g)

    def flux(self, q) -> None:
        if not len(self.facets):
            return
        if q.constant is not None:
            value = q.constant
            facets = self._facet_basis()
            self.data.load += skfem.LinearForm(lambda v, w: -value * v).assemble(facets)
        else:
            self.data.add(self._facet_basis(), lambda x, t: -q(x, t), q.uses_time)


def _fix(condition, side: str, terms: SideTerms) -> None:
    """u = g: the essential condition, g at the side's DOFs."""
    terms.fix(condition.datum)


def _flux(condition, side: str, terms: SideTerms) -> None:
    """-k du/dn = q: the natural term -int q v ds (none for an insulated side)."""
    if condition.datum.constant != 0:
        terms.flux(condition.datum)


def _robin(condition, side: str, terms: SideTerms) -> None:
    """-k du/dn = h (u - T_inf): int h u v ds on the left, int h T_inf v ds on the right."""
    terms.robin(condition.h, condition.datum)


def _radiation(condition, side: str, terms: SideTerms) -> None:
    """-k du/dn = e sigma (u^4 - T_inf^4): the nonlinear term <e sigma (u^4 - T_inf^4), v>."""
    terms.radiation(condition, side)


def _patches(condition, side: str, terms: SideTerms) -> None:
    """Each patch's terms on the facets its ``where`` claims (the first that holds wins)."""
    for patch in condition.parts:
        pose(FEM_TERMS, "method 'fem'", patch, side, terms.part(patch.where))


# condition type -> the scikit-fem terms it adds on a side, adapter(condition, side, terms)
FEM_TERMS = {
    "dirichlet": _fix,
    "neumann": _flux,
    "robin": _robin,
    "radiation": _radiation,
    "periodic": Refusal(
        "has no periodic sides (its box meshes are not joined across them); use method 'fd'"
    ),
    PATCHES: _patches,
}


def _convection(problem: Problem, basis, heat_capacity: np.ndarray):
    """The matrix of (rho C v . grad u, phi) for the steady flow ``velocity``, v and rho C at
    the quadrature points (module docstring, "A moving material"), and max |v| there."""
    flow = problem.velocity
    if flow.uses_time:
        raise SpecError(
            "velocity",
            "method 'fem' assembles its convection matrix once, for a flow steady in time; "
            "for a flow that changes use method 'fd' (on a box)",
        )
    x = _values(basis.global_coordinates())
    v = flow(x.reshape(len(x), -1).T, 0.0).T.reshape(x.shape)

    @skfem.BilinearForm
    def convection(u, phi, w):
        return w.capacity * dot(w.v, grad(u)) * phi

    return convection.assemble(basis, v=v, capacity=heat_capacity), float(np.abs(v).max())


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


def unknowns(problem: Problem, options: dict) -> int:
    """The degrees of freedom :func:`discretise` solves for at ``options`` (defaults filled
    in): its mesh and element's DOFs, counted without a solve."""
    from skfem.assembly import Dofs

    n, order = integer("n", options["n"], minimum=1), integer("order", options["order"])
    cells, resolution = options["cells"], graded(problem, options["resolution"])
    return int(Dofs(_mesh(problem, n, cells, order, resolution), ELEMENTS[cells, order]()).N)


def discretise(problem: Problem, times: np.ndarray, options: dict):
    """The finite-element states at ``times`` (the module docstring), solved once: returns the
    function of (checked) points that probes them into a Solution."""
    n = integer("n", options["n"], minimum=1)
    order = integer("order", options["order"])
    if order not in (1, 2):
        raise SpecError("order", f"must be 1 or 2, got {order}")
    shape = problem.shape
    if shape is not None and problem.dim not in SIMPLICES:
        raise SpecError(
            "domain",
            "method 'fem' meshes domains other than a box in 2D and 3D; "
            "write a 1D domain as a box [[lo, hi]]",
        )
    cells = choice("cells", options["cells"], CELLS[problem.dim])
    if shape is not None and cells != SIMPLICES[problem.dim]:
        raise SpecError(
            "cells",
            f"a domain other than a box is meshed by gmsh into "
            f"{SIMPLICES[problem.dim]} cells, not {cells}",
        )
    mesh = _mesh(problem, n, cells, order, graded(problem, options["resolution"]))
    basis = skfem.Basis(mesh, ELEMENTS[cells, order]())
    h = float(problem.lengths[0] / n)

    @skfem.BilinearForm
    def mass(u, v, w):
        return w.rho * w.capacity * u * v

    @skfem.BilinearForm
    def stiffness(u, v, w):
        if problem.K is not None:  # (K grad u) . grad v for a conductivity tensor
            K = problem.K
            return sum(
                K[a, b] * grad(u)[b] * grad(v)[a]
                for a in range(problem.dim)
                for b in range(problem.dim)
            )
        return w.k * dot(grad(u), grad(v))

    data = Data(basis.N)
    source = problem.source
    if source is not None and not source.uses_time:  # (s, v), assembled once
        data.load += skfem.LinearForm(
            lambda v, w: (
                problem.source_values(w.x.reshape(len(w.x), -1).T).reshape(w.x.shape[1:]) * v
            )
        ).assemble(basis)
    elif source is not None:  # (s(t), v) at the quadrature points, at each time
        data.add(basis, problem.source_values, True)
    walls = _shape_sides(mesh, problem, h) if shape is not None else {}
    for side, condition in problem.boundary.items():
        if shape is None:
            terms = SideTerms(data, mesh, basis, _side(mesh, problem, side))
        else:
            terms = SideTerms(data, mesh, basis, *walls[side])
        pose(FEM_TERMS, "method 'fem'", condition, side, terms)
        if terms.parted and not terms.claimed.all():  # no patch holds at some midpoint
            condition.select(terms.midpoints()[~terms.claimed])  # its SpecError, as in fd
            raise RuntimeError(f"fem: facets of side {side} belong to no patch")
    fixed = data.fixed
    free = np.flatnonzero(~fixed)
    nonlinear = problem.nonlinear or problem.radiates
    dt, count = _steps(times, options["dt"]) if not problem.steady else (0.0, 0)
    stencils = _stencils(times, dt, count)
    wanted = {int(j) for nodes, _ in stencils for j in nodes}
    u0 = np.where(fixed, data.wall_at(0.0), problem.initial_values(basis.doflocs.T))

    def probes(points: np.ndarray):
        """The matrix of the basis functions' values at ``points``."""
        return basis.probes(points.T) if shape is None else _shape_probes(basis, points).tocsr()

    if shape is None:
        described = {"mesh": [len(np.unique(mesh.p[a])) - 1 for a in range(problem.dim)]}
    else:
        import gmsh

        described = {
            "mesh": {
                "mesher": f"gmsh {gmsh.__version__} (OpenCASCADE)",
                "h": h,
                "elements": int(mesh.t.shape[1]),
                "vertices": int(mesh.p.shape[1]),
                "geometry_order": order,
            },
            "wall_facets": {side: int(len(f)) for side, (f, _w) in walls.items()},
        }
    common = {
        "method": "fem",
        "element": type(basis.elem).__name__,
        "cells": cells,
        **described,
        "dofs": int(basis.N),
    }
    if nonlinear:  # k, rho C of T or a radiating wall: Newton's method (reference.fem_nonlinear)
        from reference import fem_nonlinear

        forms = fem_nonlinear.Forms(problem, basis, data)
        if problem.steady:
            u, solved = fem_nonlinear.steady(forms, data, u0, free)
            meta = {**common, **solved}
            return lambda points: Solution(
                u=np.array([probes(points) @ u]), times=times, points=points, meta=dict(meta)
            )
        states, heats, solved = fem_nonlinear.transient(forms, data, u0, free, dt, count, wanted)
        heat_key = "heat_gained"
    else:
        # k, rho, C at the quadrature points, evaluated once (the forms run per pair of basis
        # functions: 100 pairs for P2 tetrahedra)
        k, rho, capacity = _material(problem, basis.global_coordinates().value)
        M = mass.assemble(basis, rho=rho, capacity=capacity)
        K = stiffness.assemble(basis, k=k)
        for matrix in data.stiffness:
            K = K + matrix
        peclet = None
        if problem.velocity is not None:  # (rho C v . grad u, phi): the Galerkin convection term
            convection, speed = _convection(problem, basis, rho * capacity)
            K = K + convection
            peclet = speed * h / (2 * float(np.min(k / (rho * capacity))))
        content = M @ np.ones(basis.N)  # the heat int rho C u_h dx is content @ u (M symmetric)
        if problem.steady:  # K u = load with the wall values: one solve
            u, scheme = _steady(K, data.load_at(0.0), data.wall_at(0.0), free, fixed)
            meta = {**common, "scheme": f"steady: K u = f, {scheme}", "heat": [float(content @ u)]}
            return lambda points: Solution(
                u=np.array([probes(points) @ u]), times=times, points=points, meta=dict(meta)
            )
        states, heats = _linear_steps(M, K, data, u0, free, fixed, dt, count, wanted, content)
        solved = {"scheme": "BDF2, started by extrapolated backward Euler"}
        if peclet is not None:  # above 1 Galerkin may ring at layers (module docstring)
            solved["mesh_peclet"] = peclet
        heat_key = "heat"
    meta = {
        **common,
        "scheme": solved.pop("scheme"),
        "dt": dt,
        "steps": count,
        heat_key: [
            float(sum(w * heats[int(j)] for j, w in zip(nodes, weights)))
            for nodes, weights in stencils
        ],
        "notes": "t = 0 is the nodal interpolant of u0 with the dirichlet values; times between "
        "steps by cubic Lagrange interpolation",
        **solved,
    }

    def at(points: np.ndarray) -> Solution:
        at_points = probes(points)
        values = {j: at_points @ u for j, u in states.items()}
        result = np.array(
            [sum(w * values[int(j)] for j, w in zip(nodes, weights)) for nodes, weights in stencils]
        )
        return finite_solution("fem", result, times, points, meta)

    return at


def _linear_steps(M, K, data: Data, u0, free, fixed, dt: float, count: int, wanted, content):
    """The states and heats 1^T M u at the ``wanted`` steps of the linear BDF2 (module
    docstring), each of its three matrices LU-factorised once."""

    def stepper(matrix):
        """u^{n+1} from the right-hand side and the wall values at t_{n+1}: dirichlet DOFs
        fixed, the rest by one LU."""
        lu = splu(matrix[free][:, free].tocsc())
        coupling = matrix[free][:, fixed]

        def step(rhs, wall):
            out = wall.copy()
            out[free] = lu.solve(rhs[free] - coupling @ wall[fixed])
            return out

        return step

    states = {0: u0} if 0 in wanted else {}  # the DOFs at the steps the stencils take
    heats = {0: content @ u0} if 0 in wanted else {}
    previous, u = None, u0
    if count:
        half, euler, bdf2 = (
            stepper(M + dt / 2 * K),
            stepper(M + dt * K),
            stepper(3 * M + 2 * dt * K),
        )
    load, wall = data.load_at, data.wall_at
    for step in range(1, count + 1):
        if step == 1:  # backward Euler at dt/2 twice and at dt once, data at the stage ends
            f_half, f_one, g_half, g_one = load(dt / 2), load(dt), wall(dt / 2), wall(dt)
            twice = half(M @ half(M @ u + dt / 2 * f_half, g_half) + dt / 2 * f_one, g_one)
            previous, u = u, 2 * twice - euler(M @ u + dt * f_one, g_one)
        else:
            t = step * dt
            previous, u = u, bdf2(M @ (4 * u - previous) + 2 * dt * load(t), wall(t))
        if step in wanted:
            states[step], heats[step] = u, content @ u
    return states, heats
