"""The Gaussian pulse in an affine flow (reference.pulse): its PDE, its moments, its heat."""

import math
import types

import numpy as np
import pytest

import reference
from reference.pulse import moments
from sph.problem.errors import SpecError
from sph.problem.spec import parse_problem

PERIODIC = {"type": "periodic"}
WALL = {"type": "neumann", "flux": 0}
LAM, SIGMA = 2e-3, 0.1
GAUSS = f"exp(-(x**2 + y**2) / (2*{SIGMA}**2))"
SHEAR = {
    "dim": 2,
    "domain": [[-1, 1], [-0.6, 0.6]],
    "diffusivity": LAM,
    "initial": GAUSS,
    "boundary": {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL},
    "t_end": 1.0,
    "velocity": {"flow": "shear", "rate": 1.5},
}
ROTATION = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1.5}},
    "diffusivity": LAM,
    "initial": f"exp(-((x - 0.5)**2 + y**2) / (2*{SIGMA}**2))",
    "boundary": {"default": WALL},
    "t_end": 1.0,
    "velocity": ["-y", "x"],
}
OPTIONS = {SHEAR["initial"]: [0.0, 0.0], ROTATION["initial"]: [0.5, 0.0]}


def _pulse(problem, points, t):
    center = OPTIONS[problem["initial"]]
    return reference.solve(problem, points, [t], "pulse", center=center, width=SIGMA).u[0]


@pytest.mark.parametrize("problem", [SHEAR, ROTATION], ids=["shear", "rotation"])
def test_the_pulse_solves_advection_diffusion(problem):
    """u_t + v . grad u - lambda Laplacian(u) by central differences of step e: the residual
    is the differences' own error, falling as e^2, against terms of order 1."""
    flow = parse_problem(problem).velocity
    rng = np.random.default_rng(1)
    points = OPTIONS[problem["initial"]] + rng.normal(0, 0.15, (30, 2))
    t = 0.6

    def residual(e):
        u_t = (_pulse(problem, points, t + e) - _pulse(problem, points, t - e)) / (2 * e)
        grad, lap = np.zeros((len(points), 2)), np.zeros(len(points))
        centre = _pulse(problem, points, t)
        for a in range(2):
            step = np.eye(2)[a] * e
            up, down = _pulse(problem, points + step, t), _pulse(problem, points - step, t)
            grad[:, a] = (up - down) / (2 * e)
            lap += (up - 2 * centre + down) / e**2
        advection = np.sum(flow(points, t) * grad, axis=1)
        scale = np.abs(u_t).max() + np.abs(advection).max()
        return np.abs(u_t + advection - LAM * lap).max() / scale

    coarse, fine = residual(2e-3), residual(1e-3)
    assert fine < 2e-5 and 3.5 < coarse / fine < 4.5


def test_the_shear_covariance_is_the_closed_form():
    gamma, s2 = 1.5, SIGMA**2
    A = np.array([[0.0, gamma], [0.0, 0.0]])
    for t in (0.3, 1.0, 4.0):
        m, S = moments(A, np.zeros(2), np.zeros(2), s2 * np.eye(2), LAM, t)
        closed = [
            [
                s2 * (1 + gamma**2 * t**2) + 2 * LAM * (t + gamma**2 * t**3 / 3),
                s2 * gamma * t + LAM * gamma * t**2,
            ],
            [s2 * gamma * t + LAM * gamma * t**2, s2 + 2 * LAM * t],
        ]
        assert np.abs(S - closed).max() < 1e-13 and np.abs(m).max() == 0


def test_the_pulse_keeps_its_heat_and_rides_the_rotation():
    t = math.pi / 2  # a quarter turn: the centre moves from (0.5, 0) to (0, 0.5)
    axis = np.linspace(-1.5, 1.5, 601)
    grid = np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)
    grid = grid[np.hypot(*grid.T) < 1.5]  # the disk; the pulse is below 1e-13 beyond
    u = _pulse({**ROTATION, "t_end": t}, grid, t)
    heat = u.sum() * (axis[1] - axis[0]) ** 2
    assert abs(heat / (2 * math.pi * SIGMA**2) - 1) < 1e-10
    peak = grid[np.argmax(u)]
    assert np.abs(peak - [0, 0.5]).max() <= axis[1] - axis[0]


@pytest.mark.parametrize(
    "change, options, key",
    [
        ({}, {"center": [0.1, 0.0], "width": SIGMA}, "initial"),
        ({"domain": [[-1, 1], [-0.25, 0.25]]}, {"center": [0, 0], "width": SIGMA}, "domain"),
        (
            {"boundary": {"default": PERIODIC}, "domain": [[-1, 1], [-1, 1]]},
            {"center": [0, 0], "width": SIGMA},
            "velocity",
        ),
        ({"velocity": ["0.1*y*(1 + t)", "0"]}, {"center": [0, 0], "width": SIGMA}, "velocity"),
        ({}, {"width": SIGMA}, "reference_options"),
    ],
    ids=["not-the-pulse", "walls-feel-it", "shear-across-periodic-y", "unsteady", "no-center"],
)
def test_what_the_closed_form_does_not_cover_is_refused(change, options, key):
    with pytest.raises(SpecError) as err:
        reference.solve({**SHEAR, **change}, [[0.0, 0.0]], [0.5], "pulse", **options)
    assert err.value.key == key


def test_a_method_at_rest_refuses_a_moving_material():
    """A method whose module does not say MOVING (a plugin's, here a stand-in) is refused a
    velocity before it solves, the message naming the methods that move."""
    at_rest = types.SimpleNamespace(defaults=lambda problem: {}, discretise=None)

    def load():
        """A stand-in for a method of a material at rest."""
        return at_rest

    reference.METHODS.register("at_rest")(load)
    try:
        with pytest.raises(SpecError, match="at rest") as err:
            reference.solve(SHEAR, [[0.0, 0.0]], [0.5], "at_rest")
    finally:
        reference.METHODS.remove("at_rest")
    assert err.value.key == "velocity"
    for method in ("analytic", "fd", "pulse", "spectral"):
        assert method in str(err.value)


def test_a_translated_mode_is_the_mode_at_rest_shifted():
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 0.01,
        "initial": "sin(2*pi*x)*cos(2*pi*y)",
        "boundary": {"default": PERIODIC},
        "t_end": 0.4,
        "velocity": {"flow": "translation", "speed": [1.0, -0.5]},
    }
    points = np.random.default_rng(2).random((30, 2))
    t, k = 0.4, 2 * math.pi
    x, y = (points - [1.0 * t, -0.5 * t]).T
    exact = math.exp(-2 * k**2 * 0.01 * t) * np.sin(k * x) * np.cos(k * y)
    assert np.abs(reference.solve(problem, points, [t]).u[0] - exact).max() < 1e-12
