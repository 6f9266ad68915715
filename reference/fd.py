"""Finite differences with py-pde: cell-centred grid, ghost-cell boundaries, BDF in time.

Space: ``pde.CartesianGrid`` with ``nx`` cells along axis 0 and the same spacing (as near as
the lengths allow) on the other axes; unknowns at the cell centres. Boundary conditions in
py-pde's syntax, ``{"value": g}`` (ghost u_g = 2 g - u_0, so the wall value is the mean of the
two) and ``{"derivative": -q / k}`` (outward normal derivative, u_g = u_0 + dx d). A homogeneous
material is ``pde.DiffusionPDE``, lam times the (2 dim + 1)-point Laplacian. A varying one is
the flux (finite-volume) form of rho C u_t = div(k grad u),

    rho_i C_i du_i/dt = sum_a [k_{i+1/2} (u_{i+1} - u_i) - k_{i-1/2} (u_i - u_{i-1})] / dx_a^2,

with harmonic means k_{i+1/2} = 2 k_i k_{i+1} / (k_i + k_{i+1}) at the faces (Patankar 1980,
section 4.2-3), exact for a jump of k on a face, and k_i of the cell at the wall faces.

Time: the method of lines on py-pde's right-hand side (``make_pde_rhs``) with scipy's
variable-order BDF, ``solve_ivp(method="BDF")`` (Shampine & Reichelt 1997), at tolerances
``rtol``, ``atol``: the call ``pde.ScipySolver`` makes, here once over all output times
(``t_eval``) so that BDF does not restart at each. The operator is affine, so its exact
Jacobian is probed once with 2 dim + 2 evaluations (a distance-2 colouring of the star stencil,
Curtis, Powell & Reid 1974) and handed to BDF, whose orders 1-5 are stable on the negative real axis where the spectrum
lies: no step-size limit, nothing that can blow up.

Points: multilinear interpolation (``scipy.interpolate.RegularGridInterpolator``) between the
cell centres and the ghost cells, edges and corners filled by reflecting the face ghosts again,
so a wall value is met on the whole wall.
"""

from __future__ import annotations

import numpy as np
import pde
import scipy.sparse as sparse
from scipy.integrate import solve_ivp
from scipy.sparse.linalg import spsolve
from scipy.interpolate import RegularGridInterpolator

from sph.spec import AXES, Problem
from sph.validate import integer, number

from .common import Solution

NX = {1: 400, 2: 80, 3: 16}


def defaults(problem: Problem) -> dict:
    return {"nx": NX[problem.dim], "rtol": 1e-7, "atol": 1e-10}


class HeatPDE(pde.PDEBase):
    """rho C u_t = div(k grad u) in flux form with harmonic face means of k."""

    def __init__(self, grid: pde.CartesianGrid, k: np.ndarray, capacity: np.ndarray, bc: dict,
                 source: np.ndarray | None = None):
        super().__init__()
        self.source = 0.0 if source is None else source
        self.bcs = grid.get_boundary_conditions(bc)
        self.capacity = capacity
        self.spacing = grid.discretization
        self.faces = []
        for a in range(grid.dim):
            inner = 2 * k * np.roll(k, -1, axis=a) / (k + np.roll(k, -1, axis=a))
            first, last = np.take(k, [0], axis=a), np.take(k, [-1], axis=a)
            if grid.periodic[a]:  # the face between the last and the first cell
                first = last = np.take(inner, [-1], axis=a)
            self.faces.append(np.concatenate([first, np.delete(inner, -1, axis=a), last], axis=a))

    def evolution_rate(self, state: pde.ScalarField, t: float = 0) -> pde.ScalarField:
        dim = state.grid.dim
        full = _with_ghosts(state.data, self.bcs)
        rate = np.zeros_like(state.data)
        for a, (k, dx) in enumerate(zip(self.faces, self.spacing)):
            line = full[tuple(slice(None) if b == a else slice(1, -1) for b in range(dim))]
            rate += np.diff(k * np.diff(line, axis=a), axis=a) / dx**2
        return pde.ScalarField(state.grid, (rate + self.source) / self.capacity)


