"""rho C u_t = div(k grad u) with a jump in k (eq. 15): the two-material bar's steady state
is piecewise linear, u = 1.6 x for x < 1/2, 0.8 + 0.4 (x - 1/2) beyond (flux continuity)."""

import numpy as np
import pytest
from helpers import observed_order

import sph


def bar(nx, operator, **extra):
    return dict(
        dim=1,
        domain=[[0, 1]],
        conductivity="where(x < 0.5, 1, 4)",
        density=1,
        heat_capacity=1,
        initial=0,
        t_end=2.0,
        nx=nx,
        operator=operator,
        boundary={"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": 1}},
        integrator="crank_nicolson",
        dt=0.01,
        **extra,
    )


def steady(x):
    return np.where(x < 0.5, 1.6 * x, 0.8 + 0.4 * (x - 0.5))


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_two_material_bar_reaches_the_exact_steady_state(operator):
    nxs = (20, 40, 80)
    errors = []
    for nx in nxs:
        result = sph.run(bar(nx, operator, jitter=0.05))
        assert result.status == "ok"
        errors.append(np.abs(result.u - steady(result.x[:, 0])).max())
    order = observed_order(nxs, errors)
    print(f"{operator}: max errors {errors}, order {order:.2f}")
    assert errors[-1] < 3e-3 and order > 0.8  # first order: the jump sits between particles


def test_heat_capacity_slows_the_decay():
    """With rho C = 2 everywhere the mode decays as with lambda = k / (rho C) = 1/2."""
    base = dict(
        dim=1,
        domain=[[0, 1]],
        initial="sin(pi*x)",
        t_end=0.05,
        nx=40,
        boundary={"default": {"type": "dirichlet", "value": 0}},
        operator="corrected",
    )
    slow = sph.run({**base, "conductivity": 1.0, "density": "1 + 0*x", "heat_capacity": 2.0})
    half = sph.run({**base, "diffusivity": 0.5})
    assert np.abs(slow.u - half.u).max() < 1e-12
