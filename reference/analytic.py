"""Exact solution by Fourier series on the box (homogeneous material, constant boundary data);
on a disk, a sphere or an annulus the series and steady states of ``reference.radial``; for
a 1D slab of layers (``materials:`` of constant k, rho, C) the eigenfunction series of
``reference.layered``; no other domain (key ``domain``).

For u_t = lam Laplacian(u) on prod_a [lo_a, lo_a + L_a], with a constant value (dirichlet) or
flux q = -k du/dn (neumann) on each side (``SERIES``: each side by its condition type), write
u = w + v (Carslaw & Jaeger 1959, ch. III and VI; Haberman 2013, ch. 2 and 7):

* the lift w(x, t) = c t + p0 + sum_a (A_a s_a^2 + B_a s_a), s_a = x_a - lo_a, carries the
  boundary data. It exists when the steady (or uniformly heating) state is such a polynomial:
  all sides neumann (then c = 2 lam sum_a A_a), dirichlet sides on one axis only with the other
  axes insulated, or one value on every dirichlet side with every neumann side insulated;
* v has homogeneous conditions and v(x, 0) = u0 - w(x, 0):

      v(x, t) = sum_n b_n exp(-lam |omega_n|^2 t) prod_a phi_{a, n_a}(s_a),

  per axis phi_n = sin(omega_n s) for dirichlet-dirichlet (omega_n = n pi / L, n >= 1),
  cos(omega_n s) for neumann-neumann (n >= 0), and sin (dirichlet at lo) or cos (neumann at lo)
  with omega_n = (n + 1/2) pi / L for mixed pairs (n >= 0).

The coefficients b_n = int v0 phi_n / int phi_n^2 of the polynomial part (a constant u0
included) are integrals by parts in closed form. A non-constant u0 is integrated by the
midpoint rule on ``grid`` cells per axis, which is a DST/DCT of type II (IV on mixed axes;
Strang 1999, SIAM Review 41) and is exact to rounding for a finite sum of eigenmodes below the grid size (discrete
orthogonality); its error is estimated by the change of the coefficients on a grid half as fine.

Truncation: per axis the fewest modes whose tail, bounded by the coefficient sizes and the
geometric decay of exp(-lam omega_n^2 t), stays below ``tol``. ``meta["error_bound"]`` is that
bound plus the transform error, per time; a warning is raised where it exceeds ``tol``. At t = 0
the series is not used and u0 is returned as given: for data that jump at the wall, such as the
paper's plate (u0 = 1 inside, u = 0 on the sides), no truncated series converges uniformly at
t = 0, while for t > 0 the series converges absolutely with about L / pi * sqrt(log(1 / tol) /
(lam t)) modes per axis.

A periodic axis is two problems of these (Folland 1992, ch. 2): a periodic u0 splits into
its parts even and odd about the axis's midpoint, u0 = e + o, e(s) = (u0(s) + u0(L - s)) / 2;
the even part's cosine series (neumann-neumann) and the odd part's sine series
(dirichlet-dirichlet, o(0) = o(L) = 0) hold only the modes of period L, so each evolves
as the periodic problem does, and u is the sum over the 2^p choices of the p periodic
axes (``_periodic``).

A material moving at a uniform velocity b (``velocity``) has u(x, t) = u_rest(x - b t, t) by
Galilean invariance, where the flow runs along periodic axes only (it cannot cross a wall,
``sph.problem.flows``): the series at rest, shifted and wrapped into the box. Any other flow
is refused (``reference.pulse`` has the Gaussian pulse in an affine flow).
"""

from __future__ import annotations

import dataclasses
import itertools
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.fft

from reference.common import PATCHES, Refusal, Solution, pose
from sph.problem.errors import SpecError
from sph.problem.lattice import cell_centres
from sph.problem.spec import AXES, Problem
from sph.problem.validate import integer, number

