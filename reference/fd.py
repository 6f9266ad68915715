"""Finite differences with py-pde: cell-centred grid, ghost-cell boundaries, BDF in time.

Space: ``pde.CartesianGrid`` with ``nx`` cells along axis 0 and the same spacing (as near as
the lengths allow) on the other axes; unknowns at the cell centres. A side of one condition
with constant data takes py-pde's own condition (``PYPDE``, by condition type): ``{"value": g}``
(ghost u_g = 2 g - u_0, so the wall value is the mean of the two), ``{"derivative": -q / k}``
(outward normal derivative, u_g = u_0 + dx d), py-pde's mixed condition for robin, or
"periodic". A side whose datum varies along the wall or in time, or that has patches, is a
py-pde ``ExpressionBC`` (target "virtual_point") whose callable applies the conditions' own
ghost rule (``Condition.rule`` at half a cell, k of the adjacent cell) cell by cell,

    u_g = factor u_0 + coefficient g(x_w, t),

x_w the centre of the cell's wall face, (factor, coefficient) those of the patch holding
at x_w (``select``; first ``where`` wins); the same rule as py-pde's for constant data.
A homogeneous material without a source is ``pde.DiffusionPDE``, lam times the
(2 dim + 1)-point Laplacian. Otherwise the flux (finite-volume) form of
rho C u_t = div(k grad u) + s,

    rho_i C_i du_i/dt = sum_a [k_{i+1/2} (u_{i+1} - u_i) - k_{i-1/2} (u_i - u_{i-1})] / dx_a^2
                        + s(x_i, t),

with harmonic means k_{i+1/2} = 2 k_i k_{i+1} / (k_i + k_{i+1}) at the faces (Patankar 1980,
section 4.2-3), exact for a jump of k on a face, and k_i of the cell at the wall faces.

A moving material (``velocity``, divergence-free and tangential to the walls) adds the
advection term in the same flux form, div(v u) = v . grad u when div v = 0:

    du_i/dt += -sum_a [F_{i+1/2} - F_{i-1/2}] / dx_a,   F_{i+1/2} = v_a(x_{i+1/2}, t) (u_i + u_{i+1}) / 2,

v_a the normal velocity at the face centre, zero at a wall face (no heat is carried
through a wall), the face across a periodic side shared by its two cells (``FaceVelocity``).
These are central differences: second order, the sum of u over the cells kept to rounding
on a periodic box, no numerical diffusion, but no maximum principle once the cell Peclet
number Pe_h = max|v| dx / lambda exceeds 2 (the downstream coefficient lambda / dx^2 -
v / (2 dx) turns negative; Patankar 1980, section 5.2): a layer or a front thinner than a
few cells then rings, with values beyond the data's range, where an upwind scheme would
smear it at first order instead. ``meta["cell_peclet"]`` records Pe_h (at t = 0); a
smooth solution resolved by the grid, as a Gaussian pulse a few cells wide, still
converges at order 2 above it (tests/reference/test_advection.py: Pe_h 27 to 7).

Time: the method of lines on py-pde's right-hand side (``make_pde_rhs``, numpy backend) with
scipy's variable-order BDF, ``solve_ivp(method="BDF")`` (Shampine & Reichelt 1997), at
tolerances ``rtol``, ``atol``: the call ``pde.ScipySolver`` makes, here once over all output
times (``t_eval``) so that BDF does not restart at each. The right-hand side is affine,
A u + b(t): each call takes the time BDF asks for, which reaches the ghost cells
(``set_ghost_cells(..., args={"t": t})``) and the source, so data that depend on t are
evaluated at the stage times. A does not depend on t (the factors are constants), so its
exact Jacobian is probed once at t = 0 with one evaluation per colour of a distance-2
colouring of the star stencil (Curtis, Powell & Reid 1974; ``_jacobian``) and handed to BDF,
whose orders 1-5 are stable on the negative real axis where the spectrum of diffusion
lies: no step-size limit, nothing that can blow up. Advection moves the spectrum off that
axis (central differences of a divergence-free flow: towards the imaginary axis), where
orders 3-5 are not A-stable; BDF's error control then keeps to steps and orders that are
stable, at some cost in steps. A flow that depends on t makes A depend on t: its
Jacobian is probed again at each time BDF asks for one. A steady problem (data constant in time) is the one sparse solve A u = -b.

Points: multilinear interpolation (``scipy.interpolate.RegularGridInterpolator``) between the
cell centres and the ghost cells at the output time, edges and corners filled by reflecting
the face ghosts again (with the factor of each wall cell's patch; the affine part continued
linearly along the wall within a patch, so data linear along the wall are met at a corner),
so a wall value is met on the whole wall.

A material of T (``Problem.nonlinear``) or a radiation wall (its ghost cells from the quartic
in the wall temperature, :class:`Wall`) is solved on the same grid, walls and interpolation
by ``reference.fd_nonlinear``: k at the faces from the two cells' temperatures (Kirchhoff
means), Newton's method for the steady state, BDF with the Jacobian probed at the state for
a transient; every other problem takes the linear path above, unchanged.

A disk, a sphere or an annulus with radially symmetric data (``reference.radial``: a
homogeneous material, a constant source, one condition of constant data per wall, an
initial field of r alone) goes to py-pde's PolarSymGrid or SphericalSymGrid instead
(``_solve_radial``); any other domain than a box is refused (key ``domain``: use method
'fem').
"""

