"""Every reference poses every condition type by its table (``reference.common.pose``): an
adapter, or a Refusal that says why. Registering a condition type without its entries in
these tables fails here."""

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from reference import analytic, fd, fem, radial
from reference.common import Refusal, condition_types, pose
from sph.problem.conditions import CONDITIONS, Condition, parse_condition
from sph.problem.errors import SpecError

# reference -> (its table, the subject of its refusals)
TABLES = {
    "fd": (fd.PYPDE, "method 'fd'"),
    "fem": (fem.FEM_TERMS, "method 'fem'"),
    "analytic": (analytic.SERIES, "method 'analytic'"),
    "radial": (radial.WALLS, "method 'analytic' on a disk"),
}

# one side of constant data per condition type: a new type adds its own here
EXAMPLES = {
    "dirichlet": {"type": "dirichlet", "value": 1.0},
    "neumann": {"type": "neumann", "flux": 1.0},
    "robin": {"type": "robin", "h": 2.0, "T_inf": 1.0},
    "periodic": {"type": "periodic"},
    "radiation": {"type": "radiation", "emissivity": 0.8, "T_inf": 300.0},
    "patches": [
        {"type": "dirichlet", "value": 1.0, "where": "y < 0.5"},
        {"type": "neumann", "flux": 0.5},
    ],
}


def missing(table) -> list[str]:
    """The condition types ``table`` has no entry for (neither an adapter nor a Refusal)."""
    return [name for name in condition_types() if name not in table]


def example(name: str) -> Condition:
    return parse_condition("boundary.x-", EXAMPLES[name], 2, "x-")


@pytest.mark.parametrize("reference", TABLES)
def test_every_condition_type_has_an_adapter_or_a_stated_refusal(reference):
    table, _who = TABLES[reference]
    assert not missing(table), f"{reference} has no entry for condition types {missing(table)}"
    for name, entry in table.items():
        assert name in condition_types(), f"{reference}: {name!r} is no condition type"
        assert callable(entry) or (isinstance(entry, Refusal) and entry.why), (reference, name)


def test_a_condition_type_registered_without_adapters_is_caught():
    @CONDITIONS.register("toy_adapters")
    @dataclass(frozen=True)
    class Toy(Condition):
        """A toy condition type without adapters."""

        keys: ClassVar[tuple[str, ...]] = ("type",)
        fixes_value: ClassVar[bool] = False

    try:
        for table, who in TABLES.values():
            assert missing(table) == ["toy_adapters"]
            with pytest.raises(SpecError) as error:
                pose(table, who, Toy(), "x-")
            assert error.value.key == "boundary.x-"
            assert f"{who} has no adapter for a toy_adapters side" in str(error.value)
    finally:
        CONDITIONS.remove("toy_adapters")


def test_every_condition_type_has_an_example():
    assert set(EXAMPLES) == set(condition_types())


def refused(reference: str, name: str, *context) -> bool:
    """Whether the reference refuses the type: then its SpecError names the side and the
    method and gives the reason."""
    table, who = TABLES[reference]
    if not isinstance(table[name], Refusal):
        return False
    with pytest.raises(SpecError) as error:
        pose(table, who, example(name), "x-", *context)
    assert error.value.key == "boundary.x-"
    assert str(error.value).endswith(f"{who} {table[name].why}")
    return True


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_fd_gives_a_pypde_condition(name):
    if not refused("fd", name, 1.0):
        bc = fd.pypde_condition(example(name), "x-", 2.0)
        assert bc == "periodic" if example(name).periodic else isinstance(bc, dict)


class RecordedTerms:
    """scikit-fem's side terms as calls."""

    def __init__(self, calls=None):
        self.calls = [] if calls is None else calls

    def fix(self, g):
        self.calls.append("fix")

    def flux(self, q):
        self.calls.append("flux")

    def robin(self, h, T):
        self.calls.append("robin")

    def radiation(self, condition, side):
        self.calls.append("radiation")

    def part(self, where):
        self.calls.append("part")
        return RecordedTerms(self.calls)


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_fem_adds_terms(name):
    terms = RecordedTerms()
    if refused("fem", name, terms):
        assert not terms.calls
        return
    pose(fem.FEM_TERMS, "method 'fem'", example(name), "x-", terms)
    expected = {
        "dirichlet": ["fix"],
        "neumann": ["flux"],
        "robin": ["robin"],
        "radiation": ["radiation"],
        "patches": ["part", "fix", "part", "flux"],
    }
    assert terms.calls == expected[name]


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_the_series_take_a_fixed_value_or_a_flux(name):
    if not refused("analytic", name):
        condition = example(name)
        side = pose(analytic.SERIES, "method 'analytic'", condition, "x-")
        assert side.fixed == condition.fixes_value and side.datum == condition.datum.constant


@pytest.mark.parametrize("name", list(EXAMPLES))
def test_the_radial_series_have_roots_a_lift_and_an_annulus_row(name):
    if refused("radial", name):
        return
    wall = pose(radial.WALLS, "method 'analytic' on a disk", example(name), "wall")
    for d in (2, 3):
        z = wall.roots(d, 6, 1.0, 1.0)
        assert z.shape == (6,) and np.all(np.diff(z) > 0) and z[0] >= 0
    c, w, varies = wall.lift(1.0, 1.0, 2, 0.5, 1.0, 1.0)
    assert np.isfinite(c) and np.isfinite(w(np.linspace(0, 1, 5))).all()
    row, right = wall.row(0.5, -1.0, 1.0, 0.1, 0.2)
    assert len(row) == 2 and np.isfinite(right)
