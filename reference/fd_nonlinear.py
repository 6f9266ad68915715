"""Method 'fd' when the material depends on T or a wall radiates: the flux form of
``reference.fd`` with k, rho C of the cell temperatures, Newton's method for the steady
state, BDF for a transient.

Unknowns u_i at the cell centres x_i, ghost cells from the walls' rules (``reference.fd``'s
py-pde conditions and :class:`reference.fd.Wall`; a radiation wall's ghost from its
quartic in the wall temperature). The semi-discrete equations, per cell i,

    rho C(x_i, u_i) du_i/dt = B_i(u, t),
    B_i = sum_a [k_{i+1/2} (u_{i+1} - u_i) - k_{i-1/2} (u_i - u_{i-1})] / dx_a^2 + s(x_i, t),

with the face conductivity the harmonic mean of the two cells' Kirchhoff means,

    k_{i+1/2} = 2 K_i K_{i+1} / (K_i + K_{i+1}),
    K_c = (phi_c(u_{i+1}) - phi_c(u_i)) / (u_{i+1} - u_i) = int_0^1 k(x_c, u_i + s (u_{i+1} - u_i)) ds,

phi_c the Kirchhoff transform int k(x_c, T) dT at the cell's x (GAUSS-point Gauss-Legendre,
exact for k polynomial in T of degree below 2 GAUSS). For k of T alone the face flux is
(phi(u_{i+1}) - phi(u_i)) / dx, the exact flux of a steady 1D profile between the two
centres, so the steady slab between two temperatures is exact at the cell centres (phi
linear there); for k of x alone it is the linear path's harmonic mean. At a wall face
the mean is the wall cell's over [u_w, u_0], u_w = (u_0 + u_g) / 2 the wall temperature
of the ghost rule: a dirichlet wall's flux is (phi(u_0) - phi(g)) / (dx / 2). A flux,
convective or radiating wall's rule takes the cell's k, so with a conductivity of T only
dirichlet, insulated and periodic sides are posed (``check``).

The heat is conserved semi-discretely: d/dt sum_i E(x_i, u_i) V_i, E the enthalpy
(dE/du = rho C), is the heat through the walls plus the source's, by the flux form.
``meta["heat_gained"]`` is sum_i V_i (E(x_i, u_i(t)) - E(x_i, u_i(0))) (GAUSS-point
Gauss-Legendre over [u_i(0), u_i(t)]), which BDF keeps to its tolerance.

Steady: B(u) = 0 by ``reference.newton`` from the initial field, J the central
difference of B by colours (``reference.fd._stars``, step STEP max(1, |u_j|)), until
max_i |B_i| <= TOL max_i (|J| |u| + |B - J u|)_i, the sizes of B's terms (B - J u its
affine part: the walls' data and the source). Transient: ``reference.fd._march``, scipy's
BDF on du/dt = B(u, t) / rho C(u) with the same probed Jacobian at each (t, u) BDF asks
for one.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pde
import scipy.sparse as sparse

from reference.fd import _march, _stars, _with_ghosts
from reference.newton import TOL, Evaluation, newton
from sph.problem.errors import SpecError
from sph.problem.spec import Problem

GAUSS = 4
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(GAUSS)
NODES, WEIGHTS = (_NODES + 1) / 2, _WEIGHTS / 2  # on [0, 1]
STEP = np.finfo(float).eps ** (1 / 3)  # the central difference's relative step
STEADY_MAXITER = 50

Rate = Callable[[np.ndarray, float], np.ndarray]


def check(problem: Problem) -> None:
    """Refuse what this module does not pose: a domain other than a box, and a conductivity
    of T with a side whose ghost rule takes k (a flux, robin or radiation). (A flow with
    either is refused by the problem's parser.)"""
    if problem.shape is not None:
        raise SpecError(
            "domain",
            "method 'fd' solves a material of T or a radiation wall on a box only; "
            "use method 'fem'",
        )
    if not problem.conductivity.uses_temperature:
        return
    for _name, side, part in problem.parts():
        insulated = part.type == "neumann" and part.datum is not None and part.datum.constant == 0
        if part.type not in ("dirichlet", "periodic") and not insulated:
            raise SpecError(
                "conductivity",
                f"method 'fd' takes a conductivity of T with dirichlet, insulated and periodic "
                f"sides only: side {side} is {part.type}, whose ghost rule needs k at the "
                "unknown wall temperature; use method 'fem'",
            )


class Conduction:
    """B(u, t) of the module docstring on ``grid`` with the py-pde conditions ``bc``, and
    du/dt = B / rho C(u)."""

    def __init__(
        self,
        problem: Problem,
        grid: pde.CartesianGrid,
        bc: dict[str, Any],
        source: np.ndarray | Callable[[float], np.ndarray],
    ):
        self.problem, self.source = problem, source
        self.bcs = grid.get_boundary_conditions(bc)
        self.shape = tuple(grid.shape)
        self.periodic = list(grid.periodic)
        self.spacing = grid.discretization
        self.points = grid.cell_coords.reshape(-1, grid.dim)
        self.repeated = np.repeat(self.points, GAUSS, axis=0)  # each centre at each node
        self.volume = float(np.prod(self.spacing))

    def _mean(self, low: np.ndarray, high: np.ndarray, which: int) -> np.ndarray:
        """int_0^1 f(x_i, low_i + s (high_i - low_i)) ds at each cell, f = k (which 0) or
        rho C (which 1)."""
        s = low.ravel()[:, None] + (high - low).ravel()[:, None] * NODES
        k, rho, C = self.problem.material(self.repeated, s.ravel())
        f = k if which == 0 else rho * C
        return (f.reshape(s.shape) @ WEIGHTS).reshape(low.shape)

    def balance(self, u: np.ndarray, t: float) -> np.ndarray:
        """B(u, t): the net heat flow into each cell per unit volume and the source."""
        dim = u.ndim
        full = _with_ghosts(u, self.bcs, t=t)
        total = np.zeros_like(u)
        for a, dx in enumerate(self.spacing):

            def cut(start: int, stop: int | None) -> tuple[slice, ...]:
                return tuple(slice(start, stop) if b == a else slice(None) for b in range(dim))

            line = full[tuple(slice(None) if b == a else slice(1, -1) for b in range(dim))]
            below, above = line[cut(0, -2)].copy(), line[cut(2, None)].copy()
            if not self.periodic[a]:  # the wall temperature (u_0 + u_g) / 2 at a wall face
                below[cut(0, 1)] = (line[cut(0, 1)] + line[cut(1, 2)]) / 2
                above[cut(-1, None)] = (line[cut(-2, -1)] + line[cut(-1, None)]) / 2
            K_lo, K_hi = self._mean(below, u, 0), self._mean(u, above, 0)
            left, right = K_hi[cut(0, -1)], K_lo[cut(1, None)]
            inner = 2 * left * right / (left + right)
            if self.periodic[a]:  # the face between the last cell and the first
                first = last = (
                    2
                    * K_hi[cut(-1, None)]
                    * K_lo[cut(0, 1)]
                    / (K_hi[cut(-1, None)] + K_lo[cut(0, 1)])
                )
            else:
                first, last = K_lo[cut(0, 1)], K_hi[cut(-1, None)]
            k = np.concatenate([first, inner, last], axis=a)
            total += np.diff(k * np.diff(line, axis=a), axis=a) / dx**2
        return total + (self.source(t) if callable(self.source) else self.source)

    def rate(self, u: np.ndarray, t: float) -> np.ndarray:
        """du/dt = B(u, t) / rho C(u)."""
        _k, rho, C = self.problem.material(self.points, u.ravel())
        return self.balance(u, t) / (rho * C).reshape(u.shape)

    def heat_gained(self, initial: np.ndarray, u: np.ndarray) -> float:
        """sum_i V_i (E(x_i, u_i) - E(x_i, initial_i))."""
        return float(self.volume * np.sum((u - initial) * self._mean(initial, u, 1)))

    def jacobian(self, function: Rate, u: np.ndarray, t: float) -> sparse.csc_matrix:
        """d function / du at u by central differences, one pair of evaluations per colour
        of the star stencil (``reference.fd._stars``)."""
        n = u.size
        colour, rows, cols = _stars(self.shape, self.periodic)
        h = STEP * np.maximum(1.0, np.abs(u.ravel()))
        probes = []
        for c in range(colour.max() + 1):
            bump = np.where(colour == c, h, 0.0).reshape(u.shape)
            probes.append((function(u + bump, t) - function(u - bump, t)).ravel())
        values = np.array(probes)[colour[cols], rows] / (2 * h[cols])
        return sparse.csc_matrix((values, (rows, cols)), shape=(n, n))


def steady(conduction: Conduction, initial: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
    """B(u) = 0 by Newton's method from the initial field (module docstring)."""
    shape = initial.shape

    def evaluate(u: np.ndarray) -> Evaluation:
        state = u.reshape(shape)
        R = conduction.balance(state, 0.0).ravel()
        J = conduction.jacobian(conduction.balance, state, 0.0)
        return R, J, abs(J) @ np.abs(u) + np.abs(R - J @ u)

    u, history = newton(evaluate, initial.ravel(), np.arange(initial.size), STEADY_MAXITER, "fd")
    return u.reshape(shape), {
        "solver": "steady: Newton's method with the Jacobian probed by colours (central "
        f"differences) and a backtracking line search, from the initial field, to |R| <= {TOL:g}",
        "newton_iterations": len(history) - 1,
        "residual": history[-1],
        "residuals": history,
    }


def transient(
    conduction: Conduction, initial: np.ndarray, times: np.ndarray, rtol: float, atol: float
) -> tuple[dict[float, np.ndarray], dict[str, Any]]:
    """The states at ``times`` by BDF with the Jacobian probed at each (t, u) asked for,
    the heat gained at each time, and the work."""
    shape = initial.shape

    def jacobian(t: float, y: np.ndarray) -> sparse.csc_matrix:
        return conduction.jacobian(conduction.rate, y.reshape(shape), t)

    states, work = _march(conduction.rate, jacobian, initial, times, False, rtol, atol)
    return states, {
        "solver": "scipy solve_ivp BDF with the Jacobian probed by colours (central "
        "differences) at each state BDF asks for",
        **work,
        "heat_gained": [conduction.heat_gained(initial, states[float(t)]) for t in times],
    }
