"""Method 'fd' with a material of T and radiation walls (reference.fd_nonlinear): the steady
slab against the Kirchhoff closed form in 1D and 2D, the radiating slab against its
quartic, Newton's quadratic convergence, the space order and the heat balance of a
transient, agreement with fem on a radiating plate, and the refusals
(docs/nonlinear-conduction.md, "The finite-difference reference")."""

import numpy as np
import pytest
from helpers import RADIATING, heated_slab, k_of_t_slab, observed_order, radiating_slab

import reference
from analysis.studies.pair_rules import manufactured_spec
from sph.problem.catalogue import problem
from sph.problem.conditions import SIGMA
from sph.problem.errors import SpecError


def centres(nx: int) -> np.ndarray:
    return (np.arange(nx) + 0.5) / nx


@pytest.mark.parametrize("beta", [-0.5, 1.0, 2.0])
def test_the_steady_slab_is_exact_at_the_cell_centres(beta):
    """The Kirchhoff face mean makes each face's flux (phi(u_R) - phi(u_L)) / dx and the
    dirichlet wall's (phi(u_0) - phi(g)) / (dx / 2): phi linear, the exact steady state, so
    the cell values are exact (measured at most 1.9e-15 at nx = 16, 32, 64). Between the
    centres the multilinear interpolation errs at order 2: 8.5e-4, 2.4e-4, 5.9e-5
    (beta = -0.5 and 1), 2.1e-3, 7.0e-4, 1.7e-4 (beta = 2), order 2.03 from 32 to 64."""
    between = np.linspace(0, 1, 101)[:, None]
    errors = []
    for nx in (16, 32, 64):
        points = np.concatenate([centres(nx), [0.0, 1.0]])[:, None]
        exact = reference.solve(k_of_t_slab(beta), points, method="kirchhoff").u[0]
        u = reference.solve(k_of_t_slab(beta), points, method="fd", nx=nx).u[0]
        assert np.abs(u - exact).max() <= 1e-14
        exact = reference.solve(k_of_t_slab(beta), between, method="kirchhoff").u[0]
        errors.append(
            np.abs(reference.solve(k_of_t_slab(beta), between, method="fd", nx=nx).u[0] - exact)
        )
    assert observed_order([32, 64], [e.max() for e in errors[1:]]) == pytest.approx(2.0, abs=0.15)


def test_the_slab_on_a_box_is_the_same():
    """beta = 2 on the unit square, y insulated: the 1D values (measured 2.2e-16 apart), so
    exact at the cell centres again."""
    x = centres(32)
    points = np.stack(np.meshgrid(x, x, indexing="ij"), -1).reshape(-1, 2)
    u = reference.solve(k_of_t_slab(2.0, dim=2), points, method="fd", nx=32).u[0]
    line = reference.solve(k_of_t_slab(2.0), points[:, :1], method="fd", nx=32).u[0]
    exact = reference.solve(k_of_t_slab(2.0), points[:, :1], method="kirchhoff").u[0]
    assert np.abs(u - line).max() <= 1e-14
    assert np.abs(u - exact).max() <= 1e-14


E, L, T_A, T_INF = (RADIATING[key] for key in ("E", "L", "T_A", "T_INF"))


@pytest.mark.parametrize("nx", [4, 16, 64])
def test_the_radiating_slab_is_exact(nx):
    """k = 1, x = 0 at T_A, x = L radiating: the wall temperature solves
    e sigma T_w^4 + (k / L) T_w = e sigma T_inf^4 + (k / L) T_A. The profile is linear,
    which the ghost cells (the wall's quartic at half a cell) extend exactly, so the
    discrete state is the exact one to Newton's tolerance: measured 1.1e-13, 1.1e-9 and
    3.4e-13 K off the root (of 567.2 K), the middle value 1e-12 of T_A off the line."""
    roots = np.roots([E * SIGMA, 0, 0, 1 / L, -(E * SIGMA * T_INF**4 + T_A / L)])
    (T_w,) = [z.real for z in roots if abs(z.imag) < 1e-9 and z.real > 0]
    sol = reference.solve(radiating_slab(), np.array([[L], [L / 2]]), method="fd", nx=nx)
    assert abs(sol.u[0, 0] - T_w) <= 1e-11 * T_A
    assert abs(sol.u[0, 1] - (T_A + T_w) / 2) <= 1e-11 * T_A
    assert sol.meta["newton_iterations"] <= 8


def test_newton_converges_quadratically():
    """The slab beta = 1 at nx = 32 from the initial field 0 (whose first step is the solve
    with k = 1): measured 5 steps, relative residuals 1, 0.11, 1.6e-2, 2.1e-4, 3.1e-8,
    6.5e-16: r_{k+1} / r_k^2 = 0.7 near the solution (the Jacobian by central differences).
    beta = 2 takes 5 steps too, 1, 1.1e-4, 5.7e-5, 2.9e-7, 1.1e-11, 2.4e-17 (89, 128)."""
    sol = reference.solve(k_of_t_slab(1.0), np.array([[0.5]]), method="fd", nx=32)
    r = np.array(sol.meta["residuals"])
    assert sol.meta["newton_iterations"] == len(r) - 1 <= 8
    assert sol.meta["residual"] == r[-1] <= 1e-12
    near = (r[:-1] < 1e-3) & (r[1:] > 1e-17)
    assert near.sum() >= 2
    assert np.all(r[1:][near] <= 10 * r[:-1][near] ** 2)


