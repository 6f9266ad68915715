"""Fourier pseudo-spectral solution on a fully periodic box, moving or at rest: ETDRK4 in time.

The problem: rho C (u_t + v . grad u) = div(K grad u) + s on a box whose every side is
periodic, for a homogeneous material (constant k, rho, C; a constant conductivity tensor K
too), any velocity v(x, t) of ``velocity`` (divergence-free, ``sph.problem.flows``) and any
source s(x, t). With div v = 0, v . grad u = div(v u), so in Fourier space

    d u_k / dt = L_k u_k + N_k(u, t),   L_k = -(k . K k) / (rho C),
    N(u, t) = -div(v u) + s / (rho C),

k = 2 pi m / L (m integer, per axis) the wavenumbers of the grid of ``n`` points along axis 0
(the same spacing, as near as the lengths allow, on the others; an even count per axis).

Space: u is held by its Fourier coefficients (numpy's real FFT). N is formed
pseudo-spectrally: u on the grid, the products v_a u there, their transforms times -i k_a.
Every coefficient with 3 |m_a| >= n_a on some axis is zeroed, in u0 and in N at each
evaluation (the 2/3 rule, Orszag 1971): a product of two fields of that band aliases only
onto modes outside it, so the kept modes are those of the exact product (for a velocity
whose own modes lie in the band, as for the named flows; the Taylor-Green cells have
|m| = 1). The flux form keeps the mean of u (the heat) to rounding.

Time: the exponential time differencing Runge-Kutta scheme of order 4 (ETDRK4; Cox &
Matthews 2002, J. Comput. Phys. 176), which integrates the diagonal linear part exactly and
N by four stages; its coefficients phi_j(h L) by the contour integral of Kassam & Trefethen
(2005, SIAM J. Sci. Comput. 26), 32 points on a circle of radius 1 about each h L_k, which
avoids the cancellation of the formulas at small |h L|. Diffusion is thus exact and the
step is bounded only by the explicit treatment of v, h max|v| k_max <= 2.8 on the
imaginary axis, and set for accuracy:

* ``dt: auto``: start from h_0 = min(COURANT / (max|v| max|k|), t_max / 8) (one step for
  pure diffusion without a source, where N = 0 and the step is exact), run at h and h / 2,
  and halve again until the difference of the last two runs, divided by 2^4 - 1 (Richardson:
  the error of the finer of two runs of a fourth-order scheme), is at most ``tol`` times
  max|u| (over the grid and the output times); the finer run is the answer. A given
  ``dt`` (a number) runs at dt and 2 dt. Each interval between output times gets a whole
  number of equal steps.

Error: ``meta["time_error"]`` is that Richardson estimate (max over the grid and the output
times); ``meta["space_error"]`` is max |u_n - u_{n/2}| at the nodes of the coarser grid (a
subset of the finer one) for a run at n / 2 with the same steps: the error of the run at
n / 2, which bounds that of the run at n when the coefficients decay geometrically (a
smooth solution: each halving of the mesh at least squares the error). ``error_estimate``
is their sum, relative to max|u| in ``relative_error_estimate``.

Points: the trigonometric polynomial of the kept modes evaluated at each point (per axis
the factors exp(i k_a x_a), their tensor product summed), exact for the discrete field; at
t = 0 it is the band-limited u0. Refused: a side that is not periodic (key
``boundary.<side>``), a domain other than a box (``domain``), a varying material (its key),
a steady problem (``t_end``).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from reference.common import Solution, finite_solution
from sph.problem.errors import SpecError
from sph.problem.spec import MATERIAL_KEYS, Problem
from sph.problem.validate import integer, number

MOVING = True  # poses a problem with a velocity (reference.field)
N = {1: 256, 2: 128, 3: 32}
COURANT = 1.0  # h max|v| max|k| of the first step of dt: auto
CONTOUR = 32  # points on the contour of the phi functions (Kassam & Trefethen 2005)
MAX_HALVINGS = 12  # of dt: auto
CHUNK = 4_000_000  # complex values per block when evaluating at points


def defaults(problem: Problem) -> dict:
    return {"n": N[problem.dim], "dt": "auto", "tol": 1e-10}


def _check(problem: Problem) -> None:
    if problem.steady:
        raise SpecError(
            "t_end",
            "method 'spectral' marches in time; a periodic box has no unique steady state",
        )
    if problem.shape is not None:
        raise SpecError(
            "domain",
            "method 'spectral' solves on a periodic box; for another domain use method 'fem'",
        )
    for side, condition in problem.boundary.items():
        if not condition.periodic:
            raise SpecError(
                f"boundary.{side}",
                f"method 'spectral' needs every side periodic, but {side} is {condition.type}; "
                "use method 'fd' (or 'fem' without periodic sides)",
            )
    for key in MATERIAL_KEYS:
        if getattr(problem, key).constant is None:
            raise SpecError(
                key,
                f"method 'spectral' needs a homogeneous material, but {key} is "
                f"{getattr(problem, key).text!r}; use method 'fd' or 'fem'",
            )


def kept(n: int) -> int:
    """The largest |m| the 2/3 rule keeps of n points: 3 |m| < n, so that a product's modes
    |m| <= 2 kept(n) alias (to m -+ n) beyond the kept band."""
    return (n - 1) // 3


class Grid:
    """The grid of ``shape`` points on the box, its wavenumbers and the 2/3-rule mask of the
    real FFT's coefficients (the last axis halved)."""

    def __init__(self, problem: Problem, shape: tuple[int, ...]):
        self.shape, self.dim = shape, len(shape)
        self.lo = np.array([a for a, _b in problem.domain])
        self.lengths = problem.lengths
        lines = [self.lo[a] + self.lengths[a] * np.arange(n) / n for a, n in enumerate(shape)]
        self.points = np.stack(np.meshgrid(*lines, indexing="ij"), axis=-1).reshape(-1, self.dim)
        modes = [np.fft.fftfreq(n, 1.0 / n) for n in shape[:-1]]
        modes.append(np.fft.rfftfreq(shape[-1], 1.0 / shape[-1]))
        self.modes = modes  # integer m per axis
        self.k = [
            (2 * math.pi / self.lengths[a])
            * m.reshape([-1 if b == a else 1 for b in range(self.dim)])
            for a, m in enumerate(modes)
        ]
        keep = np.ones(tuple(len(m) for m in modes), dtype=bool)
        for a, m in enumerate(modes):
            keep &= (3 * np.abs(m) < shape[a]).reshape(
                [-1 if b == a else 1 for b in range(self.dim)]
            )
        self.keep = keep
        self.k_max = max(2 * math.pi / self.lengths[a] * kept(n) for a, n in enumerate(shape))

    def forward(self, values: np.ndarray) -> np.ndarray:
        return np.fft.rfftn(values.reshape(self.shape))

    def inverse(self, coefficients: np.ndarray) -> np.ndarray:
        return np.fft.irfftn(coefficients, s=self.shape, axes=tuple(range(self.dim)))


