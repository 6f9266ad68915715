"""Time orders at fixed particles, against the exact solution of du/dt = A u + b
(``scipy.sparse.linalg.expm_multiply``), and what eq. (24) as printed really solves."""

import numpy as np
import pytest
from scipy.sparse.linalg import expm_multiply

import sph
from sph.integrators import INTEGRATORS
from sph.method import parse_spec
from sph.solver import build_system

from helpers import sine_mode

T_END = 0.01


def exact_in_time(spec):
    """u(T) of the semi-discrete system; b = 0 for Dirichlet 0."""
    particles, _, system, _ = build_system(parse_spec(spec))
    assert not system.b.any()
    u0 = np.prod(np.sin(np.pi * particles.x), axis=1) + 0.3 * np.sin(3 * np.pi * particles.x[:, 0])
    return expm_multiply(system.A * T_END, u0)


# as_printed is consistent with half the diffusivity, not with this problem (test below)
CONSISTENT = [name for name in INTEGRATORS if name != "as_printed"]


def _steps(integrator):
    """Step counts in the asymptotic range: fewer for implicit, above round-off for rk4."""
    entry = INTEGRATORS[integrator]
    return (10, 20, 40) if entry.implicit else (40, 60, 80) if entry.order >= 4 else (40, 80, 160)


@pytest.mark.parametrize("integrator", CONSISTENT)
def test_time_order_is_the_registered_order(integrator):
    order, steps = INTEGRATORS[integrator].order, _steps(integrator)
    spec = sine_mode(2, 12, t_end=T_END, integrator=integrator)
    spec["initial"] = "sin(pi*x)*sin(pi*y) + 0.3*sin(3*pi*x)"
    exact = exact_in_time(spec)
    errors = [np.abs(sph.run({**spec, "dt": T_END / n}).u - exact).max() for n in steps]
    observed = np.polyfit(np.log(T_END / np.array(steps)), np.log(errors), 1)[0]
    print(f"{integrator}: errors {errors}, observed time order {observed:.2f}")
    assert abs(observed - order) < 0.25


def test_as_printed_solves_with_half_the_diffusivity():
    # 200 steps: short enough that the parasitic root (growth ~1.05 per step here) stays
    # at round-off level; the test of its blow-up is in test_solver
    base = dict(sine_mode(1, 50, t_end=0.02), dt=1e-4, diffusivity=0.1)
    printed = sph.run({**base, "integrator": "as_printed"}).u
    full = sph.run({**base, "integrator": "heun"}).u
    half = sph.run({**base, "integrator": "heun", "diffusivity": 0.05}).u
    print(f"as_printed vs heun(lambda): {np.abs(printed - full).max():.2e}, "
          f"vs heun(lambda/2): {np.abs(printed - half).max():.2e}")
    assert np.abs(printed - half).max() < 1e-3 * np.abs(printed - full).max()