from __future__ import annotations

import warnings

import numpy as np
import pde
import scipy.sparse as sparse
from scipy.integrate import solve_ivp
from scipy.interpolate import RegularGridInterpolator
from scipy.sparse.linalg import spsolve

from reference.common import PATCHES, Refusal, Solution, finite_solution, pose
from reference.quartic import wall_temperature
from sph.problem.conditions import SIGMA
from sph.problem.errors import SpecError
from sph.problem.spec import AXES, Problem
from sph.problem.validate import integer, number

NX = {1: 400, 2: 80, 3: 16}
MOVING = True  # poses a problem with a velocity on a box (reference.field)


RADIAL_NX = 800  # a disk or ball: 400 cells along its radius (reference.radial)


def defaults(problem: Problem) -> dict:
    nx = NX[problem.dim] if problem.shape is None else RADIAL_NX
    return {"nx": nx, "rtol": 1e-7, "atol": 1e-10}


def _value(condition, side, conductivity) -> dict:
    """u = g: py-pde's value condition (ghost u_g = 2 g - u_0)."""
    return {"value": condition.datum.constant}


def _derivative(condition, side, conductivity) -> dict:
    """-k du/dn = q: the outward derivative du/dn = -q / k at the wall."""
    return {"derivative": -condition.datum.constant / conductivity}


def _mixed(condition, side, conductivity) -> dict:
    """-k du/dn = h (u - T_inf): py-pde's mixed condition du/dn + gamma u = beta,
    gamma = h / k, beta = h T_inf / k."""
    return {
        "type": "mixed",
        "value": condition.h / conductivity,
        "const": condition.h * condition.datum.constant / conductivity,
    }


def _periodic(condition, side, conductivity) -> str:
    """The side wraps round to its partner: py-pde's periodic axis."""
    return "periodic"


# condition type -> py-pde's condition of a side of constant data, adapter(condition, side, k)
PYPDE = {
    "dirichlet": _value,
    "neumann": _derivative,
    "robin": _mixed,
    "periodic": _periodic,
    "radiation": Refusal(
        "poses a radiation side by its ghost cells' quartic (Wall), not a py-pde condition"
    ),
    PATCHES: Refusal(
        "has no single py-pde condition for a side of patches; its ghost cells take their "
        "patches' rules (Wall)"
    ),
}


def pypde_condition(condition, side: str, conductivity) -> dict | str:
    """The py-pde boundary condition of ``side``, one condition of constant data, with k the
    conductivity of the cells along it (a number or an array)."""
    return pose(PYPDE, "method 'fd'", condition, side, conductivity)


def _reflection(condition, distance: float, conductivity: float) -> float:
    """The factor r of the condition's ghost rule u_g = r u_image + c at ``distance`` beyond
    the wall (``Condition.rule``)."""
    factor, _ = condition.rule(np.full(1, distance), np.full(1, conductivity))
    return float(factor[0])


