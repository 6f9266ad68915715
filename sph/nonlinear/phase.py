"""One run of a material that changes phase, by the enthalpy method (explicit; Voller &
Cross 1981, Voller 1990): the state is the volumetric enthalpy H of each particle,

    dH_i/dt = R_i(T(H), t),   T = T(H) (``sph.nonlinear.enthalpy``),

R the heat rate per unit volume of the conduction operator at the temperatures T(H):

* a conductivity independent of T: the linear run's system du/dt = A u + b(t)
  (``sph.discretise.system.assemble``: every operator, wall, material region and cut cell
  of the linear runs), R = rho C (A T + b), rho C of the particles as that system takes
  them (with ``materials`` the cut cells' means);
* a conductivity of T: the nonlinear operator's R(T, t) on the fixed pair geometry
  (``sph.nonlinear.operator``, with its walls and pair rules).

A conservative operator exchanges heat in antisymmetric pairs, so each step changes the
total enthalpy sum_i V_i H_i by what crosses the walls and what the source makes only:
with insulated walls it is constant to round-off (``meta["enthalpy_total"]`` gives it at
each stored time, ``meta["enthalpy_initial"]`` at t = 0).

Steps: euler, heun or rk4 (``run.explicit``) with the limit real_axis_limit / rho taken
at every step. dR/dH = dR/dT diag(dT/dH) has the eigenvalues of diag(dT/dH) dR/dT, the
operator's rows scaled by dT/dH = 1 / C_eff, C_eff = dH/dT the effective heat capacity
(rho C on the solid and liquid branches, rho C + rho L / (T_l - T_s) in a mushy range,
infinite on an isothermal plateau). The bound takes C_eff = rho C at every particle,
the smallest it can be: dT/dH <= 1 / (rho C) is T(H)'s Lipschitz constant, and with it
a forward-Euler step H_i + dt R_i is nondecreasing in every H_j (a monotone scheme, so
T keeps within the range of its initial and wall values). The C_eff of the current state
would allow far longer steps where every particle is mushy, but a particle that leaves
the mushy range within such a step overshoots: a slab at 0.99 inside the range
[-1, 1] with L = 100, whose wall is put at 3, took a first step 55 times the rho C limit
and its first particle reached T = 89. For the linear system rho is rho(A) for a
self-adjoint operator (V rho C A symmetric; the linear run's estimate, by Lanczos or
ARPACK), else Gershgorin's max_i sum_j |A_ij|; for the nonlinear operator its Gershgorin
bound at the current k. On a plateau or in a mushy range dT/dH is smaller, so these
bound the enthalpy system's spectral radius too, and where some particle is solid or
liquid they are that of the same material without the latent heat. Crank-Nicolson is
refused: T(H) has corners at the solidus and liquidus (on an isothermal change dT/dH
jumps from 1 / (rho C) to 0), where Newton's method on the implicit step need not
converge.

The result holds T at the stored times (``u``, ``snapshots``), H (``Result.enthalpy``) and
the liquid fraction f(H) (``Result.liquid_fraction``), and the heat flows of the
operator at each stored state (for the linear system its own flow map: the same pairs).
"""

from __future__ import annotations

import math
import time
from typing import Callable

import numpy as np

from sph.discretise.assembly import heat_flows
from sph.discretise.ghosts import GHOSTS
from sph.discretise.operators import OPERATORS
from sph.discretise.particles import Particles, make_particles
from sph.discretise.system import assemble, pair_geometry
from sph.integrate.stability import gershgorin, spectrum_bounds
from sph.method import RunSpec
from sph.nonlinear.enthalpy import EnthalpyMap
from sph.nonlinear.operator import NonlinearOperator, NotPositive
from sph.nonlinear.run import RunFailed, explicit, nonlinear_heat_flows, wall_conductivity
from sph.problem.errors import SpecError
from sph.result import Result, run_meta

Rate = Callable[[np.ndarray, float], tuple[np.ndarray, float]]
Flows = Callable[[np.ndarray, np.ndarray], tuple[dict[str, np.ndarray], float]]


def _particles(spec: RunSpec) -> Particles:
    method = spec.method
    return make_particles(
        spec.problem,
        method.nx,
        method.jitter,
        method.seed,
        method.particles,
        method.resolution,
        GHOSTS[method.ghosts].clearance,
    )


