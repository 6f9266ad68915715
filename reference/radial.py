"""Radially symmetric problems on a disk, a ball (``sphere``) or an annulus, and their exact
solutions for ``reference.analytic`` (``reference.fd`` takes the same problems to py-pde's
polar and spherical grids).

A problem is radially symmetric when its domain is a disk, a sphere or an annulus, its
material is homogeneous, its source (if any) a constant, each wall one condition
(dirichlet, neumann or robin: ``WALLS``, by condition type) of constant data, and its
initial field a function of the distance r from the centre alone. The last is checked by
evaluating ``initial`` on 65 radii along 12 directions from the centre: the values must
agree along every direction to 1e-9 of their largest size (a check at sample points, not a
proof; a field that is radial only between them would pass).

Exact solutions (Carslaw & Jaeger 1959, sections 7.7, 9.3, 9.8, 13.3; Crank 1975, ch. 5 and 6;
Haberman 2013, ch. 7). With lam = k / (rho C) and R the radius, d = 2 (disk) or 3 (ball),
u = w + v with a lift w of the wall data and the source s:

* dirichlet g:  w = g + s (R^2 - r^2) / (2 d k);
* robin h, T:   w = T + s R / (d h) + s (R^2 - r^2) / (2 d k);
* neumann q:    w = c t + A r^2, A = -q / (2 k R), c = 2 d lam A + s / (rho C) (the heat
  that enters is spread uniformly; the lift heats up unless q and s balance);

and v solves the homogeneous problem from v0 = u0 - w(r, 0) as the eigenfunction series

    v(r, t) = sum_n b_n exp(-lam mu_n^2 t) phi_n(r),   b_n = int v0 phi_n r^(d-1) dr / int phi_n^2 r^(d-1) dr,

phi_n = J0(mu_n r) on the disk and sin(mu_n r) / (mu_n r) on the ball (both at most 1 in
size), mu_n the roots of the wall's condition for z = mu R: J0(z) = 0 (dirichlet), J1(z) = 0
and z = 0 (neumann), z J1(z) = Bi J0(z) (robin, Bi = h R / k) on the disk; sin z = 0,
tan z = z and z = 0, z cot z = 1 - Bi on the ball. The zeros of J0 and J1 are scipy's
``jn_zeros``; the others are bracketed between consecutive zeros of the neighbouring
families and refined by Brent's method. The norms are in closed form, and so are the b_n of a
constant v0 (a uniform start of a dirichlet or robin disk or ball without a source: the
classical series, e.g. b_n = 2 / (z_n J1(z_n)) on the dirichlet disk and 2 (-1)^(n+1) on the
dirichlet ball). Any other radial v0 is integrated by composite 16-point Gauss-Legendre
quadrature with ``grid`` nodes along the radius, its error estimated by the change on half as
many nodes (a single eigenmode as initial field, such as j0(j01 r / R), comes out to
rounding by orthogonality). Truncation: at each time the fewest modes whose neglected rest
stays below ``tol``, the rest beyond the modes computed bounded by the largest |b_n| of
their upper half times a geometric bound of the exponentials (mu_n grow by at least 0.9 pi / R).
At t = 0 the initial condition is returned as given.

The annulus has its steady state in closed form, u = A + B ln r - s r^2 / (4 k), with A and
B from the two wall conditions (each dirichlet, neumann or robin; two neumann walls have no
unique steady state). Its transient is not here (method ``fem`` or ``fd``).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq
from scipy.special import j0, j1, jn_zeros

from reference.common import PATCHES, Refusal, Solution, pose
from sph.problem.errors import SpecError
from sph.problem.geometry import Annulus, Ball
from sph.problem.spec import Problem
from sph.problem.validate import integer, number

PROFILE_RADII, PROFILE_DIRECTIONS = 65, 12
RADIAL_TOLERANCE = 1e-9
CHUNK = 2_000_000


@dataclass(frozen=True)
class Radial:
    """A radially symmetric problem: the centre, the radii, d and the wall conditions."""

    kind: str  # "disk", "ball" or "annulus"
    centre: np.ndarray
    inner: float  # 0 for a disk or a ball
    outer: float
    d: int
    walls: dict  # side name -> Condition: {"wall": ...} or {"inner": ..., "outer": ...}
    series_walls: dict  # side name -> its wall as the exact solutions pose it (``WALLS``)

    def radius(self, points: np.ndarray) -> np.ndarray:
        return np.clip(np.linalg.norm(points - self.centre, axis=1), self.inner, self.outer)


class DirichletWall:
    """u = g on the wall: phi_n vanish there, w = g + s (R^2 - r^2) / (2 d k)."""

    def __init__(self, condition, side: str):
        self.g = condition.datum.constant

    def roots(self, d: int, count: int, R: float, k: float) -> np.ndarray:
        """The first ``count`` z = mu R: J0(z) = 0 on the disk, sin z = 0 on the ball."""
        return jn_zeros(0, count) if d == 2 else np.pi * np.arange(1, count + 1)

    def lift(self, k: float, R: float, d: int, s: float, lam: float, rho_c: float):
        """(c, w, whether w varies) of the lift c t + w(r)."""
        g = self.g
        return 0.0, lambda r: g + s * (R**2 - r**2) / (2 * d * k), s != 0

    def row(self, r_w: float, sign: float, k: float, e: float, slope: float):
        """The annulus's equation of A and B at this wall: A + B ln r_w = g + e r_w^2."""
        return [1.0, math.log(r_w)], self.g + e * r_w**2


