"""Method 'fem' with a material of T and radiation walls (reference.fem_nonlinear): the
steady slab against the Kirchhoff closed form in 1D and 2D, the radiating slab against its
quartic, Newton's quadratic convergence, BDF2's time order and the heat balance in the
enthalpy, agreement with the SPH solver on a radiating plate, and the refusals
(docs/nonlinear-conduction.md, "The references")."""

import numpy as np
import pytest
from helpers import RADIATING, gauss, heated_slab, k_of_t_slab, observed_order, radiating_slab

import reference
import sph
from sph.problem.catalogue import problem
from sph.problem.conditions import SIGMA
from sph.problem.errors import SpecError


def l2_errors(problem: dict, dim: int, order: int, resolutions, cells: int) -> list[float]:
    points, weights = gauss(dim, cells=cells)
    exact = reference.solve(problem, points, method="kirchhoff").u[0]
    errors = []
    for n in resolutions:
        u = reference.solve(problem, points, method="fem", n=n, order=order).u[0]
        errors.append(float(np.sqrt(weights @ (u - exact) ** 2)))
    return errors


@pytest.mark.parametrize("beta", [-0.5, 1.0, 2.0])
@pytest.mark.parametrize("order, expected", [(1, 2.0), (2, 3.0)])
def test_the_steady_slab_converges_at_the_elements_order(beta, order, expected):
    """L2 error against reference.kirchhoff at n = 8, 16, 32; the order between 16 and 32:
    measured 1.99 (P1; beta = 2: 1.98) and 2.99 (P2; beta = 2, whose profile is steepest at
    x = 0: 2.93, from 2.80 between 8 and 16)."""
    errors = l2_errors(k_of_t_slab(beta), 1, order, [8, 16, 32], cells=64)
    assert observed_order([16, 32], errors[1:]) == pytest.approx(expected, abs=0.1)


@pytest.mark.parametrize("order, expected", [(1, 2.0), (2, 3.0)])
def test_the_slab_on_a_box_is_the_same(order, expected):
    """The same slab (beta = 1) on the unit square, y sides insulated (Q1, Q2 cells): the
    1D errors again (7.92e-5 and 5.11e-7 at n = 32)."""
    errors = l2_errors(k_of_t_slab(1.0, dim=2), 2, order, [8, 16, 32], cells=32)
    assert observed_order([16, 32], errors[1:]) == pytest.approx(expected, abs=0.1)
    assert errors[-1] == pytest.approx(l2_errors(k_of_t_slab(1.0), 1, order, [32], 32)[0], rel=1e-6)


E, L, T_A, T_INF = (RADIATING[key] for key in ("E", "L", "T_A", "T_INF"))


def positive_root(coefficients) -> float:
    (root,) = [z.real for z in np.roots(coefficients) if abs(z.imag) < 1e-9 and z.real > 0]
    return float(root)


@pytest.mark.parametrize("order", [1, 2])
@pytest.mark.parametrize("beta", [0.0, 1e-3])
def test_the_radiating_slab_is_exact(order, beta):
    """k = 1 + beta T, x = 0 at T_A, x = L radiating: the uniform flux (phi(T_A) - phi(T_w)) / L
    with phi = T + beta T^2 / 2 leaves as e sigma (T_w^4 - T_inf^4), a quartic in T_w. In 1D
    the Galerkin solution is the exact one at the nodes (phi linear, k polynomial, exact
    quadrature): measured 2.3e-13 K (beta = 0) and 3.4e-13 K off the quartic's root."""
    T_w = positive_root(
        [E * SIGMA * L, 0, beta / 2, 1, -(T_A + beta / 2 * T_A**2 + E * SIGMA * L * T_INF**4)]
    )
    for n in (4, 16):
        sol = reference.solve(
            radiating_slab(f"1 + {beta}*T"), np.array([[L]]), method="fem", n=n, order=order
        )
        assert abs(sol.u[0, 0] - T_w) <= 1e-12 * T_A


