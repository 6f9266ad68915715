"""Radiation walls, -k du/dn = e sigma (u^4 - T_inf^4) (sph.nonlinear.walls): the
steady slab against the root of its quartic, Newton's convergence, the ghosts' Jacobian
against finite differences, the heat balance of transient runs, and the refusals
(docs/nonlinear-conduction.md, "Radiation walls")."""

import numpy as np
import pytest
from helpers import RADIATING, central_jacobian, radiating_slab

import reference
import sph
from sph.method import parse_spec
from sph.nonlinear.run import build
from sph.problem.conditions import SIGMA
from sph.problem.errors import SpecError

E, L, T_A, T_INF = (RADIATING[key] for key in ("E", "L", "T_A", "T_INF"))
K = 1.0


def slab(**keys) -> dict:
    """0 < x < L held at T_A at x = 0, radiating to T_INF at x = L (``helpers``), nx = 20."""
    return {**radiating_slab(K, nx=20), **keys}


def quartic_root() -> float:
    """The steady wall temperature: the slab's flux k (T_A - T_b) / L leaves by radiation,
    e sigma T_b^4 + (k / L) T_b = e sigma T_INF^4 + (k / L) T_A; the one positive root."""
    roots = np.roots([E * SIGMA, 0, 0, K / L, -(E * SIGMA * T_INF**4 + K / L * T_A)])
    (T_b,) = [z.real for z in roots if abs(z.imag) < 1e-9 and z.real > 0]
    return float(T_b)


def test_the_ghosts_wall_temperatures_solve_the_quartic():
    """Each radiating ghost's u_w = u_p - d q / k solves beta u_w^4 + u_w = u_p + beta
    T_inf^4 (beta = e sigma d / k), against numpy's companion-matrix root of the slab."""
    _particles, op, _pairs = build(parse_spec(slab()))
    walls = op.walls
    assert walls is not None
    T = np.linspace(900.0, 400.0, op.n)
    q = op.wall_state(T, 0.0).data[walls.ghost]
    u_p = T[walls.parent[walls.ghost]]
    d = walls.distance
    u_w = u_p - d * q / K
    beta = E * SIGMA * d / K
    r = u_p + beta * T_INF**4
    assert np.abs(beta * u_w**4 + u_w - r).max() <= 1e-12 * r.max()
    assert quartic_root() == pytest.approx(567.2074498430135, rel=1e-14)


@pytest.mark.parametrize("nx", [10, 20, 40])
def test_the_steady_slab_is_the_quartics_linear_profile(nx):
    """Measured: max error 1.1e-13, 1.1e-13, 4.5e-13 K (of 1000 K) at nx = 10, 20, 40; the
    mirror ghosts extend the linear profile exactly once the wall temperature solves the
    quartic, so the discrete steady state is the exact one."""
    result = sph.run(slab(nx=nx))
    assert result.status == "ok", result.meta["message"]
    T_b = quartic_root()
    x = result.x[:, 0]
    assert np.abs(result.u - (T_A + (T_b - T_A) * x / L)).max() <= 1e-12
    residuals = result.meta["residuals"]
    assert result.meta["iterations"] <= 8 and result.meta["line_search"] == [1.0] * len(
        result.meta["line_search"]
    )
    near = [(a, b) for a, b in zip(residuals, residuals[1:]) if a <= 1e-4 and b > 1e-15]
    assert near and all(b <= 1e3 * a**2 for a, b in near)


def test_the_radiated_heat_is_the_operators_flux():
    """x+ reports what leaves by radiation: e sigma (T_b^4 - T_INF^4) = 4327.9 W/m^2 times
    the gradient operator's lattice factor 1.0095 (its eta = 0.1 h), the same as x- takes
    in; the corrected operator's flux is exact."""
    q = E * SIGMA * (quartic_root() ** 4 - T_INF**4)
    gradient = sph.run(slab())
    assert gradient.heat_flow["x+"][0] == pytest.approx(1.0095 * q, rel=2e-4)
    assert gradient.heat_flow["x-"][0] == pytest.approx(-gradient.heat_flow["x+"][0], rel=1e-12)
    corrected = sph.run(slab(operator="corrected"))
    assert corrected.heat_flow["x+"][0] == pytest.approx(q, rel=1e-10)


BOX = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "conductivity": "1 + x",
    "initial": "400 + 100*x*y",
    "boundary": {
        "x-": {"type": "dirichlet", "value": 500},
        "x+": {"type": "radiation", "emissivity": 0.9, "T_inf": 300},
        "y+": {"type": "radiation", "emissivity": 0.5, "T_inf": "250 + 50*x"},
        "y-": {"type": "neumann", "flux": 100},
    },
    "t_end": "steady",
    "nx": 8,
}


