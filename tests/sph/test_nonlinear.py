"""A material of T (rho C(T) T_t = div(k(T) grad T) + s): the pair rules on the steady slab
against the Kirchhoff transform's closed form, Newton's convergence, the time orders on a
manufactured solution, and the refusals (docs/nonlinear-conduction.md)."""

import functools
import hashlib

import numpy as np
import pytest

import reference
import sph
from analysis.studies.pair_rules import manufactured_exact, manufactured_spec
from sph.problem.errors import SpecError

WALLS = {"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": 1}}


def slab(beta: float, **method) -> dict:
    """The steady slab 0 < x < 1, T(0) = 0, T(1) = 1, k = 1 + beta T."""
    return dict(
        dim=1,
        domain=[[0, 1]],
        conductivity=f"1 + {beta}*T",
        initial=0.0,
        boundary=WALLS,
        t_end="steady",
        **method,
    )


def closed_form(beta: float, x: np.ndarray) -> np.ndarray:
    """phi = T + beta T^2 / 2 is linear in x, phi(1) = 1 + beta / 2."""
    phi = (1 + beta / 2) * x
    return (-1 + np.sqrt(1 + 2 * beta * phi)) / beta


def slab_error(beta: float, nx: int, **method) -> tuple[sph.Result, np.ndarray]:
    result = sph.run({**slab(beta), "nx": nx, **method})
    assert result.status == "ok", result.meta["message"]
    return result, result.u - closed_form(beta, result.x[:, 0])


# -- constant k: the linear path, bit for bit ---------------------------------------------

# sha256 of u's bytes (first 16 hex digits) of each spec, computed before the nonlinear
# run existed: a constant material must not come near it
CONSTANT = {
    "slab_steady": (
        dict(
            dim=1,
            domain=[[0, 1]],
            conductivity=2.5,
            initial=0.0,
            boundary=WALLS,
            t_end="steady",
            nx=20,
        ),
        "c86d570ad2d43eb4",
    ),
    "box_heun": (
        dict(
            dim=2,
            domain=[[0, 1], [0, 1]],
            conductivity=2.5,
            density=3.0,
            heat_capacity=0.7,
            initial="sin(pi*x)*sin(pi*y)",
            boundary={"default": {"type": "dirichlet", "value": 0}},
            t_end=0.01,
            nx=12,
        ),
        "455e70cf78a752c3",
    ),
    "varying_corrected": (
        dict(
            dim=2,
            domain=[[0, 1], [0, 1]],
            conductivity="1 + x",
            initial="x*y",
            boundary={
                "default": {"type": "neumann", "flux": 0},
                "x-": {"type": "dirichlet", "value": 0},
            },
            t_end=0.01,
            nx=10,
            operator="corrected",
            integrator="rk4",
        ),
        "0599b56ecfc1e0d5",
    ),
}


@pytest.mark.parametrize("name", sorted(CONSTANT))
def test_a_material_independent_of_T_gives_the_same_bits_as_before(name):
    spec, digest = CONSTANT[name]
    result = sph.run(spec)
    assert result.status == "ok"
    assert "residuals" not in result.meta  # the linear path
    assert hashlib.sha256(result.u.tobytes()).hexdigest()[:16] == digest


def test_the_arithmetic_rule_on_a_constant_k_is_the_harmonic_one():
    spec = CONSTANT["box_heun"][0]
    harmonic, arithmetic = sph.run(spec), sph.run({**spec, "pair_conductivity": "arithmetic"})
    assert np.abs(arithmetic.u - harmonic.u).max() <= 1e-15


# -- the steady slab --------------------------------------------------------------------


def test_the_kirchhoff_reference_is_the_closed_form():
    x = np.linspace(0, 1, 21)[:, None]
    for beta in (-0.5, 0.5, 2.0):
        u = reference.solve(slab(beta), x, method="kirchhoff").u[0]
        assert np.abs(u - closed_form(beta, x[:, 0])).max() <= 1e-15


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
@pytest.mark.parametrize("beta", [-0.5, 0.5, 2.0])
def test_kirchhoff_is_exact_on_the_slab(beta, operator):
    for nx in (10, 40):
        _result, error = slab_error(beta, nx, pair_conductivity="kirchhoff", operator=operator)
        assert np.abs(error).max() <= 5e-15


