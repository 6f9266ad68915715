"""Finite differences (reference.fd, py-pde): second order in space, time error far below it,
conservative flux form for a varying material, flux signs, clear refusals."""

import numpy as np
import pytest
from helpers import DIRICHLET0, INSULATED, gauss
from helpers import sine_problem as mode

import reference
from sph.problem.errors import SpecError


def order(resolutions, errors):
    return -np.polyfit(np.log(resolutions), np.log(errors), 1)[0]


def centres(n, dim):
    x = (np.arange(n) + 0.5) / n
    return np.stack(np.meshgrid(*[x] * dim, indexing="ij"), -1).reshape(-1, dim)


@pytest.mark.parametrize("dim, resolutions", [(1, [16, 32, 64]), (2, [8, 16, 32])])
def test_second_order_in_space_with_time_error_far_below(dim, resolutions):
    points, weights = gauss(dim, cells=24 if dim == 1 else 12)
    t = 0.05
    exact = np.exp(-dim * np.pi**2 * t) * np.prod(np.sin(np.pi * points), axis=1)
    errors = [
        np.sqrt(
            weights @ (reference.solve(mode(dim), points, [t], method="fd", nx=n).u[0] - exact) ** 2
        )
        for n in resolutions
    ]
    assert order(resolutions, errors) == pytest.approx(2.0, abs=0.1)
    tight = reference.solve(
        mode(dim), points, [t], method="fd", nx=resolutions[-1], rtol=1e-10, atol=1e-13
    ).u[0]
    assert np.sqrt(weights @ (tight - exact) ** 2) == pytest.approx(errors[-1], rel=0.01)


def test_flux_form_agrees_with_diffusion_pde_for_a_constant_material():
    """conductivity "2 + 0*x" is not constant text, so it takes the HeatPDE path."""
    points = np.random.default_rng(0).uniform(0, 1, (30, 2))
    boundary = {
        "x-": {"type": "dirichlet", "value": 1},
        "y+": {"type": "neumann", "flux": 0.5},
        "default": {"type": "dirichlet", "value": 0},
    }
    homogeneous = mode(2, diffusivity=1.0, boundary=boundary)
    flux_form = mode(2, conductivity="2 + 0*x", density=2, heat_capacity=1, boundary=boundary)
    del flux_form["diffusivity"]
    a = reference.solve(homogeneous, points, [0.01, 0.05], method="fd", nx=16)
    b = reference.solve(flux_form, points, [0.01, 0.05], method="fd", nx=16)
    assert a.meta["operator"] == "pde.DiffusionPDE" and "harmonic" in b.meta["operator"]
    # homogeneous: k = lambda = 1, flux 0.5; flux form: k = 2, so the same u needs flux 1
    assert np.abs(a.u - b.u).max() > 1e-3
    flux_form["boundary"] = {**boundary, "y+": {"type": "neumann", "flux": 1.0}}
    b = reference.solve(flux_form, points, [0.01, 0.05], method="fd", nx=16)
    assert np.abs(a.u - b.u).max() < 1e-8


def test_insulated_energy_is_kept_with_varying_heat_capacity():
    """sum rho C u dx over the cells is invariant; with rho C varying, the plain mean is not."""
    n = 32
    problem = mode(
        2,
        conductivity="1 + x*y",
        density="where(x < 0.5, 1, 3)",
        heat_capacity=2,
        initial="1 + cos(pi*x)*(1 + cos(2*pi*y))",
        boundary=INSULATED,
    )
    del problem["diffusivity"]
    x = centres(n, 2)
    capacity = np.where(x[:, 0] < 0.5, 1, 3) * 2
    sol = reference.solve(problem, x, [0.0, 0.02, 0.2], method="fd", nx=n)
    energy = sol.u @ capacity / n**2
    assert np.abs(energy - energy[0]).max() < 1e-9
    assert abs(sol.u[-1].mean() - sol.u[0].mean()) > 1e-2


def test_heated_bar_gains_the_inflow():
    """Flux q = -k du/dn = -2 at x- (heat in), x+ insulated: the mean rises by 2 t / (rho C)."""
    problem = mode(
        1,
        conductivity=0.5,
        density=2,
        heat_capacity=1.5,
        initial=0,
        boundary={"x-": {"type": "neumann", "flux": -2}, "x+": {"type": "neumann", "flux": 0}},
    )
    del problem["diffusivity"]
    n = 50
    sol = reference.solve(problem, centres(n, 1), [0.1, 0.3], method="fd", nx=n)
    assert sol.u.mean(axis=1) == pytest.approx(2 * sol.times / 3.0, rel=1e-8)
    assert sol.u[-1, 0] > sol.u[-1, -1]  # hotter where the heat comes in


def test_dirichlet_walls_and_meta():
    problem = mode(
        1,
        boundary={
            "x-": {"type": "dirichlet", "value": 2},
            "x+": {"type": "dirichlet", "value": -1},
        },
    )
    sol = reference.solve(problem, [[0.0], [1.0], [0.5]], [0.3], method="fd", nx=20)
    assert sol.u[0, :2] == pytest.approx([2, -1], abs=1e-12)
    assert sol.meta["grid"] == [20]
    assert sol.meta["rhs_evaluations"] > sol.meta["lu_factorisations"] > 0
    assert sol.meta["options"] == {"nx": 20, "rtol": 1e-7, "atol": 1e-10}


def test_grid_keeps_the_spacing_on_every_axis():
    problem = mode(2, domain=[[0, 2], [0, 1]], initial=1)
    sol = reference.solve(problem, [[1.0, 0.5]], [0.01], method="fd", nx=20)
    assert sol.meta["grid"] == [20, 10] and sol.meta["spacing"] == [0.1, 0.1]


@pytest.mark.parametrize(
    "options, key", [({"nx": 1}, "nx"), ({"rtol": 0}, "rtol"), ({"dt": 1e-3}, "dt")]
)
def test_bad_options(options, key):
    with pytest.raises(SpecError) as error:
        reference.solve(mode(1), [[0.5]], [0.01], method="fd", **options)
    assert error.value.key == key


def test_material_must_be_positive():
    problem = mode(1, conductivity="x - 0.5")
    del problem["diffusivity"]
    with pytest.raises(SpecError, match="conductivity: must be finite and > 0"):
        reference.solve(problem, [[0.5]], [0.01], method="fd", nx=8)


def test_corners_between_walls_hold_the_wall_value():
    """Edge and corner ghosts are reflections of the face ghosts (py-pde would average them)."""
    plate = {
        "dim": 2,
        "domain": [[0, 2], [0, 2]],
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": DIRICHLET0,
        "t_end": 0.05,
    }
    corner = [[0.0, 0.0], [0.002, 0.001], [2.0, 2.0], [1.999, 0.0]]
    fd = reference.solve(plate, corner, [0.05], method="fd")
    exact = reference.solve(plate, corner, [0.05])
    assert np.abs(fd.u - exact.u).max() < 1e-7
    cube = mode(3, initial=1, t_end=0.01)
    edges = [[0.0, 0.0, 0.5], [0.5, 1.0, 1.0], [1.0, 0.0, 1.0]]
    assert np.abs(reference.solve(cube, edges, [0.01], method="fd", nx=6).u).max() < 1e-14
