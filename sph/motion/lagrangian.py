"""Particles carried by a prescribed flow: the heat equation in the material frame.

With the velocity v(x, t) of ``velocity`` (``sph.problem.flows``) the state is the pair
(x, u), positions and temperatures, and

    dx_i/dt = v(x_i, t),    du_i/dt = (A(x) u + b(x, t))_i,

A(x) u + b the operator assembled over the particles at their current positions (their
ghosts rebuilt from them: mirror images of the walls, copies across periodic sides;
``sph.discretise.system.assemble``). Both are advanced by the same explicit Runge-Kutta tableau
(Butcher 2008, sec. 23), so the pair keeps the integrator's order: each stage
s moves the positions X_s = x + dt sum_j a_sj v(X_j, t_j) and the temperatures
U_s = u + dt sum_j a_sj (A(X_j) U_j + b(X_j, t_j)) together, and evaluates A at X_s.
The neighbours are found again at every stage (no skin: a stage's operator is the one of
its positions, exactly; with moves of CFL h a step, a skin that lasted a few steps would
hold two to three times the pairs, and the pair pass costs per candidate). A particle that crosses a periodic side is wrapped back into
the box. Volumes are constant, exact for the incompressible flows the key admits.

A stage needs only the product A(X_s) U_s + b: where ``sph.motion.fused`` covers the
run (a box with mirror ghosts, the pairwise operators, the built-in kernels) it is
computed in one compiled pass over the pairs without a matrix, equal to the assembled
product to round-off; elsewhere the operator is assembled (``sph.discretise.system``)
at every stage. ``meta["stage_rates"]`` says which, and why a run is assembled;
``meta["stage_s"]`` is the time the stages' rates took, ``meta["steps_s"]`` that of the
steps (the stored times' work aside). A ``shifting: lind`` step is fused alike
(``FusedRates.shift``). The stored times are assembled in either case
(their heat flows and disorder need the ghosts and the operator).

The step: ``dt: auto`` takes the smaller of dt_safety times the stability limit of the
operator at t = 0 and the advective limit CFL h / max |v| (a particle moves at most a
quarter of h a step, so its neighbours change gradually). The largest diagonal entry of
A at each step's first stage over its value at t = 0, s, is recorded (its largest:
``meta["stiffening"]``): a flow that packs particles raises it, and with it the
operator's spectral radius (for these M-matrix-like operators at most twice that entry),
which is taken to scale with s: with ``dt: auto``, once dt_safety x the limit at t = 0 / s
falls below the step, the rest of the stored interval is cut into equal steps of at most
that (``meta["dt_reduced"]`` counts the cuts, ``meta["dt_min"]`` is the smallest step),
so a run whose particles pile up keeps within its stability limit. A numeric ``dt`` is
taken as given.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from sph.discretise.assembly import LinearSystem, heat_flows
from sph.discretise.ghosts import Ghosts, make_ghosts
from sph.discretise.kernels import KERNELS, Kernel
from sph.discretise.operators import OPERATORS
from sph.discretise.particles import Particles, make_particles
from sph.discretise.system import assemble
from sph.integrate.integrators import INTEGRATORS
from sph.integrate.stability import spectrum_bounds
from sph.method import RunSpec, steps_to, time_step
from sph.motion.disorder import FIELDS, measure
from sph.motion.fused import FusedRates, fused_rates, unfused_reason
from sph.motion.shifting import shift
from sph.problem.bounds import max_principle_bound
from sph.problem.errors import SpecError
from sph.problem.method_keys import Method
from sph.problem.spec import AXES, Problem
from sph.result import Result, run_meta

CLEARANCE = 0.25  # a shift stops this many dx short of a wall
CFL = 0.25  # dt <= CFL h / max |v| (Monaghan 1992, sec. 10) with dt: auto
GROWTH_LIMIT = 10.0  # |u| beyond this many times the maximum-principle bound: diverged


def _periodic_axes(problem: Problem) -> list[int]:
    return [
        a
        for a in range(problem.dim)
        if problem.shape is None and problem.boundary[AXES[a] + "-"].periodic
    ]


def _wrap(x: np.ndarray, problem: Problem, axes: list[int]) -> np.ndarray:
    """Positions moved back into the box across its periodic sides (those outside only:
    a stage moves a few)."""
    for a in axes:
        lo, hi = problem.domain[a]
        out = np.flatnonzero((x[:, a] < lo) | (x[:, a] >= hi))
        if len(out):
            x[out, a] = lo + np.mod(x[out, a] - lo, hi - lo)
    return x


def _combined(dt: float, weights: tuple, slopes: list[np.ndarray]) -> np.ndarray:
    """dt sum_j b_j k_j, in place: the values of dt * sum(b * k for ...) (0 + a is a)."""
    out = weights[0] * slopes[0]
    for b, k in zip(weights[1:], slopes[1:]):
        out += b * k
    out *= dt
    return out


def _shifted(
    problem: Problem,
    method: Method,
    particles: Particles,
    u: np.ndarray,
    t: float,
    dt: float,
    axes: list[int],
    kernel: Kernel,
    fast: FusedRates | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Positions and field after a Fickian shift (``sph.motion.shifting``); a particle the
    shift would take within CLEARANCE dx of a wall (or out of the box) stays put. With
    ``fast`` (the run's fused stages) the shift is its compiled pass, equal to round-off."""
    assert problem.velocity is not None
    distance = float(np.abs(problem.velocity(particles.x, t)).max()) * dt
    if fast is not None:
        x, v = fast.shift(particles.x, u, t, distance)
    else:
        h = method.h_factor * particles.dx
        k = problem.material(particles.x)[0]
        ghosts = make_ghosts(problem, particles, method.ghosts, kernel.support * h, None, k)
        ghost_u = ghosts.rule @ u + ghosts.offsets(t)
        x, v = shift(
            particles.x, u, ghost_u, particles.volume, ghosts, kernel, h, particles.dx, distance
        )
    margin = CLEARANCE * particles.dx
    if problem.shape is not None:
        inside = problem.shape.sdf(x) < -margin
    else:
        inside = np.ones(len(x), dtype=bool)
        for a in range(problem.dim):
            if a not in axes:
                lo, hi = problem.domain[a]
                inside &= (x[:, a] > lo + margin) & (x[:, a] < hi - margin)
    x[~inside], v[~inside] = particles.x[~inside], u[~inside]
    return _wrap(x, problem, axes), v


