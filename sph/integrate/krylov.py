"""Iterative sparse solves: M x = r, M = I - c A, for the implicit steps of
``crank_nicolson`` (``Krylov``), and algebraic multigrid for those steps when stiff and
for steady states (``Multigrid``).

Jacobi-preconditioned conjugate gradients when M is symmetric (the conservative operators
on a lattice), else BiCGStab (van der Vorst 1992). Each product is one fused CSR pass of
``sph.integrate.sparse`` (q = p - c A p, threaded beyond its size threshold), and the conjugate
gradients' vector updates are two fused passes:

    x += alpha p,  r -= alpha q,  z = D^-1 r,  (r . z, r . r)      (one pass)
    p = z + beta p                                                 (one pass)

with D the diagonal of M. Every solve starts from the line through the last two
solutions (the previous steps' states, O(dt^2) from the next) and stops at
|r - M x|_2 <= SOLVE_TOL |r|_2. No set-up beyond the diagonal; the iterations grow as
sqrt(1 + c rho(A)) (3D, N = 1e6, c rho = 21: about 30 iterations).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numba import njit, prange

from sph.integrate import sparse
from sph.integrate.stability import symmetric

SOLVE_TOL = 1e-12  # the stopping rule of every solve here: |r - M x|_2 <= SOLVE_TOL |r|_2
SOLVE_MAXITER = 2000


@njit(cache=True, parallel=True)
def _cg_update(x, res, p, q, inverse_diagonal, alpha):
    rz = 0.0
    rr = 0.0
    for i in prange(len(x)):
        x[i] += alpha * p[i]
        res[i] -= alpha * q[i]
        rz += res[i] * res[i] * inverse_diagonal[i]
        rr += res[i] * res[i]
    return rz, rr


@njit(cache=True, parallel=True)
def _cg_direction(p, res, inverse_diagonal, beta):
    for i in prange(len(p)):
        p[i] = inverse_diagonal[i] * res[i] + beta * p[i]


class Multigrid:
    """M x = r by BiCGStab preconditioned with classical (Ruge-Stuben) algebraic multigrid
    (pyamg), the hierarchy built once; each solve starts from the last solution (for
    implicit steps, the previous state, close to the next), to |r - M x|_2 <=
    SOLVE_TOL |r|_2: 2 to 3 iterations whatever dt for I - dt/2 A, but a set-up of its
    own (3D, N = 1e6, dt/2 rho = 21: 37 s, then 4 s a step); for -A of a steady state, 5
    or 6 (the NAFEMS T4 plate at 6e5 particles: 5 s against 165 s for SuperLU)."""

    def __init__(self, M: sp.csr_matrix, maxiter: int = SOLVE_MAXITER):
        import pyamg

        self.hierarchy, self.maxiter = pyamg.ruge_stuben_solver(M.tocsr()), maxiter
        self.x, self.iterations = None, []

    def solve(self, r: np.ndarray) -> np.ndarray:
        residuals = []
        with np.errstate(all="ignore"):
            self.x = self.hierarchy.solve(
                r,
                x0=self.x,
                tol=SOLVE_TOL,
                accel="bicgstab",
                maxiter=self.maxiter,
                residuals=residuals,
            )
        self.iterations.append(len(residuals) - 1)
        return self.x


class Krylov:
    """The solver of the module docstring for M = I - c A (``A`` CSR); ``solve(r)``."""

    def __init__(self, A: sp.csr_matrix, c: float):
        matrix = sparse.kernel_matrix(A)
        threaded = sparse.threaded(matrix.nnz)
        self._stage = sparse.STAGE[matrix.layout, threaded]
        self._csr = (*matrix.arrays, np.zeros(A.shape[0]))  # b = 0: the stage is A v
        self.c, self.inverse_diagonal = c, 1.0 / (1.0 - c * A.diagonal())
        self.symmetric = symmetric(A)
        self.x, self.previous, self.iterations = None, None, []

    def _apply(self, v: np.ndarray, out: np.ndarray) -> np.ndarray:
        """out = M v = v - c A v, one fused pass."""
        self._stage(*self._csr, v, v, out, out, 0.0, -self.c, True, False)
        return out

    def solve(self, r: np.ndarray) -> np.ndarray:
        if self.x is None:
            x = np.zeros_like(r)
        elif self.previous is None:
            x = self.x.copy()
        else:
            x = 2 * self.x - self.previous
        goal = SOLVE_TOL * np.linalg.norm(r)
        x, iterations = (self._cg if self.symmetric else self._bicgstab)(r, x, goal)
        if iterations > SOLVE_MAXITER:
            raise RuntimeError(
                f"crank_nicolson: the iterative solve did not converge in "
                f"{SOLVE_MAXITER} iterations"
            )
        self.previous, self.x = self.x, x
        self.iterations.append(iterations)
        return x

    def _cg(self, r, x, goal):
        q = np.empty_like(r)
        res = r - self._apply(x, q)
        p = self.inverse_diagonal * res
        rz, rr = float(res @ p), float(res @ res)
        for k in range(SOLVE_MAXITER + 1):
            if np.sqrt(rr) <= goal:
                return x, k
            self._apply(p, q)
            alpha = rz / float(p @ q)
            rz_next, rr = _cg_update(x, res, p, q, self.inverse_diagonal, alpha)
            _cg_direction(p, res, self.inverse_diagonal, rz_next / rz)
            rz = rz_next
        return x, SOLVE_MAXITER + 1

    def _bicgstab(self, r, x, goal):
        v, t = np.empty_like(r), np.empty_like(r)
        res = r - self._apply(x, v)
        shadow, rho, alpha, omega = res.copy(), 1.0, 1.0, 1.0
        v[:], p = 0.0, np.zeros_like(r)
        for k in range(SOLVE_MAXITER + 1):
            if np.linalg.norm(res) <= goal:
                return x, k
            rho, previous = shadow @ res, rho
            p = res + (rho / previous) * (alpha / omega) * (p - omega * v)
            phat = self.inverse_diagonal * p
            self._apply(phat, v)
            alpha = rho / (shadow @ v)
            s = res - alpha * v
            shat = self.inverse_diagonal * s
            self._apply(shat, t)
            omega = (t @ s) / (t @ t) if t @ t > 0 else 0.0
            x += alpha * phat + omega * shat
            res = s - omega * t
        return x, SOLVE_MAXITER + 1
