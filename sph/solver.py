"""One SPH heat-conduction run: particles, ghosts, neighbours, the fixed operator, time loop.

Particles do not move (a solid at rest), so positions, neighbour lists and kernel weights
are computed once and the run reduces to du/dt = A u + b (``sph.discretise.assembly``).
"""

from __future__ import annotations

import logging
import math
import os
import sys
import time
import warnings
from typing import Callable, Iterable, Mapping

import numpy as np
import scipy.sparse as sp

from sph.discretise.assembly import LinearSystem, heat_flows
from sph.discretise.ghosts import Ghosts, surface_rule
from sph.discretise.interfaces import RAY_RADIUS, box_fold, sectors_at
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.discretise.particles import Particles
from sph.discretise.probes import probe_map
from sph.discretise.system import assemble, method_particles
from sph.integrate.integrators import INTEGRATORS
from sph.integrate.krylov import Multigrid
from sph.integrate.sparse import max_abs
from sph.integrate.stability import spectrum_bounds
from sph.method import RunSpec, parse_spec, steps_to, time_step
from sph.problem.bounds import max_principle_bound
from sph.problem.errors import SpecError
from sph.problem.method_keys import Method
from sph.problem.spec import Regions
from sph.result import Result, run_meta
from sph.sizing import Estimate, estimate

log = logging.getLogger(__name__)
log.addHandler(logging.NullHandler())  # no bare copy of its warnings (Python's last resort)


class OperatorUnstableWarning(RuntimeWarning):
    """The assembled operator has a growing eigenmode (status ``operator_unstable``, or
    ``diverged``): issued, and logged on ``sph.solver``, before the first step."""


def growth_warning(operator: str, growth: float, t_end: float) -> str:
    """One line: max Re(lambda) = g, a mode grows 10x every ln(10) / g, and by
    exp(g t_end) = 10^(g t_end / ln 10) over the run."""
    decades = growth * t_end / math.log(10)
    return (
        f"operator {operator} has a growing eigenmode: max Re(lambda) = {growth:.3e}, a mode "
        f"grows 10x in t = {math.log(10) / growth:.3g} (by 10^{decades:.3g} over t_end = "
        f"{t_end:g})"
    )


GROWTH_LIMIT = 10.0  # |u| beyond this many times the maximum-principle bound: diverged


def build_system(spec: RunSpec) -> tuple[Particles, Ghosts, LinearSystem, int]:
    """Particles, ghosts, and the assembled du/dt = A u + b (with its boundary heat-flow
    map, ``system.flow``); also the neighbour-pair count."""
    method = spec.method
    particles = method_particles(spec.problem, method)
    return (particles, *assemble(spec.problem, method, particles))


def heat_flow_note(system: LinearSystem, method: Method) -> dict[str, str]:
    """``{"heat_flow_note": why}`` when the heat flows are not reported (an operator whose
    map is not a sum of pair fluxes), else nothing."""
    if system.flow is None or system.flow.known:
        return {}
    return {
        "heat_flow_note": f"{method.operator}: its map is a product of two pair maps "
        "(a gradient, then a divergence), not a sum of two-point fluxes, so the heat "
        "crossing each side is not computed: heat_flow is empty and heat_imbalance NaN "
        "(every side is periodic, so no heat leaves the domain)"
    }


def _progress(steps: int, work: float, wanted: bool | None) -> Iterable[int]:
    """A tqdm bar over the steps when wanted (None: only on a terminal and for a run that
    should take more than a couple of seconds, ``work`` pair updates at ~5e8 per second)."""
    if wanted is None:
        wanted = sys.stderr.isatty() and work / 5e8 > 2.0
    if not wanted:
        return range(1, steps + 1)
    from tqdm import tqdm

    return tqdm(range(1, steps + 1), desc="sph", unit="step", mininterval=0.5, leave=False)