GRID = {1: 8192, 2: 1024, 3: 128}
CHUNK = 2_000_000  # array elements per block when evaluating the series at many points
TRANSFORMS_KEPT = 4  # coefficient tensors a process keeps (_Transformed)
_TRANSFORMS: dict = {}  # (u0's text, dim, box, axes, grid) -> _Transformed._tensor


RADIAL_GRID = 4096  # Gauss-Legendre nodes along the radius of a disk or ball (reference.radial)


def defaults(problem: Problem) -> dict:
    grid = GRID[problem.dim] if problem.shape is None else RADIAL_GRID
    return {"grid": grid, "tol": 1e-10, "max_modes": 100_000}


@dataclass(frozen=True)
class Side:
    """A side as the series take it: a fixed value (eigenfunctions vanish there) or a
    flux (eigenfunctions have zero slope there), and that number for the lift."""

    fixed: bool
    datum: float  # the wall value if fixed, else the flux q = -k du/dn


def _constant(condition, side: str) -> float:
    """The side's datum, which the series need constant along the wall and in time."""
    if condition.varies:
        raise SpecError(
            f"boundary.{side}",
            f"method 'analytic' has no series for a {condition.type} side whose "
            f"{condition.datum_key} {condition.datum.text!r} varies along the wall or in time; "
            "use method 'fd' or 'fem'",
        )
    return condition.datum.constant


def _value(condition, side: str) -> Side:
    """u = g: sine modes at the side, the lift takes the value g."""
    return Side(fixed=True, datum=_constant(condition, side))


def _flux(condition, side: str) -> Side:
    """-k du/dn = q: cosine modes at the side, the lift takes the flux q."""
    return Side(fixed=False, datum=_constant(condition, side))


NO_SERIES = "(the box's eigenfunctions are those of dirichlet and neumann sides)"
# condition type -> the side as the series take it, adapter(condition, side)
SERIES = {
    "dirichlet": _value,
    "neumann": _flux,
    "robin": Refusal(f"has no series for a robin side {NO_SERIES}; use method 'fd' or 'fem'"),
    "radiation": Refusal(
        "has no series for a radiation side (its flux is nonlinear in the wall temperature)"
    ),
    "periodic": Refusal(
        "takes a periodic side only as a pair on one axis with constant data elsewhere"
    ),
    PATCHES: Refusal(
        "has no series for a side of patches (a list of conditions); use method 'fd' or 'fem'"
    ),
}


@dataclass(frozen=True)
class Axis:
    """The eigenfunctions phi_n(s) of -d^2/ds^2 on [0, L] for one pair of side types."""

    length: float
    cosine: bool  # neumann at lo: cos; dirichlet at lo: sin
    shift: float  # 1/2 for a mixed pair
    first: int  # 1 for dirichlet-dirichlet, whose n = 0 mode vanishes

    @classmethod
    def of(cls, length: float, sides: tuple[Side, Side]) -> "Axis":
        lo, hi = (side.fixed for side in sides)
        return cls(
            length=length,
            cosine=not lo,
            shift=0.5 if lo != hi else 0.0,
            first=int(lo and hi),
        )

    def modes(self, count: int) -> np.ndarray:
        return np.arange(self.first, self.first + count)

    def omega(self, n):
        return (n + self.shift) * np.pi / self.length

    def phi(self, s, n) -> np.ndarray:
        """phi_n(s) as a (len(s), len(n)) matrix."""
        return (np.cos if self.cosine else np.sin)(np.multiply.outer(s, self.omega(n)))

    def norm2(self, n) -> np.ndarray:
        return np.where(self.omega(n) == 0, self.length, self.length / 2)

    def moments(self, power: int, n) -> np.ndarray:
        """int_0^L s^power phi_n(s) ds, by parts; sin and cos of omega L taken exactly."""
        L, w = self.length, self.omega(n)
        sign, zero = (-1.0) ** n, np.zeros(np.shape(n))
        sin_wl, cos_wl = (sign, zero) if self.shift else (zero, sign)
        safe = np.where(w == 0, 1.0, w)
        int_sin, int_cos = (1 - cos_wl) / safe, sin_wl / safe
        for j in range(1, power + 1):
            int_sin, int_cos = (
                (-(L**j) * cos_wl + j * int_cos) / safe,
                (L**j * sin_wl - j * int_sin) / safe,
            )
        result = int_cos if self.cosine else int_sin
        return np.where(w == 0, L ** (power + 1) / (power + 1), result)

    def transform(self, samples: np.ndarray, axis: int) -> np.ndarray:
        """Midpoint-rule coefficients along ``axis`` of samples at the cell centres."""
        cells = samples.shape[axis]
        kind = 4 if self.shift else 2
        y = (scipy.fft.dct if self.cosine else scipy.fft.dst)(samples, type=kind, axis=axis)
        if self.first:  # the top DST-II output (n = cells) has twice the discrete norm
            y = np.delete(y, -1, axis=axis)
        n = self.modes(y.shape[axis])
        scale = (self.length / cells / 2) / self.norm2(n)
        return y * scale.reshape([-1 if a == axis else 1 for a in range(samples.ndim)])

    def decay(self, n, lam: float, t: float) -> np.ndarray:
        return np.exp(-lam * t * self.omega(n) ** 2)

    def tail(self, start: int, lam: float, t: float) -> float:
        """A bound of sum_{n >= start} exp(-lam omega_n^2 t) (geometric ratio bound)."""
        ratio = np.exp(-lam * t * (np.pi / self.length) ** 2 * (2 * (start + self.shift) + 1))
        return float(self.decay(start, lam, t) / (1 - ratio))


