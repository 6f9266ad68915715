"""Finite elements (reference.fem, scikit-fem): L2 orders 2 (P1/Q1) and 3 (P2/Q2) with the
time error below the space error, conservation with varying rho C, flux signs, refusals."""

import numpy as np
import pytest
from helpers import INSULATED, gauss
from helpers import sine_problem as mode

import reference
from sph.problem.errors import SpecError


def simpson(n, dim):
    """Nodes of the (2n + 1)^dim grid and composite Simpson weights: exact on Q2 elements."""
    w = np.ones(2 * n + 1)
    w[1:-1:2], w[2:-1:2] = 4, 2
    w /= 6 * n
    x = np.linspace(0, 1, 2 * n + 1)
    points = np.stack(np.meshgrid(*[x] * dim, indexing="ij"), -1).reshape(-1, dim)
    weights = np.prod(np.stack(np.meshgrid(*[w] * dim, indexing="ij"), -1).reshape(-1, dim), 1)
    return points, weights


def order(resolutions, errors):
    return -np.polyfit(np.log(resolutions), np.log(errors), 1)[0]


CASES = [  # dim, element order, cells, resolutions, dt at the finest, expected L2 order
    (1, 1, "line", [8, 16, 32], 1e-4, 2),
    (1, 2, "line", [4, 8, 16], 2e-5, 3),
    (2, 1, "quad", [8, 16, 32], 1e-4, 2),
    (2, 2, "quad", [4, 8, 16], 2e-5, 3),
    (2, 2, "tri", [4, 8, 16], 2e-5, 3),
]


@pytest.mark.parametrize("dim, degree, cells, resolutions, dt, expected", CASES)
def test_l2_orders_with_time_error_below_space_error(dim, degree, cells, resolutions, dt, expected):
    points, weights = gauss(dim, cells=24 if dim == 1 else 10)
    t = 0.05
    exact = np.exp(-dim * np.pi**2 * t) * np.prod(np.sin(np.pi * points), axis=1)

    def error(n, step):
        sol = reference.solve(
            mode(dim), points, [t], method="fem", n=n, order=degree, cells=cells, dt=step
        )
        return np.sqrt(weights @ (sol.u[0] - exact) ** 2)

    errors = [error(n, dt) for n in resolutions]
    assert order(resolutions, errors) == pytest.approx(expected, abs=0.1)
    assert abs(error(resolutions[-1], dt / 2) - errors[-1]) < 0.02 * errors[-1]


def test_insulated_energy_is_kept_with_varying_heat_capacity():
    n = 8
    problem = mode(
        2,
        conductivity="1 + x*y",
        density="where(x < 0.5, 1, 3)",
        heat_capacity=2,
        initial="1 + cos(pi*x)*(1 + cos(2*pi*y))",
        boundary=INSULATED,
    )
    del problem["diffusivity"]
    points, weights = simpson(n, 2)
    sol = reference.solve(problem, points, [0.0, 0.02, 0.2], method="fem", n=n, dt=1e-3)
    # rho C jumps at x = 0.5, a mesh line: Simpson is exact on each side, and a node on the
    # line carries half its weight with each side's rho C
    capacity = np.where(points[:, 0] < 0.5, 2.0, 6.0)
    capacity[points[:, 0] == 0.5] = 4.0
    energy = sol.u @ (weights * capacity)
    assert np.abs(energy - energy[0]).max() < 1e-10
    assert abs(sol.u[-1] @ weights - sol.u[0] @ weights) > 1e-2


def test_heated_bar_gains_the_inflow():
    """Neumann flux q = -k du/dn = -2 at x- (heat in): the mean rises 2 t / (rho C)."""
    problem = mode(
        1,
        conductivity=0.5,
        density=2,
        heat_capacity=1.5,
        initial=0,
        boundary={"x-": {"type": "neumann", "flux": -2}, "x+": {"type": "neumann", "flux": 0}},
    )
    del problem["diffusivity"]
    points, weights = simpson(16, 1)
    sol = reference.solve(problem, points, [0.1, 0.3], method="fem", n=16)
    assert sol.u @ weights == pytest.approx(2 * sol.times / 3.0, rel=1e-10)
    assert sol.u[-1, 0] > sol.u[-1, -1]