class HeatPDE(pde.PDEBase):
    """rho C (u_t + v . grad u) = div(k grad u) + s in flux form: harmonic face means of k,
    and for a flow ``velocity`` the central advective flux v_f (u_L + u_R) / 2 at each face
    (v_f the normal velocity at the face centre, zero on a wall)."""

    def __init__(
        self,
        grid: pde.CartesianGrid,
        k: np.ndarray,
        capacity: np.ndarray,
        bc: dict,
        source=None,
        velocity: "FaceVelocity | None" = None,
    ):
        super().__init__()
        self.source = 0.0 if source is None else source  # an array, or a function of t
        self.bcs = grid.get_boundary_conditions(bc)
        self.capacity = capacity
        self.spacing = grid.discretization
        self.velocity = velocity
        self.faces = []
        for a in range(grid.dim):
            inner = 2 * k * np.roll(k, -1, axis=a) / (k + np.roll(k, -1, axis=a))
            first, last = np.take(k, [0], axis=a), np.take(k, [-1], axis=a)
            if grid.periodic[a]:  # the face between the last and the first cell
                first = last = np.take(inner, [-1], axis=a)
            self.faces.append(np.concatenate([first, np.delete(inner, -1, axis=a), last], axis=a))

    def evolution_rate(self, state: pde.ScalarField, t: float = 0) -> pde.ScalarField:
        dim = state.grid.dim
        full = _with_ghosts(state.data, self.bcs, t=t)
        rate = np.zeros_like(state.data)
        carried = np.zeros_like(state.data)
        flow = self.velocity(t) if self.velocity is not None else None
        for a, (k, dx) in enumerate(zip(self.faces, self.spacing)):
            line = full[tuple(slice(None) if b == a else slice(1, -1) for b in range(dim))]
            rate += np.diff(k * np.diff(line, axis=a), axis=a) / dx**2
            if flow is not None:
                middle = (
                    line[tuple(slice(1, None) if b == a else slice(None) for b in range(dim))]
                    + line[tuple(slice(None, -1) if b == a else slice(None) for b in range(dim))]
                ) / 2
                carried += np.diff(flow[a] * middle, axis=a) / dx
        source = self.source(t) if callable(self.source) else self.source
        return pde.ScalarField(state.grid, (rate + source) / self.capacity - carried)


class FaceVelocity:
    """The normal velocity v_a at the centres of the cell faces of each axis a, arrays of
    the grid's shape with one more along a (the faces at lo and hi included): zero on the
    faces of a wall (the flow is tangential there, ``sph.problem.flows.check_flow``), the
    face at hi also the one at lo on a periodic axis. A flow that depends on t is evaluated
    again at each time asked for."""

    def __init__(self, flow, grid: pde.CartesianGrid, periodic):
        self.flow, self.periodic = flow, list(periodic)
        self.points = []
        for a in range(grid.dim):
            lines = list(grid.axes_coords)
            lo, hi = grid.axes_bounds[a]
            lines[a] = np.linspace(lo, hi, grid.shape[a] + 1)
            self.points.append(np.stack(np.meshgrid(*lines, indexing="ij"), axis=-1))
        self.steady = None if flow.uses_time else self._at(0.0)

    def _at(self, t: float) -> list[np.ndarray]:
        out = []
        for a, points in enumerate(self.points):
            v = self.flow(points.reshape(-1, points.shape[-1]), t)[:, a].reshape(points.shape[:-1])
            ends = [0, -1]
            if self.periodic[a]:
                first = np.take(v, [-1], axis=a)
                v = np.concatenate([first, np.delete(v, 0, axis=a)], axis=a)
            else:
                index = [slice(None)] * v.ndim
                for end in ends:
                    index[a] = end
                    v[tuple(index)] = 0.0
            out.append(v)
        return out

    def __call__(self, t: float) -> list[np.ndarray]:
        return self.steady if self.steady is not None else self._at(float(t))

    def cell_peclet(self, spacing, lam: float) -> float:
        """max over the faces of |v_a| dx_a / lambda (a time-dependent flow: at t = 0)."""
        return max(float(np.abs(v).max() * dx / lam) for v, dx in zip(self(0.0), spacing))


