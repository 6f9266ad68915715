"""The exact Fourier series (reference.analytic): exact on modes, checked against the method
of images on the paper's plate, honest truncation, lifts, conservation, clear refusals."""

import math
import warnings

import numpy as np
import pytest
from helpers import DIRICHLET0, INSULATED, gauss

import reference
from sph.problem.errors import SpecError

PLATE = {
    "dim": 2,
    "domain": [[0, 2], [0, 2]],
    "diffusivity": 1.0,
    "initial": 1,
    "boundary": DIRICHLET0,
    "t_end": 0.05,
}


def box(dim, **keys):
    problem = {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "diffusivity": 1.0,
        "initial": 0,
        "boundary": DIRICHLET0,
        "t_end": 0.05,
    }
    problem.update(keys)
    return problem


def material(dim, **keys):
    """A box problem given by conductivity, density, heat_capacity instead of diffusivity."""
    problem = box(dim, **keys)
    del problem["diffusivity"]
    return problem


def images(x, t, L=2.0, lam=1.0, terms=6):
    """u0 = 1 on (0, L), u = 0 at both ends, by the method of images (erf sums)."""
    E = lambda z: np.vectorize(math.erf)(z / (2 * math.sqrt(lam * t)))  # noqa: E731
    return sum(
        0.5 * (E(x - 2 * m * L) - E(x - (2 * m + 1) * L))
        - 0.5 * (E(x - (2 * m - 1) * L) - E(x - 2 * m * L))
        for m in range(-terms, terms + 1)
    )


MODES = {  # side types at lo, hi -> (function, frequency / pi) of an eigenmode
    ("dirichlet", "dirichlet"): ("sin", 2.0),
    ("neumann", "neumann"): ("cos", 3.0),
    ("dirichlet", "neumann"): ("sin", 1.5),
    ("neumann", "dirichlet"): ("cos", 0.5),
}


def condition(kind):
    return {"type": kind, "value": 0} if kind == "dirichlet" else {"type": kind, "flux": 0}


@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("pair", list(MODES))
def test_single_modes_are_exact_for_every_side_pair(dim, pair):
    function, frequency = MODES[pair]
    axes = "xyz"[:dim]
    boundary = {a + s: condition(kind) for a in axes for s, kind in zip("-+", pair)}
    initial = "*".join(f"{function}({frequency}*pi*{a})" for a in axes)
    points = np.random.default_rng(dim).uniform(0, 1, (40, dim))
    times = np.array([0.0, 0.002, 0.05])
    sol = reference.solve(
        box(dim, initial=initial, boundary=boundary),
        points,
        times,
        grid={1: 256, 2: 64, 3: 16}[dim],
    )
    shape = np.prod(getattr(np, function)(frequency * np.pi * points), axis=1)
    exact = np.exp(-dim * (frequency * np.pi) ** 2 * times)[:, None] * shape
    assert np.abs(sol.u - exact).max() < 1e-12
    assert sol.meta["transform_error"] < 1e-13


def test_plate_series_matches_the_method_of_images():
    rng = np.random.default_rng(0)
    points = rng.uniform(0, 2, (300, 2))
    times = [1e-4, 0.001, 0.01, 0.05]
    sol = reference.solve(PLATE, points, times)
    for i, t in enumerate(times):
        exact = images(points[:, 0], t) * images(points[:, 1], t)
        assert np.abs(sol.u[i] - exact).max() < 1e-10
        assert sol.meta["error_bound"][i] < 1e-10
    modes = [max(m) for m in sol.meta["n_modes"]]
    assert modes == sorted(modes, reverse=True)  # more modes at earlier times
    assert sol.meta["coefficients"] == "closed form"


def test_plate_at_t0_is_the_initial_data_and_walls_hold_zero_later():
    walls = np.array([[0.0, 1.0], [2.0, 0.3], [1.0, 0.0], [0.5, 2.0]])
    sol = reference.solve(PLATE, np.vstack([walls, [[1.0, 1.0]]]), [0.0, 0.01])
    assert np.all(sol.u[0] == 1.0)
    assert np.abs(sol.u[1, :4]).max() < 1e-12
    assert abs(sol.u[1, 4] - images(1.0, 0.01) ** 2) < 1e-10


def test_small_times_warn_when_max_modes_cannot_reach_tol():
    with pytest.warns(RuntimeWarning, match="exceeds tol"):
        sol = reference.solve(PLATE, [[1.0, 0.01]], [1e-6], max_modes=50)
    assert sol.meta["error_bound"][0] > 1e-10
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = reference.solve(PLATE, [[1.0, 0.01]], [1e-6])
    assert sol.meta["error_bound"][0] < 1e-10
    assert abs(sol.u[0, 0] - images(1.0, 1e-6) * images(0.01, 1e-6)) < 1e-10