def test_the_jacobian_of_the_radiating_ghosts_is_their_derivative():
    """Two radiating sides meeting at a corner (ghosts reflected across both: two
    generations), against central differences of R: measured 2.9e-10 relative."""
    _particles, op, _pairs = build(parse_spec(BOX))
    assert op.walls is not None and len(op.walls.generations) == 2
    T = 400 + 50 * np.random.default_rng(0).random(op.n)
    J = op.jacobian(T, op.evaluate(T)).toarray()
    assert np.abs(J - central_jacobian(op, T, 1e-4)).max() <= 1e-8 * np.abs(J).max()


@pytest.mark.parametrize("integrator", ["heun", "crank_nicolson"])
def test_radiating_runs_balance_their_heat(integrator):
    result = sph.run({**BOX, "t_end": 0.2, "integrator": integrator, "output_times": [0.1]})
    assert result.status == "ok", result.meta["message"]
    assert result.meta["heat_imbalance"] <= 1e-13
    assert 300 < result.u.min() and result.u.max() < 500  # between T_inf and the wall
    flows = result.heat_flow
    assert flows["x+"][-1] > 0 and flows["y+"][-1] > 0  # both radiate heat away


def test_the_steady_box_balances_and_its_walls_report_their_flows():
    result = sph.run(BOX)
    assert result.status == "ok"
    assert result.meta["heat_imbalance"] <= 1e-13
    flows = result.heat_flow
    total = sum(float(v[0]) for v in flows.values())
    assert abs(total) <= 1e-10 * abs(flows["x-"][0])


def test_a_melting_slab_heated_by_radiation():
    """A phase change with a radiating wall (the nonlinear operator's route): surroundings
    at 1500 K melt a bar at 1000 K (its melting point) through x+; x- insulated."""
    spec = {
        "dim": 1,
        "domain": [[0, 0.1]],
        "conductivity": 50.0,
        "density": 7000.0,
        "heat_capacity": 500.0,
        "initial": 1000.0,
        "boundary": {
            "x-": {"type": "neumann", "flux": 0},
            "x+": {"type": "radiation", "emissivity": 1.0, "T_inf": 1500},
        },
        "latent_heat": 2e5,
        "melting_temperature": 1000.0,
        "t_end": 200.0,
        "nx": 20,
    }
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    assert result.liquid_fraction is not None
    assert 0 < result.liquid_fraction[-1].max() and result.liquid_fraction[-1].min() == 0
    assert result.meta["enthalpy_total"][-1] > result.meta["enthalpy_initial"]
    assert result.meta["heat_imbalance"] <= 1e-12


def test_a_negative_absolute_temperature_reached_ends_the_run_failed():
    spec = slab(
        t_end=0.01,
        initial=0.0,
        boundary={
            "x-": {"type": "neumann", "flux": 1e6},  # a strong heat loss at x-
            "x+": {"type": "radiation", "emissivity": 1.0, "T_inf": 0},
        },
    )
    result = sph.run(spec)
    assert result.status == "failed"
    assert result.meta["message"].startswith("boundary.x+: radiation takes absolute (kelvin)")


REFUSED = [
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1000},
                "x+": {"type": "radiation", "emissivity": 0.5, "T_inf": -1},
            }
        },
        "boundary.x+.T_inf",
    ),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1000},
                "x+": {"type": "radiation", "emissivity": 1.5, "T_inf": 300},
            }
        },
        "boundary.x+.emissivity",
    ),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1000},
                "x+": {"type": "radiation", "emissivity": 0, "T_inf": 300},
            }
        },
        "boundary.x+.emissivity",
    ),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1000},
                "x+": {"type": "radiation", "T_inf": 300},
            }
        },
        "boundary.x+.emissivity",
    ),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1000},
                "x+": {"type": "radiation", "emissivity": 1},
            }
        },
        "boundary.x+.T_inf",
    ),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": -5},
                "x+": {"type": "radiation", "emissivity": 1, "T_inf": 300},
            }
        },
        "boundary.x-.value",
    ),
    ({"initial": -3.0}, "initial"),
    ({"ghosts": "wall"}, "ghosts"),
    ({"operator": "laplace"}, "operator"),
    ({"probes": {"mid": [0.05]}}, "probes"),
    (
        {
            "materials": [{"where": "x < 0.05", "conductivity": 1}, {"conductivity": 2}],
            "conductivity": None,
        },
        "materials",
    ),
]


@pytest.mark.parametrize("keys, key", REFUSED)
def test_what_radiation_walls_do_not_take_is_refused(keys, key):
    spec = {k: v for k, v in slab(**keys).items() if v is not None}
    with pytest.raises(SpecError) as refused:
        sph.run(spec)
    assert refused.value.key == key


def test_the_series_refuse_a_radiation_wall():
    """The series refuse it (fd and fem solve it: tests/reference/test_fd_nonlinear.py,
    test_fem_nonlinear.py)."""
    with pytest.raises(SpecError) as refused:
        problem = {k: v for k, v in slab(t_end=0.1).items() if k != "nx"}
        reference.solve(problem, np.array([[0.05]]), method="analytic")
    assert refused.value.key == "boundary.x+"
    assert "radiation" in str(refused.value)
