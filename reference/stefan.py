"""The two-phase Stefan problem on a half-line: Neumann's similarity solution.

A material at rest fills x > 0, all of it at T_0 on one side of its melting temperature
T_m (solid below it, liquid above); from t = 0 the wall x = 0 is held at T_w on the other
side. The phase the wall makes (phase 1: liquid when T_w > T_m, melting; solid when
T_w < T_m, freezing) fills 0 < x < X(t), the initial phase (phase 2) x > X(t). In each
phase T_t = alpha_p T_xx with alpha_p = k_p / (rho C_p); at the front T = T_m, and the
front moves by the heat balance across it (the Stefan condition): for melting the heat
arriving from phase 1 minus the heat going on into phase 2 melts rho L dX/dt,

    rho L dX/dt = -k_1 T_x(X-, t) + k_2 T_x(X+, t),

and for freezing, the same with the signs of the temperature differences turned over
(T -> 2 T_m - T maps one onto the other, the latent heat released instead of absorbed).

No length enters the problem, so T depends on x / sqrt(t) alone and the front is
X(t) = 2 lambda sqrt(alpha_1 t). With eta = x / (2 sqrt(alpha_p t)) the similarity
solutions of the heat equation are erf(eta) and erfc(eta); those that take T_w at x = 0,
T_0 as x -> inf (and at t = 0) and T_m at the front are

    T_1(x, t) = T_w + (T_m - T_w) erf(x / (2 sqrt(alpha_1 t))) / erf(lambda),       x < X,
    T_2(x, t) = T_0 + (T_m - T_0) erfc(x / (2 sqrt(alpha_2 t))) / erfc(nu lambda),  x > X,

nu = sqrt(alpha_1 / alpha_2) (so that X / (2 sqrt(alpha_2 t)) = nu lambda). At the front
T_1,x = (T_m - T_w) exp(-lambda^2) / (sqrt(pi alpha_1 t) erf(lambda)) and
T_2,x = -(T_m - T_0) exp(-nu^2 lambda^2) / (sqrt(pi alpha_2 t) erfc(nu lambda)), and
dX/dt = lambda sqrt(alpha_1 / t). Put into the Stefan condition, divided by
rho sqrt(alpha_1 / t) (k_1 / sqrt(alpha_1) = rho C_1 sqrt(alpha_1),
k_2 / sqrt(alpha_2) = rho C_2 sqrt(alpha_1) / nu), t drops out:

    St_1 exp(-lambda^2) / erf(lambda) - St_2 exp(-nu^2 lambda^2) / (nu erfc(nu lambda))
        = sqrt(pi) lambda,

with the Stefan numbers St_1 = C_1 |T_w - T_m| / L and St_2 = C_2 |T_m - T_0| / L (the
same equation for freezing). The left side falls strictly from +inf (lambda -> 0) to -inf
(lambda -> inf): its first term falls, exp(-y^2) / erfc(y) = 1 / erfcx(y) rises, so the
root is unique; it is bracketed by halving and doubling from 1 and found by Brent's method
(scipy.optimize.brentq) to 1e-15. The second term is 1 / erfcx, which does not underflow.
The one-phase problem (T_0 = T_m, St_2 = 0: phase 2 stays at T_m) is the special case
lambda exp(lambda^2) erf(lambda) = St_1 / sqrt(pi): lambda = 0.6201 at St_1 = 1.

This module's set-up: a box whose side x- holds the constant T_w (dirichlet), whose side
x+ is insulated or held at T_0 (the far end), every other side insulated or periodic; a
constant initial T_0; the top-level ``latent_heat`` with ``melting_temperature`` (an
isothermal change); a constant density and heat capacity, a conductivity constant or of
T alone and constant in each phase (e.g. ``where(T < 0, 2, 1)``: k_1 and k_2 are read from
the expression over each phase's temperatures); no source. The half-line is a finite box,
so the far end must not be felt: a problem whose front reaches x+ by the last time, or
whose phase 2 differs from T_0 at x+ by more than TAIL of |T_w - T_0| there (the erfc
tail, ``meta["far_tail"]``), is refused. Anything else is refused naming its key.

``meta``: ``lambda``, ``front`` (X at each time), ``stefan`` (St_1, St_2), ``nu``,
``alpha`` (alpha_1, alpha_2), ``melting`` (True: phase 1 is the liquid), ``far_tail``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.optimize import brentq
from scipy.special import erf, erfc, erfcx

from reference.common import Solution, finite_solution
from sph.problem.errors import SpecError
from sph.problem.spec import Problem, Regions

PHASE = True  # poses a problem with a phase change (reference.field)
TAIL = 1e-6  # phase 2's departure from T_0 at the far end, relative to |T_w - T_0|
SAMPLES = 33  # temperatures per phase at which a conductivity of T must be constant
CONSTANT = 1e-12  # ... to this relative spread
XTOL = 1e-15


def defaults(problem: Problem) -> dict:
    return {}


def _g(lam: float, st1: float, st2: float, nu: float) -> float:
    """The transcendental equation's left side minus its right (module docstring)."""
    return (
        st1 * math.exp(-lam * lam) / math.erf(lam)
        - (st2 / nu) / float(erfcx(nu * lam))
        - math.sqrt(math.pi) * lam
    )


