"""The steady slab of a conductivity of T: the Kirchhoff transform's closed form.

On a box whose sides x- and x+ are dirichlet (T = T_w), neumann (-k dT/dn = q) or robin
(-k dT/dn = h (T - T_inf)) walls with constant data, every other side insulated or
periodic, no source, the steady state of div(k(T) grad T) = 0 depends on x alone. With
the Kirchhoff variable

    phi(T) = integral from T_0 to T of k(s) ds    (T_0 a datum of the walls),

k(T) grad T = grad phi, so phi'' = 0: the flux J = -k dT/dx = -dphi/dx in +x is
uniform and

    phi(T(x)) = phi(T_a) - J (x - a),    phi(T_b) - phi(T_a) + J (b - a) = 0,

T_a, T_b the wall temperatures at x = a, b; T(x) is phi's inverse (phi increases with T
wherever k > 0). The outward normal is -x at x- and +x at x+, so a wall's condition reads
at x-: q = -J, h (T_a - T_inf) = -J; at x+: q = J, h (T_b - T_inf) = J. Then

* a neumann wall gives J; the other wall's temperature is its value or, for robin,
  T_inf -/+ J / h; the flux wall's follows from phi by inversion;
* else J is the root of phi(T_b(J)) - phi(T_a(J)) + J (b - a) = 0, T_a(J) = T_a or
  T_inf - J / h at x-, T_b(J) = T_b or T_inf + J / h at x+: increasing in J (its slope
  is L + k(T_a) / h_a + k(T_b) / h_b, the terms of dirichlet walls absent), bracketed by
  +-(T_max - T_min) (max h + k_max / L) over the data's range [T_min, T_max], found by
  bisection and Newton steps to round-off. Two dirichlet walls give
  J = -(phi(T_b) - phi(T_a)) / (b - a) directly.

For k = k0 (1 + beta T) and T_0 = T_a (phi a quadratic),

    T(x) = (-1 + sqrt((1 + beta T_a)^2 + 2 beta phi(T(x)) / k0)) / beta,

the linear profile as beta -> 0. For any other k(T) this module integrates phi by
composite Gauss-Legendre quadrature (PANELS panels of POINTS points: exact for a k
polynomial of degree < 2 POINTS on each panel, else to round-off for a smooth k) and
inverts it by bisection and Newton steps, to round-off. The density and heat capacity do
not enter a steady state. A k that is not positive over the data's range (no steady
state of this form) is refused, as is a problem outside the form above, naming the key
(two neumann walls, which fix no level, the spec refuses on ``t_end``).
"""

from __future__ import annotations

from typing import Callable

import numpy as np

from reference.common import Solution, finite_solution
from sph.problem.errors import SpecError
from sph.problem.spec import Problem

PANELS = 64
POINTS = 8
BISECTIONS = 60
NEWTON_STEPS = 3


def defaults(problem: Problem) -> dict:
    return {}


def _walls(problem: Problem) -> tuple[tuple, tuple]:
    """The walls x- and x+ as ("value", T), ("flux", q) or ("robin", h, T_inf), after
    checking the problem has the slab's form."""
    if problem.shape is not None:
        raise SpecError("domain", "method 'kirchhoff' solves a box (a slab along x)")
    if not problem.steady:
        raise SpecError("t_end", "method 'kirchhoff' gives the steady state: t_end: steady")
    if problem.source is not None:
        raise SpecError("source", "method 'kirchhoff' solves the slab without a source")
    k = problem.conductivity
    if k.uses_space or problem.tensor is not None:
        raise SpecError(
            "conductivity", "method 'kirchhoff' needs a conductivity of T alone (e.g. '1 + T')"
        )
    walls: list[tuple] = []
    for side in ("x-", "x+"):
        condition = problem.boundary[side]
        datum = condition.datum
        if condition.type not in ("dirichlet", "neumann", "robin") or (
            datum is None or datum.constant is None
        ):
            raise SpecError(
                f"boundary.{side}",
                "method 'kirchhoff' needs a dirichlet, neumann or robin wall of constant data here",
            )
        value = float(datum.constant)
        if condition.type == "robin":
            walls.append(("robin", float(getattr(condition, "h")), value))
        else:
            walls.append(("value" if condition.type == "dirichlet" else "flux", value))
    for side in problem.sides[2:]:
        condition = problem.boundary[side]
        insulated = (
            condition.type == "neumann"
            and condition.datum is not None
            and condition.datum.constant == 0.0
        )
        if not (condition.periodic or insulated):
            raise SpecError(
                f"boundary.{side}",
                "method 'kirchhoff': the sides across x are insulated or periodic",
            )
    return walls[0], walls[1]


def _k(problem: Problem) -> Callable[[np.ndarray], np.ndarray]:
    k = problem.conductivity
    return lambda T: k.of_temperature(T)


def kirchhoff_phi(k: Callable[[np.ndarray], np.ndarray], lo: float, T: np.ndarray) -> np.ndarray:
    """phi(T) = integral from lo to T of k, by composite Gauss-Legendre (PANELS x POINTS)."""
    nodes, weights = np.polynomial.legendre.leggauss(POINTS)
    s = ((np.arange(PANELS)[:, None] + (nodes + 1) / 2) / PANELS).ravel()  # on [0, 1]
    w = np.tile(weights / 2 / PANELS, PANELS)
    T = np.asarray(T, dtype=float)
    span = T - lo
    return span * (k(lo + span[..., None] * s) @ w)