@pytest.mark.parametrize("rule", ["harmonic", "arithmetic"])
@pytest.mark.parametrize("beta", [-0.5, 0.5, 2.0])
def test_the_means_are_second_order_with_a_bias(beta, rule):
    """Measured (docs/nonlinear-conduction.md): max error 9.3e-4 (harmonic, beta = -0.5),
    3.2e-4 (0.5), 3.5e-3 (2) at nx = 20, a quarter of it at 40; the error has one sign,
    that of beta (T above the exact profile for beta > 0)."""
    errors = []
    for nx in (20, 40):
        _result, error = slab_error(beta, nx, pair_conductivity=rule)
        errors.append(np.abs(error).max())
        assert np.sign(error.mean()) == np.sign(beta)
        assert abs(error.mean()) >= 0.3 * np.abs(error).max()  # a bias, not an oscillation
    order = np.log2(errors[0] / errors[1])
    assert 1.8 <= order <= 2.2
    assert errors[1] <= 1e-3


@pytest.mark.parametrize("rule", ["harmonic", "arithmetic", "kirchhoff"])
@pytest.mark.parametrize("beta", [-0.5, 0.5, 2.0])
def test_newton_converges_quadratically_in_few_iterations(beta, rule):
    result, _error = slab_error(beta, 40, pair_conductivity=rule)
    residuals = result.meta["residuals"]
    assert result.meta["iterations"] <= 8
    assert result.meta["residual"] == residuals[-1] <= 1e-13
    assert result.meta["line_search"] == [1.0] * result.meta["iterations"]  # full steps
    near = [(a, b) for a, b in zip(residuals, residuals[1:]) if a <= 1e-5 and b > 1e-15]
    assert near  # some step near the solution above round-off
    for r, following in near:
        assert following <= 1e3 * r**2


def test_the_heat_through_the_slab_is_the_kirchhoff_flux():
    """-k dT/dx = -(phi(1) - phi(0)) = -(1 + beta / 2) everywhere: heat enters at x+, as
    much as the operator passes for k = 1 and the profile T = x (the gradient operator's
    own flux is 1.0095 of the exact one on the lattice, from its eta = 0.1 h), times
    1 + beta / 2."""
    beta = 2.0
    result, _error = slab_error(beta, 20, pair_conductivity="kirchhoff")
    linear = sph.run({**slab(beta), "conductivity": 1.0, "nx": 20}).heat_flow
    flow = result.heat_flow
    assert flow["x+"][0] == pytest.approx((1 + beta / 2) * linear["x+"][0], rel=1e-12)
    assert flow["x-"][0] == pytest.approx(-flow["x+"][0], rel=1e-12)
    assert result.meta["heat_imbalance"] <= 1e-12


def test_a_2d_slab_is_exact_with_kirchhoff_and_the_multigrid():
    spec = {
        **slab(2.0),
        "dim": 2,
        "domain": [[0, 1], [0, 0.5]],
        "boundary": {**WALLS, "default": {"type": "neumann", "flux": 0}},
        "nx": 16,
        "pair_conductivity": "kirchhoff",
    }
    for solver in ("direct", "amg"):
        result = sph.run({**spec, "steady_solver": solver})
        assert result.status == "ok", result.meta["message"]
        assert np.abs(result.u - closed_form(2.0, result.x[:, 0])).max() <= 1e-12


def test_newton_that_does_not_converge_ends_failed(monkeypatch):
    import sph.nonlinear.run as run

    monkeypatch.setattr(run, "NEWTON_MAXITER", 1)
    result = sph.run({**slab(2.0), "nx": 20})
    assert result.status == "failed"
    assert "did not converge in 1 iterations" in result.meta["message"]
    assert len(result.meta["residuals"]) == 2


def test_a_conductivity_that_goes_non_positive_ends_failed_with_its_temperature():
    spec = {**slab(-1.0), "boundary": {**WALLS, "x+": {"type": "dirichlet", "value": 2}}}
    result = sph.run({**spec, "nx": 20})
    assert result.status == "failed"
    message = result.meta["message"]
    assert message.startswith("conductivity: ") and "at T = " in message
    assert float(message.split("at T = ")[1].split(":")[0]) >= 1.0  # k = 1 - T <= 0 there


# -- transient: a manufactured solution -------------------------------------------------

# T = 1 + sin(pi x) e^-t / 2 with k = 1 + T / 2, rho C = 1 + T / 5, and the source
# s = rho C T_t - k'(T) T_x^2 - k T_xx (analysis.studies.pair_rules)
MANUFACTURED = {**manufactured_spec(0.5, 0.2, 0.2), "nx": 10}
manufactured = manufactured_exact


@functools.cache
def fine_in_time() -> np.ndarray:
    """The same particles stepped by rk4 at dt = t_end / 4000: the time-converged field."""
    result = sph.run({**MANUFACTURED, "integrator": "rk4", "dt": 0.2 / 4000})
    assert result.status == "ok"
    return result.u


