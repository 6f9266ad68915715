"""Time integrators for the fixed linear system du/dt = D(u) = A u + b.

Each integrator is a small named unit in the registry ``INTEGRATORS`` with its order, its
matrix products per step, whether it is implicit, and the extent of its stability region
on the negative real axis (|dt * lambda| <= limit), which sets the stability limit
dt <= limit / rho(A) of ``sph.integrate.stability``, registered by decorating its stepper class with
``@INTEGRATORS.register(name, order=..., stages=..., real_axis_limit=...)``; the first line
of the stepper's docstring is its description.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp

from sph.discretise.assembly import LinearSystem
from sph.integrate import sparse
from sph.integrate.krylov import Krylov, Multigrid
from sph.problem.registry import Entry, Registry


@dataclass(frozen=True)
class Integrator(Entry):
    """A registered time integrator: order, matrix products per step, stability on the
    negative real axis (stable for dt |lambda| <= limit), implicit or not, and its
    Butcher tableau where it is an explicit Runge-Kutta method."""

    name: str
    description: str
    stepper: Callable[[LinearSystem, float], "Stepper"]
    order: int
    stages: int
    real_axis_limit: float
    implicit: bool = False
    # (a, b, c) of an explicit Runge-Kutta method (Butcher 2008, sec. 23): what advances
    # particles that move with their temperatures (sph.motion.lagrangian); None otherwise
    tableau: tuple | None = None


INTEGRATORS: Registry[Integrator] = Registry(
    "integrator", Integrator, "stepper", group="sph.integrators"
)


class Stepper:
    """Base of the steppers: ``u = step(u)`` advances u by dt and returns the new state (a
    buffer of the stepper: the old one is reused, so keep copies, not references). Stage
    passes are the fused CSR kernels of ``sph.integrate.sparse``: ``stage(v, u, acc, nxt, a, c)``
    sets k = A v + b, acc = u + c k (``init``) or acc += c k, and nxt = u + a k.
    ``retime(dt)`` changes the step for the steps that follow (the solver shortens the
    steps of an interval so that it lands on a stored time)."""

    def __init__(self, system: LinearSystem, dt: float):
        self.system, self.dt, self.n = system, dt, system.n
        matrix = sparse.kernel_matrix(system.A)
        self.b = system.b.copy() if system.forcing is not None else system.b
        self.layout, self._csr = matrix.layout, (*matrix.arrays, self.b)
        self.use_threads(sparse.threaded(matrix.nnz))
        self.spare = np.empty(self.n)
        self.t = 0.0  # the time of the state the next ``step`` starts from

    def step(self, u: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def retime(self, dt: float) -> None:
        """Steps of dt from here on."""
        self.dt = dt

    def at(self, t: float) -> None:
        """Set b to b(t) for the stages that follow (data that depend on t only)."""
        if self.system.forcing is not None:
            self.b[:] = self.system.forcing(t)

    def use_threads(self, threaded: bool) -> None:
        """Run the serial or the threaded build of the stage kernels."""
        self._stage = sparse.STAGE[self.layout, threaded]
        self._rate = sparse.RATE[self.layout, threaded]

    def stage(self, v, u, acc, nxt=None, a=0.0, c=0.0, init=False):
        self._stage(*self._csr, v, u, acc, acc if nxt is None else nxt, a, c, init, nxt is not None)

    def rate(self, v, out):
        self._rate(*self._csr, v, out)
        return out


@INTEGRATORS.register("euler", order=1, stages=1, real_axis_limit=2.0, tableau=((), (1.0,), (0.0,)))
class Euler(Stepper):
    """Forward Euler: u^{n+1} = u^n + dt D(u^n). Order 1."""

    def step(self, u):
        new = self.spare
        self.at(self.t)
        self.stage(u, u, new, c=self.dt, init=True)
        self.spare, self.t = u, self.t + self.dt
        return new


@INTEGRATORS.register(
    "heun", order=2, stages=2, real_axis_limit=2.0, tableau=(((1.0,),), (0.5, 0.5), (0.0, 1.0))
)
class Heun(Stepper):
    """Predictor-corrector, order 2: the paper's "velocity Verlet" (docs/paper-notes.md).

    u* = u^n + dt D(u^n),  u^{n+1} = u^n + dt/2 (D(u^n) + D(u*))."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.pred = np.empty(self.n)

    def step(self, u):
        new, half = self.spare, 0.5 * self.dt
        self.at(self.t)
        self.stage(u, u, new, self.pred, a=self.dt, c=half, init=True)
        self.at(self.t + self.dt)
        self.stage(self.pred, u, new, c=half)
        self.spare, self.t = u, self.t + self.dt
        return new


