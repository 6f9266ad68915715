"""The Fourier pseudo-spectral reference (reference.spectral) on periodic boxes: exact cases,
its convergence on the Taylor-Green cells, its own error estimates, what it refuses."""

import math

import numpy as np
import pytest

import reference
from sph.problem import catalogue
from sph.problem.errors import SpecError

PERIODIC = {"default": {"type": "periodic"}}
TAYLOR_GREEN = catalogue.problem("taylor_green")  # Peclet number U L / lambda = 100
POINTS = np.random.default_rng(0).random((150, 2))


def test_a_translated_mode_matches_the_series_to_1e_10():
    """u0 = sin(2 pi x) cos(2 pi y) carried at (1, -0.5): the advection is N, stepped by
    ETDRK4; the series is exact (Galilean shift)."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 0.01,
        "initial": "sin(2*pi*x)*cos(2*pi*y)",
        "boundary": PERIODIC,
        "t_end": 1.0,
        "velocity": {"flow": "translation", "speed": [1.0, -0.5]},
    }
    times = [0.0, 0.5, 1.0]
    spectral = reference.solve(problem, POINTS, times, "spectral", n=16)
    exact = reference.solve(problem, POINTS, times, "analytic")
    error = np.abs(spectral.u - exact.u).max()
    assert error < 1e-10
    assert spectral.meta["space_error"] < 1e-14  # one mode: exact on any grid that holds it
    assert 0.3 * error < spectral.meta["error_estimate"] < 3 * error  # the time error, told


@pytest.mark.slow
def test_a_translated_pulse_matches_the_closed_form_to_1e_10():
    """A Gaussian of width 0.1 in a periodic box of side 2 (its images below 1e-20 at the
    sides), carried obliquely: the pulse reference sums its images."""
    problem = {
        "dim": 2,
        "domain": [[-1, 1], [-1, 1]],
        "diffusivity": 2e-3,
        "initial": "exp(-(x**2 + y**2) / (2*0.1**2))",
        "boundary": PERIODIC,
        "t_end": 1.0,
        "velocity": {"flow": "translation", "speed": [0.7, -0.4]},
    }
    points = 2 * POINTS - 1
    spectral = reference.solve(problem, points, [0.5, 1.0], "spectral", n=128, tol=1e-11)
    pulse = reference.solve(problem, points, [0.5, 1.0], "pulse", center=[0, 0], width=0.1)
    assert np.abs(spectral.u - pulse.u).max() < 1e-10
    assert spectral.meta["error_estimate"] < 1e-9


def test_the_stream_function_mode_only_diffuses():
    """sin(2 pi x) sin(2 pi y) is the Taylor-Green stream function: v . grad u0 = 0 and u0 is
    an eigenfunction of the Laplacian, so u = exp(-8 pi^2 lambda t) u0."""
    problem = {**TAYLOR_GREEN, "initial": "sin(2*pi*x)*sin(2*pi*y)"}
    u = reference.solve(problem, POINTS, [1.0], "spectral", n=32).u[0]
    x, y = POINTS.T
    exact = math.exp(-8 * math.pi**2 * 0.01) * np.sin(2 * math.pi * x) * np.sin(2 * math.pi * y)
    assert np.abs(u - exact).max() < 1e-13


@pytest.mark.slow
def test_taylor_green_converges_spectrally_to_1e_8():
    """Each doubling of n squares the error at least: |u_64 - u_32| ~ 1e-3, |u_128 - u_64|
    ~ 1e-8 (the space estimates of the runs at 64 and 128), measured at points too."""
    times = [0.5, 1.0]
    coarse = reference.solve(TAYLOR_GREEN, POINTS, times, "spectral", n=64)
    solved = reference.field(TAYLOR_GREEN, times, "spectral")  # n = 128
    fine = solved.at(POINTS)
    assert fine.meta["grid"] == [128, 128] and fine.meta["time_error"] < 1e-10
    assert 1e-4 < coarse.meta["space_error"] < 1e-2
    assert fine.meta["space_error"] < 3e-8 and fine.meta["error_estimate"] < 3e-8
    assert coarse.meta["space_error"] / fine.meta["space_error"] > 1e4
    between = np.abs(fine.u - coarse.u).max()  # the error of n = 64, at the points
    assert between <= fine.meta["space_error"] * 1.01 and between > 0.1 * fine.meta["space_error"]
    heat = solved.at(_grid(64)).u[-1].mean()
    assert abs(heat - _grid_mean(TAYLOR_GREEN)) < 1e-12  # the flux form keeps the mean


def _grid(n):
    axis = np.arange(n) / n
    return np.stack(np.meshgrid(axis, axis, indexing="ij"), axis=-1).reshape(-1, 2)


def _grid_mean(problem):
    """The mean of u0 (exactly: exp(-8) I0(4)^2, the von Mises blob's mean)."""
    from scipy.special import i0

    assert problem["initial"].startswith("exp(-4*")
    return math.exp(-8) * i0(4.0) ** 2


def test_a_time_dependent_source_is_stepped_to_its_tolerance():
    """rho C u_t = k u_xx + 2 cos(2 pi x) cos t from 0: u = a(t) cos(2 pi x) with
    a' = -c a + cos t, c = 4 pi^2 k / (rho C)."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": 0.02,
        "density": 2.0,
        "initial": "0",
        "boundary": PERIODIC,
        "t_end": 1.0,
        "source": "2*cos(2*pi*x)*cos(t)",
    }
    sol = reference.solve(problem, POINTS, [1.0], "spectral", n=16)
    c, t = 0.04 * math.pi**2, 1.0
    a = (c * math.cos(t) + math.sin(t) - c * math.exp(-c * t)) / (1 + c * c)
    error = np.abs(sol.u[0] - a * np.cos(2 * math.pi * POINTS[:, 0])).max()
    assert error < 1e-10 * 0.5 and sol.meta["time_error"] < 1e-10
    assert 0.3 * error < sol.meta["time_error"] < 3 * error


@pytest.mark.parametrize("name", ["aniso_mode", "aniso_pulse"])
def test_a_conductivity_tensor_is_the_series_of_the_catalogue(name):
    """K = R diag(1, 0.1) R^T: -(k . K k) per mode, one exact step at rest; the narrow
    pulse's estimate (the run at n / 2) is far above its error at n = 128."""
    problem = catalogue.problem(name)
    sol = reference.solve(problem, POINTS, None, "spectral")
    exact = reference.solve(problem, POINTS, None, "analytic")
    assert np.abs(sol.u - exact.u).max() < 1e-10 and sol.meta["steps"] == 1
    assert sol.meta["error_estimate"] < (1e-13 if name == "aniso_mode" else 2e-3)


def test_the_two_thirds_rule_keeps_modes_whose_products_alias_beyond_the_band():
    """3 |m| < n: for n = 96 the modes up to 31 (a product's mode 2 x 32 = 64 would alias to
    64 - 96 = -32, a kept mode, were 32 kept); the meta says how many."""
    from reference.spectral import kept

    assert [kept(n) for n in (95, 96, 97, 128)] == [31, 31, 32, 42]
    for n in (95, 96, 97, 128):
        assert 2 * kept(n) - n < -kept(n)
    sol = reference.solve(TAYLOR_GREEN, POINTS, [0.01], "spectral", n=96)
    assert sol.meta["kept_modes"] == [31, 31]


def test_pure_diffusion_takes_one_exact_step():
    problem = {
        "dim": 1,
        "domain": [[0, 2]],
        "diffusivity": 0.1,
        "initial": "cos(pi*x) + 0.3*sin(3*pi*x)",
        "boundary": PERIODIC,
        "t_end": 0.5,
    }
    x = np.linspace(0, 2, 41)
    sol = reference.solve(problem, x, [0.5], "spectral", n=16)
    exact = reference.solve(problem, x, [0.5], "analytic")
    assert np.abs(sol.u - exact.u).max() < 1e-14 and sol.meta["steps"] == 1


@pytest.mark.parametrize(
    "change, key",
    [
        (
            {"boundary": {"default": {"type": "neumann", "flux": 0}}, "velocity": None},
            "boundary.x-",
        ),
        ({"domain": {"disk": {"center": [0.5, 0.5], "radius": 0.5}}, "velocity": None}, "domain"),
        ({"conductivity": "1 + x*(1 - x)", "diffusivity": None}, "conductivity"),
        ({"t_end": "steady", "velocity": None}, "t_end"),
    ],
    ids=["walls", "disk", "varying-material", "steady"],
)
def test_what_is_not_a_periodic_homogeneous_box_is_refused(change, key):
    problem = {k: v for k, v in {**TAYLOR_GREEN, **change}.items() if v is not None}
    if "disk" in str(problem["domain"]):
        problem["boundary"] = {"default": {"type": "neumann", "flux": 0}}
    with pytest.raises(SpecError) as err:
        times = None if problem["t_end"] == "steady" else [0.1]
        reference.solve(problem, [[0.5, 0.5]], times, "spectral")
    assert err.value.key == key