class NeumannWall:
    """-k du/dn = q on the wall: phi_n have zero slope there, w = c t + A r^2 with
    A = -q / (2 k R), c = 2 d lam A + s / (rho C)."""

    def __init__(self, condition, side: str):
        self.q = condition.datum.constant

    def roots(self, d: int, count: int, R: float, k: float) -> np.ndarray:
        """The first ``count`` z = mu R: z = 0 and J1(z) = 0 on the disk, z = 0 and
        tan z = z on the ball."""
        if d == 2:
            return np.concatenate([[0.0], jn_zeros(1, count - 1)]) if count > 1 else np.zeros(1)
        f = lambda x: x * math.cos(x) - math.sin(x)  # noqa: E731  tan z = z
        return np.array(
            [0.0] + [brentq(f, n * np.pi + 1e-12, (n + 0.5) * np.pi) for n in range(1, count)]
        )

    def lift(self, k: float, R: float, d: int, s: float, lam: float, rho_c: float):
        """(c, w, whether w varies) of the lift c t + w(r)."""
        A = -self.q / (2 * k * R)
        return 2 * d * lam * A + s / rho_c, lambda r: A * r**2, A != 0

    def row(self, r_w: float, sign: float, k: float, e: float, slope: float):
        """The annulus's equation of A and B at this wall: -k sign u'(r_w) = q."""
        return [0.0, -k * sign / r_w], self.q - slope


class RobinWall:
    """-k du/dn = h (u - T) on the wall: z J1(z) = Bi J0(z) (disk) or z cot z = 1 - Bi (ball),
    Bi = h R / k, w = T + s R / (d h) + s (R^2 - r^2) / (2 d k)."""

    def __init__(self, condition, side: str):
        self.h, self.T = condition.h, condition.datum.constant

    def roots(self, d: int, count: int, R: float, k: float) -> np.ndarray:
        """The first ``count`` z = mu R, bracketed by the neighbouring families' zeros."""
        bi = self.h * R / k
        if d == 2:  # z J1(z) = Bi J0(z), one root between j1_{n-1} and j0_n
            f = lambda x: x * j1(x) - bi * j0(x)  # noqa: E731
            lower = np.concatenate([[0.0], jn_zeros(1, count - 1)]) if count > 1 else np.zeros(1)
            upper = jn_zeros(0, count)
            return np.array([brentq(f, a, b) for a, b in zip(lower, upper)])
        # on the ball: z cos z = (1 - Bi) sin z, one root in (n pi, (n + 1) pi)
        f = lambda x: x * math.cos(x) - (1 - bi) * math.sin(x)  # noqa: E731
        return np.array([brentq(f, max(n * np.pi, 1e-9), (n + 1) * np.pi) for n in range(count)])

    def lift(self, k: float, R: float, d: int, s: float, lam: float, rho_c: float):
        """(c, w, whether w varies) of the lift c t + w(r)."""
        T, h = self.T, self.h
        return 0.0, lambda r: T + s * R / (d * h) + s * (R**2 - r**2) / (2 * d * k), s != 0

    def row(self, r_w: float, sign: float, k: float, e: float, slope: float):
        """The annulus's equation of A and B at this wall: -k sign u'(r_w) = h (u(r_w) - T)."""
        h = self.h
        return [h, h * math.log(r_w) + k * sign / r_w], h * self.T + h * e * r_w**2 + slope