def run_moving(spec: RunSpec, started: float, fused: bool = True) -> Result:
    """One run on moving particles (module docstring), as ``sph.run`` returns it;
    ``fused`` False assembles every stage, also where the fused rates cover the run."""
    problem, method = spec.problem, spec.method
    flow = problem.velocity
    assert flow is not None
    integrator = INTEGRATORS[method.integrator]
    assert integrator.tableau is not None  # sph.method refuses the others
    a_coef, b_coef, c_coef = integrator.tableau
    kernel = KERNELS[method.kernel]
    start = make_particles(problem, method.nx, method.jitter, method.seed, method.particles)
    h = method.h_factor * start.dx
    ghosts, system, n_pairs = assemble(problem, method, start)
    reason = unfused_reason(problem, method) if fused else "asked for"
    fast = fused_rates(problem, method, start.dx, start.volume) if reason is None else None
    build_s = time.perf_counter() - started
    axes = _periodic_axes(problem)
    moved = lambda x: dataclasses.replace(start, x=_wrap(x, problem, axes), centres=None)
    rho_A, growth = spectrum_bounds(system.A, OPERATORS[method.operator].self_adjoint)
    dt_limit = integrator.real_axis_limit / rho_A if rho_A > 0 else math.inf
    t_end = spec.t_end
    dt = time_step(method, dt_limit, t_end)
    if method.dt is None:  # the advective limit too: a particle moves at most CFL h a step
        speed = (
            float(np.abs(flow(start.x, 0.0)).max())
            if not flow.uses_time
            else max(float(np.abs(flow(start.x, t)).max()) for t in np.linspace(0, t_end, 9))
        )
        if speed > 0:
            dt = min(dt, CFL * h / speed)
    schedule = steps_to(t_end, dt, problem.output_times)
    if not schedule.steps <= method.max_steps:
        raise SpecError("max_steps", f"the run needs {schedule.steps} steps, above max_steps")
    diagonal0 = float(np.abs(system.A.diagonal()).max())
    x, u = start.x.copy(), problem.initial_values(start.x)
    u0 = u.copy()
    limit = GROWTH_LIMIT * max_principle_bound(problem, x, u, t_end)
    scale = limit if limit < sys.float_info.max else sys.float_info.max
    n_times = len(schedule.times)
    snapshots = np.full((n_times, len(u)), np.nan)
    positions = np.full((n_times, *x.shape), np.nan)
    disorder: dict[str, list[float]] = {name: [] for name in FIELDS}
    flows: dict[str, list[float]] = {}
    imbalance, stiffening, status, message, t, taken = 0.0, 1.0, "ok", "", 0.0, 0

    def store(k: int, particles: Particles, system: LinearSystem, ghosts: Ghosts) -> float:
        snapshots[k], positions[k] = u, particles.x
        measured = measure(particles.x, particles.volume, ghosts, kernel, h)
        for name, number in measured.items():
            disorder[name].append(number)
        booked, worst = heat_flows(system, u[None, :], np.array([schedule.times[k]]))
        for side, values in booked.items():
            flows.setdefault(side, []).append(float(values[0]))
        return worst

    stage_s = 0.0

    def rates(X: np.ndarray, U: np.ndarray, ts: float, reuse: bool) -> tuple[np.ndarray, ...]:
        """(dx/dt, du/dt, diag A) at the stage state (X, U) and time ts."""
        nonlocal stage_s
        begun = time.perf_counter()
        X = _wrap(X, problem, axes)
        if fast is not None:
            du, diagonal = fast(X, U, ts)
        else:
            here = dataclasses.replace(start, x=X, centres=None)
            stage = system if reuse else assemble(problem, method, here)[1]
            du, diagonal = stage.A @ U + stage.b_at(ts), stage.A.diagonal()
        stage_s += time.perf_counter() - begun
        return flow(X, ts), du, diagonal

    steps_s = 0.0  # the time of the steps, the stored times' work aside
    current, reduced, dt_taken = 1.0, 0, math.inf  # the last step's stiffening; steps cut
    for k, (count, dt) in enumerate(zip(schedule.counts, schedule.dts)):
        stepping = time.perf_counter()
        left, target = int(count), float(schedule.times[k])
        while left > 0:
            if method.dt is None and current > 1.0:  # the stiffened operator's limit
                allowed = method.dt_safety * dt_limit / current
                if allowed < dt:  # the rest of the interval in steps of at most allowed
                    left = math.ceil((target - t) / allowed)
                    dt = (target - t) / left
                    reduced += 1
            if taken >= method.max_steps:
                status = "failed"
                message = f"max_steps: {taken} steps taken before t = {target:.4g}"
                break
            slopes_x: list[np.ndarray] = []
            slopes_u: list[np.ndarray] = []
            for s, ts in enumerate(t + np.asarray(c_coef) * dt):
                X, U = x.copy(), u.copy()
                for j, a in enumerate(a_coef[s - 1] if s else ()):
                    if a != 0:  # X + 0 v is X
                        X += dt * a * slopes_x[j]
                        U += dt * a * slopes_u[j]
                vx, vu, diagonal = rates(X, U, float(ts), reuse=s == 0 and taken == 0)
                slopes_x.append(vx)
                slopes_u.append(vu)
                if s == 0:
                    current = float(np.abs(diagonal).max()) / diagonal0
                    stiffening = max(stiffening, current)
            x = _wrap(x + _combined(dt, b_coef, slopes_x), problem, axes)
            u = u + _combined(dt, b_coef, slopes_u)
            taken += 1
            dt_taken = min(dt_taken, dt)
            left -= 1
            t = target if left == 0 else t + dt
            if method.shifting == "lind":
                x, u = _shifted(problem, method, moved(x), u, t, dt, axes, kernel, fast)
            if not np.abs(u).max() <= scale:
                status = "diverged"
                message = f"diverged at step {taken} of {schedule.steps} (t = {t:.4g})"
                break
        steps_s += time.perf_counter() - stepping
        if status != "ok":
            break
        here = moved(x.copy())
        stored_ghosts, stored_system, _pairs = assemble(problem, method, here)
        imbalance = max(imbalance, store(k, here, stored_system, stored_ghosts))
    meta = run_meta(
        spec.mapping,
        started,
        dt=float(schedule.dts.max()),
        dt_min=min(schedule.dt_min, dt_taken),
        dt_limit=dt_limit,
        dt_reduced=reduced,
        spectral_radius=rho_A,
        max_real_eigenvalue=growth,
        steps=taken,
        t_end=t_end,
        n_particles=len(u),
        n_ghosts=len(ghosts),
        n_pairs=n_pairs,
        dx=start.dx,
        h=h,
        message=message,
        build_s=build_s,
        heat_imbalance=imbalance if status == "ok" else math.nan,
        stiffening=stiffening,
        stage_rates="fused" if fast is not None else f"assembled ({reason})",
        stage_s=stage_s,
        steps_s=steps_s,
        disorder=disorder,
        heat=[float(system.flow.capacity @ s) for s in snapshots] if system.flow else [],
        heat_initial=float(system.flow.capacity @ u0) if system.flow else math.nan,
        heat_scale=float(system.flow.capacity @ np.abs(u0)) if system.flow else math.nan,
        initial_range=[float(u0.min()), float(u0.max())],
    )
    return Result(
        x=x,
        u=u.copy(),
        volume=start.volume,
        times=schedule.times,
        snapshots=snapshots,
        status=status,
        meta=meta,
        heat_flow={  # NaN at the stored times a diverged run did not reach
            side: np.concatenate([v, np.full(n_times - len(v), np.nan)])
            for side, v in flows.items()
        },
        rho_c=system.flow.capacity / start.volume if system.flow is not None else None,
        positions=positions,
    )
