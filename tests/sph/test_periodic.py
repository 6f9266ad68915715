"""Periodic sides: the ghosts are translated copies, so a ring and a slab periodic in x
keep their exact modes; heat crosses the periodic sides without being lost."""

import numpy as np
import pytest

import reference
import sph

RING = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 1.0,
    "initial": "sin(2*pi*x)",
    "t_end": 0.01,
    "boundary": {"default": {"type": "periodic"}},
}
SLAB = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1.0,
    "t_end": 0.02,
    "initial": "sin(2*pi*x)*sin(pi*y) + 1",
    "boundary": {
        "x-": {"type": "periodic"},
        "x+": {"type": "periodic"},
        "y-": {"type": "dirichlet", "value": 1},
        "y+": {"type": "dirichlet", "value": 1},
    },
}


def ring_exact(x, t):
    return np.exp(-4 * np.pi**2 * t) * np.sin(2 * np.pi * x)


def slab_exact(p, t):
    return 1 + np.exp(-5 * np.pi**2 * t) * np.sin(2 * np.pi * p[:, 0]) * np.sin(np.pi * p[:, 1])


@pytest.mark.parametrize(
    "problem,exact,nxs",
    [
        (RING, lambda r: ring_exact(r.x[:, 0], 0.01), (20, 40, 80)),
        (SLAB, lambda r: slab_exact(r.x, 0.02), (10, 20, 40)),
    ],
    ids=["ring", "slab"],
)
@pytest.mark.slow
def test_corrected_converges_at_order_two_on_periodic_modes(problem, exact, nxs):
    errors = []
    for nx in nxs:
        result = sph.run({**problem, "nx": nx, "operator": "corrected"})
        errors.append(np.abs(result.u - exact(result)).max())
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    print(f"periodic, corrected: errors {errors}, orders {orders}")
    assert np.all(orders > 1.9)  # measured 2.02, 2.00 (ring); 2.11, 2.02 (slab)


def test_heat_goes_round_a_periodic_ring():
    result = sph.run({**RING, "nx": 40, "operator": "gradient", "initial": "1 + sin(2*pi*x)"})
    stored = result.volume @ result.u
    assert abs(stored - 1.0) < 1e-12  # nothing leaves a ring
    assert abs(result.heat_flow["x-"][0] + result.heat_flow["x+"][0]) < 1e-12
    assert result.meta["heat_imbalance"] < 1e-12


@pytest.mark.slow
def test_finite_differences_wrap_round_too():
    x = np.linspace(0, 1, 7)[:, None]
    assert (
        np.abs(reference.solve(RING, x, [0.01], "fd").u[0] - ring_exact(x[:, 0], 0.01)).max() < 2e-5
    )
    points = np.random.default_rng(1).uniform(0, 1, (50, 2))
    assert (
        np.abs(reference.solve(SLAB, points, [0.02], "fd").u[0] - slab_exact(points, 0.02)).max()
        < 1e-3
    )  # measured 5.3e-6 and 1.7e-4


def test_what_periodic_cannot_go_with_is_refused():
    one_sided = {**SLAB["boundary"], "x+": {"type": "dirichlet", "value": 0}}
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**SLAB, "boundary": one_sided})
    assert err.value.key == "boundary.x+" and "periodic" in str(err.value)
    with pytest.raises(sph.SpecError) as err:
        sph.run({**SLAB, "nx": 10, "ghosts": "phantom"})
    assert err.value.key == "ghosts"
    with pytest.raises(sph.SpecError):
        reference.solve(SLAB, [[0.5, 0.5]], [0.02], "fem")