ONE_PER_WALL = "takes one dirichlet, neumann or robin condition per wall"
# condition type -> its wall as the radial problems pose it, adapter(condition, side);
# reference.fd's polar and spherical grids take the same walls (by reference.fd.PYPDE)
WALLS = {
    "dirichlet": DirichletWall,
    "neumann": NeumannWall,
    "robin": RobinWall,
    "radiation": Refusal(f"{ONE_PER_WALL}, not a radiation wall (nonlinear in its temperature)"),
    "periodic": Refusal(
        f"{ONE_PER_WALL}, not a periodic wall (periodic sides are a box's); use method 'fem'"
    ),
    PATCHES: Refusal(f"{ONE_PER_WALL}, not a list of patches; use method 'fem'"),
}


def _directions(d: int) -> np.ndarray:
    if d == 2:
        angle = 2 * np.pi * np.arange(PROFILE_DIRECTIONS) / PROFILE_DIRECTIONS
        return np.column_stack([np.cos(angle), np.sin(angle)])
    k = np.arange(PROFILE_DIRECTIONS) + 0.5  # a Fibonacci lattice on the sphere, then +x
    polar = np.arccos(1 - 2 * k / PROFILE_DIRECTIONS)
    azimuth = np.pi * (1 + 5**0.5) * k
    out = np.column_stack(
        [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]
    )
    out[0] = [1.0, 0.0, 0.0]
    return out


def radial_problem(problem: Problem, method: str) -> Radial:
    """The :class:`Radial` of ``problem``, or a SpecError naming the key that is not radial."""
    shape = problem.shape
    use = (
        "use method 'fem'"
        if method == "fd"
        else "use method 'fem' (or 'fd' for radially symmetric data)"
    )
    if not isinstance(shape, (Ball, Annulus)):
        raise SpecError(
            "domain",
            f"method {method!r} takes a box, a disk, a sphere or an annulus; "
            f"the domain is a {type(shape).__name__.lower()}: use method 'fem'",
        )
    if not problem.homogeneous:
        varying = next(
            key
            for key in ("conductivity", "density", "heat_capacity")
            if getattr(problem, key).constant is None
        )
        raise SpecError(
            varying,
            f"method {method!r} on a {_name(shape)} needs a homogeneous "
            f"material, but {varying} is {getattr(problem, varying).text!r}; "
            "use method 'fem'",
        )
    if problem.source is not None and problem.source.constant is None:
        raise SpecError(
            "source",
            f"method {method!r} on a {_name(shape)} takes a constant source, "
            f"not {problem.source.text!r}; {use}",
        )
    walls, series = {}, {}
    for side in problem.sides:
        condition = problem.boundary[side]
        series[side] = pose(WALLS, f"method {method!r} on a {_name(shape)}", condition, side)
        if condition.varies:
            raise SpecError(
                f"boundary.{side}",
                f"method {method!r} on a {_name(shape)} needs data "
                f"constant along the wall and in time, not "
                f"{condition.datum.text!r}; use method 'fem'",
            )
        walls[side] = condition
    d = shape.dim
    if isinstance(shape, Ball):
        radial = Radial("disk" if d == 2 else "ball", shape.c, 0.0, shape.R, d, walls, series)
    else:
        radial = Radial("annulus", shape.c, shape.Ri, shape.Ro, 2, walls, series)
    radii = np.linspace(radial.inner, radial.outer, PROFILE_RADII)
    directions = _directions(d)
    points = radial.centre + radii[:, None, None] * directions[None]
    values = problem.initial_values(points.reshape(-1, d)).reshape(len(radii), len(directions))
    spread = np.abs(values - values[:, :1]).max()
    if spread > RADIAL_TOLERANCE * np.abs(values).max():
        where = np.unravel_index(np.argmax(np.abs(values - values[:, :1])), values.shape)
        raise SpecError(
            "initial",
            f"method {method!r} on a {_name(shape)} needs an initial field "
            f"of the distance from the centre alone, but {problem.initial.text!r} "
            f"differs by {spread:.3g} between directions at r = "
            f"{radii[where[0]]:g}; use method 'fem'",
        )
    return radial


def _name(shape) -> str:
    return {2: "disk", 3: "sphere"}[shape.dim] if isinstance(shape, Ball) else "annulus"


def profile(problem: Problem, radial: Radial, r: np.ndarray) -> np.ndarray:
    """u0 at radii ``r`` (along +x from the centre)."""
    points = radial.centre + np.multiply.outer(r, np.eye(radial.d)[0])
    return problem.initial_values(points)


# -- eigenfunctions of the disk and the ball ---------------------------------------------


