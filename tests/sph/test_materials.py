"""Material regions (``materials:``): first match wins, the same field as the nested
``where`` expression it stands for, and clear errors for lists that cannot work."""

import numpy as np
import pytest
from helpers import sine_mode

import sph

BAR = {**sine_mode(1, 40, t_end=0.02), "initial": "sin(pi*x)"}
del BAR["diffusivity"]
REGIONS = [
    {"name": "copper", "where": "x < 0.5", "conductivity": 4.0, "heat_capacity": 2.0},
    {"name": "steel", "conductivity": 1.0},
]


def fields(spec, x):
    return np.array(sph.parse_spec(spec).problem.material(x))


X = np.linspace(0, 1, 1001)[:, None]


def test_regions_give_the_field_of_the_nested_where():
    nested = {
        **BAR,
        "conductivity": "where(x < 0.5, 4, 1)",
        "heat_capacity": "where(x < 0.5, 2, 1)",
    }
    assert np.array_equal(fields({**BAR, "materials": REGIONS}, X), fields(nested, X))


def test_first_match_wins():
    overlapping = [
        {"name": "a", "where": "x < 0.5", "conductivity": 4.0},
        {"name": "b", "where": "x < 0.8", "conductivity": 2.0},
        {"name": "c", "conductivity": 1.0},
    ]
    nested = {**BAR, "conductivity": "where(x < 0.5, 4, where(x < 0.8, 2, 1))"}
    assert np.array_equal(fields({**BAR, "materials": overlapping}, X), fields(nested, X))


def test_pairs_across_regions_take_their_series_conductance():
    """The bar of three regions held at 0 and 1: its steady state is linear in each region
    with the flux continuous. With materials, a pair that joins two regions takes the
    series conductance of its segment (sph.discretise.interfaces), so that field is the discrete
    steady state to round-off, with both interfaces off the particles' midpoints and a
    pair of the 0.05-thin middle layer's neighbours spanning it (two crossings). The same
    jumps written as a where() expression keep the harmonic mean of the pair's ends: an
    O(dx) error beside each interface (measured 4e-3 at nx = 40)."""
    layers = [
        {"name": "a", "where": "x < 0.43", "conductivity": 4.0},
        {"name": "b", "where": "x < 0.48", "conductivity": 0.5},
        {"name": "c", "conductivity": 1.0},
    ]
    spec = {
        "dim": 1,
        "domain": [[0, 1]],
        "initial": 0,
        "t_end": "steady",
        "nx": 40,
        "boundary": {
            "x-": {"type": "dirichlet", "value": 0},
            "x+": {"type": "dirichlet", "value": 1},
        },
    }
    resistance = np.array([0.43 / 4, 0.05 / 0.5, 0.52 / 1])
    q = 1 / resistance.sum()

    def exact(x):
        return q * np.where(
            x < 0.43,
            x / 4,
            np.where(x < 0.48, 0.43 / 4 + (x - 0.43) / 0.5, 0.43 / 4 + 0.1 + (x - 0.48)),
        )

    for operator in ("gradient", "corrected"):
        series = sph.run({**spec, "operator": operator, "materials": layers})
        assert np.abs(series.u - exact(series.x[:, 0])).max() < 1e-12, operator
        if operator == "corrected":  # gradient's flow carries its lattice bias (0.95 % here)
            assert series.heat_flow["x+"][0] == pytest.approx(-q, rel=1e-11)
    harmonic = sph.run(
        {
            **spec,
            "operator": "corrected",
            "conductivity": "where(x < 0.43, 4, where(x < 0.48, 0.5, 1))",
        }
    )
    assert np.abs(harmonic.u - exact(harmonic.x[:, 0])).max() > 1e-3


def test_lists_that_cannot_work_are_refused():
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**BAR, "materials": [REGIONS[1], REGIONS[0]]})
    assert err.value.key == "materials[0].where"
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**BAR, "materials": REGIONS, "conductivity": 1.0})
    assert err.value.key == "materials"
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**BAR, "materials": [{**REGIONS[0], "colour": "red"}]})
    assert err.value.key == "materials[0].colour"
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**BAR, "materials": [{"where": "x < 0.5", "conductivity": -1}]})
    assert err.value.key == "materials[0].conductivity"
    uncovered = sph.run({**BAR, "materials": REGIONS[:1]})  # nothing beyond x = 0.5
    assert uncovered.status == "failed" and uncovered.meta["message"].startswith("materials:")


def test_a_3d_layered_wall_with_a_convective_face_gives_its_series_resistances():
    """A 3D box of two layers (k = 2 below z = 0.4, 0.5 above), held at 100 below and
    cooled through h = 10 to 20 on top, insulated around: the heat crosses resistances in
    series, q = 80 / (0.4/2 + 0.6/0.5 + 1/10) per unit area, the interface at 100 - q 0.2.
    With the series conductance of the pairs that cross the interface (sph.discretise.interfaces)
    corrected gives them to round-off, with the interface on the lattice's cell faces
    (nx = 5, 10) or between them (nx = 7); with the harmonic mean of the pair's ends it was
    first order (interface error 0.119, 0.059 at nx = 5, 10). The heat balances to
    round-off."""
    q = 80 / (0.4 / 2 + 0.6 / 0.5 + 1 / 10)
    spec = {
        "dim": 3,
        "domain": [[0, 0.5], [0, 0.5], [0, 1]],
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "materials": [
            {"name": "lower", "where": "z < 0.4", "conductivity": 2.0},
            {"name": "upper", "conductivity": 0.5},
        ],
        "boundary": {
            "default": {"type": "neumann", "flux": 0},
            "z-": {"type": "dirichlet", "value": 100},
            "z+": {"type": "robin", "h": 10, "T_inf": 20},
        },
        "probes": {"interface": [0.25, 0.25, 0.4], "top": [0.25, 0.25, 1.0]},
    }
    for nx in (5, 7, 10):
        result = sph.run({**spec, "nx": nx})
        errors = [
            abs(result.probes["interface"][0] - (100 - 0.2 * q)),
            abs(result.probes["top"][0] - (20 + q / 10)),
            abs(result.heat_flow["z+"][0] / 0.25 - q) / q,
        ]
        assert max(errors) < 1e-8, (nx, errors)  # measured below 2.2e-10
        assert result.meta["heat_imbalance"] < 1e-10