def _phi(hL: np.ndarray) -> tuple[np.ndarray, ...]:
    """exp(hL / 2), exp(hL) and the ETDRK4 coefficients Q, f1, f2, f3 divided by h
    (Kassam & Trefethen 2005, eq. 2.5 with the contour mean)."""
    roots = np.exp(1j * math.pi * (np.arange(1, CONTOUR + 1) - 0.5) / CONTOUR)
    z = hL[..., None] + roots
    ez = np.exp(z)
    q = np.mean((np.exp(z / 2) - 1) / z, axis=-1).real
    f1 = np.mean((-4 - z + ez * (4 - 3 * z + z**2)) / z**3, axis=-1).real
    f2 = np.mean((2 + z + ez * (z - 2)) / z**3, axis=-1).real
    f3 = np.mean((-4 - 3 * z - z**2 + ez * (4 - z)) / z**3, axis=-1).real
    return np.exp(hL / 2), np.exp(hL), q, f1, f2, f3


class Equation:
    """L and N of the module docstring on one grid."""

    def __init__(self, problem: Problem, grid: Grid):
        self.grid = grid
        capacity = problem.density.constant * problem.heat_capacity.constant
        K = problem.K if problem.K is not None else problem.conductivity.constant * np.eye(grid.dim)
        self.L = (
            -sum(K[a, b] * grid.k[a] * grid.k[b] for a in range(grid.dim) for b in range(grid.dim))
            / capacity
        )
        self.L = np.broadcast_to(self.L, grid.keep.shape).copy()
        self.flow = problem.velocity
        self.problem, self.capacity = problem, capacity
        self._v: list[np.ndarray] | None = None  # v on the grid, for a flow steady in time
        if self.flow is not None and not self.flow.uses_time:
            self._v = self.velocity(0.0)
        self.timed_source = problem.source is not None and problem.source.uses_time
        self._s = None
        if problem.source is not None and not self.timed_source:
            self._s = grid.forward(problem.source_values(grid.points)) / capacity
        self.active = self.flow is not None or problem.source is not None
        self.speed = self._speed()
        self._cache: dict[float, tuple[np.ndarray, ...]] = {}

    def velocity(self, t: float) -> list[np.ndarray]:
        """The components of v on the grid at time t."""
        if self._v is not None:
            return self._v
        assert self.flow is not None
        v = self.flow(self.grid.points, t)
        return [v[:, a].reshape(self.grid.shape) for a in range(self.grid.dim)]

    def _speed(self) -> float:
        """max|v| over the grid (at 9 times up to t_end for a flow that depends on t)."""
        if self.flow is None:
            return 0.0
        times = np.linspace(0, self.problem.t_end or 1.0, 9) if self._v is None else [0.0]
        return float(max(np.abs(c).max() for t in times for c in self.velocity(float(t))))

    def nonlinear(self, coefficients: np.ndarray, t: float) -> np.ndarray:
        """N(u, t): -div(v u) + s / (rho C), masked to the kept modes."""
        grid = self.grid
        out = np.zeros_like(coefficients)
        if self.flow is not None:
            u = grid.inverse(coefficients)
            v = self.velocity(t)
            for a in range(grid.dim):
                out -= 1j * grid.k[a] * grid.forward(v[a] * u)
        if self._s is not None:
            out += self._s
        elif self.timed_source:
            out += grid.forward(self.problem.source_values(grid.points, t)) / self.capacity
        out[~grid.keep] = 0.0
        return out

    def coefficients(self, h: float) -> tuple[np.ndarray, ...]:
        key = float(h)
        if key not in self._cache:
            self._cache[key] = _phi(h * self.L)
        return self._cache[key]

    def step(self, u: np.ndarray, t: float, h: float) -> np.ndarray:
        """One ETDRK4 step (Cox & Matthews 2002, eqs. 26-29) from t to t + h."""
        E2, E, q, f1, f2, f3 = self.coefficients(h)
        if not self.active:
            return E * u
        Nu = self.nonlinear(u, t)
        a = E2 * u + h * q * Nu
        Na = self.nonlinear(a, t + h / 2)
        b = E2 * u + h * q * Na
        Nb = self.nonlinear(b, t + h / 2)
        c = E2 * a + h * q * (2 * Nb - Nu)
        Nc = self.nonlinear(c, t + h)
        return E * u + h * (f1 * Nu + 2 * f2 * (Na + Nb) + f3 * Nc)


