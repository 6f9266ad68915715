"""Every registry describes its entries, the spec checks names against them, and each
declared constraint holds: ``python -m sph list`` prints them all."""

import logging
import os
import subprocess
import sys
import textwrap
import types
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
from helpers import sine_mode

import sph.problem.registry as registry_module
from sph.cli import registries
from sph.discretise.operators import OPERATORS
from sph.method import parse_spec
from sph.problem.conditions import CONDITIONS, parse_condition
from sph.problem.errors import SpecError
from sph.problem.registry import Entry, Registry
from sph.problem.spec import METHOD_DEFAULTS

ROOT = Path(__file__).resolve().parents[2]

ENTRIES = [(kind, entry) for kind, registry in registries().items() for entry in registry.entries()]


@pytest.mark.parametrize("kind,entry", ENTRIES, ids=[f"{k}:{e.name}" for k, e in ENTRIES])
def test_every_entry_has_a_one_line_description(kind, entry):
    assert entry.description and "\n" not in entry.description and len(entry.description) < 100


@pytest.mark.slow
def test_list_shows_every_entry_with_its_description():
    proc = subprocess.run([sys.executable, "-m", "sph", "list"], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    text = " ".join(proc.stdout.split())  # descriptions are wrapped to the terminal
    for _kind, entry in ENTRIES:
        assert f"{entry.name}" in proc.stdout and " ".join(entry.description.split()) in text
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
    "radiation": {"emissivity": 0.8, "T_inf": 300.0},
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


# -- plugins: entry points ---------------------------------------------------------------


@dataclass(frozen=True)
class Toy(Entry):
    """An entry of the toy registry of the plugin tests."""

    name: str
    description: str
    make: object


@pytest.fixture
def toys(tmp_path, monkeypatch):
    """A fresh registry of group ``test.toys`` with one built-in entry, importable as
    ``toy_registry.TOYS``; ``plugin(name, source)`` writes a plugin module and installs an
    entry point of the group naming it."""
    toys = Registry("toy", Toy, "make", group="test.toys")

    @toys.register("builtin")
    def builtin():
        """The built-in toy."""

    module = types.ModuleType("toy_registry")
    module.TOYS, module.imports = toys, []
    monkeypatch.setitem(sys.modules, "toy_registry", module)
    monkeypatch.syspath_prepend(str(tmp_path))
    points = []
    monkeypatch.setattr(
        registry_module, "installed_entry_points", lambda: metadata.EntryPoints(points)
    )

    def plugin(name: str, source: str) -> None:
        (tmp_path / f"{name}.py").write_text(
            "from toy_registry import TOYS, imports\n"
            f"imports.append({name!r})\n" + textwrap.dedent(source)
        )
        monkeypatch.delitem(sys.modules, name, raising=False)
        points.append(metadata.EntryPoint(name, name, "test.toys"))

    toys.plugin, toys.imports = plugin, module.imports
    yield toys
    for point in points:
        sys.modules.pop(point.value, None)


def test_plugins_load_once_before_the_first_lookup(toys):
    toys.plugin(
        "toy_extra",
        '''
        @TOYS.register("extra")
        def extra():
            """A toy from a plugin."""
        ''',
    )
    assert toys.imports == []  # nothing imported until a lookup
    assert "extra" in toys and toys["extra"].description == "A toy from a plugin."
    assert list(toys) == ["builtin", "extra"] and len(toys.entries()) == 2
    assert toys.imports == ["toy_extra"]  # once
    assert toys.origin("extra") == "toy_extra" and toys.origin("builtin") is None


def test_a_broken_plugin_is_skipped_with_one_line_and_what_it_added_removed(toys, caplog):
    toys.plugin("toy_missing", "import no_such_module_anywhere\n")
    toys.plugin(
        "toy_clash",
        '''
        @TOYS.register("first")
        def first():
            """Registered before the clash."""

        @TOYS.register("builtin")
        def builtin():
            """Takes a built-in name."""
        ''',
    )
    toys.plugin(
        "toy_fine",
        '''
        @TOYS.register("fine")
        def fine():
            """A plugin that loads."""
        ''',
    )
    with caplog.at_level(logging.WARNING, logger="sph.plugins"):
        assert list(toys) == ["builtin", "fine"]  # the others skipped, "first" removed
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 and all("\n" not in line for line in lines)
    assert "entry point test.toys: toy_missing = toy_missing" in lines[0]
    assert "ModuleNotFoundError: No module named 'no_such_module_anywhere'" in lines[0]
    assert "toy 'builtin' is already registered (built in)" in lines[1]
    assert toys["builtin"].description == "The built-in toy."
    with pytest.raises(SpecError) as err:  # a spec naming it learns why it is missing
        toys.choose("toy", "first")
    assert "unknown toy 'first'" in str(err.value) and "not loaded: " in str(err.value)
    assert "toy_clash" in str(err.value) and "\n" not in str(err.value)
    caplog.clear()
    assert "fine" in toys and not caplog.records  # warned once, not at every lookup


@pytest.mark.slow
def test_a_broken_distribution_is_one_warning_line_and_stops_no_other_run(tmp_path):
    """An installed distribution whose plugin does not import, and one whose plugin takes a
    built-in name: ``list`` and a run that names neither go on, each saying so in one
    line; a run that names what the broken plugin registered is refused with the reason."""
    info = tmp_path / "sph_broken-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: sph-broken\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(
        "[sph.kernels]\nmissing = sph_broken_missing\n\n[sph.operators]\nclash = sph_broken_clash\n"
    )
    (tmp_path / "sph_broken_clash.py").write_text(
        "from sph.discretise.operators import OPERATORS, gradient\n"
        "OPERATORS.register('broken_first')(gradient)\n"
        "OPERATORS.register('gradient')(gradient)\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(tmp_path)])}

    def cli(*args):
        return subprocess.run(
            [sys.executable, "-m", "sph", *args], capture_output=True, text=True, env=env
        )

    where = "plugin not loaded, skipped: distribution 'sph-broken' 0.1, entry point "
    warnings = [
        f"{where}sph.kernels: missing = sph_broken_missing (ModuleNotFoundError: No module "
        "named 'sph_broken_missing')",
        f"{where}sph.operators: clash = sph_broken_clash (operator 'gradient' is already "
        "registered (built in))",
    ]
    listed = cli("list")
    assert listed.returncode == 0 and "Traceback" not in listed.stderr
    assert [line.partition(": ")[2] for line in listed.stderr.splitlines()] == warnings
    assert "gradient" in listed.stdout and "broken_first" not in listed.stdout

    ran = cli("run", "mode_2d", "--set", "nx=8")
    assert ran.returncode == 0 and "status      ok" in ran.stdout
    assert [line.partition(": ")[2] for line in ran.stderr.splitlines()] == warnings

    refused = cli("run", "mode_2d", "--set", "nx=8", "--set", "operator=broken_first")
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    error = refused.stderr.splitlines()[-1]
    assert error.startswith("error: operator: unknown operator 'broken_first'")
    assert error.endswith(f"not loaded: {warnings[1].removeprefix('plugin not loaded, skipped: ')}")


def test_entries_a_plugin_imports_for_the_first_time_stay_built_in(toys, tmp_path):
    """A plugin whose import is the first of a module with built-in entries (here
    ``toy_more``, outside the plugin's package) neither owns them nor takes them away
    when it fails."""
    (tmp_path / "toy_more.py").write_text(
        "from toy_registry import TOYS\n\n"
        "@TOYS.register('more')\n"
        "def more():\n"
        "    '''A built-in toy of another module.'''\n"
    )
    toys.plugin("toy_late", "import toy_more\nraise RuntimeError('late')\n")
    try:
        assert list(toys) == ["builtin", "more"] and toys.origin("more") is None
    finally:
        sys.modules.pop("toy_more", None)