def box_sides(problem: Problem) -> list[list[Side]]:
    """Per axis its (lo, hi) sides as the series take them (``SERIES``), or a SpecError
    naming the first side they cannot take."""
    if problem.source is not None:
        raise SpecError(
            "source", "method 'analytic' has no series with a source; use method 'fd' or 'fem'"
        )
    sides = {
        side: pose(SERIES, "method 'analytic'", condition, side)
        for side, condition in problem.boundary.items()
    }
    return [[sides[AXES[a] + s] for s in "-+"] for a in range(problem.dim)]


def _lift(
    problem: Problem, lam: float, sides: list[list[Side]]
) -> tuple[float, float, np.ndarray, np.ndarray]:
    """(c, p0, A, B) of the lift c t + p0 + sum_a A_a s_a^2 + B_a s_a, or a SpecError."""
    dim, k = problem.dim, problem.conductivity.constant
    A, B = np.zeros(dim), np.zeros(dim)
    fixed = [a for a in range(dim) if any(b.fixed for b in sides[a])]
    if not fixed:
        for a, (lo, hi) in enumerate(sides):
            B[a] = lo.datum / k
            A[a] = -(lo.datum + hi.datum) / (2 * k * problem.lengths[a])
        return 2 * lam * A.sum(), 0.0, A, B
    checked = [a for a in range(dim) if len(fixed) > 1 or a not in fixed]
    hot = [
        AXES[a] + s for a in checked for s, b in zip("-+", sides[a]) if not b.fixed and b.datum != 0
    ]
    values = {b.datum for a in fixed for b in sides[a] if b.fixed}
    if hot or len(values) > 1 and len(fixed) > 1:
        why = (
            f"neumann side {hot[0]} has a nonzero flux"
            if hot
            else f"the dirichlet values {sorted(values)} differ on axes "
            f"{', '.join(AXES[a] for a in fixed)}"
        )
        raise SpecError(
            "boundary",
            f"method 'analytic' lifts the boundary data by a polynomial "
            f"steady state, which does not exist here: {why}; use method "
            f"'fd' or 'fem'",
        )
    if len(fixed) > 1:
        return 0.0, values.pop(), A, B
    a, (lo, hi) = fixed[0], sides[fixed[0]]
    L = problem.lengths[a]
    if lo.fixed == hi.fixed:
        B[a] = (hi.datum - lo.datum) / L
        return 0.0, lo.datum, A, B
    if lo.fixed:
        B[a] = -hi.datum / k
        return 0.0, lo.datum, A, B
    B[a] = lo.datum / k
    return 0.0, hi.datum - B[a] * L, A, B


