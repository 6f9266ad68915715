"""Heat-flux and convective walls with a conductivity of T (sph.nonlinear.walls): the steady
slabs against the Kirchhoff transform's closed form per pair rule, Newton's convergence,
the ghosts' Jacobian against finite differences, the heat through the wall, a transient
heat balance, and what stays refused (docs/nonlinear-conduction.md)."""

import numpy as np
import pytest
from helpers import central_jacobian

import reference
import sph
from sph.method import parse_spec
from sph.nonlinear.run import build
from sph.problem.errors import SpecError

FLUX = {"type": "neumann", "flux": -1.0}  # heat enters through x+
ROBIN = {"type": "robin", "h": 2.0, "T_inf": 1.5}


def slab(wall: dict, **keys) -> dict:
    """0 < x < 1, T(0) = 0, k = 1 + T / 2, ``wall`` at x = 1, steady."""
    return {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": "1 + 0.5*T",
        "initial": 0.0,
        "boundary": {"x-": {"type": "dirichlet", "value": 0}, "x+": wall},
        "t_end": "steady",
        "nx": 20,
        **keys,
    }


def run(spec: dict) -> tuple[sph.Result, np.ndarray, reference.Solution]:
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    exact = reference.solve(parse_spec(spec).problem, result.x, method="kirchhoff")
    return result, result.u - exact.u[0], exact


@pytest.mark.parametrize("wall", [FLUX, ROBIN], ids=["flux", "robin"])
@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_kirchhoff_is_exact_on_the_flux_and_robin_slabs(wall, operator):
    """Measured: max error 2.6e-15 / 4.4e-16 (flux, gradient / corrected), 1.6e-15 /
    3.3e-16 (robin); 5 Newton steps, quadratic."""
    result, error, _exact = run(slab(wall, pair_conductivity="kirchhoff", operator=operator))
    assert np.abs(error).max() <= 1e-13
    residuals = result.meta["residuals"]
    assert result.meta["iterations"] <= 8
    near = [(a, b) for a, b in zip(residuals, residuals[1:]) if a <= 1e-3 and b > 1e-15]
    assert near and all(b <= 1e3 * a**2 for a, b in near)


@pytest.mark.parametrize("wall", [FLUX, ROBIN], ids=["flux", "robin"])
@pytest.mark.parametrize("rule", ["harmonic", "arithmetic"])
def test_the_means_are_second_order_on_the_flux_and_robin_slabs(wall, rule):
    """Measured (harmonic, flux): 8.35e-4, 2.09e-4, 5.24e-5 at nx = 10, 20, 40, order 2.00,
    the mean error +8.0e-4 ... +5.0e-5 (the bias of k rising with T)."""
    errors, means = [], []
    for nx in (10, 20, 40):
        result, error, _exact = run(slab(wall, pair_conductivity=rule, operator="corrected", nx=nx))
        errors.append(np.abs(error).max())
        means.append(error.mean())
        assert result.meta["iterations"] <= 8
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert errors[0] < 1.2e-3 and np.all(orders > 1.9), (errors, orders)
    assert np.all(np.array(means) > 0)


@pytest.mark.parametrize("rule", ["harmonic", "kirchhoff"])
def test_the_heat_through_the_wall_is_the_prescribed_flux(rule):
    """x+ reports -1 (heat in) for the flux wall and h (T_b - T_inf) for the robin wall, T_b
    the closed form's wall temperature; x- gives it back."""
    flux, _error, _exact = run(slab(FLUX, pair_conductivity=rule, operator="corrected"))
    assert flux.heat_flow["x+"][0] == pytest.approx(
        -1.0, rel=1e-10 if rule == "kirchhoff" else 1e-3
    )
    assert flux.heat_flow["x-"][0] == pytest.approx(-flux.heat_flow["x+"][0], rel=1e-12)
    robin, _error, exact = run(slab(ROBIN, pair_conductivity=rule, operator="corrected"))
    q = ROBIN["h"] * (exact.meta["T_b"] - ROBIN["T_inf"])
    assert robin.heat_flow["x+"][0] == pytest.approx(q, rel=1e-10 if rule == "kirchhoff" else 1e-3)


BOX = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "conductivity": "1 + 0.5*T",
    "initial": "0.2 + 0.5*x*y",
    "boundary": {
        "x-": {"type": "dirichlet", "value": 0.5},
        "x+": {"type": "neumann", "flux": "0.3 + 0.2*y"},
        "y+": {"type": "robin", "h": 3, "T_inf": "0.2 + x"},
        "y-": {"type": "neumann", "flux": 0},
    },
    "t_end": "steady",
    "nx": 8,
}