def test_transformed_initial_condition_has_an_honest_error_estimate():
    """u0 = x (1 - x) is no finite mode sum; exactly, b_n = 8 / (n pi)^3 for odd n."""
    x = np.linspace(0, 1, 11)
    with pytest.warns(RuntimeWarning, match="exceeds tol"):
        sol = reference.solve(box(1, initial="x*(1 - x)"), x, [0.01, 0.1], grid=512)
    n = np.arange(1, 4000, 2)
    for i, t in enumerate(sol.times):
        exact = (
            8 / (n * np.pi) ** 3 * np.exp(-((n * np.pi) ** 2) * t) * np.sin(np.outer(x, n) * np.pi)
        ).sum(1)
        error = np.abs(sol.u[i] - exact).max()
        assert error <= sol.meta["error_bound"][i] < 1e-5
    assert 0 < sol.meta["transform_error"] < 1e-5


@pytest.mark.parametrize(
    "lo, hi, steady",
    [
        ({"type": "dirichlet", "value": 1}, {"type": "dirichlet", "value": 3}, lambda x: 1 + 2 * x),
        ({"type": "dirichlet", "value": 2}, {"type": "neumann", "flux": 1}, lambda x: 2 - 0.5 * x),
        (
            {"type": "neumann", "flux": -1},
            {"type": "dirichlet", "value": 0},
            lambda x: 0.5 * (1 - x),
        ),
    ],
)
def test_constant_boundary_data_are_lifted_to_the_steady_state(lo, hi, steady):
    x = np.linspace(0, 1, 9)
    problem = box(1, diffusivity=2.0, initial="sin(3*x)", boundary={"x-": lo, "x+": hi})
    sol = reference.solve(problem, x, [0.0, 20.0])  # k = lambda = 2
    assert np.abs(sol.u[0] - np.sin(3 * x)).max() == 0
    assert np.abs(sol.u[1] - steady(x)).max() < 1e-10


def test_lift_on_one_axis_in_2d_with_insulated_others():
    problem = box(
        2,
        boundary={
            "x-": {"type": "dirichlet", "value": 1},
            "x+": {"type": "dirichlet", "value": 0},
            "default": condition("neumann"),
        },
    )
    points = np.random.default_rng(2).uniform(0, 1, (20, 2))
    sol = reference.solve(problem, points, [0.05, 5.0])
    x, n = points[:, 0], np.arange(1, 20000)
    transient = (
        -2 / (n * np.pi) * np.exp(-((n * np.pi) ** 2) * 0.05) * np.sin(np.outer(x, n) * np.pi)
    ).sum(1)
    assert np.abs(sol.u[0] - (1 - x + transient)).max() < 1e-9
    assert np.abs(sol.u[1] - (1 - x)).max() < 1e-10


def test_insulated_box_keeps_its_mean_and_heated_box_gains_the_inflow():
    points, weights = gauss(2, 4, 8)
    insulated = box(2, initial="1 + cos(pi*x)*cos(pi*y)", boundary=INSULATED)
    sol = reference.solve(insulated, points, [0.0, 0.01, 0.05, 1.0])
    assert np.abs(sol.u @ weights - 1.0).max() < 1e-12
    # all neumann, heat flowing in at x- (q = -k du/dn = -3): the mean rises by 3 t / (rho C L)
    heated = material(
        2,
        conductivity=2.0,
        density=1.5,
        heat_capacity=2.0,
        initial="1 + cos(pi*y)",
        boundary={"x-": {"type": "neumann", "flux": -3.0}, "default": condition("neumann")},
    )
    sol = reference.solve(heated, points, [0.0, 0.1, 0.4])
    assert np.abs(sol.u @ weights - (1 + 3 * sol.times / 3.0)).max() < 1e-12
    assert sol.meta["lift"]["c"] == pytest.approx(1.0)


def test_solution_api():
    sol = reference.solve(box(1, initial="sin(pi*x)", output_times=[0.01]), np.linspace(0, 1, 5))
    assert sol.times.tolist() == [0.01, 0.05]
    assert sol.u.shape == (2, 5)
    assert np.array_equal(np.asarray(sol), sol.u)
    assert sol.meta["method"] == "analytic" and sol.meta["options"]["tol"] == 1e-10