def _wall(wall: tuple, sign: float, J: float) -> tuple[float, float]:
    """The temperature of a dirichlet or robin wall at flux J in +x and its dT/dJ (sign:
    -1 at x-, +1 at x+)."""
    if wall[0] == "value":
        return wall[1], 0.0
    return wall[2] + sign * J / wall[1], sign / wall[1]


def _invert(k: Callable, T_0: float, target: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """T of phi(T) = target (phi from T_0) in [lo, hi], by bisection and Newton steps."""
    lo_, hi_ = np.full(len(target), lo), np.full(len(target), hi)
    for _ in range(BISECTIONS):  # phi increases with T
        mid = (lo_ + hi_) / 2
        below = kirchhoff_phi(k, T_0, mid) < target
        lo_, hi_ = np.where(below, mid, lo_), np.where(below, hi_, mid)
    T = (lo_ + hi_) / 2
    for _ in range(NEWTON_STEPS):
        T = T - (kirchhoff_phi(k, T_0, T) - target) / k(T)
    return T


def _flux(k: Callable, walls: tuple, T_0: float, L: float, span: tuple, k_max: float) -> float:
    """J of two dirichlet or robin walls: the root of phi(T_b(J)) - phi(T_a(J)) + J L."""
    h = max([w[1] for w in walls if w[0] == "robin"], default=0.0)
    reach = (span[1] - span[0]) * (h + k_max / L) + 1e-300

    def G(J: float) -> tuple[float, float]:
        (T_a, dA), (T_b, dB) = _wall(walls[0], -1.0, J), _wall(walls[1], 1.0, J)
        phi = kirchhoff_phi(k, T_0, np.array([T_a, T_b]))
        slope = L + float(k(np.array([T_b]))[0]) * dB - float(k(np.array([T_a]))[0]) * dA
        return float(phi[1] - phi[0]) + J * L, slope

    lo, hi = -reach, reach
    for _ in range(BISECTIONS + 20):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if G(mid)[0] < 0 else (lo, mid)
    J = (lo + hi) / 2
    for _ in range(NEWTON_STEPS):
        value, slope = G(J)
        J -= value / slope
    return J


def discretise(
    problem: Problem, times: np.ndarray, options: dict
) -> Callable[[np.ndarray], Solution]:
    """T(x) of the module docstring, on the unique x of the points asked for."""
    walls = _walls(problem)
    (a, b) = problem.domain[0]
    L = b - a
    k = _k(problem)
    data = [w[-1] for w in walls if w[0] != "flux"]
    span = (min(data), max(data))
    nodes = span[0] + (span[1] - span[0]) * np.linspace(0, 1, PANELS * POINTS + 1)
    values = k(nodes)
    if not np.all(np.isfinite(values) & (values > 0)):
        bad = nodes[~(np.isfinite(values) & (values > 0))][0]
        raise SpecError(
            "conductivity",
            f"method 'kirchhoff': k is not positive at T = {bad:.6g}, within the wall data "
            f"{span[0]:g} to {span[1]:g}",
        )
    T_0 = data[0]
    flux = [w for w in walls if w[0] == "flux"]
    if flux:  # J given; the other wall's temperature, then the flux wall's by phi
        J = flux[0][1] if walls[1][0] == "flux" else -flux[0][1]
        fixed = 1 if walls[0][0] == "flux" else 0
        T_fixed = _wall(walls[fixed], 1.0 if fixed else -1.0, J)[0]
        phi_fixed = float(kirchhoff_phi(k, T_0, np.array(T_fixed)))
        other = phi_fixed + (J * L if fixed else -J * L)  # phi_a = phi_b + J L
        lo, hi = _bracket(k, T_0, other, T_fixed)
        T_other = float(_invert(k, T_0, np.array([other]), lo, hi)[0])
        T_a, T_b = (T_other, T_fixed) if fixed else (T_fixed, T_other)
    else:
        J = _flux(k, walls, T_0, L, span, float(values.max()))
        T_a, T_b = _wall(walls[0], -1.0, J)[0], _wall(walls[1], 1.0, J)[0]
    phi_a = float(kirchhoff_phi(k, T_0, np.array(T_a)))
    total = float(kirchhoff_phi(k, T_a, np.array(T_b)))

    def at(points: np.ndarray) -> Solution:
        x, inverse = np.unique(points[:, 0], return_inverse=True)
        target = phi_a - J * (x - a)
        T = _invert(k, T_0, target, min(T_a, T_b), max(T_a, T_b))
        u = np.broadcast_to(T[inverse], (len(times), len(points))).copy()
        meta = {"phi_b": total, "flux": J, "T_a": T_a, "T_b": T_b}
        return finite_solution("kirchhoff", u, times, points, meta)

    return at


def _bracket(k: Callable, T_0: float, target: float, T: float) -> tuple[float, float]:
    """[lo, hi] about T holding the T of phi(T) = target, by doubling the step (k must stay
    positive out there; else ``conductivity`` is refused)."""
    step = max(1.0, abs(T))
    rising = float(kirchhoff_phi(k, T_0, np.array(T))) < target
    for _ in range(200):
        far = T + step if rising else T - step
        value = float(k(np.array([far]))[0])
        if not (np.isfinite(value) and value > 0):
            raise SpecError(
                "conductivity",
                f"method 'kirchhoff': k is not positive at T = {far:.6g}, on the way to the "
                "flux wall's temperature",
            )
        if (float(kirchhoff_phi(k, T_0, np.array(far))) >= target) == rising:
            return (T, far) if rising else (far, T)
        step *= 2
    raise SpecError("boundary", "method 'kirchhoff': the flux wall's temperature is not finite")
