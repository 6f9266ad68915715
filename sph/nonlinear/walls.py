"""The ghosts of the walls whose flux the nonlinear run solves per ghost, from the state.

A box's mirror ghost g is the image of its parent p (a real particle, or an earlier ghost
of a corner's chain, whose real particle is s) across one wall, at distance d on either
side. A wall of flux q(u_w) = -k du/dn at the wall temperature u_w is solved here
(``Condition.solved``): a radiation wall, e sigma (u_w^4 - T_inf^4), always, and with a
conductivity of T a neumann wall's q (other than 0) and a robin wall's h (u_w - T_inf).
Its rule's linear part is the symmetric image u_g = u_p - 2 d D / k_G
(``Condition.image``; k_G the conductivity the rule was built with: the real particle's
for a material independent of T, 1 for a material of T), the datum D filled in from
the state. The flux balance across the half cell from p to the wall gives u_w as the
root of F(u_w) = 0, per pair rule the one its wall pair's flux takes:

* pair means (T extrapolated, u_g = 2 u_w - u_p, D = k_G (u_p - u_w) / d): the pair's
  mean of k(T_p) and k(T_g) is k(u_w) to O(d^2), so
  F(u_w) = k(x_w, u_w) (u_w - u_p) + d q(u_w) (for a constant k and radiation, the quartic
  beta u_w^4 + u_w = u_p + beta T_inf^4, beta = e sigma d / k);
* kirchhoff (phi = integral of k dT extrapolated, ``sph.nonlinear.operator``): the
  integral, exact for the steady 1D profile (k du/dx is uniform there),
  F(u_w) = integral from T_s to u_w of k dT + d q(u_w) - psi_p, psi_p = phi_p - phi(T_s)
  the parent's by its rule (0 for a real parent), and phi_g = phi_p - 2 d q(u_w): its
  phi datum is q(u_w), exactly the flux (a neumann wall's: its datum, linear in phi);
  its T datum as for the means, for the frozen system and the bounds.

F increases with u_w near u_p (k > 0, q' >= 0; for kirchhoff everywhere, the root unique);
for a robin or radiation wall of a real parent it lies between u_p and T_inf. Newton's
method from u_p, bisecting where a step leaves the bracket of the signs seen, to a change
of TOL relative (NEWTON_STEPS at most); the integral by GAUSS_POINTS-point Gauss-Legendre
(exact for a k polynomial of degree < 2 GAUSS_POINTS, and so is Newton's derivative). A
radiating wall whose root would be below 0 K (F(0) > 0) is refused, naming the wall. By
the implicit function theorem du_w/da = -F_a / F_u, with F_u = k(u_w) + k'(u_w) (u_w - u_p)
+ d q'(u_w), F_a = -k(u_w) for the means (k' by the operator's central difference), and
F_u = k(u_w) + d q'(u_w), F_a = -k(T_s) - dpsi_p/dT_s for kirchhoff. For the means the
ghost's factor is du_g/du_p = 2 du_w/du_p - 1 (radiation with a constant k:
(1 - 4 beta u_w^3) / (1 + 4 beta u_w^3)), its row of dT_ghost / dT the rule's times the
factors of its chain; for kirchhoff dq/dT_s = q'(u_w) du_w/dT_s, with dpsi_p/dT_s =
-k(T_s) sum G_pk (over its wall temperatures) + sum G_pk dq_k/dT_s (over its fluxes). The
data of a generation of ghosts (those whose parents are real, then those whose parents
are ghosts of the first, ...) are solved in turn, each from its parents'.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp

from sph.discretise.system import PairGeometry
from sph.nonlinear.errors import NegativeTemperature
from sph.problem.spec import Problem

GAUSS_POINTS = 4
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(GAUSS_POINTS)
NODES, WEIGHTS = (_NODES + 1) / 2, _WEIGHTS / 2  # on [0, 1]
NEWTON_STEPS = 60
TOL = 1e-15

Conductivity = Callable[[np.ndarray | None, np.ndarray], np.ndarray]  # k(points, T)


def mean_k(k: Conductivity, points: np.ndarray | None, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The mean of k(points, T) over T in [a, b] by Gauss-Legendre (k(a) where a = b)."""
    nodes = a[:, None] + (b - a)[:, None] * NODES
    at = None if points is None else np.repeat(points, GAUSS_POINTS, axis=0)
    return k(at, nodes.ravel()).reshape(nodes.shape) @ WEIGHTS


@dataclass(frozen=True)
class WallState:
    """The solved walls at a state: the T data (the rule's D), the phi data (kirchhoff:
    the fluxes, the other data as given) and the derivatives (means: du_g / du_p per
    solved ghost; kirchhoff: dq / dT_s per datum, 0 where not solved)."""

    data: np.ndarray
    phi_data: np.ndarray | None
    factor: np.ndarray