def _with_ghosts(data: np.ndarray, bcs, reflections=(), periodic=()) -> np.ndarray:
    """The cell values padded by one layer of py-pde ghost cells.

    With ``reflections`` (per axis the factor r of u_g = r u_inner + beta at each side: -1
    dirichlet, +1 neumann) the edge and corner ghosts are filled as well, axis after axis, by
    the same rule applied to the ghost layers of the earlier axes (beta continued from the
    nearest face cell): a double reflection, which keeps a corner between two walls at their
    value, where py-pde's corner average does not. A ``periodic`` axis wraps round instead."""
    dim = data.ndim
    full = np.zeros(tuple(n + 2 for n in data.shape))
    full[(slice(1, -1),) * dim] = data
    bcs.set_ghost_cells(full)
    wraps = list(periodic) or [False] * dim
    for a in range(1, len(reflections)):  # the faces of axis 0 are py-pde's already
        def at(i, wide):
            return tuple(i if b == a else slice(None) if wide and b < a else slice(1, -1)
                         for b in range(dim))
        if wraps[a]:
            full[at(0, True)], full[at(-1, True)] = full[at(-2, True)], full[at(1, True)]
            continue
        for (ghost, inner), r in zip(((0, 1), (-1, -2)), reflections[a]):
            beta = full[at(ghost, False)] - r * full[at(inner, False)]
            others = [b for b in range(dim) if b != a]
            for b in others:  # beta continued across the earlier axes' ghost layers
                if b < a:
                    axis = others.index(b)
                    beta = np.pad(beta, [(1, 1) if c == axis else (0, 0) for c in range(beta.ndim)],
                                  mode="wrap" if wraps[b] else "edge")
            full[at(ghost, True)] = r * full[at(inner, True)] + beta
    return full


def _interpolate(grid, data: np.ndarray, bcs, reflections, points: np.ndarray,
                 periodic=()) -> np.ndarray:
    """Multilinear interpolation over the cell centres and the ghost-cell centres."""
    axes = [np.concatenate([[c[0] - dx], c, [c[-1] + dx]])
            for c, dx in zip(grid.axes_coords, grid.discretization)]
    full = _with_ghosts(data, bcs, reflections, periodic)
    return RegularGridInterpolator(axes, full, method="linear")(points)


def _boundary(problem: Problem, k: np.ndarray) -> dict:
    """py-pde conditions per side, from each side's condition (``sph.conditions``)."""
    bc = {}
    for a in range(problem.dim):
        for s, end in zip("-+", (0, -1)):
            wall = np.take(k, end, axis=a)
            bc[AXES[a] + s] = problem.boundary[AXES[a] + s].pypde(wall if wall.ndim else float(wall))
    return bc


def _jacobian(rhs, shape: tuple[int, ...], periodic=()) -> sparse.csc_matrix:
    """The matrix A of the affine rhs(u) = A u + b on the star stencil, probed by colours.

    Colour (sum_a (a + 1) i_a) mod (2 dim + 1) differs across every star, so one evaluation
    per colour gives each row's entry at the one cell of that colour in its star. A star
    that wraps round a periodic axis breaks the colouring: there each column is probed."""
    dim, n = len(shape), int(np.prod(shape))
    if any(periodic):
        offset = rhs(np.zeros(shape), 0.0).ravel()
        columns = []
        for j in range(n):
            unit = np.zeros(n)
            unit[j] = 1.0
            columns.append(sparse.csc_matrix((rhs(unit.reshape(shape), 0.0).ravel() - offset)[:, None]))
        return sparse.hstack(columns, format="csc")
    index = np.indices(shape).reshape(dim, -1)
    colour = (np.arange(1, dim + 1) @ index) % (2 * dim + 1)
    offset = rhs(np.zeros(shape), 0.0).ravel()
    probes = np.array([rhs((colour == c).astype(float).reshape(shape), 0.0).ravel() - offset
                       for c in range(2 * dim + 1)])
    rows, cols = [np.arange(n)], [np.arange(n)]
    for a in range(dim):
        for step in (-1, 1):
            neighbour = index.copy()
            neighbour[a] += step
            inside = (neighbour[a] >= 0) & (neighbour[a] < shape[a])
            rows.append(np.flatnonzero(inside))
            cols.append(np.ravel_multi_index(neighbour[:, inside], shape))
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    matrix = sparse.csc_matrix((probes[colour[cols], rows], (rows, cols)), shape=(n, n))
    test = np.random.default_rng(0).standard_normal(n)
    if not np.allclose(matrix @ test + offset, rhs(test.reshape(shape), 0.0).ravel(),
                       rtol=1e-9, atol=1e-9 * np.abs(matrix).max()):
        raise RuntimeError("fd: the operator is not an affine star stencil; cannot probe it")
    return matrix