class Wall:
    """The ghost cells of a side whose data vary along it or in time, that has patches, or
    that radiates: u_g = factor u_adjacent + coefficient g(wall point, t), (factor,
    coefficient) the rule of the patch holding at the wall point (``Condition.rule`` at half
    a cell, k of the adjacent cell). A py-pde ``ExpressionBC`` calls it, target
    "virtual_point", with the adjacent cell values of the whole side (an array of the side's
    shape), dx, the wall points' coordinates and t (the ``args={"t": t}`` of
    ``set_ghost_cells``).

    A radiation patch's datum is its flux g = q = e sigma (u_w^4 - T_inf^4) (the rule is
    neumann's, u_g = u_0 - 2 d q / k_0, d half a cell) at the wall temperature
    u_w = (u_0 + u_g) / 2: eliminating u_g, u_w is the root of the quartic
    beta u_w^4 + u_w = u_0 + beta T_inf^4, beta = e sigma d / k_0, per wall face
    (``reference.quartic.wall_temperature``, Newton's method from above)."""

    def __init__(
        self,
        condition,
        points: np.ndarray,
        distance: float,
        conductivity: np.ndarray,
        side: str = "",
    ):
        self.shape = conductivity.shape  # the side's cells: the grid's shape less one axis
        self.points = points.reshape(-1, points.shape[-1])
        patch = condition.select(self.points)
        k = np.broadcast_to(conductivity, self.shape).ravel()
        factor, coefficient = np.empty(len(patch)), np.empty(len(patch))
        self.static, self.timed, self.radiating = np.zeros(len(patch)), [], []
        self.key = f"boundary.{side}"
        for index, part in enumerate(condition.patches):
            hit = patch == index
            factor[hit], coefficient[hit] = part.rule(np.full(hit.sum(), distance), k[hit])
            if part.nonlinear:  # radiation: its flux from the state at each call
                beta = part.emissivity * SIGMA * distance / k[hit]
                self.radiating.append((hit, part, coefficient[hit], beta))
            elif part.datum is not None and part.datum.uses_time:
                self.timed.append((hit, part, coefficient[hit]))
            elif hit.any():
                self.static[hit] = coefficient[hit] * part.data(self.points[hit])
        self.factor, self.patch = factor.reshape(self.shape), patch.reshape(self.shape)
        self.checked = False

    def affine(self, t: float) -> np.ndarray:
        """coefficient g(wall point, t) on the side's cells."""
        out = self.static
        if self.timed:
            out = out.copy()
            for hit, part, coefficient in self.timed:
                out[hit] = coefficient * part.data(self.points[hit], t)
        return out.reshape(self.shape)

    def __call__(self, value, dx, *coordinates_and_t):
        *coordinates, t = coordinates_and_t
        if not self.checked:  # py-pde's wall points are the ones the rule was chosen at
            given = np.stack(np.broadcast_arrays(*coordinates), axis=-1)
            given = given.reshape(-1, len(coordinates))
            if given.shape != self.points.shape or not np.allclose(given, self.points):
                raise RuntimeError("fd: py-pde's wall points differ from the side's cell faces")
            self.checked = True
        ghost = self.factor * value + self.affine(float(t))
        return ghost + self.radiated(value, float(t)) if self.radiating else ghost

    def radiated(self, value: np.ndarray, t: float) -> np.ndarray:
        """coefficient q on the side's cells, q the radiation patches' flux at the wall
        temperature their quartic gives from the adjacent cell values (zero elsewhere)."""
        out = np.zeros(len(self.points))
        adjacent = np.broadcast_to(np.asarray(value, dtype=float), self.shape).ravel()
        for hit, part, coefficient, beta in self.radiating:
            T_inf = part.data(self.points[hit], t)
            r = adjacent[hit] + beta * T_inf**4
            if r.size and r.min() < 0:
                raise SpecError(
                    self.key,
                    "radiation takes absolute (kelvin) temperatures: the cell next to the wall "
                    f"reached {adjacent[hit][np.argmin(r)]:.6g}",
                )
            u_w = wall_temperature(beta, r)
            out[hit] = coefficient * part.emissivity * SIGMA * (u_w**4 - T_inf**4)
        return out.reshape(self.shape)


def _continue(beta, factor, patch, axis: int):
    """beta, the factor and the patch index of a Wall padded by one cell at both ends of
    ``axis`` (a ghost layer of an earlier axis): beta linearly, 2 beta_0 - beta_1, where the
    two nearest cells lie in one patch (data linear along the wall are met at the corner),
    else its end value; the factor and the patch are those of the nearest wall cell."""
    width = [(1, 1) if c == axis else (0, 0) for c in range(beta.ndim)]
    near = np.pad(patch, width, mode="edge")
    linear = near == np.pad(patch, width, mode="reflect")
    beta = np.where(
        linear,
        np.pad(beta, width, mode="reflect", reflect_type="odd"),
        np.pad(beta, width, mode="edge"),
    )
    return beta, np.pad(factor, width, mode="edge"), near


