"""The catalogue's problems of a moving material (taylor_green, shear_pulse, rotating_pulse,
translated_mode), each checked by the references that pose it: the exact or converged one,
and the grid and mesh methods against it at their default resolutions."""

import json
import math

import numpy as np
import pytest

import reference
from sph.problem import catalogue
from sph.problem.errors import SpecError
from sph.problem.spec import parse_problem

MOVING = ("taylor_green", "shear_pulse", "rotating_pulse", "translated_mode")
PULSES = {"shear_pulse": [0.0, 0.0], "rotating_pulse": [0.5, 0.0]}
TIMES = [0.5, 1.0]


def _points(name, count=300):
    """Points where the field is: about the pulse (at t = 1) or over the box."""
    rng = np.random.default_rng(0)
    if name == "shear_pulse":
        points = rng.normal(0, 0.2, (count, 2))
        return points[(np.abs(points[:, 0]) < 1) & (np.abs(points[:, 1]) < 0.75)]
    if name == "rotating_pulse":
        return 0.5 * np.array([math.cos(1.0), math.sin(1.0)]) + rng.normal(0, 0.12, (count, 2))
    return rng.random((count, 2))


def _pulse(name, points):
    return reference.solve(
        catalogue.problem(name), points, TIMES, "pulse", center=PULSES[name], width=0.1
    )


def test_the_moving_problems_are_in_the_catalogue_with_their_peclet_numbers():
    """Each has its flow and a description; U L / lambda as the descriptions give it."""
    speeds = {  # (max |v| in the domain, the length L of its Peclet number)
        "taylor_green": (1.0, 1.0),
        "shear_pulse": (1.5 * 0.75, 2.0),
        "rotating_pulse": (1.5, 3.0),
        "translated_mode": (math.hypot(1.0, 0.5), 1.0),
    }
    peclet = {"taylor_green": 100, "shear_pulse": 1125, "rotating_pulse": 2250}
    peclet["translated_mode"] = 112
    for name in MOVING:
        problem = parse_problem(catalogue.problem(name))
        assert problem.velocity is not None
        lo, hi = np.array(problem.domain).T
        grid = lo + (hi - lo) * np.random.default_rng(1).random((4000, 2))
        if problem.shape is not None:
            grid = grid[problem.shape.contains(grid)]
        top, length = speeds[name]
        assert np.linalg.norm(problem.velocity(grid), axis=1).max() == pytest.approx(top, rel=0.02)
        assert round(top * length / problem.lam) == peclet[name]
        assert f"{peclet[name]}" in catalogue.load()[name]["description"], name


@pytest.mark.slow
def test_taylor_green_fd_converges_to_the_spectral_reference():
    """The spectral reference at its default n = 128 (its own error about 1e-8) against fd
    at nx 40 and 80 (cell Peclet numbers 2.5 and 1.25): order 2, 1.5e-3 at the default."""
    problem = catalogue.problem("taylor_green")
    points = _points("taylor_green")
    spectral = reference.solve(problem, points, TIMES, "spectral")
    assert spectral.meta["error_estimate"] < 3e-8
    errors = [
        np.abs(reference.solve(problem, points, TIMES, "fd", nx=nx).u - spectral.u).max()
        for nx in (40, 80)
    ]
    assert errors[1] < 2.5e-3 and 1.8 < math.log2(errors[0] / errors[1]) < 2.2
    json.dumps(spectral.meta)


@pytest.mark.slow
def test_translated_mode_by_the_series_the_spectral_reference_and_fd():
    problem = catalogue.problem("translated_mode")
    points = _points("translated_mode")
    exact = reference.solve(problem, points, TIMES, "analytic")
    t = np.array(TIMES)[:, None]
    x, y = (points[None] - np.array([1.0, -0.5]) * t[..., None]).transpose(2, 0, 1)
    closed = np.exp(-8 * math.pi**2 * 0.01 * t) * np.sin(2 * math.pi * x) * np.cos(2 * math.pi * y)
    assert np.abs(exact.u - closed).max() < 1e-12
    spectral = reference.solve(problem, points, TIMES, "spectral", n=16)
    assert np.abs(spectral.u - exact.u).max() < 1e-10
    fd = reference.solve(problem, points, TIMES, "fd")
    assert 1e-3 < np.abs(fd.u - exact.u).max() < 4e-3  # second order at 80 cells, cell Pe 1.25
    with pytest.raises(SpecError, match="not the pulse|differs from the pulse"):
        reference.solve(problem, points, TIMES, "pulse", center=[0.5, 0.5], width=0.1)


def test_shear_pulse_by_the_closed_form_and_fd():
    """The pulse's walls feel it below 1e-8; fd at its default 80 x 60 cells (cell Peclet
    number 14) is 1e-2 off, at 160 x 120 a quarter of that (its order 2)."""
    points = _points("shear_pulse")
    pulse = _pulse("shear_pulse", points)
    assert pulse.meta["wall_tail"] < 1e-8
    problem = catalogue.problem("shear_pulse")
    fd = reference.solve(problem, points, TIMES, "fd")
    assert fd.meta["grid"] == [80, 60] and fd.meta["cell_peclet"] > 2
    assert 5e-3 < np.abs(fd.u - pulse.u).max() < 1.5e-2
    for method, key in (("fem", "boundary.x-"), ("spectral", "boundary.y-")):
        with pytest.raises(SpecError) as err:
            reference.solve(problem, points, TIMES, method)
        assert err.value.key == key


def test_rotating_pulse_by_the_closed_form_and_fem():
    """fem's default (P2, h = 3 / 40, mesh Peclet number 28 at the wall) is 3e-3 off the
    closed form; fd and spectral do not pose a disk in motion."""
    points = _points("rotating_pulse")
    pulse = _pulse("rotating_pulse", points)
    assert pulse.meta["wall_tail"] < 1e-12
    problem = catalogue.problem("rotating_pulse")
    fem = reference.solve(problem, points, TIMES, "fem")
    assert fem.meta["element"] == "ElementTriP2" and fem.meta["mesh_peclet"] > 1
    assert 1e-3 < np.abs(fem.u - pulse.u).max() < 5e-3
    json.dumps(fem.meta)
    for method, key in (("fd", "velocity"), ("spectral", "domain"), ("analytic", "velocity")):
        with pytest.raises(SpecError) as err:
            reference.solve(problem, points, TIMES, method)
        assert err.value.key == key, method