def _evaluate(weights: np.ndarray, phis: list[np.ndarray]) -> np.ndarray:
    """sum_n weights[n] prod_a phis[a][p, n_a] for every point p, in blocks of points."""
    out = np.zeros(len(phis[0]))
    if weights.size == 0:
        return out
    rest = int(np.prod(weights.shape[1:]))
    block = max(1, CHUNK // max(rest, weights.shape[0]))
    for start in range(0, len(out), block):
        part = slice(start, start + block)
        value = phis[0][part] @ weights.reshape(weights.shape[0], -1)
        for phi in phis[1:]:
            value = np.einsum("pm,pmr->pr", phi[part], value.reshape(len(value), phi.shape[1], -1))
        out[part] = value[:, 0]
    return out


def _truncate(sizes: np.ndarray, beyond: float, budget: float) -> tuple[int, float]:
    """The fewest leading terms whose dropped rest sum(sizes[M:]) + beyond is <= budget."""
    rest = np.append(np.cumsum(sizes[::-1])[::-1], 0.0) + beyond
    keep = int(np.argmax(rest <= budget)) if rest[-1] <= budget else len(sizes)
    return keep, float(rest[keep])


class _Separable:
    """scale * prod_a f_a(s_a), each f_a a quadratic in s_a, with closed-form coefficients."""

    def __init__(self, scale: float, polynomials, axes: list[Axis], count: int):
        self.scale, self.axes = scale, axes
        self.coefficients = []
        for axis, poly in zip(axes, polynomials):
            n = axis.modes(count)
            c = sum(p * axis.moments(m, n) for m, p in enumerate(poly) if p) / axis.norm2(n)
            self.coefficients.append(c)

    def __call__(self, s: np.ndarray, lam: float, t: float, budget: float):
        """Values at local coordinates s (n, dim), the truncation bound and modes per axis."""
        sizes, beyond = [], []
        for axis, c in zip(self.axes, self.coefficients):
            sizes.append(np.abs(c) * axis.decay(axis.modes(len(c)), lam, t))
            beyond.append(np.abs(c).max() * axis.tail(axis.first + len(c), lam, t))
        totals = np.array([z.sum() + b for z, b in zip(sizes, beyond)])
        value, kept, dropped = abs(self.scale) * np.ones(len(s)), [], []
        for a, (axis, c) in enumerate(zip(self.axes, self.coefficients)):
            others = np.prod(np.delete(totals, a))
            share = budget / (len(self.axes) * others * abs(self.scale))
            keep, rest = _truncate(sizes[a], beyond[a], share)
            n = axis.modes(keep)
            value = value * (axis.phi(s[:, a], n) @ (c[:keep] * axis.decay(n, lam, t)))
            kept.append(keep)
            dropped.append(rest)
        held = np.array([z[:m].sum() for z, m in zip(sizes, kept)])
        bound = abs(self.scale) * (np.prod(held + dropped) - np.prod(held))
        return np.sign(self.scale) * value, bound, kept


class _Transformed:
    """The coefficient tensor of a non-constant u0 by the midpoint rule (DST/DCT).

    Truncation bounds use, per axis, the largest |b_n| over the other indices; coefficients
    beyond the grid are taken no larger than the largest in the upper half of the grid.
    The tensor depends on u0, the box, the axes and the grid alone, so a process keeps the
    last ``TRANSFORMS_KEPT`` (a table or a map asks for the same problem at many runs'
    points)."""

    def __init__(self, problem: Problem, axes: list[Axis], cells: int):
        self.axes = axes
        key = (problem.initial.text, problem.dim, problem.domain, tuple(axes), cells)
        if key not in _TRANSFORMS:
            _TRANSFORMS[key] = self._tensor(problem, cells)
            while len(_TRANSFORMS) > TRANSFORMS_KEPT:
                _TRANSFORMS.pop(next(iter(_TRANSFORMS)))
        self.coefficients, self.error, self.sizes = _TRANSFORMS[key]

    def _tensor(self, problem: Problem, cells: int) -> tuple[np.ndarray, float, list[np.ndarray]]:
        """(coefficients, their error estimate, per axis the largest |b_n| over the others)."""
        coefficients = self._transform(problem, cells)
        coarse = self._transform(problem, cells // 2)
        common = tuple(slice(0, m) for m in coarse.shape)
        error = float(np.abs(coefficients[common] - coarse).max())
        dim = len(self.axes)
        sizes = [
            np.abs(coefficients).max(axis=tuple(b for b in range(dim) if b != a))
            for a in range(dim)
        ]
        for array in (coefficients, *sizes):
            array.flags.writeable = False  # shared by every solve of the same u0
        return coefficients, error, sizes

    def _transform(self, problem: Problem, cells: int) -> np.ndarray:
        grid, _volume = cell_centres(problem.domain, (cells,) * problem.dim)
        values = problem.initial_values(grid).reshape((cells,) * problem.dim)
        for a, axis in enumerate(self.axes):
            values = axis.transform(values, a)
        return values

    def __call__(self, s: np.ndarray, lam: float, t: float, budget: float):
        shape, dim = self.coefficients.shape, len(self.axes)
        decays = [axis.decay(axis.modes(m), lam, t) for axis, m in zip(self.axes, shape)]
        totals = np.array(
            [g.sum() + axis.tail(axis.first + len(g), lam, t) for axis, g in zip(self.axes, decays)]
        )
        kept, bound = [], 0.0
        for a, (axis, g, size) in enumerate(zip(self.axes, decays, self.sizes)):
            others = np.prod(np.delete(totals, a))
            beyond = size[len(size) // 2 :].max() * axis.tail(axis.first + len(g), lam, t)
            keep, rest = _truncate(size * g, beyond, budget / (dim * others))
            kept.append(keep)
            bound += rest * others
        bound += self.error * np.prod([g[:m].sum() for g, m in zip(decays, kept)])
        weights = self.coefficients[tuple(slice(0, m) for m in kept)]
        for a, (g, m) in enumerate(zip(decays, kept)):
            weights = weights * g[:m].reshape([-1 if b == a else 1 for b in range(dim)])
        phis = [
            axis.phi(s[:, a], axis.modes(m)) for a, (axis, m) in enumerate(zip(self.axes, kept))
        ]
        return _evaluate(weights, phis), bound, kept


def _periodic_axes(problem: Problem) -> list[int]:
    return [
        a
        for a in range(problem.dim)
        if problem.shape is None and problem.boundary[AXES[a] + "-"].periodic
    ]


def _periodic(problem: Problem, points: np.ndarray, times: np.ndarray, options: dict) -> Solution:
    """u of a box with periodic axes: the sum of the even and odd problems of each (docstring)."""
    from sph.problem.conditions import parse_condition
    from sph.problem.expressions import Expression

    periodic = _periodic_axes(problem)
    walls = {
        "even": parse_condition("boundary", {"type": "neumann", "flux": 0}, problem.dim),
        "odd": parse_condition("boundary", {"type": "dirichlet", "value": 0}, problem.dim),
    }
    lo = np.array([a for a, _b in problem.domain])
    hi = np.array([b for _a, b in problem.domain])
    total, bounds = np.zeros((len(times), len(points))), np.zeros(len(times))
    for parity in itertools.product(("even", "odd"), repeat=len(periodic)):
        boundary = dict(problem.boundary)
        if "odd" in parity:  # the walls' (constant) data are even: the even part holds them
            for side, condition in problem.boundary.items():
                if not condition.periodic and condition.datum is not None:
                    homogeneous = {"type": condition.type, condition.datum_key: 0}
                    boundary[side] = parse_condition("boundary", homogeneous, problem.dim)
        for a, kind in zip(periodic, parity):
            boundary[AXES[a] + "-"] = boundary[AXES[a] + "+"] = walls[kind]

        def part(coords, parity=parity):
            x = np.stack(np.broadcast_arrays(*coords[: problem.dim]), axis=-1).reshape(
                -1, problem.dim
            )
            out = np.zeros(len(x))
            for mirror in itertools.product((False, True), repeat=len(periodic)):
                y, sign = x.copy(), 1.0
                for a, kind, flip in zip(periodic, parity, mirror):
                    if flip:
                        y[:, a] = lo[a] + hi[a] - y[:, a]
                        sign *= -1.0 if kind == "odd" else 1.0
                out += sign * problem.initial_values(y)
            return out / 2 ** len(periodic)

        text = f"{'/'.join(parity)} part of {problem.initial.text}"
        posed = dataclasses.replace(
            problem, boundary=boundary, initial=Expression(text, problem.dim, part, None)
        )
        solution = solve(posed, points, times, options)
        total += solution.u
        bounds += np.asarray(solution.meta.get("error_bound", np.zeros(len(times))))
    return Solution(
        u=total,
        times=times,
        points=points,
        meta={
            "method": "analytic",
            "error_bound": bounds.tolist(),
            "tol": number("tol", options["tol"], positive=True),
            "periodic": len(periodic),
        },
    )


def discretise(problem: Problem, times: np.ndarray, options: dict):
    """The function of the points that gives their Solution (:func:`solve`): with a
    conductivity tensor its coefficients are computed here, once (``reference.anisotropic``);
    the box's and the radial series at each call (a box's u0 coefficients are kept anyway,
    ``_Transformed``)."""
    if problem.velocity is not None:
        return _translated(problem, times, options)
    if problem.tensor is not None:
        from reference import anisotropic

        return anisotropic.discretise(problem, times, options)
    return lambda points: solve(problem, points, times, options)


MOVING = True  # a uniform translation (reference.field)


def _translated(problem: Problem, times: np.ndarray, options: dict):
    """u_rest(x - b t, t) for a uniform velocity b along the periodic axes (docstring)."""
    flow = problem.velocity
    lo = np.array([a for a, _b in problem.domain])
    probe = lo + problem.lengths * np.array(
        [[0.5] * problem.dim, *(np.eye(problem.dim) * 0.25 + 0.5)]
    )
    A, b = flow.linear(probe, 0.0, 1e-4 * float(problem.lengths.max()))
    if flow.uses_time or np.abs(A).max() > 1e-12 * max(np.abs(b).max(), 1e-300):
        raise SpecError(
            "velocity",
            "method 'analytic' has a material moving at one constant velocity only "
            "(use method 'pulse' for a Gaussian in an affine flow)",
        )
    rest = dataclasses.replace(problem, velocity=None)
    periodic = [a for a in range(problem.dim) if problem.boundary[AXES[a] + "-"].periodic]

    def at(points: np.ndarray) -> Solution:
        u = np.empty((len(times), len(points)))
        bounds, meta = [], {}
        for k, t in enumerate(times):
            shifted = points - b * t  # b is zero along the axes of walls
            for a in periodic:
                shifted[:, a] = lo[a] + np.mod(shifted[:, a] - lo[a], problem.lengths[a])
            solution = discretise(rest, np.array([t]), options)(shifted)
            u[k] = solution.u[0]
            bounds.extend(solution.meta.get("error_bound", [0.0]))
            meta = solution.meta
        return Solution(
            u=u,
            times=times,
            points=points,
            meta={**meta, "error_bound": bounds, "velocity": b.tolist()},
        )

    return at


def solve(problem: Problem, points: np.ndarray, times: np.ndarray, options: dict) -> Solution:
    """u at ``points`` for each of ``times`` from the series of the module docstring (on a
    disk, a ball or an annulus those of ``reference.radial``)."""
    if problem.tensor is not None:
        from reference import anisotropic

        return anisotropic.solve(problem, points, times, options)
    if _periodic_axes(problem):
        return _periodic(problem, points, times, options)
    if problem.shape is not None:
        from reference import radial

        return radial.solve(problem, points, times, options)
    if not problem.homogeneous:
        from reference import layered

        layers = layered.layers_of(problem)  # a 1D slab of materials: its own series
        if layers is not None:
            return layered.solve(problem, layers, points, times, options)
        varying = next(
            key
            for key in ("conductivity", "density", "heat_capacity")
            if getattr(problem, key).constant is None
        )
        raise SpecError(
            varying,
            f"method 'analytic' needs a homogeneous material, but {varying} "
            f"is {getattr(problem, varying).text!r}; use method 'fd' or 'fem'",
        )
    cells = integer("grid", options["grid"], minimum=8)
    tol = number("tol", options["tol"], positive=True)
    count = integer("max_modes", options["max_modes"], minimum=1)
    lam, dim = problem.lam, problem.dim
    sides = box_sides(problem)
    axes = [Axis.of(problem.lengths[a], sides[a]) for a in range(dim)]
    c, p0, A, B = _lift(problem, lam, sides)
    if problem.steady:  # the lift is the steady state when it does not heat up
        if c != 0:
            raise SpecError(
                "t_end",
                "steady: the fluxes through the sides do not balance, so "
                "the temperature keeps rising (no steady state)",
            )
        s = points - np.array([lo for lo, _ in problem.domain])
        u = (p0 + s**2 @ A + s @ B)[None, :]
        return Solution(
            u=u,
            times=times,
            points=points,
            meta={
                "method": "analytic",
                "lift": {"p0": float(p0), "A": A.tolist(), "B": B.tolist()},
                "error_bound": [0.0],
                "tol": tol,
                "notes": "steady: the polynomial lift",
            },
        )

    u0 = problem.initial.constant
    terms = []
    if (u0 or 0.0) != p0:
        terms.append(_Separable((u0 or 0.0) - p0, [(1.0,)] * dim, axes, count))
    for a in np.flatnonzero((A != 0) | (B != 0)):
        polys = [(1.0,)] * dim
        polys[a] = (0.0, B[a], A[a])
        terms.append(_Separable(-1.0, polys, axes, count))
    if u0 is None:
        terms.append(_Transformed(problem, axes, cells))

    lo = np.array([d[0] for d in problem.domain])
    s = points - lo
    u = np.empty((len(times), len(points)))
    bounds, modes = [], []
    for i, t in enumerate(times):
        if t == 0:
            u[i] = problem.initial_values(points)
            bounds.append(0.0)
            modes.append([0] * dim)
            continue
        u[i] = c * t + p0 + s**2 @ A + s @ B
        bound, kept = 0.0, np.zeros(dim, int)
        for term in terms:
            value, b, m = term(s, lam, t, tol / len(terms))
            u[i] += value
            bound += b
            kept = np.maximum(kept, m)
        bounds.append(float(bound))
        modes.append(kept.tolist())
        if bound > tol:
            warnings.warn(
                f"analytic: at t = {t:g} the error bound {bound:.1e} exceeds tol = "
                f"{tol:g}; raise grid or max_modes",
                RuntimeWarning,
                stacklevel=3,
            )
    transformed = u0 is None
    meta = {
        "method": "analytic",
        "diffusivity": lam,
        "tol": tol,
        "max_modes": count,
        "lift": {"c": float(c), "p0": float(p0), "A": A.tolist(), "B": B.tolist()},
        "coefficients": (
            f"midpoint rule by DST/DCT on {cells}^{dim} cells, closed form for the lift"
            if transformed
            else "closed form"
        ),
        "grid": cells if transformed else None,
        "transform_error": terms[-1].error if transformed else 0.0,
        "n_modes": modes,
        "error_bound": bounds,
        "notes": "t = 0 returns the initial condition as given; for t > 0 the error bound is "
        "the truncation tail plus the coefficient error",
    }
    return Solution(u=u, times=times, points=points, meta=meta)