def _with_ghosts(data: np.ndarray, bcs, reflections=(), periodic=(), t: float = 0.0) -> np.ndarray:
    """The cell values padded by one layer of py-pde ghost cells (at time t).

    With ``reflections`` (per axis and side the factor r of u_g = r u_inner + beta: -1
    dirichlet, +1 neumann, or the side's :class:`Wall` with r per cell) the edge and corner
    ghosts are filled as well, axis after axis, by the same rule applied to the ghost layers
    of the earlier axes (beta continued from the nearest face cells: its end value for a
    py-pde condition, linearly within a patch for a Wall, see ``_continue``): a double
    reflection, which keeps a corner between two walls at their value, where py-pde's
    corner average does not. A ``periodic`` axis wraps round instead."""
    dim = data.ndim
    full = np.zeros(tuple(n + 2 for n in data.shape))
    full[(slice(1, -1),) * dim] = data
    bcs.set_ghost_cells(full, args={"t": t})
    wraps = list(periodic) or [False] * dim
    for a in range(1, len(reflections)):  # the faces of axis 0 are py-pde's already

        def at(i, wide):
            return tuple(
                i if b == a else slice(None) if wide and b < a else slice(1, -1) for b in range(dim)
            )

        if wraps[a]:
            full[at(0, True)], full[at(-1, True)] = full[at(-2, True)], full[at(1, True)]
            continue
        for (ghost, inner), rule in zip(((0, 1), (-1, -2)), reflections[a]):
            wall = rule if isinstance(rule, Wall) else None
            r = wall.factor if wall else rule
            patch = wall.patch if wall else None
            beta = full[at(ghost, False)] - r * full[at(inner, False)]
            others = [b for b in range(dim) if b != a]
            for b in others:  # beta continued across the earlier axes' ghost layers
                if b < a:
                    axis = others.index(b)
                    width = [(1, 1) if c == axis else (0, 0) for c in range(beta.ndim)]
                    if wall is None:
                        beta = np.pad(beta, width, mode="wrap" if wraps[b] else "edge")
                    elif wraps[b]:
                        beta, r, patch = (np.pad(v, width, mode="wrap") for v in (beta, r, patch))
                    else:
                        beta, r, patch = _continue(beta, r, patch, axis)
            full[at(ghost, True)] = r * full[at(inner, True)] + beta
    return full


def _interpolate(
    grid, data: np.ndarray, bcs, reflections, points: np.ndarray, periodic=(), t: float = 0.0
) -> np.ndarray:
    """Multilinear interpolation over the cell centres and the ghost-cell centres."""
    axes = [
        np.concatenate([[c[0] - dx], c, [c[-1] + dx]])
        for c, dx in zip(grid.axes_coords, grid.discretization)
    ]
    full = _with_ghosts(data, bcs, reflections, periodic, t)
    return RegularGridInterpolator(axes, full, method="linear")(points)


def _face_points(problem: Problem, grid, axis: int, side: str) -> np.ndarray:
    """The wall points of one side's cells, (cells along the other axes..., dim)."""
    lines = [
        np.array([problem.domain[a][0 if side == "-" else 1]]) if a == axis else grid.axes_coords[a]
        for a in range(problem.dim)
    ]
    points = np.stack(np.meshgrid(*lines, indexing="ij"), axis=-1)
    return np.take(points, 0, axis=axis)


def _boundary(problem: Problem, grid, k: np.ndarray) -> tuple[dict, dict]:
    """py-pde conditions per side: py-pde's own for one condition of constant data
    (``PYPDE``), else (data that vary, patches, radiation) an ``ExpressionBC`` with the
    side's :class:`Wall` (also returned, per side)."""
    bc, walls = {}, {}
    for a in range(problem.dim):
        for s, end in zip("-+", (0, -1)):
            side, wall_k = AXES[a] + s, np.take(k, end, axis=a)
            condition = problem.boundary[side]
            if not condition.varies and not any(p.nonlinear for p in condition.patches):
                bc[side] = pypde_condition(
                    condition, side, wall_k if wall_k.ndim else float(wall_k)
                )
                continue
            walls[side] = Wall(
                condition,
                _face_points(problem, grid, a, s),
                grid.discretization[a] / 2,
                wall_k,
                side,
            )
            bc[side] = {"virtual_point": walls[side]}
    return bc, walls


def _colours(count: int, periodic: bool) -> np.ndarray:
    """Colours of the cells 0..count-1 of an axis such that any two of i - 1, i, i + 1
    differ (wrapping round on a periodic axis): i mod 3, the last count mod 3 cells of a
    periodic axis whose count is no multiple of 3 taking colours 3 and 4."""
    colour = np.arange(count) % 3
    if periodic and count % 3:
        colour[count - count % 3 :] = 3 + np.arange(count % 3)
    return colour


