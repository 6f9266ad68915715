"""Material regions (``materials:``): first match wins, the same field as the nested
``where`` expression it stands for, and clear errors for lists that cannot work."""

import numpy as np
import pytest

import sph

from helpers import sine_mode

BAR = {**sine_mode(1, 40, t_end=0.02), "initial": "sin(pi*x)"}
del BAR["diffusivity"]
REGIONS = [{"name": "copper", "where": "x < 0.5", "conductivity": 4.0, "heat_capacity": 2.0},
           {"name": "steel", "conductivity": 1.0}]


def test_regions_give_the_field_of_the_nested_where():
    regions = sph.run({**BAR, "materials": REGIONS})
    nested = sph.run({**BAR, "conductivity": "where(x < 0.5, 4, 1)",
                      "heat_capacity": "where(x < 0.5, 2, 1)"})
    assert regions.status == nested.status == "ok"
    assert np.array_equal(regions.u, nested.u)


def test_first_match_wins():
    overlapping = [{"name": "a", "where": "x < 0.5", "conductivity": 4.0},
                   {"name": "b", "where": "x < 0.8", "conductivity": 2.0},
                   {"name": "c", "conductivity": 1.0}]
    result = sph.run({**BAR, "materials": overlapping})
    nested = sph.run({**BAR, "conductivity": "where(x < 0.5, 4, where(x < 0.8, 2, 1))"})
    assert np.array_equal(result.u, nested.u)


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


def test_a_3d_layered_wall_with_a_convective_face_converges_at_first_order_to_the_series_resistances():
    """A 3D box of two layers (k = 2 below z = 0.4, 0.5 above), held at 100 below and
    cooled through h = 10 to 20 on top, insulated around: the heat crosses resistances in
    series, q = 80 / (0.4/2 + 0.6/0.5 + 1/10) per unit area, the interface at 100 - q 0.2.
    corrected converges to it at first order only (measured interface error 0.119, 0.059;
    flow 0.065, 0.033 per unit area at nx = 5, 10): a pair that straddles the interface
    takes the harmonic mean of its two ends' k, which is the series conductance only for a
    pair split evenly, a finding. The heat balances to round-off."""
    q = 80 / (0.4 / 2 + 0.6 / 0.5 + 1 / 10)
    spec = {"dim": 3, "domain": [[0, 0.5], [0, 0.5], [0, 1]], "initial": 0, "t_end": "steady",
            "operator": "corrected",
            "materials": [{"name": "lower", "where": "z < 0.4", "conductivity": 2.0},
                          {"name": "upper", "conductivity": 0.5}],
            "boundary": {"default": {"type": "neumann", "flux": 0},
                         "z-": {"type": "dirichlet", "value": 100},
                         "z+": {"type": "robin", "h": 10, "T_inf": 20}},
            "probes": {"interface": [0.25, 0.25, 0.4], "top": [0.25, 0.25, 1.0]}}
    errors = []
    for nx in (5, 10):
        result = sph.run({**spec, "nx": nx})
        errors.append([abs(result.probes["interface"][0] - (100 - 0.2 * q)),
                       abs(result.probes["top"][0] - (20 + q / 10)),
                       abs(result.heat_flow["z+"][0] / 0.25 - q)])
        assert result.meta["heat_imbalance"] < 1e-10
    orders = np.log2(np.array(errors[0]) / np.array(errors[1]))
    assert np.all((orders > 0.8) & (orders < 1.3)), (errors, orders)
    assert errors[1][0] < 0.1 and errors[1][2] < 0.05 * q