def _linear(
    spec: RunSpec, particles: Particles
) -> tuple[np.ndarray, Callable[[EnthalpyMap], Rate], Flows, dict]:
    """rho C, the rate of H and the heat flows by the linear run's system."""
    problem, method = spec.problem, spec.method
    ghosts, system, n_pairs = assemble(problem, method, particles)
    assert system.flow is not None  # assemble gives every system its flow map
    c = system.flow.capacity / particles.volume
    A = system.A
    self_adjoint = OPERATORS[method.operator].self_adjoint
    rho = spectrum_bounds(A, True)[0] if self_adjoint else float(gershgorin(A)[0])

    def rate_of(emap: EnthalpyMap) -> Rate:
        def rate(H: np.ndarray, t: float) -> tuple[np.ndarray, float]:
            return c * (A @ emap.temperature(H) + system.b_at(t)), rho

        return rate

    def flows(snapshots: np.ndarray, times: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
        return heat_flows(system, snapshots, times)

    common = dict(n_ghosts=len(ghosts), n_pairs=n_pairs, spectral_bound=rho)
    return c, rate_of, flows, common


def _nonlinear(
    spec: RunSpec, particles: Particles, T0: np.ndarray
) -> tuple[np.ndarray, Callable[[EnthalpyMap], Rate], Flows, dict]:
    """rho C, the rate of H and the heat flows by the nonlinear operator (k of T)."""
    geometry = pair_geometry(
        spec.problem, spec.method, particles, wall_conductivity(spec, particles)
    )
    op = NonlinearOperator(spec.problem, spec.method, geometry)
    c = op.capacity(T0)  # rho and C do not depend on T here (sph.problem.spec)

    def rate_of(emap: EnthalpyMap) -> Rate:
        def rate(H: np.ndarray, t: float) -> tuple[np.ndarray, float]:
            e = op.evaluate(emap.temperature(H), t)
            return e.R, op.bound(e)  # C_eff = rho C (module docstring)

        return rate

    def flows(snapshots: np.ndarray, times: np.ndarray) -> tuple[dict[str, np.ndarray], float]:
        return nonlinear_heat_flows(op, snapshots, times)

    common = dict(
        n_ghosts=len(geometry.ghosts),
        n_pairs=len(geometry.row),
        pair_conductivity=spec.method.pair_conductivity,
    )
    return c, rate_of, flows, common


def run_phase(spec: RunSpec, started: float) -> Result:
    """The run of ``spec``, whose material changes phase (module docstring)."""
    problem = spec.problem
    try:
        particles = _particles(spec)
        T0 = problem.initial_values(particles.x)
        nonlinear = problem.nonlinear or problem.radiates
        route = _nonlinear(spec, particles, T0) if nonlinear else _linear(spec, particles)
    except NotPositive:
        raise
    except SpecError as err:  # refused for these particles (too few neighbours, ...)
        raise RunFailed("", str(err)) from None
    c, rate_of, flows_of, common = route
    rho = problem.density(particles.x)  # independent of T (sph.problem.spec)
    L, solidus, liquidus = problem.phase_values(particles.x)
    emap = EnthalpyMap.of(c, rho, L, solidus, liquidus)
    H0 = emap.enthalpy(T0)
    build_s = time.perf_counter() - started
    times, snapshots, status, fields = explicit(spec, rate_of(emap), H0, started)
    H = snapshots[-1] if status == "ok" else fields.pop("last")
    fields.pop("last", None)
    temperatures = emap.temperature(snapshots)
    volume = particles.volume
    meta = run_meta(
        spec.mapping,
        started,
        n_particles=len(T0),
        dx=particles.dx,
        h=spec.method.h_factor * particles.dx,
        dx_min=particles.finest,
        h_min=spec.method.h_factor * particles.finest,
        build_s=build_s,
        enthalpy_initial=float(H0 @ volume),
        enthalpy_total=[float(h @ volume) for h in snapshots],
        **common,
        **fields,
    )
    flows: dict[str, np.ndarray] = {}
    meta["heat_imbalance"] = math.nan
    if status == "ok":
        flows, meta["heat_imbalance"] = flows_of(temperatures, times)
    return Result(
        x=particles.x,
        u=emap.temperature(H),
        volume=volume,
        times=times,
        snapshots=temperatures,
        status=status,
        meta=meta,
        heat_flow=flows,
        rho_c=c,
        enthalpy=snapshots,
        liquid_fraction=emap.fraction(snapshots),
    )
