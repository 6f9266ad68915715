"""The eigenfunction series of a slab of layers (reference.layered): it solves c u_t = k u_xx
in each layer, keeps u and k u_x continuous at the interfaces, starts from u0, and agrees
with finite elements."""

import numpy as np
import pytest

import reference
from reference.layered import layers_of
from sph.problem.spec import parse_problem

A = 0.7  # the interface


def slab(k: float = 10.0, c: float = 4.0, left=("dirichlet", 0.0), right=("dirichlet", 1.0)):
    side = lambda kind, datum: {"type": kind, ("value" if kind == "dirichlet" else "flux"): datum}
    return {
        "dim": 1,
        "domain": [[0, 1]],
        "initial": "x + sin(pi*x)",
        "t_end": 0.05,
        "materials": [
            {"name": "below", "where": f"x < {A}", "conductivity": 1.0, "density": 2.0},
            {"name": "above", "conductivity": k, "density": c, "heat_capacity": 0.5},
        ],
        "boundary": {"x-": side(*left), "x+": side(*right)},
    }


CASES = {
    "dirichlet ends, k ratio 10": slab(),
    "dirichlet ends, k ratio 100": slab(100.0, 10.0),
    "a flux end": slab(right=("neumann", -2.0)),
    "both insulated": slab(0.1, 3.0, ("neumann", 0.0), ("neumann", 0.0)),
}


def u(problem, x, t):
    return reference.solve(problem, np.atleast_1d(x)[:, None], np.atleast_1d(t)).u


@pytest.mark.parametrize("case", list(CASES))
def test_the_series_solves_the_heat_equation_in_each_layer(case):
    """c u_t - k u_xx by central differences (dx = 1e-3, dt = 1e-6) at t = 0.01, 0.05,
    relative to max|c u_t|: below 1e-4 everywhere farther than 0.01 from the interface."""
    problem = CASES[case]
    layers = layers_of(parse_problem(problem))
    x = np.concatenate([np.linspace(0.02, A - 0.01, 40), np.linspace(A + 0.01, 0.98, 20)])
    k = np.where(x < A, layers.k[0], layers.k[1])
    c = np.where(x < A, layers.c[0], layers.c[1])
    hx, ht = 1e-3, 1e-6
    for t in (0.01, 0.05):
        ut = (u(problem, x, t + ht) - u(problem, x, t - ht))[0] / (2 * ht)
        uxx = (u(problem, x + hx, t) - 2 * u(problem, x, t) + u(problem, x - hx, t))[0] / hx**2
        assert np.abs(c * ut - k * uxx).max() < 1e-4 * np.abs(c * ut).max(), t


@pytest.mark.parametrize("case", list(CASES))
def test_the_series_keeps_the_temperature_and_the_flux_continuous(case):
    """Each layer's quadratic through its values at 1, 2 and 3 times 1e-4 from the
    interface, extrapolated to it (errors O(1e-8 u_xxx)): the two limits of u agree to
    1e-7, those of k u_x to 1e-4 of the flux."""
    problem = CASES[case]
    layers = layers_of(parse_problem(problem))
    assert layers.edges[1] == pytest.approx(A, abs=1e-15)
    e = 1e-4
    x = A + e * np.array([-1, -2, -3, 1, 2, 3])
    for t in (0.005, 0.05):
        values = u(problem, x, t)[0]
        below, above = values[:3], values[3:]
        value = np.array([3, -3, 1])  # f(0) of the quadratic through f(1), f(2), f(3)
        slope = np.array([5, -8, 3]) / (2 * e)  # f'(0) of it, steps towards the interface
        assert abs(value @ below - value @ above) < 1e-7, t
        flux_below, flux_above = layers.k[0] * slope @ below, -layers.k[1] * slope @ above
        assert abs(flux_below - flux_above) < 1e-4 * max(abs(flux_below), 1.0), t


@pytest.mark.parametrize("case", list(CASES))
def test_the_modes_are_orthogonal_and_reproduce_the_initial_condition(case):
    """With the weight c the first 200 modes' Gram matrix is the identity to 1e-12, and
    sum b_n^2 = int c v0^2 (Parseval: the modes are complete for v0 = u0 - the lift)."""
    problem = parse_problem(CASES[case])
    layers = layers_of(problem)
    roots = layers.roots(200)
    if layers.zero_mode:
        roots = np.concatenate([[0.0], roots])
    nodes, weights = layers.quadrature(roots[-1])
    X, _top = layers.modes(roots, nodes)
    assert np.abs((X * weights) @ X.T - np.eye(len(roots))).max() < 1e-12
    v0 = problem.initial_values(nodes[:, None]) - layers.lift(nodes)
    b = X @ (weights * v0)
    assert np.sum(b**2) == pytest.approx(weights @ v0**2, rel=1e-6)
    x = np.linspace(0, 1, 11)
    assert np.array_equal(u(CASES[case], x, 0.0)[0], problem.initial_values(x[:, None]))


def test_the_series_agrees_with_finite_elements_and_reaches_the_steady_state():
    """P2 finite elements (400 elements, the interface on a node) agree to 2e-5 at
    t = 0.01 and 0.05 (measured 4.8e-6, 1.8e-7); at t = 10 the field is the lift, linear
    in each layer with the flux (0 - 1) / (0.7 / 1 + 0.3 / 100) through both."""
    problem = CASES["dirichlet ends, k ratio 100"]
    x = np.linspace(0, 1, 201)[:, None]
    exact = reference.solve(problem, x, [0.01, 0.05])
    fem = reference.solve(problem, x, [0.01, 0.05], "fem", n=400)
    assert np.abs(fem.u - exact.u).max() < 2e-5
    q = 1 / (0.7 + 0.3 / 100)
    late = reference.solve(problem, x, [10.0]).u[0]
    line = np.where(x[:, 0] < A, q * x[:, 0], q * A + q / 100 * (x[:, 0] - A))
    assert np.abs(late - line).max() < 1e-12
