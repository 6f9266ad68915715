"""A volumetric source, rho C u_t = div(k grad u) + s: the steady bar u = s / (2k) x (1 - x),
the heat it makes leaving through the walls, and a transient where fd and fem agree."""

import numpy as np
import pytest

import reference
import sph

BAR = {
    "dim": 1,
    "domain": [[0, 1]],
    "conductivity": 1.0,
    "initial": 0,
    "t_end": "steady",
    "source": 2.0,
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
}
TRANSIENT = {**BAR, "t_end": 0.1, "source": "10*exp(-x)", "initial": "sin(pi*x)"}


def test_sph_steady_bar_converges_at_order_two():
    errors = []
    for nx in (10, 20, 40):
        result = sph.run({**BAR, "nx": nx, "operator": "corrected"})
        errors.append(np.abs(result.u - result.x[:, 0] * (1 - result.x[:, 0])).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 1.8), errors  # the mirror ghosts are exact for linear fields only


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_the_heat_made_leaves_through_the_walls(operator):
    result = sph.run({**BAR, "nx": 20, "operator": operator})
    assert (
        abs(result.heat_flow["x-"][0] - 1.0) < 1e-12
        and abs(result.heat_flow["x+"][0] - 1.0) < 1e-12
    )
    assert result.meta["heat_imbalance"] < 1e-12
    transient = sph.run({**TRANSIENT, "nx": 40, "operator": operator, "output_times": [0, 0.05]})
    assert transient.meta["heat_imbalance"] < 1e-12  # measured 7e-15 (gradient)


@pytest.mark.parametrize("method", ["fd", "fem"])
def test_references_solve_the_steady_bar(method):
    x = np.linspace(0, 1, 5)[:, None]
    assert (
        np.abs(reference.solve(BAR, x, None, method).u[0] - x[:, 0] * (1 - x[:, 0])).max() < 1e-10
    )


def test_references_agree_on_a_transient_source_and_the_series_refuses_it():
    points = np.linspace(0.05, 0.95, 10)[:, None]
    fd = reference.solve(TRANSIENT, points, [0.1], "fd").u[0]
    fem = reference.solve(TRANSIENT, points, [0.1], "fem").u[0]
    assert np.abs(fd - fem).max() < 1e-4  # measured 2.5e-6
    with pytest.raises(sph.SpecError) as err:
        reference.solve({**TRANSIENT, "conductivity": 1.0}, points, [0.1], "analytic")
    assert err.value.key == "source"
