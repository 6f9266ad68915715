"""Convective (robin) walls, -k du/dn = h (u - T_inf), in the SPH ghosts, py-pde and
scikit-fem: the steady state of a bar in closed form, the limits h -> 0 (insulated) and
h -> inf (the wall at T_inf), and a 2D transient where the three agree and the corrected
operator converges at order 2."""

import numpy as np
import pytest

import reference
import sph

ROBIN = {"type": "robin", "h": 2.0, "T_inf": 0.0}
# u(0) = 1, convective end at x = 1: the steady state is linear, u = 1 - h / (k + h) x
BAR = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 1.0,
    "initial": 0,
    "t_end": 5.0,
    "boundary": {"x-": {"type": "dirichlet", "value": 1}, "x+": ROBIN},
}
PLATE = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1.0,
    "initial": "sin(pi*x)*sin(pi*y) + 1",
    "t_end": 0.05,
    "boundary": {
        "default": {"type": "robin", "h": 3.0, "T_inf": 0.5},
        "y-": {"type": "dirichlet", "value": 0},
    },
}


def steady(x):
    return 1 - 2.0 / 3.0 * x


@pytest.mark.parametrize("operator", ["gradient", "corrected", "laplace"])
def test_sph_bar_reaches_the_closed_form_steady_state(operator):
    # the ghost rule is exact for a linear field, and the slowest mode has decayed by 5e-12
    result = sph.run({**BAR, "nx": 20, "operator": operator})
    assert result.status == "ok"
    assert np.abs(result.u - steady(result.x[:, 0])).max() < 1e-10  # measured 3e-12


@pytest.mark.parametrize("method,bound", [("fem", 1e-10), ("fd", 1e-7)])  # 3e-12, 1.9e-9
def test_references_bar_reach_the_closed_form_steady_state(method, bound):
    x = np.linspace(0, 1, 11)[:, None]
    u = reference.solve(BAR, x, [5.0], method).u[0]
    assert np.abs(u - steady(x[:, 0])).max() < bound


def test_robin_tends_to_insulated_and_to_a_fixed_wall():
    base = {
        **BAR,
        "t_end": 0.05,
        "initial": "cos(pi*x)",
        "nx": 20,
        "operator": "corrected",
        "boundary": {"default": {}},
    }
    run = lambda condition: sph.run({**base, "boundary": {"default": condition}}).u  # noqa: E731
    insulated = run({"type": "neumann", "flux": 0})
    fixed = run({"type": "dirichlet", "value": 0.3})
    assert np.abs(run({"type": "robin", "h": 1e-9, "T_inf": 0.3}) - insulated).max() < 1e-8
    assert np.abs(run({"type": "robin", "resistance": 1e-9, "T_inf": 0.3}) - fixed).max() < 1e-6


@pytest.mark.slow
def test_references_agree_on_a_2d_convective_plate():
    points = np.random.default_rng(0).uniform(0.05, 0.95, (200, 2))
    fd = reference.solve(PLATE, points, [0.05], "fd", nx=160).u[0]
    fem = reference.solve(PLATE, points, [0.05], "fem", n=80).u[0]
    assert np.abs(fd - fem).max() < 2e-4  # measured 4.0e-5


@pytest.mark.slow
def test_corrected_converges_at_order_two_on_the_convective_plate():
    errors = []
    for nx in (10, 20, 40):
        result = sph.run({**PLATE, "nx": nx, "operator": "corrected"})
        ref = reference.solve(PLATE, result.x, [0.05], "fem", n=80).u[0]
        errors.append(np.sqrt(np.sum(result.volume * (result.u - ref) ** 2)))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"corrected on the convective plate: errors {errors}, orders {orders}")
    assert np.all(orders > 1.8)  # measured 2.07, 2.02


def test_what_robin_cannot_go_with_is_refused():
    with pytest.raises(sph.SpecError) as err:
        sph.run({**BAR, "nx": 20, "ghosts": "phantom"})
    assert err.value.key == "ghosts" and "robin" in str(err.value)
    with pytest.raises(sph.SpecError) as err:
        reference.solve(BAR, [[0.5]], [1.0], "analytic")
    assert err.value.key == "boundary.x+" and "fd" in str(err.value)
