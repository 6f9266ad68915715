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
from . import sparse
from .assembly import LinearSystem


class Stepper:
    """Base of the steppers: ``step(u)`` advances u in place by dt. Stage passes are the
    fused CSR kernels of ``sph.sparse``: ``stage(v, acc, nxt, a, c)`` sets k = A v + b,
    acc += c k and (unless nxt is None) nxt = u + a k."""

    def __init__(self, system: LinearSystem, dt: float):
        A = system.A
        self.system, self.dt, self.n = system, dt, system.n
        self._csr = (*sparse.csr_arrays(A), system.b)
        threads = sparse.threaded(A.nnz)
        self._stage, self._rate = sparse.STAGE[threads], sparse.RATE[threads]
        self.u0 = None  # the u of the step being taken (stage base)

    def stage(self, v, acc, nxt, a, c):
        self._stage(*self._csr, v, self.u0, acc, acc if nxt is None else nxt, a, c, nxt is not None)

    def rate(self, v, out):
        self._rate(*self._csr, v, out)
        return out


class Euler(Stepper):
    """Forward Euler: u^{n+1} = u^n + dt D(u^n). Order 1."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.acc = np.empty(self.n)

    def step(self, u):
        self.u0 = u
        self.acc[:] = u
        self.stage(u, self.acc, None, 0.0, self.dt)
        u[:] = self.acc
        return u


class Heun(Stepper):
    """Predictor-corrector (the paper's "velocity Verlet", SPEC section 4), order 2:
    u* = u^n + dt D(u^n),  u^{n+1} = u^n + dt/2 (D(u^n) + D(u*))."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.acc, self.pred = np.empty(self.n), np.empty(self.n)

    def step(self, u):
        self.u0 = u
        self.acc[:] = u
        self.stage(u, self.acc, self.pred, self.dt, 0.5 * self.dt)
        self.stage(self.pred, self.acc, None, 0.0, 0.5 * self.dt)
        u[:] = self.acc
        return u


class AsPrinted(Stepper):
    """Eq. (24) exactly as printed: u^{n+1} = u^{n-1} + dt/2 (D^n + D^{n+1}), with
    D^{n+1} = D(u^n + dt D^n) and u^{-1} = u^0. It spans two steps with the increment of
    one, so it is consistent with u_t = (lambda / 2) Laplacian(u); as a three-level scheme
    it has a parasitic root of modulus > 1 for every dt > 0 (weakly unstable)."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.previous, self.pred = None, np.empty(self.n)

    def step(self, u):
        if self.previous is None:
            self.previous = u.copy()
        self.u0 = u
        new = self.previous  # accumulates u^{n-1} + dt/2 (D^n + D^{n+1}) in place
        self.stage(u, new, self.pred, self.dt, 0.5 * self.dt)
        self.stage(self.pred, new, None, 0.0, 0.5 * self.dt)
        self.pred[:] = u  # pred is free again: it becomes u^{n-1} of the next step
        u[:] = new
        self.previous, self.pred = self.pred, new
        return u


class RK4(Stepper):
    """Classical fourth-order Runge-Kutta."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.acc, self.y1, self.y2 = np.empty(self.n), np.empty(self.n), np.empty(self.n)

    def step(self, u):
        dt, acc, y1, y2 = self.dt, self.acc, self.y1, self.y2
        self.u0 = u
        acc[:] = u
        self.stage(u, acc, y1, 0.5 * dt, dt / 6)
        self.stage(y1, acc, y2, 0.5 * dt, dt / 3)
        self.stage(y2, acc, y1, dt, dt / 3)
        self.stage(y1, acc, None, 0.0, dt / 6)
        u[:] = acc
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
        from scipy.sparse.linalg import splu

        eye = sp.identity(system.n, format="csc")
        self.lu = splu((eye - 0.5 * dt * system.A).tocsc())
        self.k1 = np.empty(system.n)
        self.taken = 0

    def step(self, u):
        if self.taken < self.STARTUP_STEPS:
            for _ in range(2):
                u[:] = self.lu.solve(u + 0.5 * self.dt * self.system.b)
        else:
            u[:] = self.lu.solve(u + 0.5 * self.dt * (self.rate(u, self.k1) + self.system.b))
        self.taken += 1
        return u


@dataclass(frozen=True)
class Integrator:
    name: str
    order: int
    stages: int  # matrix products per step
    real_axis_limit: float  # stable for dt * |lambda| <= limit on the negative real axis
    stepper: Callable[[LinearSystem, float], Stepper]


INTEGRATORS: dict[str, Integrator] = {
    i.name: i for i in (
        Integrator("euler", 1, 1, 2.0, Euler),
        Integrator("heun", 2, 2, 2.0, Heun),
        Integrator("as_printed", 2, 2, 2.0, AsPrinted),
        Integrator("rk4", 4, 4, 2.785293563405, RK4),
        Integrator("crank_nicolson", 2, 2, np.inf, CrankNicolson),
    )
}