@dataclass(frozen=True)
class FluxGhosts:
    """The solved reflections of a box's mirror ghosts (module docstring)."""

    ghost: np.ndarray  # the ghosts (and their data: one datum per reflection) solved
    parent: np.ndarray  # of every ghost: a real particle, or n_real + an earlier ghost
    source: np.ndarray  # of every ghost: its chain's real particle
    generations: tuple[np.ndarray, ...]  # positions into ``ghost``, generation by generation
    levels: tuple[np.ndarray, ...]  # every ghost whose parent is a ghost, by generation
    distance: np.ndarray  # d per solved ghost
    points: np.ndarray  # its wall point (its datum's)
    k_rule: np.ndarray  # k_G per solved ghost
    k_fixed: np.ndarray | None  # a material independent of T: k_s per solved ghost
    conditions: tuple  # the condition of each boundary part
    part: np.ndarray  # the boundary part of each solved ghost
    names: tuple[str, ...]  # the side of each boundary part
    temperature: np.ndarray  # of every datum: a wall temperature (dirichlet)
    kirchhoff: bool
    n_real: int

    def _k(self, k: Conductivity, at: np.ndarray, T: np.ndarray) -> np.ndarray:
        if self.k_fixed is not None:
            return self.k_fixed[at]
        return k(None if self.kirchhoff else self.points[at], T)

    def _flux(
        self, at: np.ndarray, u: np.ndarray, datum: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """q(u) and q'(u) of the solved ghosts ``at``, each by its part's condition."""
        q, dq = np.empty_like(u), np.empty_like(u)
        part = self.part[at]
        for p in np.unique(part):
            mine = part == p
            q[mine], dq[mine] = self.conditions[p].flux(u[mine], datum[mine])
        return q, dq

    def _balance(
        self,
        k: Conductivity,
        dk: Conductivity,
        at: np.ndarray,
        a: np.ndarray,
        c: np.ndarray,
        datum: np.ndarray,
        u: np.ndarray,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """F(u), dF/du and -dF/da (module docstring) of the solved ghosts ``at``."""
        q, dq = self._flux(at, u, datum)
        d, k_u = self.distance[at], self._k(k, at, u)
        if self.kirchhoff:
            value = (u - a) * mean_k(k, None, a, u) + d * q - c
            return value, k_u + d * dq, self._k(k, at, a)
        slope = 0 if self.k_fixed is not None else dk(self.points[at], u) * (u - a)
        return (u - a) * k_u + d * q, k_u + slope + d * dq, k_u

    def _root(
        self,
        F: Callable[[np.ndarray], tuple],
        at: np.ndarray,
        a: np.ndarray,
        c: np.ndarray,
        datum: np.ndarray,
    ) -> np.ndarray:
        """u_w of F(u_w) = 0 (module docstring) for the solved ghosts ``at``."""
        part = self.part[at]
        lowest = np.array([x.lowest for x in self.conditions])[part]
        bounded = np.array([x.type != "neumann" for x in self.conditions])[part] & (c == 0)
        lo = np.where(bounded, np.minimum(a, datum), -np.inf)
        hi = np.where(bounded, np.maximum(a, datum), np.inf)
        floor = np.isfinite(lowest)
        if floor.any():
            at_floor = F(np.where(floor, lowest, a))[0]
            bad = floor & (at_floor > 0)
            if bad.any():
                worst = int(np.argmax(bad))
                raise NegativeTemperature(
                    f"boundary.{self.names[self.part[at][worst]]}",
                    "radiation takes absolute (kelvin) temperatures: the temperature next "
                    f"to the wall reached {a[worst]:.6g}",
                )
            lo = np.where(floor, np.maximum(lo, lowest), lo)
        u = np.clip(a, lo, hi)
        for _ in range(NEWTON_STEPS):
            value, slope, _pull = F(u)
            lo, hi = np.where(value < 0, u, lo), np.where(value > 0, u, hi)
            new = u - value / slope
            inside = (new >= lo) & (new <= hi) | ~(np.isfinite(lo) & np.isfinite(hi))
            new = np.where(inside | (value == 0), new, (lo + hi) / 2)
            done = np.abs(new - u) <= TOL * (np.abs(u) + np.abs(a) + 1e-300)
            u = new
            if done.all():
                break
        return u

    def state(
        self,
        T: np.ndarray,
        base: np.ndarray,
        S: sp.csr_matrix,
        G: sp.csr_matrix,
        k: Conductivity,
        dk: Conductivity,
    ) -> WallState:
        """The wall data at the state T (``base`` the data as given) and their derivatives,
        k(points, T) and dk/dT(points, T) the conductivity."""
        data = base.copy()
        phi = base.copy() if self.kirchhoff else None
        factor = np.ones(len(self.ghost)) if not self.kirchhoff else np.zeros(len(base))
        n, linear = self.n_real, S @ T
        G = G.tocsr()
        for at in self.generations:
            g = self.ghost[at]
            p = self.parent[g]
            inner = p >= n
            u_p = T[np.minimum(p, n - 1)]
            if inner.any():
                u_p = np.where(inner, (linear + G @ data)[np.maximum(p - n, 0)], u_p)
            datum = base[g]
            if self.kirchhoff:
                assert phi is not None
                s = self.source[g]
                a, c, dc = T[s], np.zeros(len(g)), np.zeros(len(g))
                if inner.any():
                    c, dc = self._parent_phi(T, base, phi, factor, G, g, p, s, k)
            else:
                a, c, dc = u_p, np.zeros(len(g)), np.zeros(len(g))
            F = lambda u: self._balance(k, dk, at, a, c, datum, u)  # noqa: B023
            u_w = self._root(F, at, a, c, datum)
            _value, slope, pull = F(u_w)
            ratio = (pull + dc) / slope
            data[g] = self.k_rule[at] * (u_p - u_w) / self.distance[at]
            if self.kirchhoff:
                assert phi is not None
                q, dq = self._flux(at, u_w, datum)
                phi[g], factor[g] = q, dq * ratio
            else:
                factor[at] = 2 * ratio - 1
        return WallState(data, phi, factor)

    def _parent_phi(
        self,
        T: np.ndarray,
        base: np.ndarray,
        phi: np.ndarray,
        slope: np.ndarray,
        G: sp.csr_matrix,
        g: np.ndarray,
        p: np.ndarray,
        s: np.ndarray,
        k: Conductivity,
    ) -> tuple[np.ndarray, np.ndarray]:
        """psi_p = phi_p - phi(T_s) of the parents of the ghosts ``g`` and d psi_p / dT_s."""
        inner = p >= self.n_real
        rows = G[np.where(inner, p - self.n_real, 0)].tocoo()
        keep = inner[rows.row]
        r, col, w = rows.row[keep], rows.col[keep], rows.data[keep]
        hot = self.temperature[col]
        Ts = T[s][r]
        d = base[col]
        integral = np.where(hot, (d - Ts) * mean_k(k, None, Ts, np.where(hot, d, Ts)), phi[col])
        derivative = np.where(hot, -k(None, Ts), slope[col])
        c = np.bincount(r, weights=w * integral, minlength=len(g))
        dc = np.bincount(r, weights=w * derivative, minlength=len(g))
        return c, dc

    def ghost_jacobian(self, S: sp.csr_matrix, factor: np.ndarray) -> sp.csr_matrix:
        """dT_ghost / dT for the means: the linear rule S with each ghost's row times the
        product of the factors of the solved reflections in its chain (a box's mirror
        ghost has one entry per row, its chain's real particle)."""
        product = np.ones(len(self.parent))
        product[self.ghost] = factor
        for level in self.levels:  # a generation's parents are the one before
            product[level] *= product[self.parent[level] - self.n_real]
        return (sp.diags(product) @ S).tocsr()


def flux_ghosts(problem: Problem, geometry: PairGeometry, rule: str) -> FluxGhosts | None:
    """The solved reflections of ``geometry``'s ghosts, None without a solved wall."""
    ghosts = geometry.ghosts
    conditions = ghosts.data.conditions
    solved = np.array(
        [conditions[p].solved(problem.nonlinear) for p in ghosts.data.part], dtype=bool
    )
    if not solved.any():
        return None
    chain = ghosts.reflections
    assert chain is not None  # a box's mirror ghosts (sph.method refuses the others)
    ghost = np.flatnonzero(solved)  # datum r is the reflection that made ghost r
    n = geometry.n
    x = geometry.x
    parent = chain.parent
    distance = np.linalg.norm(x[n + ghost] - x[parent[ghost]], axis=1) / 2
    k_s = None if problem.nonlinear else problem.material(x[:n])[0][ghosts.source[ghost]]
    generation = np.zeros(len(parent), dtype=np.int64)
    for g in range(len(parent)):
        if parent[g] >= n:
            generation[g] = generation[parent[g] - n] + 1
    levels = generation[ghost]
    return FluxGhosts(
        ghost=ghost,
        parent=parent,
        source=ghosts.source,
        generations=tuple(np.flatnonzero(levels == level) for level in np.unique(levels)),
        levels=tuple(
            np.flatnonzero(generation == level)
            for level in range(1, int(generation.max(initial=0)) + 1)
        ),
        distance=distance,
        points=ghosts.data.points[ghost],
        k_rule=np.ones(len(ghost)) if k_s is None else k_s,
        k_fixed=k_s,
        conditions=conditions,
        part=ghosts.data.part[ghost],
        names=tuple(side for _name, side, _c in problem.parts()),
        temperature=np.array([conditions[p].fixes_value for p in ghosts.data.part], dtype=bool),
        kirchhoff=rule == "kirchhoff",
        n_real=n,
    )