@INTEGRATORS.register("as_printed", order=2, stages=2, real_axis_limit=2.0)
class AsPrinted(Stepper):
    """Eq. (24) as printed: a three-level scheme at half the diffusivity, weakly unstable.

    u^{n+1} = u^{n-1} + dt/2 (D^n + D^{n+1}), with
    D^{n+1} = D(u^n + dt D^n) and u^{-1} = u^0. It spans two steps with the increment of
    one, so it is consistent with u_t = (lambda / 2) Laplacian(u); as a three-level scheme
    it has a parasitic root of modulus > 1 for every dt > 0 (weakly unstable)."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.previous, self.pred = None, np.empty(self.n)

    def step(self, u):
        if self.previous is None:
            self.previous = u.copy()
        new, half = self.previous, 0.5 * self.dt  # u^{n-1}, accumulated into u^{n+1}
        self.at(self.t)
        self.stage(u, u, new, self.pred, a=self.dt, c=half)
        self.at(self.t + self.dt)
        self.stage(self.pred, u, new, c=half)
        self.previous, self.t = u, self.t + self.dt
        return new


@INTEGRATORS.register(
    "rk4",
    order=4,
    stages=4,
    real_axis_limit=2.785293563405,
    tableau=(
        ((0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)),
        (1 / 6, 1 / 3, 1 / 3, 1 / 6),
        (0.0, 0.5, 0.5, 1.0),
    ),
)
class RK4(Stepper):
    """Classical fourth-order Runge-Kutta: four stages per step."""

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.y1, self.y2 = np.empty(self.n), np.empty(self.n)

    def step(self, u):
        dt, new, y1, y2, t = self.dt, self.spare, self.y1, self.y2, self.t
        self.at(t)
        self.stage(u, u, new, y1, a=0.5 * dt, c=dt / 6, init=True)
        self.at(t + 0.5 * dt)
        self.stage(y1, u, new, y2, a=0.5 * dt, c=dt / 3)
        self.stage(y2, u, new, y1, a=dt, c=dt / 3)
        self.at(t + dt)
        self.stage(y1, u, new, c=dt / 6)
        self.spare, self.t = u, t + dt
        return new


IMPLICIT_DIRECT_LIMIT = (
    50_000  # crank_nicolson: SuperLU up to this many particles, iterative beyond
)
STIFF = 100.0  # dt/2 x 2 max|A_ii| (a bound on dt/2 rho(A)) above this: multigrid, else Krylov


@INTEGRATORS.register("crank_nicolson", order=2, stages=2, real_axis_limit=np.inf, implicit=True)
class CrankNicolson(Stepper):
    """Crank-Nicolson, the implicit trapezoidal rule: order 2, A-stable.

    (I - dt/2 A) u^{n+1} = (I + dt/2 A) u^n + dt/2 (b^n + b^{n+1}), with (I - dt/2 A)
    factorised once per step size (SuperLU) up to IMPLICIT_DIRECT_LIMIT particles; beyond, solved to a
    relative residual of SOLVE_TOL by Jacobi-preconditioned conjugate gradients or
    BiCGStab (``sph.integrate.krylov``), or, for a step so large that dt/2 rho(A) may exceed STIFF, by
    BiCGStab with algebraic multigrid (``sph.integrate.krylov.Multigrid``), whose iterations do not grow with dt.

    Rannacher (1984) start: the first two steps are each two backward-Euler half steps,
    (I - dt/2 A) u^{n+1/2} = u^n + dt/2 b^{n+1/2}, which use the same factorisation and damp the
    stiff modes of non-smooth data (which plain CN, amplification -> -1, leaves ringing)
    without losing second order."""

    STARTUP_STEPS = 2

    def __init__(self, system, dt):
        super().__init__(system, dt)
        self.lu = self._factorise(dt)
        self.k1 = np.empty(system.n)
        self.taken = 0

    def _factorise(self, dt):
        """The solver of (I - dt/2 A) x = r: SuperLU, multigrid or a Krylov method."""
        from scipy.sparse.linalg import splu

        system = self.system
        implicit = lambda: sp.identity(system.n, format="csr") - 0.5 * dt * system.A
        if system.n <= IMPLICIT_DIRECT_LIMIT:
            return splu(implicit().tocsc())
        if dt * np.abs(system.A.diagonal()).max() > STIFF:
            return Multigrid(implicit())
        return Krylov(system.A, 0.5 * dt)

    def retime(self, dt):
        """A new step: factorised again, unless it equals the step to 1e-12 (round-off of
        the interval's length / its steps), where the factorised step is kept."""
        if abs(dt - self.dt) > 1e-12 * self.dt:
            self.lu, self.dt = self._factorise(dt), dt

    def step(self, u):
        half, b = 0.5 * self.dt, self.system.b_at
        if self.taken < self.STARTUP_STEPS:
            for end in (self.t + half, self.t + self.dt):
                u[:] = self.lu.solve(u + half * b(end))
        else:
            self.at(self.t)  # rate = A u + b^n
            u[:] = self.lu.solve(u + half * (self.rate(u, self.k1) + b(self.t + self.dt)))
        self.taken += 1
        self.t += self.dt
        return u
