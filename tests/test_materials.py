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