def neumann_lambda(st1: float, st2: float = 0.0, nu: float = 1.0) -> float:
    """lambda of X = 2 lambda sqrt(alpha_1 t) for the Stefan numbers St_1 > 0 (the wall's
    phase), St_2 >= 0 (the initial phase) and nu = sqrt(alpha_1 / alpha_2) > 0."""
    if not (st1 > 0 and st2 >= 0 and nu > 0):
        raise ValueError(f"needs St_1 > 0, St_2 >= 0, nu > 0; got {st1}, {st2}, {nu}")
    lo, hi = 1.0, 1.0
    while _g(lo, st1, st2, nu) <= 0:
        lo /= 2
    while _g(hi, st1, st2, nu) >= 0:
        hi *= 2
    return float(brentq(_g, lo, hi, args=(st1, st2, nu), xtol=XTOL, rtol=4 * np.finfo(float).eps))


@dataclass(frozen=True)
class Neumann:
    """Neumann's solution of the module docstring for the wall at x = a."""

    T_w: float
    T_0: float
    T_m: float
    alpha1: float
    alpha2: float
    lam: float
    a: float = 0.0

    @property
    def nu(self) -> float:
        return math.sqrt(self.alpha1 / self.alpha2)

    def front(self, t: np.ndarray | float) -> np.ndarray:
        """X(t) = a + 2 lambda sqrt(alpha_1 t)."""
        return self.a + 2 * self.lam * np.sqrt(self.alpha1 * np.asarray(t, dtype=float))

    def temperature(self, x: np.ndarray, t: float) -> np.ndarray:
        """T(x, t); T_0 everywhere beyond the wall at t = 0."""
        s = np.asarray(x, dtype=float) - self.a
        if t <= 0:
            return np.where(s > 0, self.T_0, self.T_w)
        one = self.T_w + (self.T_m - self.T_w) * erf(s / (2 * np.sqrt(self.alpha1 * t))) / erf(
            self.lam
        )
        two = self.T_0 + (self.T_m - self.T_0) * erfc(s / (2 * np.sqrt(self.alpha2 * t))) / erfc(
            self.nu * self.lam
        )
        return np.where(s < self.front(t) - self.a, one, two)

    def tail(self, x: float, t: float) -> float:
        """|T_2(x, t) - T_0| / |T_w - T_0|: how much of the front's heat reaches x."""
        if t <= 0 or self.T_0 == self.T_m:
            return 0.0
        s = x - self.a
        part = float(erfc(s / (2 * math.sqrt(self.alpha2 * t))) / erfc(self.nu * self.lam))
        return abs(self.T_m - self.T_0) * part / abs(self.T_w - self.T_0)


def _constant(problem: Problem, key: str) -> float:
    expression = getattr(problem, key)
    if expression.constant is None:
        raise SpecError(key, f"method 'stefan' takes a constant {key}")
    return float(expression.constant)


def _phase_conductivity(problem: Problem, lo: float, hi: float, phase: str) -> float:
    """k over the open range (lo, hi) of one phase's temperatures: constant there."""
    k = problem.conductivity
    if k.constant is not None:
        return float(k.constant)
    if k.uses_space or not k.uses_temperature:
        raise SpecError(
            "conductivity", "method 'stefan' takes a conductivity constant, or of T alone"
        )
    if hi <= lo:  # the phase has one temperature (one-phase: phase 2 at T_m)
        return float(k.of_temperature(np.array([lo]))[0])
    T = lo + (hi - lo) * (np.arange(1, SAMPLES + 1) / (SAMPLES + 1))
    values = k.of_temperature(T)
    if (
        not np.all(np.isfinite(values) & (values > 0))
        or np.ptp(values) > CONSTANT * np.abs(values).max()
    ):
        raise SpecError(
            "conductivity",
            f"method 'stefan' takes a conductivity constant in each phase; it varies over the "
            f"{phase}'s temperatures ({lo:g}, {hi:g})",
        )
    return float(values[0])


def _insulated(condition: object) -> bool:
    datum = getattr(condition, "datum", None)
    return (
        getattr(condition, "type", "") == "neumann" and datum is not None and datum.constant == 0.0
    )


