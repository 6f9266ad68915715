"""Exact solution of a 1D slab of layers (``materials:`` with constant k, rho, C in each
region) by its eigenfunction series.

On [x_0, x_m] split at x_1 < ... < x_{m-1} into layers of constant k_i and c_i = rho_i C_i,

    c_i u_t = k_i u_xx   in each layer,
    u and k u_x continuous at every interface,

with a constant value (dirichlet) or flux q = -k du/dn (neumann) on each end. Write
u = w + v (Carslaw & Jaeger 1959, sec. 3.13; Ozisik 1993, ch. 9; Hickson, Barry &
Mercer 2009, Math. Comput. Model. 50, 1569, for the multilayer form):

* the lift w is the steady state: linear in each layer with one flux through all of them,
  q = (u_0 - u_m) / sum_i d_i / k_i between two dirichlet ends, the neumann end's flux
  otherwise (two neumann ends: only both insulated, w = 0);
* v(x, t) = sum_n b_n exp(-mu_n t) X_n(x), the X_n the eigenfunctions of the
  Sturm-Liouville problem -(k X')' = mu c X with the ends' homogeneous conditions. In layer
  i, X_n = a_i sin(omega_i (x - x_i) + phi_i), omega_i = sqrt(mu c_i / k_i); continuity of
  X and k X' carries (a_i, phi_i) from one layer to the next.

The eigenvalues come from the modified Pruefer angle (Pruefer 1926; Pryce 1993, ch. 5):
with sigma_i = k_i omega_i = sqrt(mu k_i c_i), tan psi = sigma X / (k X') advances by
omega_i d_i across layer i and maps by tan psi' = (sigma_{i+1} / sigma_i) tan psi (in the
same half-turn) at an interface. psi(x_m; mu) increases with mu, from psi(x_0) = 0
(dirichlet) or pi / 2 (neumann), and mu_n is where it reaches the n-th multiple of pi
(dirichlet end) or of pi past pi / 2 (neumann end) above psi(x_0): the transcendental
equation of the layers, each root bracketed to within n_interfaces pi / S in sqrt(mu),
S = sum_i d_i sqrt(c_i / k_i), and found by Brent's method. No root is missed or counted
twice (the angle counts them).

The X_n are orthogonal with the weight c(x); b_n = int c v(x, 0) X_n / int c X_n^2, by
composite Gauss-Legendre quadrature in each layer (panels of at most a quarter wavelength
of the last mode kept), exact to rounding for a smooth u0 in each layer. Truncation: modes
up to the first whose bound |v0|_c max|X_n| exp(-mu_n t) / sqrt(int c X_n^2), times the
geometric tail factor, is below ``tol``. At t = 0 the series is not used and u0 is
returned as given (as ``reference.analytic`` does).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from reference.common import Solution
from sph.problem.errors import SpecError
from sph.problem.spec import Problem, Regions

SCAN = 4096  # points along the slab at which the region index is read for its interfaces
BISECTIONS = 60  # halvings that place an interface (to rounding on the unit slab)
NODES = 16  # Gauss-Legendre nodes per panel


@dataclass(frozen=True)
class Layers:
    """The slab: interface positions ``edges`` (m + 1, the ends included), k and c = rho C
    per layer, and its ends: ``fixed`` (dirichlet) and the datum (value or flux q)."""

    edges: np.ndarray
    k: np.ndarray
    c: np.ndarray
    fixed: tuple[bool, bool]
    data: tuple[float, float]

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.edges)

    def layer(self, x: np.ndarray) -> np.ndarray:
        """The layer index of each point (an interface point counts to the layer above)."""
        return np.clip(np.searchsorted(self.edges, x, side="right") - 1, 0, len(self.k) - 1)

    # -- the lift ---------------------------------------------------------------------
    def lift(self, x: np.ndarray) -> np.ndarray:
        """The steady state w(x): linear in each layer, one flux q through them all."""
        (lo_fixed, hi_fixed), (lo, hi) = self.fixed, self.data
        resistance = self.widths / self.k
        if lo_fixed and hi_fixed:
            q, start = (lo - hi) / resistance.sum(), lo  # q = -k u_x, the flux in +x
        elif lo_fixed:
            q, start = hi, lo  # -k du/dn at x_m is -k u_x
        elif hi_fixed:
            q = -lo  # -k du/dn at x_0 is k u_x
            start = hi + q * resistance.sum()
        else:
            if lo != 0 or hi != 0:
                raise SpecError(
                    "boundary",
                    "method 'analytic' on a layered slab with two neumann ends needs both "
                    "insulated (otherwise the slab keeps heating); use method 'fd' or 'fem'",
                )
            return np.zeros_like(x)
        at_edges = start - q * np.concatenate([[0.0], np.cumsum(resistance)])
        i = self.layer(x)
        return at_edges[i] - q * (x - self.edges[i]) / self.k[i]

    # -- the eigenproblem -------------------------------------------------------------
    @property
    def start(self) -> float:
        """psi at x_0: 0 at a dirichlet end, pi / 2 at a neumann end."""
        return 0.0 if self.fixed[0] else math.pi / 2

    def angle(self, root: float) -> tuple[float, np.ndarray, np.ndarray]:
        """psi(x_m) for mu = root**2, and per layer the amplitude a_i and phase phi_i of X
        (a_0 = 1) in X = a_i sin(omega_i (x - x_i) + phi_i)."""
        omega = root * np.sqrt(self.c / self.k)
        sigma = np.sqrt(self.k * self.c)  # sigma_i / root: only their ratios enter
        psi, a = self.start, 1.0
        amplitude, phase = np.empty(len(self.k)), np.empty(len(self.k))
        for i, d in enumerate(self.widths):
            amplitude[i], phase[i] = a, psi
            end = psi + omega[i] * d
            if i + 1 < len(self.k):
                ratio = sigma[i] / sigma[i + 1]
                turns = round(end / math.pi)
                rest = end - turns * math.pi  # in [-pi/2, pi/2]
                s, co = math.sin(rest), math.cos(rest)
                psi = turns * math.pi + math.atan2(s / ratio, co)  # tan psi' = tan / ratio
                a = a * math.hypot(s, co * ratio)  # X and k X' continuous
            else:
                psi = end
        return psi, amplitude, phase

    def targets(self, count: int) -> np.ndarray:
        """The first ``count`` values psi(x_m) of the eigenvalues above psi(x_0)."""
        offset = 0.0 if self.fixed[1] else math.pi / 2
        first = math.floor((self.start - offset) / math.pi) + 1
        return offset + math.pi * (first + np.arange(count))

    @property
    def zero_mode(self) -> bool:
        """Two neumann ends: the constant is an eigenfunction (mu = 0)."""
        return not self.fixed[0] and not self.fixed[1]

    def roots(self, count: int) -> np.ndarray:
        """sqrt(mu_n) of the first ``count`` nonzero eigenvalues, each bracketed from the
        angle's bounds |psi(x_m) - psi(x_0) - root S| <= n_interfaces pi."""
        S = float(np.sum(self.widths * np.sqrt(self.c / self.k)))
        slack = (len(self.k) - 1) * math.pi + 1e-9
        out = np.empty(count)
        for n, target in enumerate(self.targets(count)):
            gap = lambda r, target=target: self.angle(r)[0] - target
            lo = max((target - self.start - slack) / S, 0.0)
            hi = (target - self.start + slack) / S
            out[n] = lo if gap(lo) == 0 else brentq(gap, lo, hi, xtol=1e-15, rtol=1e-15)
        return out

    def modes(self, roots: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """X_n at x (modes, points), normalised to int c X_n^2 = 1, and their maxima."""
        i = self.layer(x)
        out = np.empty((len(roots), len(x)))
        top = np.empty(len(roots))
        for n, root in enumerate(roots):
            if root == 0:
                out[n] = 1.0
                top[n] = 1.0
            else:
                _psi, amplitude, phase = self.angle(root)
                omega = root * np.sqrt(self.c / self.k)
                out[n] = amplitude[i] * np.sin(omega[i] * (x - self.edges[i]) + phase[i])
                top[n] = amplitude.max()
            norm = math.sqrt(self.norm2(root))
            out[n] /= norm
            top[n] /= norm
        return out, top

    def norm2(self, root: float) -> float:
        """int c X^2 over the slab, in closed form per layer."""
        if root == 0:
            return float(np.sum(self.c * self.widths))
        _psi, a, phi = self.angle(root)
        omega = root * np.sqrt(self.c / self.k)
        d = self.widths
        return float(
            np.sum(
                self.c
                * a**2
                * (d / 2 - (np.sin(2 * (omega * d + phi)) - np.sin(2 * phi)) / (4 * omega))
            )
        )

    def quadrature(self, root_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Composite Gauss-Legendre nodes and weights times c, each panel at most a quarter
        wavelength of the mode of sqrt(mu) = root_max."""
        g, w = np.polynomial.legendre.leggauss(NODES)
        nodes, weights = [], []
        for i, d in enumerate(self.widths):
            omega = root_max * math.sqrt(self.c[i] / self.k[i])
            panels = max(4, math.ceil(omega * d / (math.pi / 2)))
            left = self.edges[i] + d * np.arange(panels) / panels
            nodes.append((left[:, None] + d / panels * (g + 1) / 2).ravel())
            weights.append(np.tile(w * d / panels / 2 * self.c[i], panels))
        return np.concatenate(nodes), np.concatenate(weights)


def layers_of(problem: Problem) -> Layers | None:
    """The layers of a 1D problem posed with ``materials:`` whose regions hold constant
    k, rho and C, or None for any other problem. The interfaces are where the region
    index changes along the slab (read at SCAN points, each change placed by bisection)."""
    if problem.dim != 1 or not isinstance(problem.conductivity, Regions):
        return None
    keys = (problem.conductivity, problem.density, problem.heat_capacity)
    if any(value.constant is None for r in keys for _n, _w, value in r.regions):
        return None
    (lo, hi), regions = problem.domain[0], problem.conductivity
    x = np.linspace(lo, hi, SCAN + 1)
    index = regions.index(x[:, None])
    edges = [lo]
    for j in np.flatnonzero(index[1:] != index[:-1]):
        a, b = x[j], x[j + 1]
        for _ in range(BISECTIONS):
            mid = (a + b) / 2
            if regions.index(np.array([[mid]]))[0] == index[j]:
                a = mid
            else:
                b = mid
        edges.append((a + b) / 2)
    edges.append(hi)
    layer = np.concatenate([[index[0]], index[1:][index[1:] != index[:-1]]])
    value = lambda field: np.array([field.regions[r][2].constant for r in layer])
    from reference.analytic import box_sides

    (lo_side, hi_side) = box_sides(problem)[0]
    return Layers(
        edges=np.array(edges),
        k=value(problem.conductivity),
        c=value(problem.density) * value(problem.heat_capacity),
        fixed=(lo_side.fixed, hi_side.fixed),
        data=(lo_side.datum, hi_side.datum),
    )


def solve(
    problem: Problem, layers: Layers, points: np.ndarray, times: np.ndarray, options: dict
) -> Solution:
    """u at ``points`` for each of ``times`` from the series of the module docstring."""
    tol, max_modes = float(options["tol"]), int(options["max_modes"])
    x = points[:, 0]
    positive = [t for t in times if t > 0]
    t_min = min(positive) if positive else math.inf
    if problem.steady:
        return Solution(
            u=layers.lift(x)[None, :],
            times=times,
            points=points,
            meta={"method": "analytic", "series": "layered", "error_bound": [0.0], "tol": tol},
        )
    count = 16
    while True:  # enough modes for the earliest time: the last one's bound below tol
        roots = layers.roots(count)
        if layers.zero_mode:
            roots = np.concatenate([[0.0], roots])
        nodes, weights = layers.quadrature(roots[-1])
        v0 = problem.initial_values(nodes[:, None]) - layers.lift(nodes)
        size = math.sqrt(float(weights @ v0**2))  # |v0|_c bounds every |b_n|
        X, top = layers.modes(roots, nodes)
        mu = roots**2
        ratio = math.exp(-t_min * (mu[-1] - mu[-2])) if t_min < math.inf else 0.0
        last = size * top[-1] * math.exp(-t_min * mu[-1]) / (1 - min(ratio, 0.5))
        if last <= tol or count >= max_modes or t_min == math.inf:
            break
        count = min(2 * count, max_modes)
    b = X @ (weights * v0)
    at, _top = layers.modes(roots, x)
    u = np.empty((len(times), len(x)))
    for j, t in enumerate(times):
        if t == 0:
            u[j] = problem.initial_values(points)
        else:
            u[j] = layers.lift(x) + (b * np.exp(-mu * t)) @ at
    return Solution(
        u=u,
        times=times,
        points=points,
        meta={
            "method": "analytic",
            "series": "layered",
            "interfaces": layers.edges[1:-1].tolist(),
            "n_modes": len(roots),
            "error_bound": [float(last) if t > 0 else 0.0 for t in times],
            "tol": tol,
            "notes": "eigenfunction series of the layered slab; t = 0 returns the initial "
            "condition as given",
        },
    )