def _stars(shape: tuple[int, ...], periodic=()) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The colour of each cell and the (row, column) pairs of the star stencil.

    Each cell's colour is the tuple of its axes' colours (``_colours``), so two cells of one
    star (its centre and its neighbours along each axis, across a periodic side too) differ
    in colour, and one evaluation per colour gives each row's entry at the one cell of that
    colour in its star (Curtis, Powell & Reid 1974): at most 3^dim evaluations, 5^dim with
    periodic axes whose counts are no multiple of 3. A grid without periodic axes takes the
    2 dim + 1 colours (sum_a (a + 1) i_a) mod (2 dim + 1) instead, which differ across
    every star that does not wrap round."""
    dim, n = len(shape), int(np.prod(shape))
    wraps = list(periodic) or [False] * dim
    index = np.indices(shape).reshape(dim, -1)
    if any(wraps):
        code = np.zeros(n, dtype=int)
        for a in range(dim):
            code = code * 5 + _colours(shape[a], wraps[a])[index[a]]
        _, colour = np.unique(code, return_inverse=True)
    else:  # without periodic axes 2 dim + 1 colours do: sum_a (a + 1) i_a mod (2 dim + 1)
        colour = (np.arange(1, dim + 1) @ index) % (2 * dim + 1)
    rows, cols = [np.arange(n)], [np.arange(n)]
    for a in range(dim):
        for step in (-1, 1):
            neighbour = index.copy()
            neighbour[a] += step
            if wraps[a]:
                neighbour[a] %= shape[a]
                inside = np.ones(n, dtype=bool)
            else:
                inside = (neighbour[a] >= 0) & (neighbour[a] < shape[a])
            rows.append(np.flatnonzero(inside))
            cols.append(np.ravel_multi_index(neighbour[:, inside], shape))
    pairs = np.unique(np.concatenate(rows) * n + np.concatenate(cols))  # 2 cells: one pair
    return colour, pairs // n, pairs % n


def _jacobian(rhs, shape: tuple[int, ...], periodic=(), t: float = 0.0) -> sparse.csc_matrix:
    """The matrix A of the affine rhs(u, t) = A(t) u + b(t) on the star stencil, probed by
    colours at time t (``_stars``): A's columns of one colour are rhs(mask) - rhs(0)."""
    n = int(np.prod(shape))
    colour, rows, cols = _stars(shape, periodic)
    offset = rhs(np.zeros(shape), t).ravel()
    probes = np.array(
        [
            rhs((colour == c).astype(float).reshape(shape), t).ravel() - offset
            for c in range(colour.max() + 1)
        ]
    )
    matrix = sparse.csc_matrix((probes[colour[cols], rows], (rows, cols)), shape=(n, n))
    test = np.random.default_rng(0).standard_normal(n)
    if not np.allclose(
        matrix @ test + offset,
        rhs(test.reshape(shape), t).ravel(),
        rtol=1e-9,
        atol=1e-9 * np.abs(matrix).max(),
    ):
        raise RuntimeError("fd: the operator is not an affine star stencil; cannot probe it")
    return matrix


def _march(
    rhs, jacobian, initial: np.ndarray, times: np.ndarray, steady: bool, rtol: float, atol: float
) -> tuple[dict, dict]:
    """The grid states at ``times`` (t -> state; inf for the steady state) and the work: BDF
    over all later times at once, or the one sparse solve J u = -rhs(0)."""
    shape = initial.shape
    later = np.unique(times[times > 0])
    states, work = {0.0: initial.copy()}, {"rhs_evaluations": 0, "lu_factorisations": 0}
    if steady:  # rhs(u) = J u + rhs(0) = 0, one sparse solve
        solution = spsolve(jacobian.tocsc(), -rhs(np.zeros(shape), 0.0).ravel())
        states, later = {np.inf: solution.reshape(shape)}, []
        work = {"rhs_evaluations": 2 * len(shape) + 2, "lu_factorisations": 1}
    if len(later):
        with warnings.catch_warnings():
            # scipy's BDF subtracts a row of its difference array that it left unset
            # (np.empty) when it first reaches order 5, and overwrites the result
            warnings.filterwarnings(
                "ignore", "invalid value encountered in subtract", RuntimeWarning, "scipy"
            )
            run = solve_ivp(
                lambda t, y: rhs(y.reshape(shape), t).ravel(),
                (0.0, later[-1]),
                initial.ravel(),
                method="BDF",
                t_eval=later,
                jac=jacobian,
                rtol=rtol,
                atol=atol,
            )
        if not run.success:
            raise RuntimeError(f"fd: BDF failed: {run.message}")
        states.update(zip(later, run.y.T.reshape(-1, *shape)))
        work = {"rhs_evaluations": int(run.nfev), "lu_factorisations": int(run.nlu)}
    return states, work


