"""Newton's method for method 'fem' when the material depends on T or a wall radiates.

The weak form is ``reference.fem``'s with k and rho C of u_h: find u_h in V_h, u_h = g on
the dirichlet DOFs, such that for every v in V_h vanishing there

    d/dt (E(u_h), v) + a(u_h, t; v) = l(t; v),
    a(u, t; v) = (k(x, u) grad u, grad v) + <h u, v>_robin
                 + <e sigma (u^4 - T_inf(t)^4), v>_radiation,
    l(t; v) = (s(t), v) - <q(t), v>_neumann + <h T_inf(t), v>_robin,

with E(x, u) the enthalpy, dE/du = rho C(x, u): the conservative form dE/dt = div(k grad u)
+ s, so that the heat (1, E(u_h)) changes by what the walls and the source give, whatever
rho C(T). All integrands are taken at the quadrature points, u_h interpolated there.

Steady: R_i(u) = a(u; phi_i) - l(phi_i) = 0 on the free DOFs, Jacobian

    J_ij = (k grad phi_j + k'(u) phi_j grad u, grad phi_i) + <h phi_j, phi_i>_robin
           + <4 e sigma u^3 phi_j, phi_i>_radiation,

k' = dk/du by ``sph.problem.expressions.temperature_derivative`` (the SPH Jacobian's
central difference). Start: the linear solve with k frozen at the initial field (the
radiation's tangent there), or the initial field itself where that solve leaves the
material's range. Newton's steps J du = -R with ``reference.newton``'s line search, until
max_i |R_i| <= TOL max_i (|J| |u| + |l|)_i over the free DOFs.

Transient: the steps of ``reference.fem`` in E. Backward Euler from u^n at t over h,

    (E(u) - E(u^n), phi_i) + h (a(u, t + h; phi_i) - l(t + h; phi_i)) = 0,

the Richardson start u^1 = 2 E_{dt/2} E_{dt/2} u^0 - E_dt u^0 and then BDF2,

    (3 (E(u) - E(u^n)) - (E(u^n) - E(u^{n-1})), phi_i) + 2 dt (a - l)(t_{n+1}; phi_i) = 0,

each by the Newton iteration above (Jacobian alpha (rho C(u) phi_j, phi_i) + tau J_ij, from
u^n for a stage, from 2 u^n - u^{n-1} for BDF2). E(u) - E(w) = int_w^u rho C ds at each
quadrature point by GAUSS-point Gauss-Legendre: exact for rho C polynomial in T of degree
below 2 GAUSS, and the interval is a step's change. For rho C independent of T the step
is the linear one's, M (3 u - 4 u^n + u^{n-1}).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sparse
import skfem
from scipy.sparse.linalg import splu
from skfem.helpers import dot, grad

from reference.fem import Data, _quadrature, _values
from reference.newton import TOL, Evaluation, newton
from sph.problem.conditions import SIGMA, Condition
from sph.problem.errors import SpecError
from sph.problem.expressions import temperature_derivative
from sph.problem.spec import Problem

STEADY_MAXITER = 50
STEP_MAXITER = 25
GAUSS = 4
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(GAUSS)
NODES, WEIGHTS = (_NODES + 1) / 2, _WEIGHTS / 2  # on [0, 1]


@skfem.LinearForm
def _conduction(v: Any, w: Any) -> Any:
    return w.k * dot(grad(w.u), grad(v))


@skfem.BilinearForm
def _tangent(du: Any, v: Any, w: Any) -> Any:
    return w.k * dot(grad(du), grad(v)) + w.dk * du * dot(grad(w.u), grad(v))


@skfem.BilinearForm
def _weighted(du: Any, v: Any, w: Any) -> Any:
    return w.c * du * v


@dataclass(frozen=True)
class Radiating:
    """A radiating part of the wall: its facets, emissivity and condition (T_inf)."""

    facets: skfem.FacetBasis
    emissivity: float
    condition: Condition
    key: str  # boundary.<side>, for a wall below 0 K

    def terms(self, u: np.ndarray, t: float) -> tuple[np.ndarray, sparse.spmatrix]:
        """<e sigma (u^4 - T_inf^4), phi_i> and <4 e sigma u^3 phi_j, phi_i>."""
        x = _values(self.facets.global_coordinates())
        T = _values(self.facets.interpolate(u))
        if T.size and T.min() < 0:
            raise SpecError(
                self.key,
                f"radiation takes absolute (kelvin) temperatures: the wall reached {T.min():.6g}",
            )
        T_inf = self.condition.data(x.reshape(len(x), -1).T, t).reshape(T.shape)
        e = self.emissivity * SIGMA
        flux = skfem.LinearForm(lambda v, w: w.q * v).assemble(self.facets, q=e * (T**4 - T_inf**4))
        return flux, _weighted.assemble(self.facets, c=4 * e * T**3)


class Forms:
    """a(u, t; phi_i), its Jacobian, rho C and the enthalpy increments at the quadrature
    points of ``basis``."""

    def __init__(self, problem: Problem, basis: skfem.Basis, data: Data):
        self.problem, self.basis = problem, basis
        x = _values(basis.global_coordinates())
        self.points = x.reshape(len(x), -1).T
        self.repeated = np.repeat(self.points, GAUSS, axis=0)  # each point at each node
        self.P = _quadrature(basis)[0]  # (f, phi_i) = P @ f at the quadrature points
        self.robin = sum(data.stiffness, sparse.csr_matrix((basis.N, basis.N)))
        self.radiating: list[Radiating] = data.radiating

    def values(self, u: np.ndarray) -> np.ndarray:
        """u_h at the quadrature points (elements, points)."""
        return _values(self.basis.interpolate(u))

    def _k(self, T: np.ndarray) -> np.ndarray:
        return self.problem.material(self.points, T.ravel())[0].reshape(T.shape)

    def operator(self, u: np.ndarray, t: float, tangent: bool = True) -> tuple[np.ndarray, Any]:
        """a(u, t; phi_i) and its Jacobian J (without the k' term for tangent False)."""
        T = self.values(u)
        k = self._k(T)
        uses_T = tangent and self.problem.conductivity.uses_temperature
        dk = temperature_derivative(self._k, T) if uses_T else np.zeros_like(T)
        field = self.basis.interpolate(u)
        vector = _conduction.assemble(self.basis, k=k, u=field) + self.robin @ u
        matrix = _tangent.assemble(self.basis, k=k, dk=dk, u=field) + self.robin
        for part in self.radiating:
            flux, slope = part.terms(u, t)
            vector, matrix = vector + flux, matrix + slope
        return vector, matrix

    def capacity(self, T: np.ndarray) -> sparse.spmatrix:
        """(rho C(u) phi_j, phi_i), rho C at the quadrature point values T."""
        _k, rho, C = self.problem.material(self.points, T.ravel())
        return _weighted.assemble(self.basis, c=(rho * C).reshape(T.shape))

    def enthalpy(self, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """(E(high) - E(low), phi_i): int_low^high rho C ds at each quadrature point."""
        s = low[..., None] + (high - low)[..., None] * NODES
        _k, rho, C = self.problem.material(self.repeated, s.ravel())
        return self.P @ ((high - low) * ((rho * C).reshape(s.shape) @ WEIGHTS)).ravel()


def steady(
    forms: Forms, data: Data, u0: np.ndarray, free: np.ndarray
) -> tuple[np.ndarray, dict[str, Any]]:
    """The steady state (module docstring) from the initial field u0 (wall values set)."""
    load = data.load_at(0.0)

    def evaluate(u: np.ndarray) -> Evaluation:
        a, J = forms.operator(u, 0.0)
        return a - load, J, abs(J) @ np.abs(u) + np.abs(load)

    a, frozen = forms.operator(u0, 0.0, tangent=False)
    start = u0.copy()
    start[free] += splu(frozen.tocsr()[free][:, free].tocsc()).solve((load - a)[free])
    try:
        evaluate(start)
    except SpecError:  # the frozen solve left the material's range: from u0 itself
        start = u0
    u, history = newton(evaluate, start, free, STEADY_MAXITER, "fem")
    scheme = (
        "steady: Newton's method on the weak form with its exact Jacobian and a backtracking "
        f"line search, from the linear solve with k at the initial field, to |R| <= {TOL:g}"
    )
    meta = {
        "scheme": scheme,
        "newton_iterations": len(history) - 1,
        "residual": history[-1],
        "residuals": history,
    }
    return u, meta


def transient(
    forms: Forms,
    data: Data,
    u0: np.ndarray,
    free: np.ndarray,
    dt: float,
    count: int,
    wanted: set[int],
) -> tuple[dict[int, np.ndarray], dict[int, float], dict[str, Any]]:
    """The states and heats gained (1, E(u^n) - E(u^0)) at the ``wanted`` steps of ``count``
    steps dt (module docstring), and the Newton counts."""
    iterations: list[int] = []

    def solve(
        previous: np.ndarray, guess: np.ndarray, alpha: float, old: np.ndarray, tau: float, t: float
    ) -> np.ndarray:
        """u of alpha (E(u) - E(previous), phi) - old + tau (a - l)(t; phi) = 0."""
        low, load, wall = forms.values(previous), data.load_at(t), data.wall_at(t)
        u = np.where(data.fixed, wall, guess)

        def evaluate(u: np.ndarray) -> Evaluation:
            T = forms.values(u)
            a, A = forms.operator(u, t)
            R = alpha * forms.enthalpy(low, T) - old + tau * (a - load)
            J = alpha * forms.capacity(T) + tau * A
            return R, J, abs(J) @ np.abs(u) + np.abs(old) + tau * np.abs(load)

        try:
            u, history = newton(evaluate, u, free, STEP_MAXITER, "fem")
        except RuntimeError as err:
            raise SpecError("dt", f"{err} at t = {t:g}; give a smaller dt") from None
        iterations.append(len(history) - 1)
        return u

    none = np.zeros_like(u0)
    states = {0: u0} if 0 in wanted else {}
    heats = {0: 0.0} if 0 in wanted else {}
    gained, previous, u, change = 0.0, u0, u0, none  # change: (E(u^n) - E(u^{n-1}), phi_i)
    for step in range(1, count + 1):
        if step == 1:  # backward Euler at dt/2 twice and at dt once, extrapolated
            half = solve(u, u, 1.0, none, dt / 2, dt / 2)
            twice = solve(half, half, 1.0, none, dt / 2, dt)
            new = 2 * twice - solve(u, u, 1.0, none, dt, dt)
        else:
            new = solve(u, 2 * u - previous, 3.0, change, 2 * dt, step * dt)
        change = forms.enthalpy(forms.values(u), forms.values(new))
        gained += float(change.sum())  # (E(u^{n+1}) - E(u^n), 1): the phi_i sum to 1
        previous, u = u, new
        if step in wanted:
            states[step], heats[step] = u, gained
    meta = {
        "scheme": "BDF2 in the enthalpy, started by extrapolated backward Euler, Newton's method "
        f"at each stage to |R| <= {TOL:g}",
        "newton_iterations": int(sum(iterations)),
        "newton_max": max(iterations, default=0),
    }
    return states, heats, meta