@pytest.mark.parametrize("rule", ["harmonic", "kirchhoff"])
def test_the_jacobian_of_the_solved_ghosts_is_their_derivative(rule):
    """A flux and a robin side meeting at a corner, and the robin side's ghosts reflected
    from the dirichlet side's: against central differences of R."""
    _particles, op, _pairs = build(parse_spec({**BOX, "pair_conductivity": rule}))
    assert op.walls is not None and len(op.walls.generations) == 2
    T = 0.3 + 0.4 * np.random.default_rng(0).random(op.n)
    J = op.jacobian(T, op.evaluate(T)).toarray()
    assert np.abs(J - central_jacobian(op, T, 1e-5)).max() <= 1e-7 * np.abs(J).max()


@pytest.mark.parametrize("integrator", ["heun", "crank_nicolson"])
def test_the_heat_a_flux_wall_lets_in_is_the_flux_times_time(integrator):
    """An insulated slab heated through x+ at q = -1: the heat gained by t is the reported
    inflow times t to round-off (kirchhoff: the wall's pair terms are q alone, the others
    antisymmetric), the inflow the flux, and the same slab insulated gains none."""
    walls = {"x-": {"type": "neumann", "flux": 0}}
    spec = {
        **slab(FLUX, pair_conductivity="kirchhoff", operator="corrected"),
        "boundary": {**walls, "x+": FLUX},
        "initial": "0.5*x",
        "t_end": 0.2,
        "output_times": [0.1, 0.2],
        "integrator": integrator,
    }
    heated = sph.run(spec)
    insulated = sph.run({**spec, "boundary": {**walls, "x+": {"type": "neumann", "flux": 0}}})
    assert heated.status == insulated.status == "ok"

    def heat(result: sph.Result, u: np.ndarray) -> float:
        return float(result.volume @ u)

    start = heat(heated, 0.5 * heated.x[:, 0])
    gained = np.array([heat(heated, u) - start for u in heated.snapshots])
    inflow = -heated.heat_flow["x+"]
    assert inflow == pytest.approx(np.full(2, inflow[0]), rel=1e-14)
    assert gained == pytest.approx(inflow * np.array([0.1, 0.2]), rel=1e-12)
    assert inflow[0] == pytest.approx(1.0, rel=1e-10)
    assert heated.meta["heat_imbalance"] <= 1e-12
    flat = [heat(insulated, u) - start for u in insulated.snapshots]
    assert np.abs(flat).max() <= 1e-13


def test_a_radiating_slab_with_k_of_T_is_exact_with_kirchhoff():
    """0 < x < 0.1 at 1000 K, x+ radiating (e = 0.8) to 300 K, k = 1 + 0.001 T: phi =
    T + 0.0005 T^2 is linear in x, the wall temperature the root of phi(T_b) - phi(1000)
    + 0.1 e sigma (T_b^4 - 300^4) = 0 (bisection). Measured: 1.7e-13 K."""
    from sph.problem.conditions import SIGMA

    spec = {
        **slab({"type": "radiation", "emissivity": 0.8, "T_inf": 300}),
        "domain": [[0, 0.1]],
        "conductivity": "1 + 0.001*T",
        "boundary": {
            "x-": {"type": "dirichlet", "value": 1000},
            "x+": {"type": "radiation", "emissivity": 0.8, "T_inf": 300},
        },
        "initial": 1000,
        "pair_conductivity": "kirchhoff",
    }
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    phi = lambda T: T + 0.0005 * T**2
    lo, hi = 300.0, 1000.0
    for _ in range(100):
        mid = (lo + hi) / 2
        if phi(mid) - phi(1000.0) + 0.1 * 0.8 * SIGMA * (mid**4 - 300.0**4) < 0:
            lo = mid
        else:
            hi = mid
    target = phi(1000.0) + (phi(lo) - phi(1000.0)) * result.x[:, 0] / 0.1
    exact = -1000 + np.sqrt(1000**2 + 2000 * target)  # phi's inverse
    assert np.abs(result.u - exact).max() <= 1e-10
    assert result.meta["iterations"] <= 8


@pytest.mark.parametrize("ghosts", ["phantom", "wall"])
def test_other_ghosts_of_a_flux_wall_are_refused(ghosts):
    with pytest.raises(SpecError) as err:
        parse_spec({**slab(ROBIN), "ghosts": ghosts})
    assert err.value.key == "ghosts"


def test_a_wall_the_run_cannot_solve_is_refused_naming_its_side(monkeypatch):
    """A condition type without a flux of the wall temperature keeps the refusal."""
    from sph.problem.conditions import Robin

    monkeypatch.setattr(Robin, "solved", lambda self, material_of_T: False)
    with pytest.raises(SpecError) as err:
        parse_spec(slab(ROBIN))
    assert err.value.key == "boundary.x+"
