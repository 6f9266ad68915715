"""Time integrators for the fixed linear system du/dt = D(u) = A u + b.

Each integrator is a small named unit in ``INTEGRATORS`` with its order and the extent of
its stability region on the negative real axis (|dt * lambda| <= limit), which sets the
stability limit dt <= limit / rho(A) of ``sph.stability``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numba import njit, prange

from .assembly import LinearSystem


@njit(cache=True, parallel=True)
def csr_affine(indptr, indices, data, u, b, out):
    """out = A u + b for CSR A: one gather per row, the whole per-step work."""
    for i in prange(len(out)):
        acc = b[i]
        for k in range(indptr[i], indptr[i + 1]):
            acc += data[k] * u[indices[k]]
        out[i] = acc


class Stepper:
    """Base of the steppers: ``step(u)`` advances u in place by dt; ``rate`` evaluates D(u)."""

    def __init__(self, system: LinearSystem, dt: float):
        A = system.A
        self.system, self.dt = system, dt
        self._csr = (A.indptr.astype(np.int64), A.indices.astype(np.int64), A.data)
        self._b = system.b

    def rate(self, u: np.ndarray, out: np.ndarray) -> np.ndarray:
        csr_affine(*self._csr, u, self._b, out)
        return out


class Euler(Stepper):
    """Forward Euler: u^{n+1} = u^n + dt D(u^n). Order 1."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.k1 = np.empty(system.n)

    def step(self, u):
        u += self.dt * self.rate(u, self.k1)
        return u


class Heun(Stepper):
    """Predictor-corrector (the paper's "velocity Verlet", SPEC section 4), order 2:
    u* = u^n + dt D(u^n),  u^{n+1} = u^n + dt/2 (D(u^n) + D(u*))."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.k1, self.k2, self.tmp = np.empty(system.n), np.empty(system.n), np.empty(system.n)

    def step(self, u):
        k1 = self.rate(u, self.k1)
        np.multiply(k1, self.dt, out=self.tmp)
        self.tmp += u
        k2 = self.rate(self.tmp, self.k2)
        k1 += k2
        u += 0.5 * self.dt * k1
        return u


class AsPrinted(Stepper):
    """Eq. (24) exactly as printed: u^{n+1} = u^{n-1} + dt/2 (D^n + D^{n+1}), with
    D^{n+1} = D(u^n + dt D^n) and u^{-1} = u^0. It spans two steps with the increment of
    one, so it is consistent with u_t = (lambda / 2) Laplacian(u); as a three-level scheme
    it has a parasitic root of modulus > 1 for every dt > 0 (weakly unstable)."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.k1, self.k2, self.tmp = np.empty(system.n), np.empty(system.n), np.empty(system.n)
        self.previous = None

    def step(self, u):
        if self.previous is None:
            self.previous = u.copy()
        k1 = self.rate(u, self.k1)
        np.multiply(k1, self.dt, out=self.tmp)
        self.tmp += u
        k2 = self.rate(self.tmp, self.k2)
        k1 += k2
        new = self.previous + 0.5 * self.dt * k1
        self.previous[:] = u
        u[:] = new
        return u


class RK4(Stepper):
    """Classical fourth-order Runge-Kutta."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.k = [np.empty(system.n) for _ in range(4)]
        self.tmp = np.empty(system.n)

    def step(self, u):
        dt, (k1, k2, k3, k4), tmp = self.dt, self.k, self.tmp
        self.rate(u, k1)
        np.add(u, 0.5 * dt * k1, out=tmp)
        self.rate(tmp, k2)
        np.add(u, 0.5 * dt * k2, out=tmp)
        self.rate(tmp, k3)
        np.add(u, dt * k3, out=tmp)
        self.rate(tmp, k4)
        u += dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return u


class CrankNicolson(Stepper):
    """Implicit trapezoidal rule, order 2, A-stable:
    (I - dt/2 A) u^{n+1} = (I + dt/2 A) u^n + dt b, with (I - dt/2 A) factorised once (SuperLU).

    Rannacher (1984) start: the first two steps are each two backward-Euler half steps,
    (I - dt/2 A) u^{n+1/2} = u^n + dt/2 b, which use the same factorisation and damp the
    stiff modes of non-smooth data (which plain CN, amplification -> -1, leaves ringing)
    without losing second order."""

    STARTUP_STEPS = 2

    def __init__(self, system, dt):
        super().__init__(system, dt)
        eye = sp.identity(system.n, format="csc")
        self.lu = spla.splu((eye - 0.5 * dt * system.A).tocsc())
        self.k1 = np.empty(system.n)
        self.taken = 0

    def step(self, u):
        if self.taken < self.STARTUP_STEPS:
            for _ in range(2):
                u[:] = self.lu.solve(u + 0.5 * self.dt * self._b)
        else:
            u[:] = self.lu.solve(u + 0.5 * self.dt * (self.rate(u, self.k1) + self._b))
        self.taken += 1
        return u


@dataclass(frozen=True)
class Integrator:
    name: str
    order: int
    real_axis_limit: float  # stable for dt * |lambda| <= limit on the negative real axis
    stepper: Callable[[LinearSystem, float], Stepper]


INTEGRATORS: dict[str, Integrator] = {
    i.name: i for i in (
        Integrator("euler", 1, 2.0, Euler),
        Integrator("heun", 2, 2.0, Heun),
        Integrator("as_printed", 2, 2.0, AsPrinted),
        Integrator("rk4", 4, 2.785293563405, RK4),
        Integrator("crank_nicolson", 2, np.inf, CrankNicolson),
    )
}