def test_newton_converges_quadratically():
    """The slab beta = 2 (P1, n = 32) from the linear solve with k at the initial field:
    measured 4 steps, residuals 4.0e-3, 8.9e-5, 4.3e-7, 1.3e-11, 2.5e-17: r_{k+1} / r_k^2
    = 5.7, 54, 72 above round-off (the last step lands on round-off)."""
    sol = reference.solve(k_of_t_slab(2.0), np.array([[0.5]]), method="fem", n=32, order=1)
    r = np.array(sol.meta["residuals"])
    assert sol.meta["newton_iterations"] == len(r) - 1 <= 8
    assert sol.meta["residual"] == r[-1] <= 1e-12
    near = (r[:-1] < 1e-2) & (r[1:] > 1e-14)
    assert near.sum() >= 2
    assert np.all(r[1:][near] <= 100 * r[:-1][near] ** 2)


# u = exp(-t) sin(pi x) + 1 with k = 1 + T / 2 and rho C = 1 + T / 4: the source
# rho C u_t - (k u_x)_x, by sympy
MANUFACTURED = (
    "(-5*exp(t)*sin(pi*x) + 6*pi**2*exp(t)*sin(pi*x) - sin(pi*x)**2 "
    "+ 4*pi**2*sin(pi*x)**2 - 2*pi**2)*exp(-2*t)/4"
)


def test_bdf2_in_the_enthalpy_is_second_order_in_time():
    """The manufactured solution at t = 0.5, P2 at n = 256 (space error far below): L2 errors
    4.2e-5, 1.0e-5, 2.5e-6 at dt = 0.05, 0.025, 0.0125, order 2.03; at most 2 Newton
    steps a stage."""
    problem = {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": "1 + 0.5*T",
        "heat_capacity": "1 + 0.25*T",
        "initial": "sin(pi*x) + 1",
        "source": MANUFACTURED,
        "boundary": {"default": {"type": "dirichlet", "value": 1}},
        "t_end": 0.5,
        "output_times": [0.5],
    }
    points, weights = gauss(1, cells=32)
    exact = np.exp(-0.5) * np.sin(np.pi * points[:, 0]) + 1
    steps, errors = [0.05, 0.025, 0.0125], []
    for dt in steps:
        sol = reference.solve(problem, points, method="fem", n=256, order=2, dt=dt)
        errors.append(np.sqrt(weights @ (sol.u[0] - exact) ** 2))
        assert sol.meta["newton_max"] <= 3
    assert observed_order(1 / np.array(steps), errors) == pytest.approx(2.0, abs=0.1)


@pytest.mark.parametrize("capacity, tolerance", [(1, 1e-13), ("1 + 0.5*T", 5e-6)])
def test_the_heat_gained_is_what_the_source_gave(capacity, tolerance):
    """An insulated slab with k = 1 + T and the source 1 + x: (1, E(u_h) - E(u_h^0)) at
    t = 0.2 is 0.2 x 1.5. With rho C of T the extrapolated start is off by O(dt^3)
    (measured 1.2e-5 at dt = 0.02, 1.3e-6 at dt = 0.01, of 0.3), BDF2 then keeps the heat."""
    problem = heated_slab(capacity)
    sol = reference.solve(problem, np.array([[0.5]]), method="fem", n=16, dt=0.01)
    assert sol.meta["heat_gained"][0] == pytest.approx(0.3, abs=tolerance)


def test_the_radiating_plate_agrees_with_sph():
    """The catalogue's radiating_plate: the unit square held at 1000 K at x-, radiating at
    x+ (e = 0.8) to 300 + 600 y,
    k = 50, y sides insulated, steady: SPH (nx = 40, Newton) against fem (P2, n = 32),
    max difference 1.9e-4 of max T (5.9e-4 at nx = 20, 6.0e-5 at nx = 80)."""
    plate = problem("radiating_plate")
    result = sph.run({**plate, "nx": 40})
    assert result.status == "ok"
    fem = reference.solve(plate, result.x, method="fem", n=32, order=2)
    assert fem.meta["newton_iterations"] <= 8
    assert np.abs(result.u - fem.u[0]).max() <= 4e-4 * fem.u[0].max()


def test_a_conductivity_not_positive_at_the_temperatures_reached_is_refused():
    """k = 1 - T is negative above T = 1, which the slab between 0 and 2 must reach."""
    problem = {**k_of_t_slab(0.0), "conductivity": "1 - T"}
    problem["boundary"] = {**problem["boundary"], "x+": {"type": "dirichlet", "value": 2}}
    with pytest.raises(SpecError) as refused:
        reference.solve(problem, np.array([[0.5]]), method="fem", n=8)
    assert refused.value.key == "conductivity"
    assert "at T = " in str(refused.value)
