"""Each method key is declared once (sph.problem.method_keys): the defaults, the checks of
parse_spec and the table of docs/run-spec.md all come from that declaration."""

import importlib
from dataclasses import fields, replace

import pytest
from helpers import sine_mode

from sph.method import DOCS, REGISTRIES, key_table, main, parse_spec
from sph.problem.errors import SpecError
from sph.problem.method_keys import KEYS, Method, with_table
from sph.problem.spec import METHOD_DEFAULTS

GOOD = sine_mode(2, 8)
STALE = "docs/run-spec.md's method keys table is out of date: run python -m sph.method --write"


def test_the_docs_table_is_the_declared_one():
    text = DOCS.read_text()
    assert with_table(text, key_table()) == text, STALE


def test_a_changed_default_makes_the_docs_table_stale(monkeypatch):
    text = DOCS.read_text()
    monkeypatch.setitem(KEYS, "nx", replace(KEYS["nx"], default=41))
    assert with_table(text, key_table()) != text


def test_the_table_needs_its_markers():
    with pytest.raises(ValueError, match="no method keys table"):
        with_table("## Method keys\n", key_table())


def test_main_prints_the_table(capsys):
    assert main([]) == 0 and capsys.readouterr().out == key_table()
    assert main(["--wrong"]) == 2


def test_the_defaults_are_the_fields_of_method_in_order():
    assert list(KEYS) == [f.name for f in fields(Method)] == list(METHOD_DEFAULTS)
    assert METHOD_DEFAULTS == {name: key.default for name, key in KEYS.items()}
    mapping = parse_spec(GOOD).mapping
    assert {k: mapping[k] for k in KEYS} == {
        **METHOD_DEFAULTS,
        **{k: GOOD[k] for k in GOOD if k in KEYS},
    }


@pytest.mark.parametrize("name", list(KEYS))
def test_each_key_is_declared_whole(name):
    key = KEYS[name]
    assert key.type in ("integer", "number", "name", "mapping")
    assert key.meaning and "\n" not in key.meaning and len(key.meaning) < 100
    if key.type == "name":
        assert bool(key.names) != bool(key.registry), "a name key takes its names or a registry's"
    else:
        assert not key.names and not key.registry
    assert (key.parser is not None) == (key.type == "mapping"), "a mapping key has its parser"
    default = key.parse(name, key.default, REGISTRIES.get(name))
    if name not in GOOD:
        assert getattr(parse_spec(GOOD).method, name) == default


def test_each_registry_is_the_one_its_key_names():
    named = {name: key.registry for name, key in KEYS.items() if key.registry}
    assert set(named) == set(REGISTRIES)
    for name, path in named.items():
        module, _, attribute = path.rpartition(".")
        assert getattr(importlib.import_module(module), attribute) is REGISTRIES[name]


def _refused(name):
    """(value, fragment of the message) pairs that the declaration of ``name`` refuses."""
    key = KEYS[name]
    if key.type == "name":
        names = key.names or list(REGISTRIES[name])
        return [("nonsense", ", ".join(names)), (names[0][:-1], f"did you mean {names[0]!r}")]
    if key.type == "mapping":  # its entries: the parser's own tests (tests/sph/test_graded.py)
        return [("auto", "must be a mapping"), ([1], "must be a mapping")]
    out = [("auto", "must be") if not key.auto else ("automatic", "must be"), ([1], "must be")]
    if key.type == "integer":
        out.append((1.5, "must be an integer"))
    else:
        out.append(("nan", "finite"))
    if key.minimum is not None:
        out.append((key.minimum - 1, f">= {key.minimum:g}"))
    if key.positive:
        out.append((0, "> 0"))
    if key.below is not None:
        out.append((key.below, f"< {key.below:g}"))
    if not key.null:
        out.append((None, ""))
    return out


CASES = [(name, value, fragment) for name in KEYS for value, fragment in _refused(name)]


@pytest.mark.parametrize("name,value,fragment", CASES)
def test_each_key_refuses_what_its_declaration_does(name, value, fragment):
    with pytest.raises(SpecError) as err:
        parse_spec({**GOOD, name: value})
    assert err.value.key == name and fragment in str(err.value)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("name", [n for n, key in KEYS.items() if key.auto or key.null])
def test_auto_and_null_are_none_in_the_method(name):
    spec = {**GOOD, name: "auto" if KEYS[name].auto else None}
    assert getattr(parse_spec(spec).method, name) is None