# T = 1 + sin(pi x) e^-t / 2 with k = 1 + T / 2, rho C = 1 + T / 5 and the source that
# makes it exact (analysis.studies.pair_rules, as tests/sph/test_nonlinear.py)
MANUFACTURED = {**manufactured_spec(0.5, 0.2, 0.2), "output_times": [0.2]}


def test_the_manufactured_transient_is_second_order_in_space():
    """At t = 0.2 with BDF at rtol 1e-10 (its error far below): max errors at the cell
    centres 1.21e-3, 3.04e-4, 7.60e-5 at nx = 16, 32, 64, orders 1.99, 2.00."""
    errors = []
    for nx in (16, 32, 64):
        x = centres(nx)
        sol = reference.solve(MANUFACTURED, x[:, None], method="fd", nx=nx, rtol=1e-10, atol=1e-12)
        errors.append(np.abs(sol.u[0] - (1 + 0.5 * np.sin(np.pi * x) * np.exp(-0.2))).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert orders == pytest.approx([2.0, 2.0], abs=0.1)


@pytest.mark.parametrize("capacity, tolerance", [(1, 1e-13), ("1 + 0.5*T", 1e-7)])
def test_the_heat_gained_is_what_the_source_gave(capacity, tolerance):
    """An insulated slab with k = 1 + T and the source 1 + x: sum_i V_i (E(u_i) - E(u_i^0))
    at t = 0.2 is 0.2 x 1.5. The flux form conserves it semi-discretely; BDF keeps it to
    round-off for rho C = 1 (a linear invariant) and to its tolerance for rho C(T), as it
    steps u rather than E: measured 8.3e-7 at rtol 1e-6, 2.7e-8 at rtol 1e-8."""
    problem = heated_slab(capacity)
    sol = reference.solve(problem, np.array([[0.5]]), method="fd", nx=32, rtol=1e-8)
    assert sol.meta["heat_gained"][0] == pytest.approx(0.3, abs=tolerance)


def test_the_radiating_plate_agrees_with_fem():
    """The catalogue's radiating_plate (x- at 1000 K, x+ radiating to
    300 + 600 y, k = 50, y insulated, steady) by fd against fem (P2, n = 32): max difference
    6.2e-4 and 1.6e-4 of max T at nx = 20 and 40 (4.1e-5 at nx = 80 against n = 64),
    fd's order 2; 4 Newton steps each."""
    plate = problem("radiating_plate")
    line = np.linspace(0, 1, 21)
    points = np.stack(np.meshgrid(line, line, indexing="ij"), -1).reshape(-1, 2)
    fem = reference.solve(plate, points, method="fem", n=32, order=2).u[0]
    differences = []
    for nx in (20, 40):
        sol = reference.solve(plate, points, method="fd", nx=nx)
        assert sol.meta["newton_iterations"] <= 8
        differences.append(np.abs(sol.u[0] - fem).max() / fem.max())
    assert differences[1] <= 2.5e-4
    assert differences[0] / differences[1] >= 3.0


DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "boundary": {"wall": {"type": "dirichlet", "value": 1}},
}
REFUSED = [
    # a conductivity of T with a robin wall: its ghost rule needs k at the wall temperature
    (
        {"boundary": {"default": {"type": "robin", "h": 1, "T_inf": 0}}},
        "conductivity",
    ),
    ({**k_of_t_slab(0.5, dim=2), **DISK}, "domain"),
    (
        {"latent_heat": 1.0, "melting_temperature": 0.5, "conductivity": 1, "t_end": 0.1},
        "latent_heat",
    ),
]


@pytest.mark.parametrize("keys, key", REFUSED)
def test_what_fd_does_not_pose_is_refused(keys, key):
    problem = {**k_of_t_slab(0.5), **keys}
    points = np.full((1, problem["dim"]), 0.5)
    with pytest.raises(SpecError) as refused:
        reference.solve(problem, points, method="fd", nx=8)
    assert refused.value.key == key
    assert "fd" in str(refused.value)


def test_a_conductivity_not_positive_at_the_temperatures_reached_is_refused():
    """k = 1 - T is negative above T = 1, which the slab between 0 and 2 must reach."""
    problem = {**k_of_t_slab(0.0), "conductivity": "1 - T"}
    problem["boundary"] = {**problem["boundary"], "x+": {"type": "dirichlet", "value": 2}}
    with pytest.raises(SpecError) as refused:
        reference.solve(problem, np.array([[0.5]]), method="fd", nx=8)
    assert refused.value.key == "conductivity"
    assert "at T = " in str(refused.value)