@pytest.mark.parametrize(
    "problem, options, key, words",
    [
        (
            material(1, conductivity="where(x < 0.5, 1, 4)"),
            {},
            "conductivity",
            "needs a homogeneous material, but conductivity is 'where(x < 0.5, 1, 4)'; "
            "use method 'fd' or 'fem'",
        ),
        (material(1, conductivity=1, density="1 + x"), {}, "density", "use method 'fd' or 'fem'"),
        (
            box(
                2,
                boundary={
                    "x-": {"type": "dirichlet", "value": 1},
                    "default": condition("dirichlet"),
                },
            ),
            {},
            "boundary",
            "the dirichlet values [0.0, 1.0] differ on axes x, y",
        ),
        (
            box(
                2,
                boundary={
                    "x-": condition("dirichlet"),
                    "y-": {"type": "neumann", "flux": 1},
                    "default": condition("neumann"),
                },
            ),
            {},
            "boundary",
            "neumann side y- has a nonzero flux",
        ),
        (box(1), {"max_mode": 10}, "max_mode", "did you mean 'max_modes'"),
        (box(1), {"tol": -1}, "tol", "> 0"),
        (box(1, initial="__import__('os')"), {}, "initial", "not allowed"),
        ({**box(1), "diffusivty": 1.0}, {}, "diffusivty", "did you mean"),
    ],
)
def test_bad_problems_and_options_are_clear_errors(problem, options, key, words):
    with pytest.raises(SpecError) as error:
        reference.solve(problem, np.full((1, problem["dim"]), 0.5), [0.01], **options)
    assert error.value.key == key
    assert words in str(error.value)


@pytest.mark.parametrize(
    "points, times, words",
    [
        ([[0.5, 0.5]], [0.01], "(n, 1)"),
        ([[1.5]], [0.01], "outside the domain"),
        ([[0.5]], [-1.0], ">= 0"),
        ([[np.nan]], [0.01], "finite"),
    ],
)
def test_bad_points_and_times(points, times, words):
    with pytest.raises(SpecError, match=words.replace("(", r"\(").replace(")", r"\)")):
        reference.solve(box(1), points, times)


def test_unknown_method():
    with pytest.raises(
        SpecError, match="valid: analytic, fd, fem, pulse, kirchhoff, spectral"
    ) as error:
        reference.solve(box(1), [[0.5]], [0.01], method="chebyshev")
    assert error.value.key == "method"


@pytest.mark.filterwarnings("ignore:analytic:RuntimeWarning")  # u0 need not fit the sides here
def test_transform_kept_for_the_same_initial_and_box_only():
    """A process keeps the coefficient tensor of u0 (reference.analytic._TRANSFORMS): a
    solve that reuses it is bitwise the fresh solve, and the same u0 on another box or
    with other side types is transformed anew (a stale tensor would move its values)."""
    from reference import analytic

    bump = "x * y * (1.5 - x) * (1 - y) * exp(x)"
    cases = [
        box(2, initial=bump, domain=[[0, 1.5], [0, 1]]),
        box(2, initial=bump, domain=[[0.5, 2], [0, 1]]),  # same lengths, moved
        box(
            2,
            initial=bump,
            domain=[[0, 1.5], [0, 1]],
            boundary={**DIRICHLET0, "y-": INSULATED["default"]},
        ),
    ]
    points = np.random.default_rng(3).uniform([0.5, 0], [1.5, 1], (50, 2))
    fresh = []
    for problem in cases:
        analytic._TRANSFORMS.clear()
        fresh.append(reference.solve(problem, points, [0.02]).u)
    analytic._TRANSFORMS.clear()
    for problem, expected in zip(cases * 2, fresh * 2):  # each after the others are kept
        assert np.array_equal(reference.solve(problem, points, [0.02]).u, expected)
    assert len(analytic._TRANSFORMS) == len(cases)
    assert not np.array_equal(fresh[0], fresh[1]) and not np.array_equal(fresh[0], fresh[2])


PERIODIC = {"type": "periodic"}


def test_a_periodic_box_is_the_sum_of_its_even_and_odd_problems():
    """Modes of period 1 along both periodic axes, and along the periodic axis of a channel
    (even and odd parts about the midpoint), against their closed forms."""
    lam, t = 0.01, 0.3
    points = np.random.default_rng(3).random((40, 2))
    x, y = points.T
    box = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": lam,
        "initial": "sin(2*pi*x)*cos(4*pi*y) + cos(2*pi*(x + 0.1)) + 0.5",
        "boundary": {"default": PERIODIC},
        "t_end": t,
    }
    k = 2 * math.pi
    exact = (
        math.exp(-lam * 5 * k**2 * t) * np.sin(k * x) * np.cos(2 * k * y)
        + math.exp(-lam * k**2 * t) * np.cos(k * (x + 0.1))
        + 0.5
    )
    assert np.abs(reference.solve(box, points, [t]).u[0] - exact).max() < 1e-12
    channel = {
        **box,
        "initial": "sin(pi*y)*(cos(2*pi*x) + sin(4*pi*x))",
        "boundary": {"x-": PERIODIC, "x+": PERIODIC, "default": {"type": "dirichlet", "value": 0}},
    }
    exact = np.sin(math.pi * y) * (
        math.exp(-lam * (math.pi**2 + k**2) * t) * np.cos(k * x)
        + math.exp(-lam * (math.pi**2 + 4 * k**2) * t) * np.sin(2 * k * x)
    )
    assert np.abs(reference.solve(channel, points, [t]).u[0] - exact).max() < 1e-12