class RadialHeat(pde.PDEBase):
    """u_t = lam Laplacian(u) + s / (rho C) on a polar or spherical grid (a constant s)."""

    def __init__(self, lam: float, rate: float, bc):
        super().__init__()
        self.lam, self.rate, self.bc = lam, rate, bc

    def evolution_rate(self, state: pde.ScalarField, t: float = 0) -> pde.ScalarField:
        return self.lam * state.laplace(self.bc) + self.rate


def _solve_radial(
    problem: Problem, points: np.ndarray, times: np.ndarray, nx: int, rtol: float, atol: float
) -> Solution:
    """A disk, ball or annulus with radially symmetric data (``reference.radial``) on
    py-pde's PolarSymGrid / SphericalSymGrid: cells of the spacing of the bounding box's
    axis 0 over ``nx`` along the radius, the symmetry condition du/dr = 0 at r = 0, each
    wall's py-pde condition (its outward normal derivative, so also on an inner wall),
    py-pde's conservative radial Laplacian; values at a point by linear interpolation in
    r = |x - centre| between the cell centres and the ghost cells."""
    from reference.radial import profile, radial_problem

    radial = radial_problem(problem, "fd")
    if problem.steady and not any(c.anchors for c in radial.walls.values()):
        raise SpecError(
            "t_end",
            f"steady: every wall of the {radial.kind} is neumann, so there "
            "is no unique steady state",
        )
    spacing = problem.lengths[0] / nx
    cells = max(2, round((radial.outer - radial.inner) / spacing))
    grid_class = pde.PolarSymGrid if radial.d == 2 else pde.SphericalSymGrid
    grid = grid_class(
        radius=radial.outer if radial.kind != "annulus" else (radial.inner, radial.outer),
        shape=cells,
    )
    k = problem.conductivity.constant
    if radial.kind == "annulus":
        bc = {
            "r-": pypde_condition(radial.walls["inner"], "inner", k),
            "r+": pypde_condition(radial.walls["outer"], "outer", k),
        }
    else:
        bc = {"r-": {"derivative": 0.0}, "r+": pypde_condition(radial.walls["wall"], "wall", k)}
    s = problem.source.constant if problem.source is not None else 0.0
    if s == 0:
        equation = pde.DiffusionPDE(diffusivity=problem.lam, bc=bc)
    else:
        equation = RadialHeat(
            problem.lam, s / (problem.density.constant * problem.heat_capacity.constant), bc
        )
    centres = grid.axes_coords[0]
    state = pde.ScalarField(grid, profile(problem, radial, centres))
    rhs = equation.make_pde_rhs(state, backend="numpy")
    jacobian = _jacobian(rhs, (cells,))
    states, work = _march(rhs, jacobian, state.data, times, problem.steady, rtol, atol)
    bcs = grid.get_boundary_conditions(bc)
    dr = grid.discretization[0]
    axis = np.concatenate([[centres[0] - dr], centres, [centres[-1] + dr]])
    r = radial.radius(points)
    u = np.array(
        [
            np.interp(r, axis, _with_ghosts(states[t], bcs, t=0.0 if problem.steady else t))
            for t in times
        ]
    )
    if not np.all(np.isfinite(u)):
        raise RuntimeError("fd: non-finite values")
    meta = {
        "method": "fd",
        "grid": [cells],
        "spacing": [float(dr)],
        "grid_type": f"pde.{grid_class.__name__}",
        "domain": radial.kind,
        "operator": "pde.DiffusionPDE" if s == 0 else "lam Laplacian(u) + s / (rho C)",
        "solver": "scipy solve_ivp BDF with the probed constant Jacobian",
        "rtol": rtol,
        "atol": atol,
        **work,
        "notes": "radially symmetric: values by linear interpolation in r between cell "
        "centres; t = 0 is the initial grid function",
    }
    return Solution(u=u, times=times, points=points, meta=meta)