def setup(problem: Problem) -> tuple[Neumann, float, dict]:
    """The solution of ``problem`` (checked to be this module's set-up), the far end's x
    and the meta common to all times."""
    if problem.shape is not None:
        raise SpecError("domain", "method 'stefan' solves a box (a slab along x)")
    if problem.steady or problem.t_end is None:
        raise SpecError("t_end", "method 'stefan' gives the melting or freezing in time")
    if problem.source is not None:
        raise SpecError("source", "method 'stefan' solves the slab without a source")
    if problem.velocity is not None:
        raise SpecError("velocity", "method 'stefan' solves a material at rest")
    if isinstance(problem.conductivity, Regions):
        raise SpecError("materials", "method 'stefan' solves one material")
    if problem.tensor is not None:
        raise SpecError("conductivity", "method 'stefan' takes a scalar conductivity")
    if problem.phase is None:
        raise SpecError(
            "latent_heat",
            "method 'stefan' needs a phase change: latent_heat and melting_temperature",
        )
    (change,) = problem.phase.changes
    assert change is not None  # a top-level phase change
    if not change.isothermal:
        raise SpecError(
            "solidus",
            "method 'stefan' solves an isothermal change: give melting_temperature, not a "
            "mushy range",
        )
    L, T_m = change.latent_heat, change.solidus
    rho, C = _constant(problem, "density"), _constant(problem, "heat_capacity")
    if problem.initial.constant is None:
        raise SpecError("initial", "method 'stefan' starts from a uniform temperature T_0")
    T_0 = float(problem.initial.constant)
    wall = problem.boundary["x-"]
    datum = getattr(wall, "datum", None)
    if not wall.fixes_value or datum is None or datum.constant is None:
        raise SpecError("boundary.x-", "method 'stefan' needs a constant dirichlet value here")
    T_w = float(datum.constant)
    melting = T_w > T_m
    if not ((T_w > T_m >= T_0) or (T_w < T_m <= T_0)):
        raise SpecError(
            "boundary.x-",
            f"method 'stefan': the wall ({T_w:g}) and the initial temperature ({T_0:g}) must "
            f"lie on the two sides of the melting temperature {T_m:g} (the initial one may "
            "equal it)",
        )
    far = problem.boundary["x+"]
    far_datum = getattr(far, "datum", None)
    held = (
        far.fixes_value
        and far_datum is not None
        and far_datum.constant is not None
        and float(far_datum.constant) == T_0
    )
    if not (_insulated(far) or held):
        raise SpecError(
            "boundary.x+",
            "method 'stefan': the far end is insulated or held at the initial temperature",
        )
    for side in problem.sides[2:]:
        condition = problem.boundary[side]
        if not (condition.periodic or _insulated(condition)):
            raise SpecError(
                f"boundary.{side}", "method 'stefan': the sides across x are insulated or periodic"
            )
    k1 = _phase_conductivity(
        problem, min(T_w, T_m), max(T_w, T_m), "liquid" if melting else "solid"
    )
    k2 = _phase_conductivity(
        problem, min(T_0, T_m), max(T_0, T_m), "solid" if melting else "liquid"
    )
    alpha1, alpha2 = k1 / (rho * C), k2 / (rho * C)
    st1, st2 = C * abs(T_w - T_m) / L, C * abs(T_m - T_0) / L
    nu = math.sqrt(alpha1 / alpha2)
    lam = neumann_lambda(st1, st2, nu)
    (a, b) = problem.domain[0]
    solution = Neumann(T_w, T_0, T_m, alpha1, alpha2, lam, a)
    meta = dict(stefan=(st1, st2), nu=nu, alpha=(alpha1, alpha2), melting=melting, far_end=b)
    meta["lambda"] = lam
    return solution, b, meta


def discretise(
    problem: Problem, times: np.ndarray, options: dict
) -> Callable[[np.ndarray], Solution]:
    """T(x, t) of the module docstring at the points asked for."""
    solution, b, meta = setup(problem)
    last = float(np.max(times))
    if solution.front(last) >= b:
        raise SpecError(
            "t_end",
            f"method 'stefan': the front reaches the far end x = {b:g} by t = {last:g} "
            f"(X = {float(solution.front(last)):.4g}); lengthen the box or shorten the time",
        )
    tail = solution.tail(b, last)
    if tail > TAIL:
        raise SpecError(
            "domain",
            f"method 'stefan': the far end x = {b:g} feels the front by t = {last:g} "
            f"({tail:.2e} of the temperature difference, above {TAIL:g}); lengthen the box",
        )
    meta = {**meta, "far_tail": tail, "front": [float(solution.front(t)) for t in times]}

    def at(points: np.ndarray) -> Solution:
        u = np.array([solution.temperature(points[:, 0], float(t)) for t in times])
        return finite_solution("stefan", u, times, points, meta)

    return at