def solve(problem: Problem, points: np.ndarray, times: np.ndarray, options: dict) -> Solution:
    """u at ``points`` for each of ``times``; see the module docstring."""
    nx = integer("nx", options["nx"], minimum=2)
    rtol = number("rtol", options["rtol"], positive=True)
    atol = number("atol", options["atol"], positive=True)
    lengths = problem.lengths
    shape = tuple(max(2, round(nx * L / lengths[0])) for L in lengths)
    periodic = [problem.boundary[AXES[a] + "-"].periodic for a in range(problem.dim)]
    grid = pde.CartesianGrid([list(d) for d in problem.domain], list(shape), periodic=periodic)
    centres = grid.cell_coords.reshape(-1, problem.dim)
    k, rho, capacity = (v.reshape(shape) for v in problem.material(centres))
    bc = _boundary(problem, k)
    if problem.homogeneous and problem.source is None:
        equation = pde.DiffusionPDE(diffusivity=problem.lam, bc=bc)
    else:
        equation = HeatPDE(grid, k, rho * capacity, bc,
                           problem.source_values(centres).reshape(shape))
    state = pde.ScalarField(grid, problem.initial_values(centres).reshape(shape))
    bcs = grid.get_boundary_conditions(bc)
    half = grid.discretization / 2  # a ghost cell centre lies half a cell beyond the wall
    reflections = [[problem.boundary[AXES[a] + s].reflection(half[a], float(np.mean(
        np.take(k, end, axis=a)))) for s, end in zip("-+", (0, -1))] for a in range(problem.dim)]
    rhs = equation.make_pde_rhs(state, backend="numpy")
    jacobian = _jacobian(rhs, shape, periodic)

    later = np.unique(times[times > 0])
    states, work = {0.0: state.data.copy()}, {"rhs_evaluations": 0, "lu_factorisations": 0}
    if problem.steady:  # rhs(u) = J u + rhs(0) = 0, one sparse solve
        steady = spsolve(jacobian.tocsc(), -rhs(np.zeros(shape), 0.0).ravel())
        states, later = {np.inf: steady.reshape(shape)}, []
        work = {"rhs_evaluations": 2 * problem.dim + 2, "lu_factorisations": 1}
    if len(later):
        run = solve_ivp(lambda t, y: rhs(y.reshape(shape), t).ravel(), (0.0, later[-1]),
                        state.data.ravel(), method="BDF", t_eval=later, jac=jacobian,
                        rtol=rtol, atol=atol)
        if not run.success:
            raise RuntimeError(f"fd: BDF failed: {run.message}")
        states.update(zip(later, run.y.T.reshape(-1, *shape)))
        work = {"rhs_evaluations": int(run.nfev), "lu_factorisations": int(run.nlu)}
    u = np.array([_interpolate(grid, states[t], bcs, reflections, points, periodic)
                  for t in times])
    if not np.all(np.isfinite(u)):
        raise RuntimeError("fd: non-finite values")
    meta = {
        "method": "fd", "grid": list(shape), "spacing": grid.discretization.tolist(),
        "operator": ("pde.DiffusionPDE" if problem.homogeneous and problem.source is None
                     else "flux form, harmonic face means of k"),
        "solver": "scipy solve_ivp BDF with the probed constant Jacobian",
        "rtol": rtol, "atol": atol, **work,
        "notes": "values between cell centres by multilinear interpolation; t = 0 is the "
                 "initial grid function",
    }
    return Solution(u=u, times=times, points=points, meta=meta)
