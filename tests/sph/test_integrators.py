"""Time orders at fixed particles, against the exact solution of du/dt = A u + b
(``scipy.sparse.linalg.expm_multiply``), and what eq. (24) as printed really solves."""

import numpy as np
import pytest
from helpers import sine_mode
from scipy.sparse.linalg import expm_multiply

import sph
from sph.integrate.integrators import INTEGRATORS
from sph.method import parse_spec
from sph.solver import build_system

T_END = 0.01


def exact_in_time(spec, t=T_END):
    """u(t) of the semi-discrete system; b = 0 for Dirichlet 0."""
    particles, _, system, _ = build_system(parse_spec(spec))
    assert not system.b.any()
    u0 = np.prod(np.sin(np.pi * particles.x), axis=1) + 0.3 * np.sin(3 * np.pi * particles.x[:, 0])
    return expm_multiply(system.A * t, u0)


# as_printed is consistent with half the diffusivity, not with this problem (test below)
CONSISTENT = [name for name in INTEGRATORS if name != "as_printed"]


def _steps(integrator):
    """Step counts in the asymptotic range: fewer for implicit, above round-off for rk4."""
    entry = INTEGRATORS[integrator]
    return (10, 20, 40) if entry.implicit else (40, 60, 80) if entry.order >= 4 else (40, 80, 160)


@pytest.mark.slow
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


@pytest.mark.slow
@pytest.mark.parametrize("integrator", CONSISTENT)
def test_time_order_is_kept_with_steps_that_land_on_output_times(integrator):
    """Output times that the steps of dt do not divide: each interval takes its own shorter
    step (crank_nicolson factorises each); the error at every stored time still falls at
    the registered order."""
    order, steps, wanted = INTEGRATORS[integrator].order, _steps(integrator), [0.0037, 0.0061]
    spec = sine_mode(2, 12, t_end=T_END, integrator=integrator, output_times=wanted)
    spec["initial"] = "sin(pi*x)*sin(pi*y) + 0.3*sin(3*pi*x)"
    exact = np.array([exact_in_time(spec, t) for t in [*wanted, T_END]])
    runs = [sph.run({**spec, "dt": T_END / n}) for n in steps]
    assert all(
        r.times.tolist() == [*wanted, T_END] and r.meta["dt_min"] < r.meta["dt"] for r in runs
    )
    errors = np.array([np.abs(r.snapshots - exact).max(axis=1) for r in runs])  # (runs, times)
    observed = np.polyfit(np.log(T_END / np.array(steps)), np.log(errors), 1)[0]
    print(f"{integrator}: errors {errors.tolist()}, observed time orders {observed}")
    assert np.all(abs(observed - order) < 0.25)


def test_as_printed_solves_with_half_the_diffusivity():
    # 200 steps: short enough that the parasitic root (growth ~1.05 per step here) stays
    # at round-off level; the test of its blow-up is in test_solver
    base = dict(sine_mode(1, 50, t_end=0.02), dt=1e-4, diffusivity=0.1)
    printed = sph.run({**base, "integrator": "as_printed"}).u
    full = sph.run({**base, "integrator": "heun"}).u
    half = sph.run({**base, "integrator": "heun", "diffusivity": 0.05}).u
    print(
        f"as_printed vs heun(lambda): {np.abs(printed - full).max():.2e}, "
        f"vs heun(lambda/2): {np.abs(printed - half).max():.2e}"
    )
    assert np.abs(printed - half).max() < 1e-3 * np.abs(printed - full).max()


@pytest.mark.parametrize(
    "method, iterative, stiff",
    [
        ({"operator": "gradient"}, "Krylov", False),  # symmetric: CG
        ({"operator": "corrected", "jitter": 0.1}, "Krylov", False),  # not symmetric: BiCGStab
        ({"operator": "gradient", "dt": 0.02}, "Multigrid", True),
    ],
)  # a stiff step: AMG
@pytest.mark.slow
def test_iterative_crank_nicolson_equals_the_direct_solve(monkeypatch, method, iterative, stiff):
    """Beyond IMPLICIT_DIRECT_LIMIT particles crank_nicolson solves its steps iteratively
    to a relative residual of 1e-12; forced here on a small 2D mode, the field equals the
    SuperLU path's to 1e-9 of its size (measured 2e-13 to 6e-13)."""
    import sph.integrate.integrators as integrators

    spec = parse_spec(
        {**sine_mode(2, 24, t_end=0.1), "integrator": "crank_nicolson", "dt": 0.005, **method}
    )
    particles, _ghosts, system, _n = build_system(spec)
    u0 = spec.problem.initial_values(particles.x)

    def final(steps=20):
        stepper = INTEGRATORS["crank_nicolson"].stepper(system, spec.method.dt)
        u = u0.copy()
        for _ in range(steps):
            u = stepper.step(u)
        return u, stepper

    direct, _ = final()
    monkeypatch.setattr(integrators, "IMPLICIT_DIRECT_LIMIT", 0)
    if not stiff:
        monkeypatch.setattr(integrators, "STIFF", np.inf)
    else:
        monkeypatch.setattr(integrators, "STIFF", 0.0)
    solved, stepper = final()
    assert type(stepper.lu).__name__ == iterative
    assert np.abs(solved - direct).max() < 1e-9 * np.abs(direct).max()
    assert max(stepper.lu.iterations) < 200
