"""Every registry describes its entries, the spec checks names against them, and each
declared constraint holds: ``python -m sph list`` prints them all."""

import subprocess
import sys

import pytest

from sph.cli import registries
from sph.errors import SpecError
from sph.method import parse_spec
from sph.operators import OPERATORS

from helpers import sine_mode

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


@pytest.mark.parametrize("kind", ["kernel", "operator", "integrator", "ghosts"])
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