def discretise(problem: Problem, times: np.ndarray, options: dict):
    """The grid states at ``times`` (the module docstring), solved once: returns the function
    of (checked) points that interpolates them into a Solution."""
    nx = integer("nx", options["nx"], minimum=2)
    rtol = number("rtol", options["rtol"], positive=True)
    atol = number("atol", options["atol"], positive=True)
    if problem.K is not None:
        raise SpecError(
            "conductivity",
            "method 'fd' (py-pde's diffusion) is isotropic; for a "
            "conductivity tensor use method 'analytic' (periodic) "
            "or 'fem'",
        )
    nonlinear = problem.nonlinear or problem.radiates
    if nonlinear:  # a material of T or a radiating wall: reference.fd_nonlinear
        from reference import fd_nonlinear

        fd_nonlinear.check(problem)
    if problem.shape is not None:
        if problem.velocity is not None:
            raise SpecError(
                "velocity",
                "method 'fd' carries a material on a box only (its radial grids hold "
                "fields of r alone); use method 'fem' or 'pulse'",
            )
        return lambda points: _solve_radial(problem, points, times, nx, rtol, atol)
    lengths = problem.lengths
    shape = tuple(max(2, round(nx * L / lengths[0])) for L in lengths)
    periodic = [problem.boundary[AXES[a] + "-"].periodic for a in range(problem.dim)]
    grid = pde.CartesianGrid([list(d) for d in problem.domain], list(shape), periodic=periodic)
    centres = grid.cell_coords.reshape(-1, problem.dim)
    initial = problem.initial_values(centres) if nonlinear else None
    k, rho, capacity = (v.reshape(shape) for v in problem.material(centres, initial))
    bc, walls = _boundary(problem, grid, k)
    if problem.source is not None and problem.source.uses_time:  # s(t) at each rhs call
        source = lambda t: problem.source_values(centres, t).reshape(shape)  # noqa: E731
    else:
        source = problem.source_values(centres).reshape(shape)
    flow = None if problem.velocity is None else FaceVelocity(problem.velocity, grid, periodic)
    bcs = grid.get_boundary_conditions(bc)
    half = grid.discretization / 2  # a ghost cell centre lies half a cell beyond the wall
    reflections = [
        [
            walls[AXES[a] + s]
            if AXES[a] + s in walls
            else _reflection(
                problem.boundary[AXES[a] + s], half[a], float(np.mean(np.take(k, end, axis=a)))
            )
            for s, end in zip("-+", (0, -1))
        ]
        for a in range(problem.dim)
    ]
    if nonlinear:
        conduction = fd_nonlinear.Conduction(problem, grid, bc, source)
        start = initial.reshape(shape)
        if problem.steady:
            u, solved = fd_nonlinear.steady(conduction, start)
            states = {np.inf: u}
        else:
            states, solved = fd_nonlinear.transient(conduction, start, times, rtol, atol)
        operator = "flux form, harmonic means of the cells' Kirchhoff means of k(T) at the faces"
    else:
        if problem.homogeneous and problem.source is None and flow is None:
            equation = pde.DiffusionPDE(diffusivity=problem.lam, bc=bc)
        else:
            equation = HeatPDE(grid, k, rho * capacity, bc, source, flow)
        state = pde.ScalarField(grid, problem.initial_values(centres).reshape(shape))
        rhs = equation.make_pde_rhs(state, backend="numpy")
        jacobian = _jacobian(rhs, shape, periodic)
        if flow is not None and problem.velocity.uses_time:  # A(t): probed again when asked
            jacobian = lambda t, y: _jacobian(rhs, shape, periodic, t)  # noqa: E731
        states, work = _march(rhs, jacobian, state.data, times, problem.steady, rtol, atol)
        solved = {"solver": "scipy solve_ivp BDF with the probed constant Jacobian", **work}
        operator = (
            "pde.DiffusionPDE"
            if isinstance(equation, pde.DiffusionPDE)
            else "flux form, harmonic face means of k"
            + ("; central advective fluxes v_f (u_L + u_R) / 2" if flow is not None else "")
        )
    meta = {
        "method": "fd",
        "grid": list(shape),
        "spacing": grid.discretization.tolist(),
        "operator": operator,
        "solver": solved.pop("solver"),
        "rule_sides": sorted(walls),  # sides whose ghosts come from Condition.rule per cell
        "rtol": rtol,
        "atol": atol,
        **solved,
        "notes": "values between cell centres by multilinear interpolation; t = 0 is the "
        "initial grid function",
    }
    if flow is not None:  # above 2 central differences may oscillate (module docstring)
        lam = float(np.min(k / (rho * capacity)))
        meta["cell_peclet"] = flow.cell_peclet(grid.discretization, lam)

    def at(points: np.ndarray) -> Solution:
        u = np.array(
            [
                _interpolate(
                    grid,
                    states[t],
                    bcs,
                    reflections,
                    points,
                    periodic,
                    0.0 if problem.steady else t,
                )
                for t in times
            ]
        )
        return finite_solution("fd", u, times, points, meta)

    return at
