"""A Gaussian pulse carried by an affine flow: the closed form of u_t + v . grad u = lambda
Laplacian(u) with v = A x + b (constant A, b; tr A = 0) in free space.

From u0 = a exp(-|x - c|^2 / (2 sigma^2)) the solution stays a Gaussian,

    u(x, t) = a sqrt(det S_0 / det S(t)) exp(-(x - m)^T S(t)^-1 (x - m) / 2),

whose mean follows the flow and whose covariance is stretched by it and grows by
diffusion (the moment equations of the Fokker-Planck equation, Risken 1989, sec. 3.1):

    dm/dt = A m + b,                    m(0) = c,
    dS/dt = A S + S A^T + 2 lambda I,   S(0) = sigma^2 I.

With Phi(t) = exp(A t): m(t) = Phi c + (integral_0^t Phi ds) b and
S(t) = Phi S_0 Phi^T + 2 lambda integral_0^t Phi(s) Phi(s)^T ds, both read from one
matrix exponential each (Van Loan 1978, thm. 1): exp([[A, b], [0, 0]] t) holds the mean's
terms, exp([[-A, I], [0, A^T]] t) = [[., G], [0, F]] gives the integral as F^T G.
For the shear A = [[0, gamma], [0, 0]] (A^2 = 0, so Phi = I + A t) this is

    S(t) = (I + A t) S_0 (I + A t)^T + 2 lambda (t I + t^2 (A + A^T) / 2 + t^3 A A^T / 3),

i.e. S_xx = sigma^2 (1 + gamma^2 t^2) + 2 lambda (t + gamma^2 t^3 / 3),
S_xy = sigma^2 gamma t + lambda gamma t^2, S_yy = sigma^2 + 2 lambda t.
The heat a (2 pi)^(d/2) sigma^d is conserved (det Phi = 1).

On a box the free-space pulse is summed over its images along the periodic axes (which
the flow must leave unchanged: A e_a = 0); the walls that are not periodic must not feel
it. The reference's own error is the largest pulse on those walls over the times,
relative to a (``meta["wall_tail"]``), and a problem where it exceeds TAIL is refused, as
is one whose ``initial`` is not the pulse of the options (checked at sample points) or
whose material, source or flow is outside the closed form.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from scipy.linalg import expm

from reference.common import Solution, finite_solution
from sph.problem.errors import SpecError
from sph.problem.spec import AXES, Problem
from sph.problem.validate import number

MOVING = True  # poses a problem with a velocity (reference.field)
TAIL = 1e-6  # the largest pulse on a wall that is not periodic, relative to its amplitude
MATCH = 1e-10  # the initial field against the pulse at sample points, relative to a
SAMPLES = 17  # sample points per axis for the initial-field check


def defaults(problem: Problem) -> dict:
    return {"center": None, "width": None, "amplitude": 1.0}


def moments(
    A: np.ndarray, b: np.ndarray, c: np.ndarray, s0: np.ndarray, lam: float, t: float
) -> tuple[np.ndarray, np.ndarray]:
    """(m(t), S(t)) of the module docstring, each from one matrix exponential."""
    d = len(c)
    mean = np.zeros((d + 1, d + 1))
    mean[:d, :d], mean[:d, d] = A * t, b * t
    E = expm(mean)
    m = E[:d, :d] @ c + E[:d, d]
    block = np.zeros((2 * d, 2 * d))
    block[:d, :d], block[:d, d:], block[d:, d:] = -A * t, np.eye(d) * t, A.T * t
    F = expm(block)
    gramian = F[d:, d:].T @ F[:d, d:]
    phi = E[:d, :d]
    return m, phi @ s0 @ phi.T + 2 * lam * gramian


def _options(problem: Problem, options: dict) -> tuple[np.ndarray, float, float]:
    if options["center"] is None or options["width"] is None:
        raise SpecError("reference_options", "pulse needs center: [x, ...] and width: sigma")
    centre = np.array([number("center", v) for v in options["center"]], dtype=float)
    if centre.shape != (problem.dim,):
        raise SpecError("center", f"must be a list of {problem.dim} numbers")
    width = number("width", options["width"], positive=True)
    return centre, width, number("amplitude", options["amplitude"])


def _flow(problem: Problem, step: float) -> tuple[np.ndarray, np.ndarray]:
    flow = problem.velocity
    if flow is None:
        return np.zeros((problem.dim, problem.dim)), np.zeros(problem.dim)
    if flow.uses_time:
        raise SpecError("velocity", "method 'pulse' has the closed form of a steady flow only")
    lo = np.array([a for a, _b in problem.domain])
    hi = np.array([b for _a, b in problem.domain])
    points = lo + (hi - lo) * np.array([[0.5] * problem.dim, *np.eye(problem.dim) * 0.25 + 0.5])
    return flow.linear(points, 0.0, step)


def discretise(
    problem: Problem, times: np.ndarray, options: dict
) -> Callable[[np.ndarray], Solution]:
    """The pulse's closed form (module docstring), checked against the problem."""
    centre, width, amplitude = _options(problem, options)
    lam = problem.lam
    if lam is None or problem.tensor is not None or problem.source is not None:
        raise SpecError(
            "conductivity", "method 'pulse' needs a homogeneous isotropic material, no source"
        )
    scale = float(problem.lengths.max())
    A, b = _flow(problem, 1e-4 * scale)
    periodic = [
        a
        for a in range(problem.dim)
        if problem.shape is None and problem.boundary[AXES[a] + "-"].periodic
    ]
    for a in periodic:
        if np.abs(A[:, a]).max() > 1e-12 * max(np.abs(A).max(), 1e-300):
            raise SpecError(
                "velocity",
                f"method 'pulse': the flow changes along the periodic axis {AXES[a]}, so the "
                "pulse's images are not carried alike",
            )
    s0 = width**2 * np.eye(problem.dim)
    state = {float(t): moments(A, b, centre, s0, lam, float(t)) for t in [0.0, *times]}

    def evaluate(points: np.ndarray, t: float) -> np.ndarray:
        m, S = state[float(t)]
        inverse = np.linalg.inv(S)
        factor = amplitude * math.sqrt(np.linalg.det(s0) / np.linalg.det(S))
        reach = 8.0 * math.sqrt(np.linalg.eigvalsh(S).max())
        shifts = [
            np.arange(-math.ceil(reach / L) - 1, math.ceil(reach / L) + 2) * L
            for L in (problem.lengths[a] for a in periodic)
        ]
        total = np.zeros(len(points))
        grid = np.meshgrid(*shifts, indexing="ij") if periodic else []
        images = np.stack([g.ravel() for g in grid], axis=1) if periodic else np.zeros((1, 0))
        for image in images:
            offset = points - m
            offset[:, periodic] += image
            total += np.exp(-0.5 * np.einsum("pi,ij,pj->p", offset, inverse, offset))
        return factor * total

    lo = np.array([a for a, _b in problem.domain])
    hi = np.array([b for _a, b in problem.domain])
    axes = [np.linspace(a, c, SAMPLES) for a, c in zip(lo, hi)]
    sample = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, problem.dim)
    if problem.shape is not None:
        sample = sample[problem.shape.contains(sample)]
    mismatch = np.abs(problem.initial_values(sample) - evaluate(sample, 0.0)).max()
    if mismatch > MATCH * abs(amplitude):
        raise SpecError(
            "initial",
            f"method 'pulse': the initial field differs from the pulse of center "
            f"{centre.tolist()}, width {width:g}, amplitude {amplitude:g} by {mismatch:.3g}",
        )
    tail = 0.0
    for _name, side, condition in problem.parts():
        if condition.periodic:
            continue
        wall = problem.wall_points(side)
        tail = max(tail, max(np.abs(evaluate(wall, t)).max() for t in [0.0, *times]))
    tail /= max(abs(amplitude), 1e-300)
    if tail > TAIL:
        raise SpecError(
            "domain",
            f"method 'pulse': the pulse reaches the walls ({tail:.3g} of its amplitude, "
            f"above {TAIL:g}): the free-space closed form does not hold there",
        )

    def at(points: np.ndarray) -> Solution:
        u = np.array([evaluate(points, t) for t in times]).reshape(len(times), len(points))
        return finite_solution("pulse", u, times, points, {"wall_tail": tail})

    return at
