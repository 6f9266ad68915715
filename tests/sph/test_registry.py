"""Every registry describes its entries, the spec checks names against them, and each
declared constraint holds: ``python -m sph list`` prints them all."""

import subprocess
import sys

import numpy as np
import pytest
from helpers import sine_mode

from sph.cli import registries
from sph.discretise.operators import OPERATORS
from sph.method import parse_spec
from sph.problem.conditions import CONDITIONS, parse_condition
from sph.problem.errors import SpecError
from sph.problem.spec import METHOD_DEFAULTS

ENTRIES = [(kind, entry) for kind, registry in registries().items() for entry in registry.entries()]


@pytest.mark.parametrize("kind,entry", ENTRIES, ids=[f"{k}:{e.name}" for k, e in ENTRIES])
def test_every_entry_has_a_one_line_description(kind, entry):
    assert entry.description and "\n" not in entry.description and len(entry.description) < 100


def test_list_shows_every_entry_with_its_description():
    proc = subprocess.run([sys.executable, "-m", "sph", "list"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    for _kind, entry in ENTRIES:
        assert f"{entry.name}" in proc.stdout and entry.description in proc.stdout
    assert "mode_2d" in proc.stdout  # the problem catalogue


@pytest.mark.parametrize("kind", [k for k in registries() if k in METHOD_DEFAULTS])
def test_an_unknown_name_is_refused_with_the_valid_ones(kind):
    spec = {**sine_mode(2, 8), kind: "nonsense"}
    with pytest.raises(SpecError) as err:
        parse_spec(spec)
    assert err.value.key == kind
    for name in registries()[kind]:
        assert name in str(err.value)


@pytest.mark.parametrize("name", list(OPERATORS))
def test_constant_conductivity_constraint_is_enforced(name):
    spec = {**sine_mode(2, 8), "operator": name}
    del spec["diffusivity"]
    spec["conductivity"] = "1 + x"
    if OPERATORS[name].constant_conductivity:
        with pytest.raises(SpecError) as err:
            parse_spec(spec)
        assert err.value.key == "operator"
    else:
        assert parse_spec(spec).method.operator == name


# one valid spec per condition type: a new type must add its own here
CONDITION_EXAMPLES = {
    "dirichlet": {"value": 1.0},
    "neumann": {"flux": 1.0},
    "robin": {"h": 2.0, "T_inf": 1.0},
    "periodic": {},
}


@pytest.mark.parametrize("name", list(CONDITIONS))
def test_every_condition_type_answers_for_the_sph_solver(name):
    """A condition class gives the SPH mirror rule and a phantom value or a refusal (the
    references' adapters: tests/reference/test_adapters.py)."""
    condition = parse_condition("boundary.x-", {"type": name, **CONDITION_EXAMPLES[name]}, 2)
    factor, coefficient = condition.rule(np.full(3, 0.1), np.ones(3))
    assert factor.shape == coefficient.shape == (3,) and np.all(np.abs(factor) <= 1)
    assert isinstance(condition.fixes_value, bool)
    assert condition.type == name and condition.describe()
    try:
        condition.phantom_value("x-")  # phantoms hold the wall value: only where it is fixed
        assert condition.fixes_value
    except SpecError as err:
        assert err.key == "ghosts" and not condition.fixes_value