class Family:
    """phi_n(r) = J0(mu_n r) (d = 2) or sin(mu_n r) / (mu_n r) (d = 3) on [0, R] with the
    homogeneous form of the wall's condition (module docstring; ``wall`` from ``WALLS``)."""

    def __init__(self, d: int, R: float, wall, k: float):
        self.d, self.R, self.wall, self.k = d, R, wall, k

    def mu(self, count: int) -> np.ndarray:
        """The first ``count`` eigenvalues mu_n, ascending."""
        return self.wall.roots(self.d, count, self.R, self.k) / self.R

    def phi(self, r: np.ndarray, mu: np.ndarray) -> np.ndarray:
        """phi_n(r) as a (len(r), len(mu)) matrix."""
        z = np.multiply.outer(r, mu)
        return j0(z) if self.d == 2 else np.sinc(z / np.pi)

    def norm2(self, mu: np.ndarray) -> np.ndarray:
        """int_0^R phi_n^2 r^(d-1) dr."""
        z, R = mu * self.R, self.R
        if self.d == 2:
            return R**2 / 2 * (j0(z) ** 2 + j1(z) ** 2)
        safe = np.where(z == 0, 1.0, z)
        return R**3 * np.where(z == 0, 1 / 3, (safe - np.sin(safe) * np.cos(safe)) / (2 * safe**3))

    def moment(self, mu: np.ndarray) -> np.ndarray:
        """int_0^R phi_n r^(d-1) dr (the coefficient integral of a constant)."""
        z, R = mu * self.R, self.R
        safe = np.where(z == 0, 1.0, z)
        if self.d == 2:
            return R**2 * np.where(z == 0, 0.5, j1(safe) / safe)
        return R**3 * np.where(z == 0, 1 / 3, (np.sin(safe) - safe * np.cos(safe)) / safe**3)