def _march(
    equation: Equation, u0: np.ndarray, times: np.ndarray, counts: list[int]
) -> dict[float, np.ndarray]:
    """The coefficients at each of ``times`` (t -> coefficients), ``counts[i]`` equal steps
    over the i-th interval between the sorted distinct times (from 0)."""
    marks = np.unique(np.concatenate([[0.0], times]))
    states = {0.0: u0}
    u, t = u0, 0.0
    for end, count in zip(marks[1:], counts):
        h = (end - t) / count
        for j in range(count):
            u = equation.step(u, t + j * h, h)
        t = float(end)
        states[t] = u
        if not np.all(np.isfinite(u)):
            raise RuntimeError(
                f"spectral: non-finite values by t = {t:g} (the step h = {h:.3g} is beyond "
                "the explicit stability limit of the advection; give a smaller dt)"
            )
    return states


def _counts(times: np.ndarray, h: float) -> list[int]:
    marks = np.unique(np.concatenate([[0.0], times]))
    return [max(1, math.ceil(float(b - a) / h - 1e-9)) for a, b in zip(marks[:-1], marks[1:])]


def _difference(a: dict, b: dict, grid: Grid, times: np.ndarray) -> float:
    return max(
        float(np.abs(grid.inverse(a[float(t)]) - grid.inverse(b[float(t)])).max()) for t in times
    )


def grid_shape(problem: Problem, n: int) -> tuple[int, ...]:
    """Even point counts per axis: n along axis 0, the same spacing (as near as may be) on
    the others."""
    lengths = problem.lengths
    return tuple(max(4, 2 * round(n * L / lengths[0] / 2)) for L in lengths)


def _initial(problem: Problem, grid: Grid) -> np.ndarray:
    """The coefficients of u0 on the grid, masked to the kept modes."""
    coefficients = grid.forward(problem.initial_values(grid.points))
    coefficients[~grid.keep] = 0.0
    return coefficients


def _scale(states: dict[float, np.ndarray], grid: Grid) -> float:
    """max |u| over the grid and the states (the scale of ``tol``)."""
    return max(max(float(np.abs(grid.inverse(c)).max()) for c in states.values()), 1e-300)


def _first_step(equation: Equation, times: np.ndarray, option: object) -> float:
    """The step of the first of the two runs: twice a given dt, or for ``auto`` the
    Courant rule of the module docstring (t_max for pure diffusion, which is exact)."""
    t_max = float(times.max())
    if option != "auto":
        return 2 * number("dt", option, positive=True)
    if not equation.active:
        return t_max
    rate = equation.speed * equation.grid.k_max
    return t_max / 8 if rate == 0 else min(COURANT / rate, t_max / 8)


