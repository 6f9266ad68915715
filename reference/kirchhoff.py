"""The steady slab of a conductivity of T: the Kirchhoff transform's closed form.

On a box whose sides x- and x+ hold the temperatures T_a and T_b (dirichlet, constant),
every other side insulated or periodic, no source, the steady state of
div(k(T) grad T) = 0 depends on x alone. With the Kirchhoff variable

    phi(T) = integral from T_a to T of k(s) ds,

k(T) grad T = grad phi, so phi'' = 0: phi is linear in x,

    phi(T(x)) = (x - a) / (b - a) phi(T_b),

and T(x) is phi's inverse there (phi increases with T wherever k > 0). For
k = k0 (1 + beta T) (phi a quadratic),

    T(x) = (-1 + sqrt((1 + beta T_a)^2 + 2 beta phi(T(x)) / k0)) / beta,
    phi(T_b) = k0 ((T_b - T_a) + beta (T_b^2 - T_a^2) / 2),

the linear profile as beta -> 0. For any other k(T) this module integrates phi by
composite Gauss-Legendre quadrature (PANELS panels of POINTS points between T_a and T_b:
exact for a k polynomial of degree < 2 POINTS on each panel, else to round-off for a
smooth k) and inverts it by bisection and Newton steps, to round-off. The density and
heat capacity do not enter a steady state. A k that is not positive between T_a and T_b
(no steady state of this form) is refused, as is a problem outside the form above.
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


def _walls(problem: Problem) -> tuple[float, float]:
    """T_a and T_b of the sides x- and x+, after checking the problem has the slab's form."""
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
    values = []
    for side in ("x-", "x+"):
        condition = problem.boundary[side]
        datum = condition.datum
        if not condition.fixes_value or datum is None or datum.constant is None:
            raise SpecError(
                f"boundary.{side}", "method 'kirchhoff' needs a constant dirichlet value here"
            )
        values.append(float(datum.constant))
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
    return values[0], values[1]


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


def discretise(
    problem: Problem, times: np.ndarray, options: dict
) -> Callable[[np.ndarray], Solution]:
    """T(x) of the module docstring, on the unique x of the points asked for."""
    T_a, T_b = _walls(problem)
    (a, b) = problem.domain[0]
    k = _k(problem)
    nodes = T_a + (T_b - T_a) * np.linspace(0, 1, PANELS * POINTS + 1)
    values = k(nodes)
    if not np.all(np.isfinite(values) & (values > 0)):
        bad = nodes[~(np.isfinite(values) & (values > 0))][0]
        raise SpecError(
            "conductivity",
            f"method 'kirchhoff': k is not positive at T = {bad:.6g}, between the wall "
            f"temperatures {T_a:g} and {T_b:g}",
        )
    total = float(kirchhoff_phi(k, T_a, np.array(T_b)))

    def at(points: np.ndarray) -> Solution:
        x, inverse = np.unique(points[:, 0], return_inverse=True)
        target = (x - a) / (b - a) * total
        lo = np.full(len(x), min(T_a, T_b))
        hi = np.full(len(x), max(T_a, T_b))
        rising = T_b >= T_a
        for _ in range(BISECTIONS):  # phi increases with T
            mid = (lo + hi) / 2
            below = (kirchhoff_phi(k, T_a, mid) < target) == rising
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        T = (lo + hi) / 2
        for _ in range(NEWTON_STEPS):
            T = T - (kirchhoff_phi(k, T_a, T) - target) / k(T)
        u = np.broadcast_to(T[inverse], (len(times), len(points))).copy()
        return finite_solution("kirchhoff", u, times, points, {"phi_b": total})

    return at