def machine_memory() -> float:
    """Physical memory of this machine in bytes (inf where the OS does not say)."""
    try:
        return float(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return math.inf


def refuse_oversize(size: Estimate, spec: RunSpec) -> None:
    """Refuse, before any work, a run that cannot be computed: one whose support holds no
    neighbour, whose operator overflows, that this machine cannot hold or that would take
    more than ``max_steps`` steps; the message gives the estimate that says so."""
    method = spec.method
    if size.n_pairs == 0:
        raise SpecError(
            "h_factor",
            f"the kernel support ({method.h_factor:g} x its radius in "
            f"h) holds no neighbour at dx = {size.dx:g}; raise h_factor",
        )
    if size.dt_limit == 0:
        key = "diffusivity" if spec.problem.diffusivity is not None else "conductivity"
        raise SpecError(
            key,
            f"the operator's entries overflow (lambda / dx^2 beyond "
            f"floating point at dx = {size.dx:g})",
        )
    memory = machine_memory()
    if size.memory_bytes > memory:
        raise SpecError(
            "nx",
            f"the run needs about {size.memory_bytes / 2**30:.3g} GiB "
            f"({size.n_particles:.3g} particles, {size.n_pairs:.3g} neighbour "
            f"pairs) and this machine has {memory / 2**30:.3g} GiB; lower nx "
            f"or h_factor",
        )
    # size.steps is an upper bound (its dt limit a lower bound, within a factor 2)
    refuse_steps(
        size.steps if method.dt is not None else size.steps / 2,
        size.dt,
        method,
        exact=method.dt is not None,
    )
    if method.max_wall_s is not None and not size.seconds <= method.max_wall_s:
        raise SpecError(
            "max_wall_s",
            f"the run is expected to take about {size.seconds:.3g} s ({size.steps:.3g} "
            f"steps), above max_wall_s = {method.max_wall_s:g} s; raise max_wall_s "
            "(--max-wall), or ask for fewer steps or particles",
        )


class OutOfTime(SpecError):
    """A run stopped past its wall-time limit (``max_wall_s``): its status is ``failed``."""


def check_wall(method: Method, started: float, taken: int, steps: int, t: float) -> None:
    """Stop a run (:class:`OutOfTime`) once it has taken more than ``max_wall_s`` seconds
    since it started; checked before every step when the spec sets ``max_wall_s``."""
    spent = time.perf_counter() - started
    if method.max_wall_s is not None and spent > method.max_wall_s:
        raise OutOfTime(
            "max_wall_s",
            f"stopped after {spent:.3g} s, above max_wall_s = {method.max_wall_s:g} s, at "
            f"step {taken} of {steps} (t = {t:.4g})",
        )


def refuse_steps(steps: float, dt: float, method: Method, exact: bool = True) -> None:
    """Refuse a run needing more than ``max_steps`` steps (``exact``: else at least so many)."""
    if not steps <= method.max_steps:
        raise SpecError(
            "max_steps",
            f"the run needs {'' if exact else 'at least '}{steps:.3g} "
            f"steps (dt {dt:.3g}), above max_steps = {method.max_steps}; "
            f"raise max_steps, a larger dt or a shorter t_end",
        )


def failed(spec: RunSpec, error: Exception, started: float) -> Result:
    """The result of a run the solver refused for its particles (status ``failed``)."""
    dim = spec.problem.dim
    meta = run_meta(spec.mapping, started, message=str(error), n_particles=0)
    return Result(
        x=np.zeros((0, dim)),
        u=np.zeros(0),
        volume=np.zeros(0),
        times=np.zeros(0),
        snapshots=np.zeros((0, 0)),
        status="failed",
        meta=meta,
    )


def run(spec: Mapping | RunSpec, progress: bool | None = None) -> Result:
    """Run one simulation: ``spec`` is a mapping of run-spec keys (every key, its default
    and meaning: docs/run-spec.md) or a parsed RunSpec.

    Returns a :class:`sph.Result`: ``x`` (N, dim) particle positions, ``u`` (N,) the field
    at the final time, ``volume`` (N,), ``times`` the stored times (the output_times and
    the final time; t = 0 only when output_times lists 0), ``snapshots`` (len(times), N),
    ``status`` and ``meta`` (the spec with defaults, dt, steps, counts, versions, wall time,
    ``message``). Statuses: ``ok``; ``dt_above_limit`` (not stepped: dt is above the
    stability limit); ``diverged`` (non-finite or far beyond the maximum-principle bound);
    ``operator_unstable`` (stepped, but the operator has a growing mode, which is said
    before the first step: a WARNING on ``sph.solver`` and an
    :class:`OperatorUnstableWarning`); ``failed`` (the
    solver refused these particles, e.g. too few neighbours for ``corrected``; the reason
    is ``meta["message"]``). A spec that is invalid, or a run this machine cannot hold or
    that needs more than ``max_steps`` steps, raises :class:`sph.SpecError` naming the key.

    ``progress``: show a progress bar (default: on a terminal, for runs of seconds or more).
    A run that takes more than ``max_wall_s`` stops with status ``failed``.
    """
    started = time.perf_counter()
    spec = parse_spec(spec)
    try:
        return _run(spec, progress, started)
    except OutOfTime as err:
        return failed(spec, err, started)


def _run(spec: RunSpec, progress: bool | None, started: float) -> Result:
    problem, method = spec.problem, spec.method
    integrator = INTEGRATORS[method.integrator]
    try:
        size = estimate(spec)
    except SpecError as err:
        return failed(spec, err, started)
    refuse_oversize(size, spec)
    if problem.phase is not None:  # a phase change: the enthalpy method
        from sph.nonlinear.operator import NotPositive
        from sph.nonlinear.phase import run_phase
        from sph.nonlinear.run import RunFailed

        try:
            return run_phase(spec, started)
        except (RunFailed, NotPositive) as err:
            return failed(spec, err, started)
    if problem.nonlinear or problem.radiates:  # the nonlinear run on the fixed geometry
        from sph.nonlinear.operator import NotPositive
        from sph.nonlinear.run import RunFailed, run_nonlinear

        try:
            return run_nonlinear(spec, started)
        except (RunFailed, NotPositive) as err:
            return failed(spec, err, started)
    if problem.velocity is not None:  # particles carried by the flow
        from sph.motion.lagrangian import run_moving

        return run_moving(spec, started)
    try:
        particles, ghosts, system, n_pairs = build_system(spec)
        u = problem.initial_values(particles.x)
    except SpecError as err:
        return failed(spec, err, started)
    build_s = time.perf_counter() - started
    probe = _probe_map(spec, particles, ghosts)
    if problem.steady:
        return _steady(spec, particles, ghosts, system, n_pairs, probe, started, build_s)

    rho_A, growth = spectrum_bounds(system.A, OPERATORS[method.operator].self_adjoint)
    dt_limit = integrator.real_axis_limit / rho_A if rho_A > 0 else math.inf
    dt = time_step(method, dt_limit, spec.t_end)
    t_end = spec.t_end
    refuse_steps(t_end / dt, dt, method)
    schedule = steps_to(t_end, dt, problem.output_times)
    refuse_steps(schedule.steps, dt, method)  # one more per output time off the steps of dt
    status, message = "ok", ""
    if growth > 1e-6 * rho_A:  # said before any step: the CLI, a script and a run log
        status = "operator_unstable"
        message = f"operator has a growing eigenmode, max Re(lambda) = {growth:.3e}"
        text = growth_warning(method.operator, growth, t_end)
        log.warning(text)
        warnings.warn(text, OperatorUnstableWarning, stacklevel=2)
    steps, dt_used = schedule.steps, schedule.dt
    snapshots = np.full((len(schedule.times), len(u)), np.nan)
    failed_step = None
    if dt_used > dt_limit * (1 + 1e-9):
        status = "dt_above_limit"
        message = (
            f"dt = {dt_used:.4g} is above the stability limit {dt_limit:.4g} of {method.integrator}"
        )
    else:
        bound = max_principle_bound(problem, particles.x, u, t_end)
        scale = (
            GROWTH_LIMIT * bound
            if bound < sys.float_info.max / GROWTH_LIMIT
            else sys.float_info.max
        )
        first = schedule.counts > 0
        stepper = integrator.stepper(system, float(schedule.dts[first][0]))
        ends = np.cumsum(schedule.counts)  # the step after which each stored time is reached
        interval = 0
        while interval < len(ends) and ends[interval] == 0:  # a stored t = 0
            snapshots[interval] = u
            interval += 1
        timed = method.max_wall_s is not None
        for n in _progress(steps, steps * system.A.nnz * integrator.stages, progress):
            if timed:
                check_wall(method, started, n - 1, steps, stepper.t)
            u = stepper.step(u)
            if not max_abs(u) <= scale:  # beyond the bound, or not finite (inf, nan)
                status, failed_step = "diverged", n
                message = f"diverged at step {n} of {steps} (t = {stepper.t:.4g})" + (
                    f"; {message}" if message else ""
                )  # e.g. the growing eigenmode found before
                break
            if ends[interval] == n:  # a stored time: land on it exactly, go on with the next step
                snapshots[interval] = u
                stepper.t = float(schedule.times[interval])
                interval += 1
                if interval < len(ends):
                    stepper.retime(float(schedule.dts[interval]))
    if message:
        log.info(message)  # also in meta["message"], which callers report
    meta = run_meta(
        spec.mapping,
        started,
        dt=dt_used,
        dt_min=schedule.dt_min,
        dt_requested=method.dt,
        dt_limit=dt_limit,
        spectral_radius=rho_A,
        max_real_eigenvalue=growth,
        steps=steps,
        t_end=t_end,
        n_particles=len(u),
        n_ghosts=len(ghosts),
        n_pairs=n_pairs,
        dx=particles.dx,
        h=method.h_factor * particles.dx,
        dx_min=particles.finest,
        h_min=method.h_factor * particles.finest,
        failed_step=failed_step,
        message=message,
        build_s=build_s,
    )
    final = u if status == "diverged" else snapshots[-1]
    times = schedule.times
    flows, meta["heat_imbalance"] = heat_flows(system, snapshots, times)
    meta.update(heat_flow_note(system, method))
    return Result(
        x=particles.x,
        u=final.copy(),
        volume=particles.volume,
        times=times,
        snapshots=snapshots,
        status=status,
        meta=meta,
        probes=_probe_values(probe, snapshots, times),
        heat_flow=flows,
        rho_c=system.flow.capacity / particles.volume if system.flow is not None else None,
    )


STEADY_TOL = 1e-10  # relative residual |A u + b| / (|A| |u| + |b|) (max norms) of an ok steady run

# the probes' names and their map u(probes) = P u + Q offsets(t) (_probe_map)
Probe = tuple[tuple[str, ...], sp.csr_matrix, sp.csr_matrix, Callable[[float], np.ndarray]]


def _probe_map(spec: RunSpec, particles: Particles, ghosts: Ghosts) -> Probe:
    """The probes' names and their affine map u(probes) = P u + Q offsets(t) (``offsets``
    the ghosts' offsets, then the wall data of the probes on a shape's wall)."""
    problem = spec.problem
    names, points = problem.probe_points()
    h: float | np.ndarray = spec.method.h_factor * particles.dx
    if particles.graded and names:  # the smoothing length of the particle nearest each probe
        from scipy.spatial import cKDTree

        nearest = cKDTree(particles.x).query(points)[1]
        h = np.asarray(particles.h(spec.method.h_factor))[nearest]
    kernel = KERNELS[spec.method.kernel]
    materials, through = None, None
    if problem.conductivity.constant is None and names:  # fit within each material
        materials = (problem.material(points)[0], problem.material(particles.x)[0])
    if (
        isinstance(problem.conductivity, Regions)
        and all(value.constant is not None for _n, _w, value in problem.conductivity.regions)
        and names
    ):  # the materials that meet at each probe (the modes take one k per material)
        fold, h_points = box_fold(problem), np.broadcast_to(h, (len(points),))
        through = [
            sectors_at(problem.conductivity, p, RAY_RADIUS * hp, fold)
            for p, hp in zip(points, h_points)
        ]
    P, Q = probe_map(names, points, particles.x, ghosts, kernel, h, materials, through)
    if problem.shape is None or not names:
        return names, P, Q, ghosts.offsets
    wall, normal, _part = problem.shape.project(points)
    on_wall = np.flatnonzero(np.abs(problem.shape.sdf(points)) <= 1e-9 * problem.shape.scale)
    P, Q, rule = P.tolil(), sp.hstack([Q, sp.csr_matrix((len(names), len(on_wall)))]).tolil(), None
    if len(on_wall):
        # the surface value of the discrete two-point balance: the mean of a ghost half a
        # spacing beyond the wall and its image inside, (u_g + u_I) / 2
        k = problem.material(particles.x)[0]
        rule = surface_rule(
            problem, particles, wall[on_wall], normal[on_wall], kernel.support * h, k
        )
        surface, coefficient = rule.surface()
        P[on_wall] = surface
        Q[on_wall] = sp.hstack([sp.csr_matrix((len(on_wall), len(ghosts))), sp.diags(coefficient)])
    data = rule.data(problem) if rule is not None else None
    offsets = (
        (lambda t: np.concatenate([ghosts.offsets(t), data.values(t)]))
        if data is not None
        else ghosts.offsets
    )
    return names, P.tocsr(), Q.tocsr(), offsets


def _probe_values(probe: Probe, snapshots: np.ndarray, times: np.ndarray) -> dict[str, np.ndarray]:
    names, P, Q, offsets = probe
    if not names:
        return {}
    at = [0.0 if t == math.inf else t for t in times]
    values = np.column_stack([P @ u + Q @ offsets(t) for u, t in zip(snapshots, at)])
    return {name: values[k] for k, name in enumerate(names)}


# steady_solver auto: SuperLU up to this many particles, pyamg beyond. In 3D SuperLU's fill
# grows fast: on ISO 10211 case 4 it took 0.48 s at 2916 particles, 2.4 s at 6248 and 16.7 s
# at 12928, the multigrid 0.12 s, 0.17 s and 0.42 s (equal to 1.4e-13).
DIRECT_LIMIT = {1: 50_000, 2: 50_000, 3: 2_000}
AMG_MAXITER = 500  # the multigrid's iterations at most (its stopping rule: sph.integrate.krylov.SOLVE_TOL, 1e-12)


def _amg(A: sp.csr_matrix, b: np.ndarray) -> tuple[np.ndarray, int]:
    """-A u = b by BiCGStab preconditioned with classical algebraic multigrid
    (``sph.integrate.krylov.Multigrid``): -A is an M-matrix-like, nearly symmetric operator."""
    solver = Multigrid(-A, maxiter=AMG_MAXITER)
    return solver.solve(b), solver.iterations[-1]


def _relative_residual(A: sp.csr_matrix, b: np.ndarray, u: np.ndarray) -> float:
    """max|A u + b| / (max row sum|A| max|u| + max|b|), 0 for a zero problem."""
    scale = abs(A).sum(axis=1).max() * np.abs(u).max() + np.abs(b).max()
    return float(np.abs(A @ u + b).max() / scale) if scale > 0 else 0.0


def _steady(
    spec: RunSpec,
    particles: Particles,
    ghosts: Ghosts,
    system: LinearSystem,
    n_pairs: int,
    probe: Probe,
    started: float,
    build_s: float,
) -> Result:
    """The steady state A u + b = 0: a sparse direct solve (SuperLU) or algebraic multigrid,
    on request (``steady_solver``) or, for ``auto``, the multigrid above DIRECT_LIMIT
    particles (by dimension), and SuperLU where the multigrid leaves a residual above
    STEADY_TOL; ``ok`` when the relative residual is below STEADY_TOL."""
    from scipy.sparse.linalg import spsolve

    A, b = system.A, system.b
    solver, iterations = spec.method.steady_solver, None
    may_fall_back = solver == "auto"
    if solver == "auto":
        solver = "direct" if len(b) <= DIRECT_LIMIT[spec.problem.dim] else "amg"
    if solver == "amg":
        u, iterations = _amg(A, b)
        residual = _relative_residual(A, b, u)
        if may_fall_back and not residual <= STEADY_TOL:
            log.info(
                "steady: the multigrid left a relative residual %.2e after %d iterations; "
                "solving directly",
                residual,
                iterations,
            )
            solver, iterations = "direct", None
    if solver == "direct":
        with np.errstate(all="ignore"):
            u = spsolve(A.tocsc(), -b)
        residual = _relative_residual(A, b, u)
    status, message = "ok", ""
    if not (np.all(np.isfinite(u)) and residual <= STEADY_TOL):
        status = "failed"
        message = (
            f"t_end: the steady solve ({solver}) left a relative residual {residual:.2e} "
            f"above {STEADY_TOL:g} (a singular or ill-conditioned operator"
            + ("; try steady_solver: direct)" if solver == "amg" else ")")
        )
    snapshots = u[None, :]
    meta = run_meta(
        spec.mapping,
        started,
        dt=math.nan,
        dt_requested=None,
        dt_limit=math.nan,
        steps=0,
        t_end=math.inf,
        n_particles=len(u),
        n_ghosts=len(ghosts),
        n_pairs=n_pairs,
        dx=particles.dx,
        h=spec.method.h_factor * particles.dx,
        dx_min=particles.finest,
        h_min=spec.method.h_factor * particles.finest,
        residual=residual,
        steady_solver=solver,
        iterations=iterations,
        failed_step=None,
        message=message,
        build_s=build_s,
    )
    times = np.array([math.inf])
    flows, meta["heat_imbalance"] = heat_flows(system, snapshots, times)
    meta.update(heat_flow_note(system, spec.method))
    return Result(
        x=particles.x,
        u=u.copy(),
        volume=particles.volume,
        times=times,
        snapshots=snapshots,
        status=status,
        meta=meta,
        probes=_probe_values(probe, snapshots, times),
        heat_flow=flows,
        rho_c=system.flow.capacity / particles.volume if system.flow is not None else None,
    )
