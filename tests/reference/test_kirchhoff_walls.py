"""reference.kirchhoff with flux and robin walls: phi(T(x)) linear with the slope the flux
gives, against the closed form of k = 1 + T / 2, and what it still refuses."""

import numpy as np
import pytest

import reference
from sph.method import parse_spec
from sph.problem.errors import SpecError

X = np.linspace(0, 1, 11)[:, None]


def solve(walls: dict) -> reference.Solution:
    spec = dict(
        dim=1,
        domain=[[0, 1]],
        conductivity="1 + 0.5*T",
        initial=0.0,
        boundary=walls,
        t_end="steady",
        nx=10,
    )
    return reference.solve(parse_spec(spec).problem, X, method="kirchhoff")


def T_of(phi: np.ndarray) -> np.ndarray:
    """The inverse of phi(T) = T + T^2 / 4."""
    return 2 * (-1 + np.sqrt(1 + phi))


ZERO = {"type": "dirichlet", "value": 0}


def test_a_flux_wall_gives_phi_the_slope_of_its_flux():
    """x+ at -k dT/dn = -1 (heat in): J = -1 in +x, phi(T(x)) = x."""
    u = solve({"x-": ZERO, "x+": {"type": "neumann", "flux": -1}}).u[0]
    assert np.abs(u - T_of(X[:, 0])).max() <= 1e-14


def test_a_flux_wall_at_x_minus_turns_the_sign():
    """x- at -k dT/dn = q with n = -x: J = -q; q = 1 leaves, phi(T(x)) = phi(T_b) + J (1 - x)."""
    u = solve({"x-": {"type": "neumann", "flux": -1}, "x+": ZERO}).u[0]
    assert np.abs(u - T_of(1 - X[:, 0])).max() <= 1e-14


def test_a_robin_wall_takes_the_root_of_its_balance():
    """x+ robin h = 2, T_inf = 1.5: phi(T_b) + 2 (T_b - 1.5) = 0, T_b = 2 sqrt(3) - 2.536
    (T_b^2 / 4 + 3 T_b - 3 = 0), phi linear between 0 and phi(T_b)."""
    solution = solve({"x-": ZERO, "x+": {"type": "robin", "h": 2, "T_inf": 1.5}})
    T_b = -6 + np.sqrt(48)
    assert solution.meta["T_b"] == pytest.approx(T_b, rel=1e-15)
    phi_b = T_b + T_b**2 / 4
    assert np.abs(solution.u[0] - T_of(phi_b * X[:, 0])).max() <= 1e-14
    assert solution.meta["flux"] == pytest.approx(2 * (T_b - 1.5), rel=1e-14)


def test_two_robin_walls_balance_one_flux():
    """J = -1.2 makes T_a = -0.5 - J / 3 = -0.1 and T_b = 1.5 + J / 2 = 0.9, and
    phi(0.9) - phi(-0.1) = 1.2 = -J."""
    solution = solve(
        {
            "x-": {"type": "robin", "h": 3, "T_inf": -0.5},
            "x+": {"type": "robin", "h": 2, "T_inf": 1.5},
        }
    )
    assert solution.meta["flux"] == pytest.approx(-1.2, rel=1e-14)
    assert solution.u[0][[0, -1]] == pytest.approx([-0.1, 0.9], abs=1e-14)


@pytest.mark.parametrize(
    "walls, key",
    [
        ({"x-": ZERO, "x+": {"type": "radiation", "emissivity": 1, "T_inf": 1}}, "boundary.x+"),
        ({"x-": ZERO, "x+": {"type": "neumann", "flux": "1 + x"}}, "boundary.x+"),
    ],
)
def test_what_it_cannot_solve_is_refused_naming_the_key(walls, key):
    with pytest.raises(SpecError) as err:
        solve(walls)
    assert err.value.key == key


@pytest.mark.parametrize(
    "walls",
    [
        {"x-": ZERO, "x+": {"type": "dirichlet", "value": 1}},
        {"x-": ZERO, "x+": {"type": "neumann", "flux": -1}},
        {"x-": ZERO, "x+": {"type": "robin", "h": 2, "T_inf": 1.5}},
    ],
)
def test_the_solution_solves_its_pde_and_its_walls_by_finite_differences(walls):
    """d/dx (k(T) dT/dx) = 0 inside and -k dT/dn the wall's flux at x = 1, from central and
    one-sided differences of the reference on a grid of h = 1e-3 (errors O(h^2))."""
    h = 1e-3
    x = np.linspace(0, 1, 1001)[:, None]
    spec = dict(dim=1, domain=[[0, 1]], conductivity="1 + 0.5*T", initial=0.0)
    problem = parse_spec({**spec, "boundary": walls, "t_end": "steady", "nx": 10}).problem
    T = reference.solve(problem, x, method="kirchhoff").u[0]
    k = lambda T: 1 + 0.5 * T  # noqa: E731
    flux = k((T[1:] + T[:-1]) / 2) * np.diff(T) / h  # k T' at the midpoints
    assert np.abs(np.diff(flux) / h).max() <= 1e-5 * np.abs(flux).max()  # (k T')' = 0
    T_b = T[-1]
    slope = (3 * T[-1] - 4 * T[-2] + T[-3]) / (2 * h)  # second-order one-sided T'(1)
    outward = -k(T_b) * slope  # -k dT/dn at x = 1, n = +x
    wall = walls["x+"]
    if wall["type"] == "dirichlet":
        assert T_b == pytest.approx(wall["value"], abs=1e-14)
    elif wall["type"] == "neumann":
        assert outward == pytest.approx(wall["flux"], abs=1e-5)
    else:
        assert outward == pytest.approx(wall["h"] * (T_b - wall["T_inf"]), abs=1e-5)
    assert T[0] == pytest.approx(0.0, abs=1e-14)