def _timed(
    equation: Equation, u0: np.ndarray, times: np.ndarray, option: object, tol: float
) -> tuple[dict[float, np.ndarray], list[int], float]:
    """The states of the finer of the last two runs, its steps per interval and the
    Richardson estimate of its error (module docstring, ``dt``)."""
    positive = times[times > 0]
    if not len(positive):
        return {0.0: u0}, [], 0.0
    counts = _counts(times, _first_step(equation, times, option))
    if not equation.active:  # N = 0: each step is exact
        return _march(equation, u0, times, counts), counts, 0.0
    coarse = _march(equation, u0, times, counts)
    for _ in range(MAX_HALVINGS):
        counts = [2 * c for c in counts]
        states = _march(equation, u0, times, counts)
        error = _difference(states, coarse, equation.grid, positive) / (2**4 - 1)
        if option != "auto" or error <= tol * _scale(states, equation.grid):
            break
        coarse = states
    return states, counts, error


def discretise(
    problem: Problem, times: np.ndarray, options: dict
) -> Callable[[np.ndarray], Solution]:
    """The Fourier coefficients at ``times`` (the module docstring), solved once: returns
    the function of (checked) points that sums them there."""
    _check(problem)
    n = integer("n", options["n"], minimum=8)
    tol = number("tol", options["tol"], positive=True)
    if options["dt"] != "auto":
        number("dt", options["dt"], positive=True)
    shape = grid_shape(problem, n)
    grid = Grid(problem, shape)
    equation = Equation(problem, grid)
    u0 = _initial(problem, grid)
    times = np.asarray(times, dtype=float)
    states, counts, time_error = _timed(equation, u0, times, options["dt"], tol)
    marks = np.unique(np.concatenate([[0.0], times]))
    h_used = min(((b - a) / c for a, b, c in zip(marks[:-1], marks[1:], counts)), default=0.0)
    # the run at n / 2 with the same steps: the space error of the coarser grid
    half_grid = Grid(problem, tuple(s // 2 for s in shape))
    half = _march(Equation(problem, half_grid), _initial(problem, half_grid), times, counts)
    every_other = tuple(slice(None, None, 2) for _ in shape)
    space_error = max(
        float(
            np.abs(
                grid.inverse(states[float(t)])[every_other] - half_grid.inverse(half[float(t)])
            ).max()
        )
        for t in marks
    )
    courant = float(h_used * equation.speed * grid.k_max)
    meta = {
        "method": "spectral",
        "grid": list(shape),
        "kept_modes": [kept(s) for s in shape],
        "scheme": "Fourier pseudo-spectral (2/3 rule), ETDRK4 (Cox & Matthews 2002)",
        "dt": float(h_used),
        "steps": int(sum(counts)),
        "courant": float(courant),
        "time_error": float(time_error),
        "space_error": float(space_error),
        "error_estimate": float(time_error + space_error),
        "relative_error_estimate": float((time_error + space_error) / _scale(states, grid)),
        "notes": "space_error is max |u_n - u_(n/2)| on the coarser nodes (the run at n/2); "
        "time_error the Richardson estimate of the finer of the last two step sizes",
    }
    band = [np.flatnonzero(3 * np.abs(m) < s) for m, s in zip(grid.modes, shape)]
    wavenumbers = [2 * math.pi * grid.modes[a][band[a]] / grid.lengths[a] for a in range(grid.dim)]
    total = int(np.prod(shape))

    def values(coefficients: np.ndarray, points: np.ndarray) -> np.ndarray:
        """The trigonometric polynomial of the kept modes at the points: the real FFT's half
        axis doubled but for its zero mode (the Nyquist mode is never kept)."""
        c = coefficients[np.ix_(*band)] / total
        c = c * np.where(grid.modes[-1][band[-1]] == 0, 1.0, 2.0)
        offset = points - grid.lo
        out = np.empty(len(points))
        per = max(1, CHUNK // max(1, c.size))
        for start in range(0, len(points), per):
            part = offset[start : start + per]
            factors = [np.exp(1j * np.outer(part[:, a], wavenumbers[a])) for a in range(grid.dim)]
            acc = c
            # contract the first axis with each point's factor, then the next, ...
            acc = np.tensordot(factors[0], acc, axes=([1], [0]))  # (p, ...)
            for a in range(1, grid.dim):
                acc = np.einsum("pj...,pj->p...", acc, factors[a])
            out[start : start + per] = acc.real
        return out

    def at(points: np.ndarray) -> Solution:
        u = np.array([values(states[float(t)], points) for t in times])
        return finite_solution("spectral", u, times, points, meta)

    return at