# measured: euler 2.4e-5, 1.2e-5, 5.9e-6; heun 3.4e-7, 8.4e-8, 2.1e-8; rk4 1.8e-9, 8.1e-11,
# 4.4e-12; crank_nicolson 3.8e-6, 7.5e-7, 1.6e-7
ORDERS = {
    "euler": (1, (100, 200, 400)),
    "heun": (2, (100, 200, 400)),
    "rk4": (4, (50, 100, 200)),
    "crank_nicolson": (2, (10, 20, 40)),
}


@pytest.mark.parametrize("integrator", sorted(ORDERS))
def test_the_time_order_of_each_integrator(integrator):
    order, counts = ORDERS[integrator]
    errors = []
    for steps in counts:
        result = sph.run({**MANUFACTURED, "integrator": integrator, "dt": 0.2 / steps})
        assert result.status == "ok", result.meta["message"]
        assert result.meta["steps"] == steps
        errors.append(np.abs(result.u - fine_in_time()).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders >= order - 0.25), orders
    assert np.all(orders <= order + 0.6), orders


def test_the_manufactured_solution_converges_in_space():
    """With the corrected operator: 5.6e-3, 1.4e-3, 3.5e-4 at nx = 10, 20, 40 (the gradient
    operator's error, 2e-3 to 3e-3, does not fall with dx here, nor for a constant k: its
    own bias on the lattice)."""
    errors = []
    for nx in (10, 20):
        result = sph.run({**MANUFACTURED, "nx": nx, "integrator": "rk4", "operator": "corrected"})
        assert result.status == "ok"
        errors.append(np.abs(result.u - manufactured(result.x[:, 0], 0.2)).max())
    assert errors[0] <= 1e-2
    assert 1.8 <= np.log2(errors[0] / errors[1]) <= 2.3


def test_the_explicit_step_follows_the_state():
    """An insulated k = 1 + 4 T rod heated from T = 0 to 1 by a uniform source: k grows
    five-fold, the stability limit of the state reached falls as much, the auto step with
    it, and a fixed step stable at the start goes above the limit on the way."""
    spec = {
        **slab(4.0),
        "t_end": 0.05,
        "source": 20.0,
        "nx": 20,
        "integrator": "heun",
        "boundary": {"default": {"type": "neumann", "flux": 0}},
    }
    result = sph.run(spec)
    assert result.status == "ok"
    meta = result.meta
    assert np.allclose(result.u, 1.0, rtol=1e-9)
    # the last step starts a step short of T = 1
    assert meta["dt_limit_min"] == pytest.approx(meta["dt_limit"] / 5, rel=5e-3)
    assert meta["dt_min"] <= 0.25 * meta["dt"]
    fixed = sph.run({**spec, "dt": 0.5 * meta["dt_limit"]})  # stable at the start only
    assert fixed.status == "dt_above_limit" and fixed.meta["failed_step"] > 1


# -- refusals ---------------------------------------------------------------------------

REFUSED = [
    ({"operator": "laplace"}, "operator"),
    ({"operator": "two_derivatives"}, "operator"),
    ({"integrator": "as_printed", "t_end": 0.1}, "integrator"),
    (
        {"boundary": {**WALLS, "x+": {"type": "robin", "h": 1, "T_inf": 0}}, "ghosts": "wall"},
        "ghosts",
    ),
    ({"boundary": {**WALLS, "x+": {"type": "neumann", "flux": 1}}, "ghosts": "wall"}, "ghosts"),
    ({"probes": {"mid": [0.5]}}, "probes"),
    ({"conductivity": "1 + x*T", "pair_conductivity": "kirchhoff"}, "pair_conductivity"),
    ({"conductivity": "1 + x", "pair_conductivity": "kirchhoff"}, "pair_conductivity"),
    ({"source": "T"}, "source"),
    ({"initial": "T"}, "initial"),
    (
        {
            "t_end": 0.1,
            "velocity": ["1", "0"],
            "dim": 2,
            "domain": [[0, 1], [0, 1]],
            "boundary": {"default": {"type": "periodic"}},
        },
        "velocity",
    ),
]


@pytest.mark.parametrize("keys, key", REFUSED)
def test_what_the_nonlinear_run_does_not_model_is_refused(keys, key):
    spec = {**slab(0.5), "nx": 10, **keys}
    with pytest.raises(SpecError) as refused:
        sph.run(spec)
    assert refused.value.key == key


def test_the_series_refuse_a_material_of_T():
    """The series refuse it (fd and fem solve it: tests/reference/test_fd_nonlinear.py,
    test_fem_nonlinear.py)."""
    spec = {**slab(0.5)}
    with pytest.raises((SpecError, NotImplementedError)) as refused:
        reference.solve(spec, np.array([[0.5]]), method="analytic")
    if isinstance(refused.value, SpecError):
        assert refused.value.key in ("conductivity", "t_end", "method")
