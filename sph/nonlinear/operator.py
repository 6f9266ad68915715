"""du/dt = F(T) = (R(T, t)) / (rho C)(T) for a material of T, from the fixed pair geometry.

With the geometric weights g_ij of a pairwise operator (``sph.discretise.system.PairGeometry``)
the heat rate per unit volume of particle i is

    R_i(T, t) = sum_j g_ij q_ij + s_i(t),

over its real and ghost neighbours j, with the pair's term q_ij by the rule
``pair_conductivity``:

* ``harmonic`` / ``arithmetic``: q_ij = k_ij (T_j - T_i), k_ij the mean of k_i = k(x_i, T_i)
  and k_j = k(x_j, T_j) (``sph.discretise.interfaces.pair_rule``); a ghost's temperature
  is its wall rule T_g = (S T)_g + offset_g(t) (``sph.discretise.ghosts``), its k that of
  its position and temperature.
* ``kirchhoff`` (k of T alone): q_ij = integral from T_i to T_j of k(T) dT = k_ij (T_j - T_i)
  with k_ij the mean of k over the pair's temperatures, by GAUSS_POINTS-point (``sph.nonlinear.walls``)
  Gauss-Legendre quadrature on [T_i, T_j] (exact for a k polynomial of degree up to
  2 GAUSS_POINTS - 1; it tends to k(T_i) (T_j - T_i) as T_j -> T_i, no division). A
  ghost's term is the wall rule taken in the Kirchhoff variable phi = integral of k dT:
  phi_g = (S phi(T))_g + (G phi(d))_g, the data d being wall temperatures, so that
  q_ig = phi_g - phi(T_i) = sum_m S_gm int_{T_i}^{T_m} k + sum_k G_gk int_{T_i}^{d_k} k
  (each rule reproduces constants, sum S + sum G = 1 on its row, checked). A dirichlet wall
  then holds phi(T_wall) as the mean of phi at the ghost and its image, and on a 1D slab
  the discrete steady state is the linear scheme's for phi, exact for a phi linear in x.

The Jacobian dR/dT is analytic in the pair rule: for the means, dq_ij/dT_j =
k_ij + dk_ij/dk_j k'(T_j) (T_j - T_i) and dq_ij/dT_i = -k_ij + dk_ij/dk_i k'(T_i)
(T_j - T_i), through the ghost rule's S for a ghost j, with k'(T) by a central difference
of the expression (step 1e-6 max(1, |T|), ``sph.problem.expressions.temperature_derivative``,
which method 'fem' uses too); for kirchhoff, the derivatives of the integral, k(T_j) and
-k(T_i) (the quadrature's own derivative differs by its error, zero for a polynomial k of
degree below 2 GAUSS_POINTS). rho C(T) and its derivative likewise.

The ghosts of a radiation wall, and with a conductivity of T of a heat-flux or convective
wall, solve their wall's flux balance at each evaluation (``sph.nonlinear.walls``): their
data are the state's, their rows of dT_ghost / dT the rule's scaled by du_g / du_p (the
means), or for kirchhoff the fluxes enter the ghost's phi, q_ig += sum_k G_gk q_k, with
their derivatives dq_k / dT_s at the chain's real particle s.

A conductivity, density or heat capacity that is not finite and positive at a temperature
reached raises :class:`NotPositive` naming its key and that temperature.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import scipy.sparse as sp

from sph.discretise.assembly import LinearSystem, boundary_flow, fold_ghosts
from sph.discretise.interfaces import pair_rule
from sph.discretise.system import PairGeometry
from sph.nonlinear.errors import NotPositive
from sph.nonlinear.walls import WallState, flux_ghosts, mean_k
from sph.problem.errors import SpecError
from sph.problem.expressions import Expression, temperature_derivative
from sph.problem.method_keys import Method
from sph.problem.spec import Problem

CONSTANTS = 1e-9  # a kirchhoff ghost rule's sum S + sum G may differ from 1 by this


def _checked(key: str, values: np.ndarray, T: np.ndarray, expression: Expression) -> np.ndarray:
    bad = ~(np.isfinite(values) & (values > 0))
    if bad.any():
        at = np.flatnonzero(bad.ravel())[0]
        temperature = np.broadcast_to(T, values.shape).ravel()[at]
        raise NotPositive(
            key,
            f"{expression.text!r} is {values.ravel()[at]:.6g} at T = {temperature:.6g}: it must "
            "stay finite and > 0 over the temperatures reached",
        )
    return values


@dataclass(frozen=True)
class Evaluation:
    """R(T, t) (heat rate per unit volume), rho C at the real particles, and the pieces a
    Jacobian, a bound or a frozen system reuse."""

    R: np.ndarray
    c: np.ndarray
    k_pair: np.ndarray  # k_ij per pair: the mean (kirchhoff: q_ij / (T_j - T_i), see frozen)
    k_top: np.ndarray  # max(k_i, k_j) per pair: the bound's conductivity
    T_all: np.ndarray  # real then ghost temperatures by the (linear) wall rules
    source: np.ndarray
    t: float
    walls: WallState | None  # the solved walls' data at the state


class NonlinearOperator:
    """F(T) = R(T, t) / (rho C)(T) of the module docstring on a fixed pair geometry."""

    def __init__(self, problem: Problem, method: Method, geometry: PairGeometry):
        self.problem, self.rule, self.geometry = problem, method.pair_conductivity, geometry
        geo = geometry
        self.n, self.row, self.col, self.g = geo.n, geo.row, geo.col, geo.g
        ghosts = geo.ghosts
        self.S = ghosts.rule.tocsr()
        abs_rows = np.asarray(abs(self.S).sum(axis=1)).ravel() if len(ghosts) else np.zeros(0)
        self.sigma = max(1.0, float(abs_rows.max()) if len(abs_rows) else 1.0)
        self.ghost = self.col >= self.n
        self.source_of = np.concatenate([np.arange(self.n), ghosts.source])  # col -> real
        self.x_real = geo.x[: self.n]
        self.walls = flux_ghosts(problem, geometry, self.rule)
        # a material independent of T (here for a radiation wall): each ghost takes the
        # conductivity of its real particle, as in the linear runs and the walls' rules
        self._k_fixed = (
            None
            if problem.nonlinear
            else self._material("conductivity", self.x_real, np.zeros(self.n))[self.source_of]
        )
        self.constant_data = not problem.unsteady_data
        self._offsets = ghosts.offset if self.constant_data and self.walls is None else None
        self._data = ghosts.data.values(0.0) if self.constant_data else None
        self._source = problem.source_values(self.x_real, 0.0) if self.constant_data else None
        if self.rule == "kirchhoff":
            self._kirchhoff_entries()

    # -- material ----------------------------------------------------------------------

    def _material(self, key: str, points: np.ndarray | None, T: np.ndarray) -> np.ndarray:
        """The material ``key`` at ``points`` (None: a field of T alone) and temperatures T."""
        expression = getattr(self.problem, key)
        if not expression.uses_space:
            values = expression.of_temperature(T)
        elif expression.uses_temperature:
            values = expression(points, T=T)
        else:
            values = expression(points)
        return _checked(key, values, T, expression)

    def _derivative(self, key: str, points: np.ndarray | None, T: np.ndarray) -> np.ndarray:
        """d(key)/dT at (points, T) by a central difference."""
        if not getattr(self.problem, key).uses_temperature:
            return np.zeros(np.shape(T))
        return temperature_derivative(lambda T: self._material(key, points, T), T)

    def capacity(self, T: np.ndarray) -> np.ndarray:
        """rho C at the real particles."""
        x = self.x_real
        return self._material("density", x, T) * self._material("heat_capacity", x, T)

    def capacity_derivative(self, T: np.ndarray) -> np.ndarray:
        """d(rho C)/dT at the real particles."""
        x = self.x_real
        rho, C = self._material("density", x, T), self._material("heat_capacity", x, T)
        return self._derivative("density", x, T) * C + rho * self._derivative("heat_capacity", x, T)

    def _k(self, T_all: np.ndarray) -> np.ndarray:
        if self._k_fixed is not None:
            return self._k_fixed
        return self._material("conductivity", self.geometry.x, T_all)

    # -- data --------------------------------------------------------------------------

    def _base(self, t: float) -> np.ndarray:
        return self._data if self._data is not None else self.geometry.ghosts.data.values(t)

    def wall_state(self, T: np.ndarray, t: float) -> WallState | None:
        """The solved walls' data at the state T and time t (``sph.nonlinear.walls``), None
        without a solved wall."""
        if self.walls is None:
            return None
        dk = lambda points, T: self._derivative("conductivity", points, T)
        return self.walls.state(
            T, self._base(t), self.S, self.geometry.ghosts.G, self._conductivity, dk
        )

    def wall_data(self, T: np.ndarray, t: float) -> np.ndarray:
        """The ghosts' wall data d at time t, each solved datum the state T's."""
        state = self.wall_state(T, t)
        return self._base(t) if state is None else state.data

    def offsets(self, t: float, T: np.ndarray | None = None) -> np.ndarray:
        """The ghosts' offsets G d at time t (with a solved wall: at the state T)."""
        if self._offsets is not None:
            return self._offsets
        if self.walls is None:
            return self.geometry.ghosts.offsets(t)
        assert T is not None, "a solved wall's offsets depend on the state"
        return self.geometry.ghosts.G @ self.wall_data(T, t)

    def _ghost_rule(self, walls: WallState | None) -> sp.csr_matrix:
        """dT_ghost / dT at the state (the pair means): the ghosts' linear rule S, with a
        solved wall its rows scaled by the factors of its reflections (``walls``)."""
        if walls is None or self.walls is None:
            return self.S
        return self.walls.ghost_jacobian(self.S, walls.factor)

    def source(self, t: float) -> np.ndarray:
        if self._source is not None:
            return self._source
        return self.problem.source_values(self.x_real, t)

    def ghost_temperatures(
        self, T: np.ndarray, t: float, walls: WallState | None = None
    ) -> np.ndarray:
        """Real then ghost temperatures, each ghost by its (linear) wall rule (with a solved
        wall, its data ``walls`` at the state T)."""
        if not len(self.geometry.ghosts):
            return T
        offsets = self.offsets(t, T) if walls is None else self.geometry.ghosts.G @ walls.data
        return np.concatenate([T, self.S @ T + offsets])

    # -- kirchhoff ---------------------------------------------------------------------

    def _kirchhoff_entries(self) -> None:
        """The integrals each pair's term sums: a real pair its own, from T_i to T_j; a
        ghost pair those of its rule in the Kirchhoff variable (module docstring)."""
        ghosts, n = self.geometry.ghosts, self.n
        real = np.flatnonzero(~self.ghost)
        gp = np.flatnonzero(self.ghost)
        P = sp.csr_matrix(
            (np.ones(len(gp)), (np.arange(len(gp)), self.col[gp] - n)),
            shape=(len(gp), len(ghosts)),
        )
        PS = (P @ self.S).tocoo()
        parts = ghosts.data.part
        conditions = ghosts.data.conditions
        temperature = np.array(
            [conditions[p].fixes_value for p in parts], dtype=bool
        )  # the data that are wall temperatures (the others: zero fluxes)
        G = ghosts.G.tocsc()[:, np.flatnonzero(temperature)].tocsr()
        self._datum_index = np.flatnonzero(temperature)
        flux = np.flatnonzero(~temperature)  # their phi data: fluxes (zero, given or solved)
        PF = (P @ ghosts.G.tocsc()[:, flux].tocsr()).tocoo()
        self._f_pair, self._f_target, self._f_weight = gp[PF.row], flux[PF.col], PF.data
        if len(ghosts):
            total = np.asarray(self.S.sum(axis=1)).ravel() + np.asarray(G.sum(axis=1)).ravel()
            used = np.unique(self.col[gp] - n)
            if len(used) and np.abs(total[used] - 1).max() > CONSTANTS:
                raise SpecError(
                    "pair_conductivity",
                    "kirchhoff: a wall rule of these ghosts does not reproduce a constant "
                    f"(its weights sum to {total[used][np.argmax(np.abs(total[used] - 1))]:.6g}); "
                    "use ghosts: mirror, or harmonic or arithmetic",
                )
        PG = (P @ G).tocoo()
        self._real = real
        self._pair = np.concatenate([real, gp[PS.row]])  # the pair of each integral
        self._target = np.concatenate([self.col[real], PS.col])  # its upper end: a real T
        self._weight = np.concatenate([np.ones(len(real)), PS.data])
        self._d_pair, self._d_target, self._d_weight = gp[PG.row], PG.col, PG.data

    def _conductivity(self, points: np.ndarray | None, T: np.ndarray) -> np.ndarray:
        return self._material("conductivity", points, T)

    def _mean_k(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """The mean of k(T) over [a, b] by Gauss-Legendre (k(a) where a = b)."""
        return mean_k(self._conductivity, None, a, b)

    # -- evaluations -------------------------------------------------------------------

    def evaluate(self, T: np.ndarray, t: float = 0.0) -> Evaluation:
        """R, rho C and the pair conductivities at the state T (time t)."""
        row, col, g = self.row, self.col, self.g
        walls = self.wall_state(T, t)
        T_all = self.ghost_temperatures(T, t, walls)
        source = self.source(t)
        c = self.capacity(T)
        if self.rule == "kirchhoff":
            Ti = T[row[self._pair]]
            upper = T[self._target]
            mean = self._mean_k(Ti, upper)
            q = np.bincount(
                self._pair, weights=self._weight * (upper - Ti) * mean, minlength=len(row)
            )
            if len(self._d_pair):
                d = self._base(t)[self._datum_index][self._d_target]
                Td = T[row[self._d_pair]]
                q += np.bincount(
                    self._d_pair,
                    weights=self._d_weight * (d - Td) * self._mean_k(Td, d),
                    minlength=len(row),
                )
            if len(self._f_pair):
                phi = self._base(t) if walls is None else walls.phi_data
                assert phi is not None
                q += np.bincount(
                    self._f_pair, weights=self._f_weight * phi[self._f_target], minlength=len(row)
                )
            k_real = self._material("conductivity", None, T)
            k_src = k_real[self.source_of[col]]
            k_top = np.maximum(k_real[row], k_src)
            jump = T_all[col] - T[row]
            tiny = 1e-12 * (np.abs(T_all[col]) + np.abs(T[row])) + 1e-300
            k_pair = np.where(np.abs(jump) > tiny, q / np.where(jump == 0, 1, jump), k_real[row])
            k_pair[self._real] = mean[: len(self._real)]  # the real pairs' integrals first
            R = np.bincount(row, weights=g * q, minlength=self.n) + source
        else:
            k_all = self._k(T_all)
            k_pair = pair_rule(self.rule, k_all[row], k_all[col])[0]
            k_top = np.maximum(k_all[row], k_all[col])
            R = (
                np.bincount(row, weights=g * k_pair * (T_all[col] - T[row]), minlength=self.n)
                + source
            )
        return Evaluation(R, c, k_pair, k_top, T_all, source, t, walls)

    def rate(self, T: np.ndarray, t: float = 0.0) -> tuple[np.ndarray, float]:
        """F(T) = R / (rho C) and the bound on its frozen operator's spectral radius."""
        e = self.evaluate(T, t)
        return e.R / e.c, self.bound(e)

    def bound(self, e: Evaluation) -> float:
        """Gershgorin's bound on the spectral radius of the operator frozen at the state:
        (1 + sigma) max_i sum_j |g_ij| max(k_i, k_j) / (rho_i C_i), with sigma >= 1 the
        largest absolute row sum of the ghosts' rule (1 for mirror ghosts)."""
        rows = np.bincount(self.row, weights=np.abs(self.g) * e.k_top, minlength=self.n)
        return float(((1 + self.sigma) * rows / e.c).max()) if self.n else 0.0

    def scale(self, e: Evaluation, T: np.ndarray) -> float:
        """The size of R's terms, max_i sum_j |g_ij| k_ij (|T_i| + |T_j|) + |s_i|: the scale
        of a relative residual."""
        terms = np.abs(self.g) * e.k_top * (np.abs(T[self.row]) + np.abs(e.T_all[self.col]))
        return float(
            (np.bincount(self.row, weights=terms, minlength=self.n) + np.abs(e.source)).max()
        )

    def jacobian(self, T: np.ndarray, e: Evaluation) -> sp.csr_matrix:
        """dR/dT at the state of ``e`` (module docstring), CSR."""
        n, row, col, g = self.n, self.row, self.col, self.g
        if self.rule == "kirchhoff":
            k_real = self._material("conductivity", None, T)
            i = row[self._pair]
            w = g[self._pair] * self._weight
            diag = -np.bincount(i, weights=w * k_real[i], minlength=n)
            if len(self._d_pair):
                di = row[self._d_pair]
                diag -= np.bincount(
                    di, weights=g[self._d_pair] * self._d_weight * k_real[di], minlength=n
                )
            J = sp.csr_matrix((w * k_real[self._target], (i, self._target)), shape=(n, n))
            if e.walls is not None and len(self._f_pair):  # dq/dT_s of the solved fluxes
                J = J + sp.csr_matrix(
                    (
                        g[self._f_pair] * self._f_weight * e.walls.factor[self._f_target],
                        (row[self._f_pair], self.geometry.ghosts.source[self._f_target]),
                    ),
                    shape=(n, n),
                )
            return (J + sp.diags(diag)).tocsr()
        T_all = e.T_all
        k_all = self._k(T_all)
        dk_all = self._derivative("conductivity", self.geometry.x, T_all)
        k_pair, dk_i, dk_j = pair_rule(self.rule, k_all[row], k_all[col])
        jump = T_all[col] - T[row]
        d_own = g * (dk_i * dk_all[row] * jump - k_pair)
        d_other = g * (dk_j * dk_all[col] * jump + k_pair)
        real, ghost = ~self.ghost, self.ghost
        J = sp.csr_matrix((d_other[real], (row[real], col[real])), shape=(n, n))
        if ghost.any():
            B = sp.csr_matrix(
                (d_other[ghost], (row[ghost], col[ghost] - n)), shape=(n, self.S.shape[0])
            )
            J = J + B @ self._ghost_rule(e.walls)
        return (J + sp.diags(np.bincount(row, weights=d_own, minlength=n))).tocsr()

    def rate_jacobian(self, T: np.ndarray, e: Evaluation) -> sp.csr_matrix:
        """dF/dT = diag(1 / rho C) dR/dT - diag(R (rho C)' / (rho C)^2)."""
        J = self.jacobian(T, e)
        dc = self.capacity_derivative(T)
        return (sp.diags(1 / e.c) @ J - sp.diags(e.R * dc / e.c**2)).tocsr()

    def linear_guess(self, T: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
        """(A, b) of the linear steady problem A u + b = 0 with the conductivity frozen at
        the state T of the real particles, each ghost taking its source's (no ghost
        temperature is read: a field that misses the wall data may put a ghost outside
        the range where k is positive), pairs by the harmonic mean, rho C = 1."""
        k = self._material("conductivity", self.x_real, T)
        ki, kj = k[self.row], k[self.source_of[self.col]]
        w = self.g * pair_rule("harmonic", ki, kj)[0]
        A, B = fold_ghosts(
            self.row,
            self.col,
            w,
            -np.bincount(self.row, weights=w, minlength=self.n),
            self.n,
            self.geometry.ghosts,
        )
        return A, B @ self.offsets(0.0, T) + self.source(0.0)

    def frozen(self, T: np.ndarray, t: float = 0.0) -> LinearSystem:
        """du/dt = A u + b with the material frozen at the state T: A u + b = F(u) at u = T
        (for kirchhoff a ghost pair's k_ij is its term over T_g - T_i, the ghost's
        temperature by its linear rule; k(T_i) where the two agree), and its heat-flow map,
        for the heat flows and the imbalance of a nonlinear result."""
        e = self.evaluate(T, t)
        w = self.g * e.k_pair / e.c[self.row]
        geo = self.geometry
        A, B = fold_ghosts(
            self.row,
            self.col,
            w,
            -np.bincount(self.row, weights=w, minlength=self.n),
            self.n,
            geo.ghosts,
        )
        capacity = e.c * geo.volume
        data = self._base(t) if e.walls is None else e.walls.data
        flow = boundary_flow(
            self.row,
            self.col,
            w,
            self.n,
            geo.ghosts,
            capacity,
            [name for name, _s, _c in self.problem.parts()],
            lambda time: float(self.source(time) @ geo.volume),
            True,
        )
        if e.walls is not None:  # the solved data of the state, not T_inf, are its data
            flow = replace(flow, data=lambda _time: data)
        return LinearSystem(A=A, b=B @ (geo.ghosts.G @ data) + e.source / e.c, flow=flow)
