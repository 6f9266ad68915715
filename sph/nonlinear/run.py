"""One run of a material of T (``sph.nonlinear.operator``): explicit Runge-Kutta steps with
the step limit of the state reached, Crank-Nicolson by Newton's method, or the steady state
by Newton's method with a backtracking line search (docs/nonlinear-conduction.md).

* Explicit (euler, heun, rk4, by their Butcher tableaux): at the start of every step the
  stability limit is real_axis_limit / rho, rho Gershgorin's bound on the spectral radius
  of the operator frozen at the current state (``NonlinearOperator.bound``, from the
  step's first evaluation, so it costs nothing). With ``dt: auto`` the step is dt_safety
  times that limit, shortened to land on each stored time; a numeric ``dt`` is checked
  against it at every step and the run ends ``dt_above_limit`` at the first step where
  it is above (``failed_step``).
* ``crank_nicolson``: T^{n+1} - T^n = dt/2 (F(T^{n+1}) + F(T^n)), solved by Newton's method
  with the analytic Jacobian from T^n, to a change and a residual below STEP_TOL of the
  state's size; the first two steps are each two backward-Euler half steps (the
  Rannacher start of the linear runs). ``dt: auto`` is t_end / 100.
* ``t_end: steady``: R(T) = 0 by Newton's method from the linear initial guess (the steady
  state of the operator frozen at the ``initial`` field; with a wall whose flux is solved
  per ghost (``sph.nonlinear.walls``) the ``initial`` field itself, whose first Newton
  step takes the wall's tangent there, where a flux frozen at the initial wall
  temperature can put a radiating wall below 0 K),
  each step halved until the 2-norm
  of R falls by at least ARMIJO of the step's fraction (backtracking line search), until
  the relative residual max|R| / (size of R's terms) is below STEADY_TOL at an iterate
  that the last step changed by at most STEADY_STEP of max|T| (then the error, which
  that step's size measures, is round-off), or below STEADY_TOL where no step reduces R
  any more (round-off).
  (STEADY_TOL, 1e-13). ``meta["residuals"]`` lists the relative residual at each iterate, ``meta["residual"]``
  the last, ``meta["iterations"]`` the Newton steps taken; no convergence within
  NEWTON_MAXITER steps, or a line search that cannot reduce R, ends the run ``failed``.

A conductivity, density or heat capacity that goes non-positive at a temperature reached
(in a line search: at every trial step) ends the run ``failed``, naming the key and the
temperature (:class:`sph.nonlinear.operator.NotPositive`, raised to ``sph.solver``).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np
import scipy.sparse as sp

from sph.discretise.assembly import heat_flows
from sph.discretise.particles import Particles
from sph.discretise.system import method_particles, pair_geometry
from sph.integrate.integrators import INTEGRATORS
from sph.integrate.krylov import Multigrid
from sph.method import RunSpec, steps_to
from sph.nonlinear.operator import NonlinearOperator, NotPositive
from sph.problem.errors import SpecError
from sph.result import Result, run_meta

STEADY_TOL = 1e-13  # the relative residual of an ok steady state (Newton's last step costs
# little and takes a quadratically converging iterate from ~1e-10 to round-off)
STEADY_STEP = 1e-10  # ... reached by a Newton step that changed T by at most this of max|T|
NEWTON_MAXITER = 50  # Newton steps of a steady solve at most
ARMIJO = 1e-4  # the line search's sufficient decrease
HALVINGS = 30  # the line search's halvings at most
STEP_TOL = 1e-12  # an implicit step's Newton tolerance, relative to the state's size
STEP_MAXITER = 25  # Newton iterations of an implicit step at most
DIRECT_LIMIT = {1: 50_000, 2: 50_000, 3: 2_000}  # as the linear steady solve's ``auto``
AMG_MAXITER = 500


class RunFailed(SpecError):
    """A nonlinear run that could not go on: its status is ``failed``, the message names
    the key to change."""


def _solver(spec: RunSpec, n: int) -> Callable[[sp.csr_matrix, np.ndarray], np.ndarray]:
    """x of J x = r: SuperLU, or BiCGStab with algebraic multigrid on -J (``steady_solver``;
    ``auto`` as the linear steady solve: direct up to DIRECT_LIMIT particles)."""
    choice = spec.method.steady_solver
    if choice == "auto":
        choice = "direct" if n <= DIRECT_LIMIT[spec.problem.dim] else "amg"
    if choice == "direct":
        from scipy.sparse.linalg import spsolve

        def direct(J: sp.csr_matrix, r: np.ndarray) -> np.ndarray:
            with np.errstate(all="ignore"):
                return np.asarray(spsolve(J.tocsc(), r))

        return direct

    def amg(J: sp.csr_matrix, r: np.ndarray) -> np.ndarray:
        return Multigrid((-J).tocsr(), maxiter=AMG_MAXITER).solve(-r)

    return amg


def _check_wall(spec: RunSpec, started: float, where: str) -> None:
    limit = spec.method.max_wall_s
    spent = time.perf_counter() - started
    if limit is not None and spent > limit:
        raise RunFailed(
            "max_wall_s", f"stopped after {spent:.3g} s, above max_wall_s = {limit:g} s, {where}"
        )


def build(spec: RunSpec) -> tuple[Particles, NonlinearOperator, int]:
    """The particles, the nonlinear operator on their fixed geometry, the pair count."""
    method = spec.method
    particles = method_particles(spec.problem, method)
    geometry = pair_geometry(spec.problem, method, particles, wall_conductivity(spec, particles))
    return particles, NonlinearOperator(spec.problem, method, geometry), len(geometry.row)


def wall_conductivity(spec: RunSpec, particles: Particles) -> np.ndarray | None:
    """k at the particles for the ghosts' rules of a material independent of T (its flux,
    convective and radiating walls divide by it), None for a material of T."""
    problem = spec.problem
    if problem.nonlinear:
        return None
    return problem.material(particles.x)[0]


def run_nonlinear(spec: RunSpec, started: float) -> Result:
    """The run of ``spec``, whose material depends on T (module docstring)."""
    problem = spec.problem
    try:
        particles, op, n_pairs = build(spec)
    except NotPositive:
        raise
    except SpecError as err:  # refused for these particles (too few neighbours, ...)
        raise RunFailed("", str(err)) from None
    u0 = problem.initial_values(particles.x)
    build_s = time.perf_counter() - started
    common = dict(
        n_particles=op.n,
        n_ghosts=len(op.geometry.ghosts),
        n_pairs=n_pairs,
        dx=particles.dx,
        h=spec.method.h_factor * particles.dx,
        dx_min=particles.finest,
        h_min=spec.method.h_factor * particles.finest,
        build_s=build_s,
        pair_conductivity=spec.method.pair_conductivity,
    )
    if problem.steady:
        u, status, fields = _steady(spec, op, u0, started)
        times = np.array([math.inf])
        snapshots = u[None, :]
    else:
        if INTEGRATORS[spec.method.integrator].implicit:
            times, snapshots, status, fields = _implicit(spec, op, u0, started)
        else:
            times, snapshots, status, fields = explicit(spec, op.rate, u0, started)
        u = snapshots[-1] if status == "ok" else fields.pop("last")
    meta = run_meta(spec.mapping, started, **common, **fields)
    flows: dict[str, np.ndarray] = {}
    meta["heat_imbalance"] = math.nan
    if status == "ok":
        flows, meta["heat_imbalance"] = nonlinear_heat_flows(op, snapshots, times)
    return Result(
        x=particles.x,
        u=u.copy(),
        volume=particles.volume,
        times=times,
        snapshots=snapshots,
        status=status,
        meta=meta,
        heat_flow=flows,
        rho_c=op.capacity(u) if np.all(np.isfinite(u)) else None,
    )


def nonlinear_heat_flows(
    op: NonlinearOperator, snapshots: np.ndarray, times: np.ndarray
) -> tuple[dict[str, np.ndarray], float]:
    """The heat leaving through each part at each stored time, from the operator frozen at
    that state (its pair fluxes are the nonlinear ones there), and the largest imbalance."""
    flows: dict[str, list[float]] = {}
    worst = 0.0
    for u, t in zip(snapshots, times):
        at = np.array([t])
        one, imbalance = heat_flows(op.frozen(u, 0.0 if t == math.inf else float(t)), u[None], at)
        worst = max(worst, imbalance) if math.isfinite(imbalance) else math.nan
        for name, value in one.items():
            flows.setdefault(name, []).append(float(np.asarray(value).ravel()[0]))
    return {name: np.array(v) for name, v in flows.items()}, worst


# -- the steady state -------------------------------------------------------------------


def _steady(
    spec: RunSpec, op: NonlinearOperator, u0: np.ndarray, started: float
) -> tuple[np.ndarray, str, dict]:
    solve = _solver(spec, op.n)
    if op.walls is None:
        A, b = op.linear_guess(u0)
        T = solve(A, -b)  # the linear initial guess
    else:  # Newton's first step from the initial field takes the walls' tangent
        T = u0.copy()
    residuals: list[float] = []
    steps: list[float] = []
    status, message = "failed", ""
    e = op.evaluate(T)
    change = math.inf  # the last Newton step's largest change of T
    for iteration in range(NEWTON_MAXITER + 1):
        _check_wall(spec, started, f"at Newton iteration {iteration}")
        scale = op.scale(e, T)
        residual = float(np.abs(e.R).max() / scale) if scale > 0 else 0.0
        residuals.append(residual)
        if not np.isfinite(residual):
            message = "t_end: Newton's method reached a non-finite residual"
            break
        if residual <= STEADY_TOL and change <= STEADY_STEP * float(np.abs(T).max()):
            status = "ok"
            break
        if iteration == NEWTON_MAXITER:
            message = (
                f"t_end: Newton's method did not converge in {NEWTON_MAXITER} iterations "
                f"(relative residual {residual:.2e} above {STEADY_TOL:g})"
            )
            break
        delta = solve(op.jacobian(T, e), -e.R)
        norm = float(np.linalg.norm(e.R))
        fraction, accepted = 1.0, None
        for _ in range(HALVINGS):
            try:
                trial = op.evaluate(T + fraction * delta)
            except NotPositive:
                trial = None
            if trial is not None and (
                np.linalg.norm(trial.R) <= (1 - ARMIJO * fraction) * norm
                or np.abs(trial.R).max() <= STEADY_TOL * op.scale(trial, T + fraction * delta)
            ):  # a sufficient decrease, or a step to round-off (which need not decrease)
                accepted = trial
                break
            fraction /= 2
        if accepted is None and residual <= STEADY_TOL:  # at round-off already
            status = "ok"
            break
        if accepted is None:
            message = (
                f"t_end: Newton's line search could not reduce the residual after iteration "
                f"{iteration} (relative residual {residual:.2e}): the steady state may not "
                "exist, or the initial field is too far from it"
            )
            break
        T, e = T + fraction * delta, accepted
        change = float(np.abs(fraction * delta).max())
        steps.append(fraction)
    fields = dict(
        dt=math.nan,
        dt_requested=None,
        dt_limit=math.nan,
        steps=0,
        t_end=math.inf,
        residual=residuals[-1],
        residuals=residuals,
        iterations=len(steps),
        line_search=steps,
        steady_solver=spec.method.steady_solver,
        failed_step=None,
        message=message,
    )
    return T, status, fields


# -- explicit steps ---------------------------------------------------------------------


def explicit(
    spec: RunSpec,
    rate: Callable[[np.ndarray, float], tuple[np.ndarray, float]],
    u0: np.ndarray,
    started: float,
) -> tuple[np.ndarray, np.ndarray, str, dict]:
    """du/dt = F(u, t) from u0 by the spec's Runge-Kutta tableau, ``rate(u, t)`` giving
    F and the bound on the spectral radius of its Jacobian at u (module docstring); the
    stored times, the states there, the status and the meta fields (``last``: the state
    reached)."""
    method, problem = spec.method, spec.problem
    integrator = INTEGRATORS[method.integrator]
    assert integrator.tableau is not None  # sph.method refuses the others
    a, b, c = integrator.tableau
    limit = integrator.real_axis_limit
    t_end = spec.t_end
    times = steps_to(t_end, method.dt or t_end, problem.output_times).times
    schedule = steps_to(t_end, method.dt, problem.output_times) if method.dt else None
    fixed = iter(np.repeat(schedule.dts, schedule.counts)) if schedule is not None else None
    ends = np.cumsum(schedule.counts) if schedule is not None else None
    snapshots = np.full((len(times), len(u0)), np.nan)
    interval = 0
    while interval < len(times) and times[interval] == 0:  # a stored t = 0
        snapshots[interval] = u0
        interval += 1
    T, t, taken = u0.copy(), 0.0, 0
    status, message, failed_step = "ok", "", None
    dts: list[float] = []
    limits: list[float] = []
    while interval < len(times):
        _check_wall(spec, started, f"at step {taken} (t = {t:.4g})")
        k0, rho = rate(T, t)
        dt_limit = limit / rho if rho > 0 else math.inf
        limits.append(dt_limit)
        target = float(times[interval])
        if fixed is not None and ends is not None:
            dt = float(next(fixed))
            land = taken + 1 == ends[interval]
            if dt > dt_limit * (1 + 1e-9):
                status, failed_step = "dt_above_limit", taken + 1
                message = (
                    f"dt = {dt:.4g} is above the stability limit {dt_limit:.4g} of "
                    f"{method.integrator} at the state of step {taken + 1} (t = {t:.4g})"
                )
                break
        else:
            dt = method.dt_safety * dt_limit if math.isfinite(dt_limit) else t_end / 100
            land = t + dt >= target * (1 - 1e-12)
            if land:
                dt = target - t
        stages = [k0]
        for s in range(1, len(b)):
            y = T + dt * sum(a[s - 1][j] * stages[j] for j in range(s))
            stages.append(rate(y, t + c[s] * dt)[0])
        T = T + dt * sum(bs * ks for bs, ks in zip(b, stages))
        taken += 1
        dts.append(dt)
        t = target if land else t + dt
        if not np.all(np.isfinite(T)):
            status, failed_step = "diverged", taken
            message = f"diverged at step {taken} (t = {t:.4g})"
            break
        if taken > method.max_steps:
            raise RunFailed(
                "max_steps",
                f"the run took more than max_steps = {method.max_steps} steps by t = {t:.4g} "
                "(its step follows the stability limit of the state reached); raise "
                "max_steps or ask for a shorter t_end",
            )
        if land:
            snapshots[interval] = T
            interval += 1
    fields = dict(
        dt=max(dts) if dts else math.nan,
        dt_min=min(dts) if dts else math.nan,
        dt_requested=method.dt,
        dt_limit=limits[0] if limits else math.nan,
        dt_limit_min=min(limits) if limits else math.nan,
        spectral_radius=limit / limits[0] if limits and limits[0] > 0 else math.nan,
        steps=taken,
        t_end=t_end,
        failed_step=failed_step,
        message=message,
        last=T,
    )
    return times, snapshots, status, fields


# -- implicit steps ---------------------------------------------------------------------


def _implicit(
    spec: RunSpec, op: NonlinearOperator, u0: np.ndarray, started: float
) -> tuple[np.ndarray, np.ndarray, str, dict]:
    method, problem = spec.method, spec.problem
    t_end = spec.t_end
    dt = method.dt if method.dt is not None else t_end / 100
    schedule = steps_to(t_end, dt, problem.output_times)
    if schedule.steps > method.max_steps:
        raise SpecError(
            "max_steps",
            f"the run needs {schedule.steps} steps (dt {dt:.3g}), above max_steps = "
            f"{method.max_steps}; raise max_steps, a larger dt or a shorter t_end",
        )
    solve = _solver(spec, op.n)
    times = schedule.times
    snapshots = np.full((len(times), len(u0)), np.nan)
    T, t, taken = u0.copy(), 0.0, 0
    iterations: list[int] = []
    ends = np.cumsum(schedule.counts)
    interval = 0
    while interval < len(ends) and ends[interval] == 0:  # a stored t = 0
        snapshots[interval] = u0
        interval += 1
    for dt_k, count in zip(schedule.dts, schedule.counts):
        for _ in range(count):
            _check_wall(spec, started, f"at step {taken} (t = {t:.4g})")
            if taken < 2:  # Rannacher: two backward-Euler half steps
                for half in range(2):
                    T, used = _theta_step(op, solve, T, t + half * dt_k / 2, dt_k / 2, 1.0, taken)
                    iterations.append(used)
            else:
                T, used = _theta_step(op, solve, T, t, dt_k, 0.5, taken)
                iterations.append(used)
            taken += 1
            t += dt_k
            if taken == ends[interval]:
                t = float(schedule.times[interval])
                snapshots[interval] = T
                interval += 1
    fields = dict(
        dt=schedule.dt,
        dt_min=schedule.dt_min,
        dt_requested=method.dt,
        dt_limit=math.inf,
        steps=taken,
        t_end=t_end,
        newton_iterations=int(sum(iterations)),
        newton_max=int(max(iterations)) if iterations else 0,
        failed_step=None,
        message="",
        last=T,
    )
    return times, snapshots, "ok", fields


def _theta_step(
    op: NonlinearOperator,
    solve: Callable[[sp.csr_matrix, np.ndarray], np.ndarray],
    T0: np.ndarray,
    t: float,
    dt: float,
    theta: float,
    step: int,
) -> tuple[np.ndarray, int]:
    """T of T - T0 = dt (theta F(T, t + dt) + (1 - theta) F(T0, t)) by Newton's method from
    T0, and the iterations it took."""
    F0 = op.rate(T0, t)[0] if theta < 1 else 0.0
    T = T0.copy()
    identity = sp.identity(op.n, format="csr")
    for iteration in range(1, STEP_MAXITER + 1):
        e = op.evaluate(T, t + dt)
        G = T - T0 - dt * (theta * e.R / e.c + (1 - theta) * F0)
        size = max(float(np.abs(T).max()), float(np.abs(T0).max()), 1e-300)
        J = identity - dt * theta * op.rate_jacobian(T, e)
        delta = solve(J, -G)
        T = T + delta
        if np.abs(delta).max() <= STEP_TOL * size and np.abs(G).max() <= 1e3 * STEP_TOL * size:
            return T, iteration
    raise RunFailed(
        "dt",
        f"Newton's method did not converge in {STEP_MAXITER} iterations at step {step + 1} "
        f"(t = {t:.4g}); take a smaller dt",
    )