def _gauss(R: float, nodes: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite 16-point Gauss-Legendre nodes and weights on [0, R] (nodes / 16 panels)."""
    x, w = np.polynomial.legendre.leggauss(16)
    panels = max(1, nodes // 16)
    edges = np.linspace(0.0, R, panels + 1)
    half = np.diff(edges) / 2
    r = (edges[:-1, None] + half[:, None] * (x[None] + 1)).ravel()
    return r, (half[:, None] * w[None]).ravel()


def _lift(problem: Problem, radial: Radial):
    """(c, w) of the lift c t + w(r) (module docstring) for the disk or ball's wall."""
    (wall,) = radial.series_walls.values()
    k, R, d = problem.conductivity.constant, radial.outer, radial.d
    s = problem.source.constant if problem.source is not None else 0.0
    rho_c = problem.density.constant * problem.heat_capacity.constant
    return wall.lift(k, R, d, s, problem.lam, rho_c)


def _annulus_steady(problem: Problem, radial: Radial) -> tuple[float, float, float]:
    """(A, B, s / 4k) of u = A + B ln r - s r^2 / (4 k) on the annulus."""
    k = problem.conductivity.constant
    s = problem.source.constant if problem.source is not None else 0.0
    e = s / (4 * k)
    rows, rhs = [], []
    for side, r_w, sign in (("inner", radial.inner, -1.0), ("outer", radial.outer, 1.0)):
        slope = sign * s * r_w / 2  # -k sign u' = -k sign B / r_w + slope
        row, right = radial.series_walls[side].row(r_w, sign, k, e, slope)
        rows.append(row), rhs.append(right)
    if not any(radial.walls[side].anchors for side in ("inner", "outer")):
        raise SpecError(
            "t_end",
            "steady: both walls of the annulus are neumann, so there is no "
            "unique steady state (and none unless the fluxes balance)",
        )
    A, B = np.linalg.solve(np.array(rows), np.array(rhs))
    return float(A), float(B), e


def solve(problem: Problem, points: np.ndarray, times: np.ndarray, options: dict) -> Solution:
    """The exact solution on a disk, ball or annulus (module docstring)."""
    radial = radial_problem(problem, "analytic")
    tol = number("tol", options["tol"], positive=True)
    nodes = integer("grid", options["grid"], minimum=32)
    max_modes = integer("max_modes", options["max_modes"], minimum=1)
    r = radial.radius(points)
    if radial.kind == "annulus":
        if not problem.steady:
            raise SpecError(
                "domain",
                "method 'analytic' has the annulus's steady state only "
                "(t_end: steady); use method 'fem' or 'fd' for its transient",
            )
        A, B, e = _annulus_steady(problem, radial)
        return Solution(
            u=(A + B * np.log(r) - e * r**2)[None, :],
            times=times,
            points=points,
            meta={
                "method": "analytic",
                "domain": "annulus",
                "error_bound": [0.0],
                "tol": tol,
                "steady": {"A": A, "B": B, "source_term": e},
                "notes": "steady: u = A + B ln r - s r^2 / (4 k)",
            },
        )
    ((side, condition),) = radial.walls.items()
    c, w, lift_varies = _lift(problem, radial)
    if problem.steady:
        if not condition.anchors:
            raise SpecError(
                "t_end",
                f"steady: the {radial.kind}'s wall is neumann, so there is no "
                "unique steady state (and none unless the flux and the "
                "source balance)",
            )
        return Solution(
            u=w(r)[None, :],
            times=times,
            points=points,
            meta={
                "method": "analytic",
                "domain": radial.kind,
                "error_bound": [0.0],
                "tol": tol,
                "notes": "steady: the lift",
            },
        )
    lam, R = problem.lam, radial.outer
    family = Family(radial.d, R, radial.series_walls[side], problem.conductivity.constant)
    u0 = problem.initial.constant
    constant = u0 is not None and not lift_varies  # v0 = u0 - w(0) is a constant
    if not constant:
        nodes_r, weights = _gauss(R, nodes)
        coarse_r, coarse_w = _gauss(R, nodes // 2)
        v0 = lambda x: profile(problem, radial, x) - w(x)  # noqa: E731
        fine, rough = (
            v0(nodes_r) * nodes_r ** (radial.d - 1),
            v0(coarse_r) * coarse_r ** (radial.d - 1),
        )

    def coefficients(mu):
        if constant:
            return (u0 - w(0.0)) * family.moment(mu) / family.norm2(mu), 0.0
        b = (weights * fine) @ family.phi(nodes_r, mu) / family.norm2(mu)
        b_coarse = (coarse_w * rough) @ family.phi(coarse_r, mu) / family.norm2(mu)
        return b, float(np.abs(b - b_coarse).max())

    positive = times[times > 0]
    delta = 0.9 * np.pi / R
    count = min(64, max_modes)
    while True:
        mu = family.mu(count)
        b, error = coefficients(mu)
        upper = np.abs(b[len(b) // 2 :]).max() if len(b) > 1 else abs(b[0])

        def beyond(t):  # the modes after the last one computed (geometric bound)
            q = math.exp(-2 * lam * t * mu[-1] * delta)
            return upper * math.exp(-lam * t * mu[-1] ** 2) * q / (1 - q) if q < 1 else math.inf

        if not len(positive) or beyond(positive.min()) <= tol / 4 or count >= max_modes:
            break
        count = min(2 * count, max_modes)
    u = np.empty((len(times), len(points)))
    bounds, modes = [], []
    for i, t in enumerate(times):
        if t == 0:
            u[i] = problem.initial_values(points)
            bounds.append(0.0)
            modes.append(0)
            continue
        decay = np.exp(-lam * mu**2 * t)
        sizes = np.abs(b) * decay
        rest = np.append(np.cumsum(sizes[::-1])[::-1], 0.0) + beyond(t)
        keep = int(np.argmax(rest <= tol / 2)) if rest[-1] <= tol / 2 else len(sizes)
        keep = max(keep, 1)
        weights_t = b[:keep] * decay[:keep]
        value = np.empty(len(points))
        block = max(1, CHUNK // keep)
        for start in range(0, len(points), block):
            part = slice(start, start + block)
            value[part] = family.phi(r[part], mu[:keep]) @ weights_t
        u[i] = c * t + w(r) + value
        bound = float(rest[keep] + error * decay[:keep].sum())
        bounds.append(bound)
        modes.append(keep)
        if bound > tol:
            warnings.warn(
                f"analytic: at t = {t:g} the error bound {bound:.1e} exceeds tol = "
                f"{tol:g}; raise grid or max_modes",
                RuntimeWarning,
                stacklevel=3,
            )
    meta = {
        "method": "analytic",
        "domain": radial.kind,
        "wall": condition.type,
        "diffusivity": lam,
        "tol": tol,
        "max_modes": max_modes,
        "n_modes": modes,
        "eigenvalues": "roots of the wall's condition (module docstring of reference.radial)",
        "coefficients": (
            "closed form"
            if constant
            else f"composite Gauss-Legendre, {len(nodes_r)} nodes along the radius"
        ),
        "grid": None if constant else len(nodes_r),
        "transform_error": 0.0 if constant else error,
        "lift": {"c": float(c), "w(0)": float(w(0.0)), "w(R)": float(w(R))},
        "error_bound": bounds,
        "notes": "t = 0 returns the initial condition as given; for t > 0 the error bound is "
        "the truncation tail plus the coefficient error",
    }
    return Solution(u=u, times=times, points=points, meta=meta)