def test_times_between_steps_are_interpolated_to_the_scheme_accuracy():
    points = np.random.default_rng(0).uniform(0, 1, (20, 2))
    exact = reference.solve(mode(2), points, [0.0123, 0.05]).u
    sol = reference.solve(mode(2), points, [0.0123, 0.05], method="fem", n=8, dt=1e-3)
    assert sol.meta["steps"] == 50
    assert np.abs(sol.u - exact).max() < 1e-3  # the space error of Q2 at n = 8
    alone = reference.solve(mode(2), points, [0.0123], method="fem", n=8, dt=1e-3)
    assert alone.meta["steps"] == 13  # 0.0123 is a step of this run, not of the first
    assert np.abs(sol.u[0] - alone.u[0]).max() < 1e-5


def test_dirichlet_walls_hold_and_auto_dt_is_reported():
    problem = mode(
        1,
        boundary={
            "x-": {"type": "dirichlet", "value": 2},
            "x+": {"type": "dirichlet", "value": -1},
        },
    )
    sol = reference.solve(problem, [[0.0], [1.0], [0.37]], [0.3], method="fem", n=8)
    assert sol.u[0, :2] == pytest.approx([2, -1], abs=1e-12)
    assert sol.meta["dt"] == pytest.approx(0.3 / 1000) and sol.meta["steps"] == 1000
    assert sol.meta["element"] == "ElementLineP2" and sol.meta["dofs"] == 17


@pytest.mark.parametrize("cells, degree", [("hex", 2), ("tet", 2)])
def test_3d_mode(cells, degree):
    points = np.random.default_rng(3).uniform(0, 1, (20, 3))
    problem = mode(3, t_end=0.02)
    exact = np.exp(-3 * np.pi**2 * 0.02) * np.prod(np.sin(np.pi * points), axis=1)
    sol = reference.solve(
        problem, points, [0.02], method="fem", n=4, order=degree, cells=cells, dt=1e-3
    )
    assert np.abs(sol.u[0] - exact).max() < 1e-2


def test_multigrid_steady_solve_is_superlu_to_its_tolerance(monkeypatch):
    """A steady system above AMG_MIN_DOFS takes CG with smoothed-aggregation multigrid: the
    same temperatures as SuperLU to round-off (NAFEMS T4: convection, dirichlet, a hot edge)."""
    import reference.fem as fem
    from sph.problem import catalogue

    t4, points = catalogue.problem("nafems_t4"), [[0.6, 0.2], [0.3, 0.5], [0.55, 0.95]]
    direct = reference.solve(t4, points, None, "fem", n=30)
    monkeypatch.setattr(fem, "AMG_MIN_DOFS", 1)
    amg = reference.solve(t4, points, None, "fem", n=30)
    assert direct.meta["scheme"].endswith("SuperLU") and "AMG" in amg.meta["scheme"]
    assert np.abs(amg.u - direct.u).max() < 1e-9 * np.abs(direct.u).max()
    again = reference.solve(t4, points, None, "fem", n=30)  # no random start in the set-up
    assert np.array_equal(again.u, amg.u)


def test_a_non_symmetric_steady_system_goes_to_superlu():
    import scipy.sparse as sp

    import reference.fem as fem

    n = fem.AMG_MIN_DOFS + 10
    upwind = sp.diags([np.full(n, 3.0), np.full(n - 1, -1.5), np.full(n - 1, -0.5)], [0, -1, 1])
    assert not fem._is_symmetric(upwind.tocsr())
    free, fixed = np.arange(n), np.zeros(n, dtype=bool)
    u, scheme = fem._steady(upwind, np.ones(n), np.zeros(n), free, fixed)
    assert scheme == "SuperLU" and np.abs(upwind @ u - 1).max() < 1e-12


@pytest.mark.parametrize(
    "options, key",
    [
        ({"order": 3}, "order"),
        ({"cells": "tri"}, "cells"),
        ({"dt": -1.0}, "dt"),
        ({"n": 0}, "n"),
        ({"nx": 8}, "nx"),
    ],
)
def test_bad_options(options, key):
    with pytest.raises(SpecError) as error:
        reference.solve(mode(1), [[0.5]], [0.01], method="fem", **options)
    assert error.value.key == key
