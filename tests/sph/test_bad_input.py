"""Bad input ends in a clean refusal naming a key, or in a finished run whose values are
finite (or flagged as not ok): random mutations of valid specs through ``sph.run`` and the
command line, and the cases a new user hit, one by one."""

import contextlib
import datetime
import gc
import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import sine_mode
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sph
from sph import cli
from sph.problem import loader
from sph.problem.spec import METHOD_DEFAULTS, PROBLEM_KEYS
from sph.result import STATUSES

KEYS = set(PROBLEM_KEYS) | set(METHOD_DEFAULTS) | {"spec", "problem"}
# max_steps keeps every accepted run to a second or so (a mutated t_end or dt is refused)
BASES = [
    sine_mode(1, 12, t_end=0.01, max_steps=20_000),
    sine_mode(2, 8, t_end=0.01, integrator="heun", max_steps=20_000),
    {**sine_mode(2, 8, t_end=0.01, max_steps=20_000), "ghosts": "phantom", "operator": "laplace"},
]
VALUES = [
    None,
    True,
    False,
    0,
    -1,
    1,
    2,
    0.5,
    1e-300,
    1e300,
    1e308,
    -1e308,
    10**6,
    2**40,
    "inf",
    "nan",
    "x",
    "sin(",
    "1/0",
    "",
    [],
    [1, 2],
    ["gradient", "laplace"],
    {},
    {"a": 1},
    "gradient",
    "corrected",
    "phantom",
    "muller",
    "rk4",
    "crank_nicolson",
    {"type": "neumann", "flux": 1e308},
    {"type": "robin"},
    [[0, 1]],
    [[0, 1], [0, 1]],
]


def _paths(value, prefix=()):
    """Every key path of a nested spec."""
    if isinstance(value, dict):
        for key, inner in value.items():
            yield prefix + (key,)
            yield from _paths(inner, prefix + (key,))


def _mutate(spec, path, value):
    out = dict(spec)
    if len(path) == 1:
        out[path[0]] = value
    else:
        out[path[0]] = _mutate(out[path[0]], path[1:], value)
    return out


NAMES = [
    "cubic_spline",
    "quintic_spline",
    "wendland_c2",
    "gaussian",
    "muller",
    "laplace_naive",
    "laplace",
    "gradient",
    "corrected",
    "mirror",
    "phantom",
    "euler",
    "heun",
    "as_printed",
    "rk4",
    "crank_nicolson",
    "auto",
    "1 + x",
    "where(x < 0.5, 2, 1)",
    "exp(-x)",
]
SCALES = [2, 0.5, 3, 0.9, 10, 0.01, 1e3, -1, 0, 1e-6, 1e6]  # hypothesis starts at the first


def _get(spec, path):
    for key in path:
        spec = spec[key]
    return spec


def _parent(spec, path):
    try:
        return _get(spec, path[:-1])
    except (KeyError, TypeError):
        return None


@st.composite
def mutated(draw):
    """One or two keys of a valid spec changed: to a nearby value of the same kind
    (a number scaled, another registered name) or to anything of the pool."""
    spec = draw(st.sampled_from(BASES))
    for _ in range(draw(st.sampled_from([1, 1, 1, 2]))):
        paths = [
            ("nx",),
            ("h_factor",),
            ("dt",),
            ("t_end",),
            ("jitter",),
            ("kernel",),
            ("operator",),
            ("ghosts",),
            ("integrator",),
            ("dt_safety",),
            ("ghost_layers",),
            ("diffusivity",),
            ("initial",),
            ("boundary", "default", "value"),
        ]
        paths = [p for p in paths if len(p) == 1 or isinstance(_parent(spec, p), dict)]
        paths += [p for p in _paths(spec) if p not in paths]
        path = draw(st.sampled_from(paths))
        try:
            old = _get(spec, path)
        except (KeyError, TypeError):
            old = None
        if draw(st.integers(0, 3)) == 3:
            value = draw(st.sampled_from(VALUES))
        elif isinstance(old, (int, float)) and not isinstance(old, bool):
            value = (
                type(old)(old * draw(st.sampled_from(SCALES)))
                if isinstance(old, float)
                else int(old * draw(st.sampled_from([s for s in SCALES if abs(s) >= 1 or s == 0])))
            )
        else:
            value = draw(st.sampled_from(NAMES))
        if isinstance(value, (int, float)) and path == ("nx",) and value > 400:
            value = draw(st.sampled_from([10**6, 2**40]))  # refused for memory, not run
        spec = _mutate(spec, path, value)
    return spec


def _acceptable(run):
    """A refusal naming a spec key, or a result: ok means finite everywhere."""
    try:
        result = run()
    except sph.SpecError as err:
        assert err.key.split(".")[0] in KEYS, err
        return "refused"
    assert result.status in STATUSES
    if result.status == "ok":
        assert np.all(np.isfinite(result.u)) and np.all(np.isfinite(result.snapshots))
    if result.status == "failed":
        assert result.meta["message"].split(":")[0].split(".")[0] in KEYS
    return result.status


OUTCOMES = []


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@pytest.mark.slow
@given(spec=mutated())
def test_sph_run_refuses_or_finishes_cleanly(spec):
    OUTCOMES.append(_acceptable(lambda: sph.run(spec)))


@pytest.mark.slow  # reads what the slow property test above recorded
def test_the_mutations_reach_the_solver():
    """The property above is not vacuous: some mutated specs run (after it, in file order)."""
    reached = sum(o != "refused" for o in OUTCOMES)
    assert OUTCOMES and reached >= 0.2 * len(OUTCOMES), OUTCOMES  # measured: 38 of 150


@settings(
    max_examples=40, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow]
)
@pytest.mark.slow
@given(spec=mutated())
def test_the_command_line_exits_cleanly(spec, tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["run", str(path), "--quiet"])  # no exception escapes
    assert code in (0, 1, 2)
    if code == 2:
        assert err.getvalue().startswith("error: ")
        assert len(err.getvalue().strip().splitlines()) == 1


@pytest.mark.parametrize(
    "change,key",
    [
        ({"nx": 1_000_000}, "nx"),  # 1e12 particles: memory
        ({"h_factor": 1e-300}, "h_factor"),  # no neighbour in the support
        ({"h_factor": 1e300, "ghosts": "phantom"}, "nx"),  # an infinite neighbourhood: memory
        ({"diffusivity": 1e308}, "diffusivity"),  # the operator overflows
        ({"t_end": 1099511627776}, "max_steps"),  # hours of steps
        ({"dt": 5e-324}, "max_steps"),
        ({"operator": ["gradient", "laplace"]}, "operator"),  # a list where a name is expected
        ({"kernel": {"a": 1}}, "kernel"),
    ],
)
def test_what_cannot_be_computed_is_refused_before_any_work(change, key):
    with pytest.raises(sph.SpecError) as err:
        sph.run({**sine_mode(2, 20, t_end=0.01), **change})
    assert err.value.key == key


def test_max_steps_can_be_raised():
    spec = {**sine_mode(1, 10, t_end=0.01), "dt": 1e-4}  # 100 steps
    with pytest.raises(sph.SpecError, match="max_steps"):
        sph.run({**spec, "max_steps": 50})
    assert sph.run({**spec, "max_steps": 100}).meta["steps"] == 100


def test_a_field_that_overflows_is_never_ok():
    result = sph.run({**sine_mode(2, 8, t_end=0.01), "initial": 1e308})
    assert result.status == "diverged" and not np.all(np.isfinite(result.u))


def test_a_refused_operator_is_failed_in_the_api_and_the_command_line(tmp_path, capsys):
    spec = {**sine_mode(2, 8), "operator": "corrected", "h_factor": 0.6}
    result = sph.run(spec)
    assert result.status == "failed" and result.meta["message"].startswith("h_factor:")
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert cli.main(["run", str(path)]) == 1  # a run that is not ok, as in the workflow
    out = capsys.readouterr().out
    assert out.count("too few neighbours") == 1 and "status      failed" in out


def test_dt_above_limit_says_so_once(tmp_path, capsys):
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump({**sine_mode(2, 8), "dt_safety": 2.0}))
    assert cli.main(["run", str(path)]) == 1
    captured = capsys.readouterr()
    assert (captured.out + captured.err).count("above the stability limit") == 1


def test_a_catalogue_problem_runs_by_name_and_null_removes_a_key(capsys):
    assert (
        cli.main(
            [
                "run",
                "mode_2d",
                "--set",
                "nx=10",
                "--set",
                "t_end=null",
                "--set",
                "steps=5",
                "--set",
                "dt=1e-4",
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "steps 5" in out and "l2_rel err" in out
    assert cli.main(["run", "mode_2x"]) == 2
    assert "did you mean 'mode_2d'" in capsys.readouterr().err


def test_a_reference_that_did_not_converge_is_flagged(tmp_path, capsys):
    spec = {**sine_mode(2, 8, t_end=1e-4), "initial": "where(x < 0.5, 1, 0)", "nx": 8}
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert cli.main(["run", str(path)]) == 0
    captured = capsys.readouterr()
    assert "not converged" in captured.out
    assert "RuntimeWarning" not in captured.err and "analytic.py" not in captured.err


def test_result_exports_csv_and_vtk(tmp_path):
    import meshio

    result = sph.run({**sine_mode(2, 8), "output_times": [0.0]})
    assert result.times[0] == 0.0 and math.isclose(result.times[-1], 0.02)
    rows = np.loadtxt(result.to_csv(tmp_path / "r.csv"), delimiter=",", skiprows=1)
    assert rows.shape == (64, 2 + 1 + 2) and np.array_equal(rows[:, -1], result.u)
    mesh = meshio.read(result.to_vtk(tmp_path / "r.vtu"))
    assert np.array_equal(mesh.point_data["u@t=0.02"], result.u)
    assert np.array_equal(mesh.points[:, :2], result.x)


# -- the same property for the newer keys: shapes, materials, tensors, periodic and robin
# sides, patches, probes, time-dependent data, steady, max_steps, the wall and relaxed
# particles; mutated anywhere in the nested spec, through sph.run and the command line --

NEWER_BASES = [
    {  # a disk with a convective wall whose surroundings warm in time, a probe
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": "sin(t)"}},
        "t_end": 0.01,
        "nx": 10,
        "probes": {"c": [0, 0], "w": [1, 0]},
        "max_steps": 20_000,
    },
    {  # a periodic strip of an anisotropic material
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": [[1, 0.2], [0.2, 2]],
        "initial": "sin(2*pi*x)*sin(pi*y)",
        "boundary": {
            "x-": {"type": "periodic"},
            "x+": {"type": "periodic"},
            "default": {"type": "dirichlet", "value": 0},
        },
        "operator": "corrected",
        "t_end": 0.01,
        "nx": 8,
        "max_steps": 20_000,
    },
    {  # two materials, a patched side, a source: one steady solve
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "materials": [
            {"name": "a", "where": "x < 0.5", "conductivity": 2, "density": 1},
            {"name": "b", "conductivity": 1},
        ],
        "source": "exp(-x)",
        "initial": 0,
        "boundary": {
            "x-": [
                {"where": "y < 0.5", "type": "dirichlet", "value": 1, "name": "low"},
                {"type": "neumann", "flux": 0},
            ],
            "default": {"type": "robin", "h": 5, "T_inf": 0},
        },
        "t_end": "steady",
        "probes": {"p": [0.25, 0.5]},
        "nx": 8,
    },
    {  # a polygon with a hole and named edges, wall particles
        "dim": 2,
        "domain": {
            "difference": [
                {"polygon": {"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}},
                {"disk": {"center": [0.5, 0.5], "radius": 0.2}},
            ]
        },
        "diffusivity": 1.0,
        "initial": 0,
        "boundary": {
            "default": {"type": "dirichlet", "value": "1 + 0*t"},
            "wall": {"type": "neumann", "flux": 1},
        },
        "ghosts": "wall",
        "t_end": 0.01,
        "nx": 12,
        "max_steps": 20_000,
    },
]

NEWER_VALUES = [
    10**400,
    "1e400",
    -(10**30),
    5e-324,
    float("inf"),
    datetime.date(2020, 1, 1),
    {7: 1},
    "x-\nbad",
    "a" * 1000,
    "t",
    "sin(t)",
    "x*t",
    "exp(1000*t)",
    "where(y < 0.5, 1, 0)",
    "steady",
    "relaxed",
    "wall",
    "two_derivatives",
    [[1, 0], [0, -1]],
    [[1, 2], [3, 4]],
    [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
    {"principal": [1, 2], "angle": 0.5},
    [{"name": "m", "conductivity": 1}],
    [{"name": "m", "where": "x < 0.1", "conductivity": 1}],
    [{"name": "m", "conductivity": 1}, {"name": "m", "conductivity": 2}],
    {"type": "robin", "h": -1, "T_inf": 0},
    {"type": "robin", "h": 1, "resistance": 1, "T_inf": 0},
    {"type": "periodic"},
    {"type": "dirichlet", "value": "sin(t)"},
    [{"where": "y < 0.5", "type": "dirichlet", "value": 0}],
    [{"where": "y < 2", "type": "dirichlet", "value": 0}, {"type": "periodic"}],
    {"disk": {"center": [0, 0], "radius": 1}},
    {"annulus": {"center": [0, 0], "inner": 1, "outer": 0.5}},
    {"polygon": {"vertices": [[0, 0], [1, 0], [0, 1]]}},
    {"polygon": {"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}},
    {"union": [{"box": [[0, 1], [0, 1]]}, {"disk": {"center": [1, 1], "radius": 0.5}}]},
    {"cylinder": {"center": [0, 0, 0], "radius": 1, "length": 1}},
    {"sphere": {"center": [0, 0, 0], "radius": 5e-324}},
    {"p": [5, 5]},
    {"p": [0.5]},
    [0.5, 0.5],
]
NEWER_NAMES = NAMES + [
    "robin",
    "periodic",
    "neumann",
    "dirichlet",
    "lattice",
    "relaxed",
    "wall",
    "two_derivatives",
    "steady",
    "direct",
    "amg",
]


def _nested_paths(value, prefix=()):
    """Every path into a nested spec, through mappings and lists."""
    items = value.items() if isinstance(value, dict) else enumerate(value)
    for key, inner in items:
        yield prefix + (key,)
        if isinstance(inner, (dict, list)):
            yield from _nested_paths(inner, prefix + (key,))


BASE_STRINGS = sorted(  # the names and expressions of the bases: a string's neighbours
    {
        v
        for base in NEWER_BASES
        for path in _nested_paths(base)
        if isinstance(v := _get(base, path), str)
    }
)
ADDED = [  # keys a user adds to a spec
    ("particles", "relaxed"),
    ("ghosts", "wall"),
    ("ghosts", "phantom"),
    ("max_steps", 1),
    ("max_wall_s", 1e-9),
    ("max_wall_s", -1),
    ("output_times", [0.005, 0.5]),
    ("t_end", "steady"),
    ("diffusivity", 50),
    ("conductivity", [[1, 0], [0, 2]]),
    ("steady_solver", "amg"),
    ("source", "sin(t)"),
    ("probes", {"q": [0.1, 0.1]}),
    (7, 1),
]


def _set(value, path, new):
    """``value`` with the item at ``path`` replaced by ``new`` (removed if ``new`` is
    ``_REMOVED``), copied along the path."""
    out = dict(value) if isinstance(value, dict) else list(value)
    if len(path) == 1:
        if new is _REMOVED:
            del out[path[0]]
        else:
            out[path[0]] = new
    else:
        out[path[0]] = _set(out[path[0]], path[1:], new)
    return out


_REMOVED = object()


@st.composite
def newer_mutated(draw):
    """A valid spec of the newer keys with one or two changes: an item anywhere in it set
    to a nearby value (a number scaled, another name) or to anything of the pools, an item
    removed, or a key added."""
    spec = draw(st.sampled_from(NEWER_BASES))
    for _ in range(draw(st.sampled_from([1, 1, 1, 2]))):
        kind = draw(st.sampled_from(["set", "set", "set", "set", "remove", "add"]))
        if kind == "add":
            key, value = draw(st.sampled_from(ADDED))
            spec = {**spec, key: value}
            continue
        paths = list(_nested_paths(spec))
        leaves = [p for p in paths if p != ("dim",) and not isinstance(_get(spec, p), (dict, list))]
        path = draw(st.sampled_from(leaves if kind == "set" and draw(st.booleans()) else paths))
        if kind == "remove":
            spec = _set(spec, path, _REMOVED)
            continue
        old = _get(spec, path)
        pick = draw(st.integers(0, 3))
        if pick == 3:
            value = draw(st.sampled_from(VALUES + NEWER_VALUES))
        elif isinstance(old, (int, float)) and not isinstance(old, bool):
            value = old * draw(st.sampled_from(SCALES))
            value = int(value) if isinstance(old, int) and abs(value) < 2**62 else value
        elif isinstance(old, str):
            value = draw(st.sampled_from(BASE_STRINGS + NEWER_NAMES))
        else:
            value = draw(st.sampled_from(NEWER_VALUES))
        if path == ("nx",) and isinstance(value, (int, float)) and value > 100:
            value = 10**6  # refused for memory, not run
        spec = _set(spec, path, value)
    return spec


def _acceptable_newer(spec, run):
    """A refusal naming a key of the spec (or 'spec'), or a result of a listed status:
    ok means finite fields and probes, failed a message that starts with a key."""
    names = KEYS | {str(k) for k in spec}
    try:
        result = run()
    except sph.SpecError as err:
        assert err.key.split(".")[0].split("[")[0] in names, err
        assert "\n" not in str(err) and len(str(err)) <= 200, str(err)[:300]
        return "refused"
    assert result.status in STATUSES
    if result.status == "ok":
        assert np.all(np.isfinite(result.u)) and np.all(np.isfinite(result.snapshots))
        assert all(np.all(np.isfinite(v)) for v in result.probes.values())
    if result.status == "failed":
        assert result.meta["message"].split(":")[0].split(".")[0].split("[")[0] in names
    return result.status


NEWER_OUTCOMES: list[str] = []
NEWER_SETTINGS = settings(
    max_examples=40,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def test_the_newer_bases_run_ok():
    """Each base of the mutations below is valid and runs: a mutation starts from a run."""
    assert all(sph.run(spec).status == "ok" for spec in NEWER_BASES)


@NEWER_SETTINGS
@given(spec=newer_mutated())
def test_newer_keys_mutated_refuse_or_finish_cleanly(spec):
    NEWER_OUTCOMES.append(_acceptable_newer(spec, lambda: sph.run(spec)))


def test_the_newer_mutations_reach_the_solver():
    """The property above is not vacuous (it runs first, in file order): a share of the
    mutated specs gets past the checks into the solver, reported here."""
    reached = sum(o != "refused" for o in NEWER_OUTCOMES)
    share = reached / max(1, len(NEWER_OUTCOMES))
    print(f"newer keys: {reached} of {len(NEWER_OUTCOMES)} mutated specs reached the solver")
    assert len(NEWER_OUTCOMES) >= 20 and share >= 0.2, NEWER_OUTCOMES


@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(spec=newer_mutated())
def test_newer_keys_mutated_through_the_command_line(spec, tmp_path_factory):
    """Exit status 0, 1 or 2, never a traceback (status 3 is a fault of the program), and a
    refusal is one line of at most 200 characters."""
    path = tmp_path_factory.mktemp("cli") / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["run", str(path), "--quiet"])
    assert code in (0, 1, 2), err.getvalue()[:300]
    if code == 2:
        assert err.getvalue().startswith("error: ")
        assert len(err.getvalue().strip().splitlines()) == 1
        assert len(err.getvalue().strip()) <= 200


# -- the cases of a mutation run of the newer keys, one by one --------------------------

BASE_YAML = """\
dim: 2
domain: [[0, 1], [0, 1]]
diffusivity: 1.0
initial: "sin(pi*x)*sin(pi*y)"
boundary: {default: {type: dirichlet, value: 0}}
t_end: 0.01
nx: 8
"""


def _cli(tmp_path, text, *extra):
    """Exit status and stderr of ``python -m sph run`` on a spec file holding ``text``."""
    path = tmp_path / "spec.yaml"
    path.write_text(text)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(["run", str(path), "--quiet", *extra])
    return code, err.getvalue()


def _refused(code, err, key):
    """One line, ``error: <key>: ...``, at most 200 characters, exit status 2."""
    assert code == 2, err
    assert len(err.splitlines()) == 1 and len(err.rstrip("\n")) <= 200, err[:400]
    assert err.startswith(f"error: {key}"), err[:400]


def _alias_bomb(where: str) -> str:
    """Nine levels of anchors, each ten aliases of the one before: 10^9 values expanded."""
    levels = ["&a0 [x, x, x, x, x, x, x, x, x, x]"]
    levels += [f"&a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    return f"{where}: [{', '.join(levels)}]\n"


@pytest.mark.parametrize(
    "text,key",
    [
        (BASE_YAML + _alias_bomb("description"), "spec"),
        (
            BASE_YAML.replace("diffusivity: 1.0\n", "")
            + "materials:\n  - name: "
            + _alias_bomb("x").split(": ", 1)[1]
            + "    conductivity: 1\n",
            "spec",
        ),
        (BASE_YAML + "self: &s [*s]\n", "spec"),  # an alias inside its own anchor
    ],
)
def test_an_alias_bomb_is_refused_while_it_is_read(tmp_path, text, key, monkeypatch):
    composed = []  # the nodes the loader composes: the text's, never the expansion's
    compose = loader._Loader.compose_node

    def counted(self, parent, index):
        composed.append(1)
        return compose(self, parent, index)

    monkeypatch.setattr(loader._Loader, "compose_node", counted)
    code, err = _cli(tmp_path, text)
    _refused(code, err, key)
    assert "*a" not in err and "x, x" not in err  # the structure is not echoed
    assert len(composed) <= 200 and ("more than 1000000 values" in err or "alias" in err)


def test_aliases_of_a_small_spec_are_read():
    spec = loader.load(BASE_YAML + "probes: {a: &p [0.5, 0.5], b: *p}\n")
    assert spec["probes"] == {"a": [0.5, 0.5], "b": [0.5, 0.5]}


HUGE = "1" + "0" * 400


@pytest.mark.parametrize(
    "old,new,key",
    [
        ("nx: 8", f"nx: {HUGE}", "nx"),
        ("t_end: 0.01", f"t_end: 0.01\nprobes: {{p: [{HUGE}, 0.5]}}", "probes.p"),
        ("[[0, 1], [0, 1]]", f"[[0, {HUGE}], [0, 1]]", "domain.x"),
        ("[[0, 1], [0, 1]]", f"{{disk: {{center: [0, 0], radius: {HUGE}}}}}", "domain.disk.radius"),
        (
            "dim: 2\ndomain: [[0, 1], [0, 1]]",
            f"dim: 3\ndomain: {{cylinder: {{center: [0, 0, 0], radius: {HUGE}, length: 1}}}}",
            "domain.cylinder.radius",
        ),
        ("t_end: 0.01", f"t_end: {HUGE}", "t_end"),
        ("nx: 8", "nx: 8\nmax_steps: " + HUGE, "max_steps"),
        ("value: 0", f"value: {HUGE}", "boundary.default.value"),
        ("diffusivity: 1.0", f"conductivity: [[{HUGE}, 0], [0, 1]]", "conductivity"),
    ],
)
def test_a_huge_integer_is_refused_naming_its_key(tmp_path, old, new, key):
    _refused(*_cli(tmp_path, BASE_YAML.replace(old, new)), key)


@pytest.mark.parametrize(
    "text,key",
    [
        (BASE_YAML + "7: 1\n", "7"),
        (
            BASE_YAML.replace("[[0, 1], [0, 1]]", "{disk: {center: [0, 0], radius: 1}, 7: 1}"),
            "domain.7",
        ),
        (
            BASE_YAML.replace("default:", "null: {type: dirichlet, value: 0}, default:"),
            "boundary.None",
        ),
    ],
)
def test_a_key_that_is_not_a_string_is_refused(tmp_path, text, key):
    _refused(*_cli(tmp_path, text), key)


def test_a_date_stays_a_string_and_other_tags_are_refused(tmp_path):
    materials = BASE_YAML.replace(
        "diffusivity: 1.0", "materials: [{name: 2020-01-01, conductivity: 1}]"
    )
    assert loader.load(materials)["materials"][0]["name"] == "2020-01-01"
    assert _cli(tmp_path, materials)[0] == 0
    for tagged in (
        "!!binary aGVsbG8=",
        "!!set {a, b}",
        "!!timestamp 2020-01-01",
        "!!python/tuple [1]",
    ):
        code, err = _cli(tmp_path, materials.replace("2020-01-01", tagged))
        _refused(code, err, "spec")
        assert "line 3, column" in err
    # through the API, a value that is not plain data names its key
    spec = {**sine_mode(2, 8), "description": datetime.date(2020, 1, 1)}
    with pytest.raises(sph.SpecError, match="description: .* got a date"):
        sph.run(spec)
    with pytest.raises(sph.SpecError) as err:
        sph.run({**sine_mode(2, 8), "probes": {"p": {0.5, 0.6}}})
    assert err.value.key == "probes.p"


def _unions(depth: int):
    domain = {"box": [[0, 1], [0, 1]]}
    for _ in range(depth):
        domain = {"union": [domain, {"box": [[0, 1], [0, 1]]}]}
    return domain


def test_deep_nesting_is_refused(tmp_path):
    flow = "{box: [[0, 1], [0, 1]]}"
    for _ in range(400):
        flow = f"{{union: [{flow}, {{box: [[0, 1], [0, 1]]}}]}}"
    text = BASE_YAML.replace("[[0, 1], [0, 1]]", flow)
    code, err = _cli(tmp_path, text)
    _refused(code, err, "spec")
    assert "deeper than" in err
    spec = {**sine_mode(2, 8), "domain": _unions(1200)}
    with pytest.raises(sph.SpecError, match="deeper than") as refused:
        sph.run(spec)
    assert refused.value.key.startswith("domain.union[0]")
    nested = {**sine_mode(2, 8), "domain": _unions(6)}  # a few levels are fine
    assert sph.parse_spec(nested).problem.shape is not None


@pytest.mark.parametrize(
    "text,key",
    [
        (BASE_YAML + '"x-\\nbad": 1\n', "x-\\nbad"),
        (
            BASE_YAML.replace("default:", '"x-\\nbad": {type: dirichlet, value: 0}, default:'),
            "boundary.x-\\nbad",
        ),
        (BASE_YAML + 'probes: {"a\\nb": [2, 2]}\n', "probes.a\\nb"),
        (BASE_YAML + "foo: [1, 2\nbar: }\n", "spec"),  # a syntax error
        (BASE_YAML + "foo: !!python/object:os.system x\n", "spec"),
        (BASE_YAML + "kernel: " + "a" * 1_000_000 + "\n", "kernel"),
        (BASE_YAML + "a" * 1_000_000 + ": 1\n", "spec"),  # a long unknown key: YAML refuses it
        (BASE_YAML + '"' + "a" * 1000 + '": 1\n', "a" * 40),
        (BASE_YAML + "operator: [" + ", ".join(["gradient"] * 10_000) + "]\n", "operator"),
        (BASE_YAML.replace("value: 0", "value: '" + "x+" * 400 + "x'"), "boundary.default.value"),
    ],
)
def test_every_refusal_is_one_short_line(tmp_path, text, key):
    code, err = _cli(tmp_path, text)
    _refused(code, err, key)
    assert "aaaaaaaaaa" * 10 not in err


def test_yaml_errors_give_the_line_and_column(tmp_path):
    code, err = _cli(tmp_path, BASE_YAML + "foo: [1, 2\nbar: }\n")
    assert "line 9, column" in err and "not valid YAML" in err
    code, err = _cli(tmp_path, BASE_YAML + "\t- x\n")
    _refused(code, err, "spec")
    (tmp_path / "latin1.yaml").write_bytes(BASE_YAML.encode() + b"description: caf\xe9\n")
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        assert cli.main(["run", str(tmp_path / "latin1.yaml")]) == 2
    assert "not UTF-8" in err.getvalue()


def test_an_internal_error_is_one_line_with_status_3(tmp_path, monkeypatch):
    """A fault of the program (not of the spec) is neither a traceback nor status 1."""
    import sph.solver

    def broken(*args, **kwargs):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(sph.solver, "run", broken)
    code, err = _cli(tmp_path, BASE_YAML)
    assert code == 3 and len(err.splitlines()) == 1
    assert err.startswith("error: internal error") and "ZeroDivisionError" in err


DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "diffusivity": 1.0,
    "initial": 1,
    "boundary": {"wall": {"type": "dirichlet", "value": 0}},
    "t_end": 0.01,
}


def _no_work(monkeypatch):
    """Building the particles or a shape's clipped lattice fails the test: what is refused
    must be refused before any of it."""
    from sph import sizing
    from sph.discretise import system

    def built(*args, **kwargs):
        raise AssertionError("particles built before the refusal")

    monkeypatch.setattr(sizing, "clipped_lattice", built)
    monkeypatch.setattr(system, "make_particles", built)


def test_a_large_shaped_run_is_refused_before_its_lattice_is_built(monkeypatch):
    _no_work(monkeypatch)
    size = sph.estimate({**DISK, "nx": 1_000_000})  # 7.9e11 particles: never built
    assert size.n_particles == pytest.approx(math.pi * 500_000**2, rel=1e-3)
    with pytest.raises(sph.SpecError) as err:
        sph.run({**DISK, "nx": 1_000_000})
    assert err.value.key == "nx" and "GiB" in str(err.value)


SHAPES = [
    DISK,
    {
        **DISK,
        "domain": {"annulus": {"center": [0, 0], "inner": 0.3, "outer": 1}},
        "boundary": {"default": {"type": "neumann", "flux": 0}},
    },
    {
        **DISK,
        "domain": {"polygon": {"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}},
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    },
    {**DISK, "dim": 3, "domain": {"sphere": {"center": [0, 0, 0], "radius": 1}}},
    {
        **DISK,
        "dim": 3,
        "domain": {"cylinder": {"center": [0, 0, 0], "radius": 1, "length": 2}},
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    },
]


@pytest.mark.parametrize("ghosts", ["mirror", "wall"])
@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: next(iter(s["domain"])))
def test_a_shape_sized_from_its_measure_matches_its_lattice(shape, ghosts, monkeypatch):
    """Beyond SHAPE_COUNTED lattice points the estimate takes the particles from the
    shape's measure and the ghosts from its wall's: within a few per cent of the count."""
    from sph import sizing

    spec = {**shape, "nx": 80 if shape["dim"] == 2 else 32, "ghosts": ghosts}
    counted = sph.estimate(spec)
    monkeypatch.setattr(sizing, "SHAPE_COUNTED", 0)
    measured = sph.estimate(spec)
    assert measured.n_particles == pytest.approx(counted.n_particles, rel=0.03)
    assert measured.n_ghosts == pytest.approx(counted.n_ghosts, rel=0.25)
    assert measured.memory_bytes >= 0.9 * counted.memory_bytes


def _wavy(n: int) -> list:
    a = 2 * np.pi * np.arange(n) / n
    r = 1 + 0.1 * np.sin(7 * a)
    return np.column_stack([r * np.cos(a), r * np.sin(a)]).tolist()


def _calls(action) -> int:
    """The Python and C function calls ``action()`` makes (a loop over the edges, or a
    search per edge, makes a call per edge)."""
    count = [0]

    def profile(frame, event, arg):
        count[0] += event in ("call", "c_call")

    gc.disable()  # a collection would call the finalizers of earlier tests' garbage
    sys.setprofile(profile)
    try:
        action()
    finally:
        sys.setprofile(None)
        gc.enable()
    return count[0]


def test_a_polygon_of_many_vertices_costs_the_same_calls_as_a_small_one():
    """Building, sampling and the signed distance make as many function calls at 2 x 10^4
    vertices as at 10^3: none is per edge (each edge a part: its index was a search per
    edge; the nearest edge was a loop over the edges in Python)."""
    from sph.problem.geometry import Polygon

    points = np.random.default_rng(0).uniform(-1.2, 1.2, (1000, 2))
    counts = []
    for n in (1000, 1000, 20_000):  # the first imports what the polygon uses
        held, vertices = [], _wavy(n)
        build = _calls(lambda: held.append(Polygon(vertices)))
        polygon = held[0]
        sample = _calls(lambda: polygon.sample(polygon.scale / 200))
        sdf = _calls(lambda: polygon.sdf(points))
        band = _calls(lambda: polygon.sdf_within(points, 0.01))
        counts.append((build, sample, sdf, band))
    small, large = counts[1], counts[2]
    assert all(b <= a + 10 for a, b in zip(small, large)), counts


def test_a_polygon_measures_few_edges_per_point(monkeypatch):
    """Of 2 x 10^4 edges, the signed distance measures at most a few hundred per point (the
    edges about as near as the nearest: the wavy ring's troughs seen from its centre), and
    within a band of the wall fewer than one."""
    from sph.problem.geometry import Polygon

    polygon = Polygon(_wavy(20_000))
    points = np.random.default_rng(0).uniform(-1.2, 1.2, (2000, 2))
    measured = []
    on_edges = polygon._on_edges
    monkeypatch.setattr(
        polygon, "_on_edges", lambda x, e: measured.append(len(e)) or on_edges(x, e)
    )
    polygon.sdf(points)
    assert sum(measured) <= 500 * len(points)  # a loop: 2 x 10^4 per point
    measured.clear()
    polygon.sdf_within(points, 0.01)
    assert sum(measured) <= 2 * len(points)


def test_the_signed_distance_within_a_band_is_the_clipped_distance():
    from sph.problem.geometry import Composite, Polygon

    polygon = Polygon(_wavy(300), holes=[[[0.1, 0.1], [0.3, 0.1], [0.2, 0.3]]])
    disk = sph.parse_problem(DISK).shape
    points = np.vstack(
        [np.random.default_rng(2).uniform(-1.3, 1.3, (5000, 2)), polygon.a, disk.sample(0.1)[0]]
    )
    for shape in (polygon, Composite("difference", [polygon, disk])):
        for width in (1e-9, 0.01, 0.3, 10.0):
            band = shape.sdf_within(points, width)
            assert np.array_equal(band, np.clip(shape.sdf(points), -width, width)), width


def test_the_edge_tree_finds_the_loop_s_nearest_edge_bit_for_bit(monkeypatch):
    from sph.problem import geometry

    polygon = geometry.Polygon(_wavy(300), holes=[[[0.1, 0.1], [0.3, 0.1], [0.2, 0.3]]])
    vertices = np.vstack([polygon.a, (polygon.a + polygon.b) / 2])  # ties and points on edges
    points = np.vstack([np.random.default_rng(1).uniform(-1.3, 1.3, (5000, 2)), vertices])
    tree = polygon._nearest(points)
    monkeypatch.setattr(geometry, "DIRECT_EDGES", 10**9)
    loop = polygon._nearest(points)
    assert all(np.array_equal(a, b) for a, b in zip(tree, loop))


def test_a_polygon_beyond_the_limits_is_refused_before_the_work(monkeypatch):
    from sph.problem import geometry
    from sph.problem.geometry import MAX_PARTS, MAX_VERTICES

    many = {**SHAPES[2], "nx": 40, "domain": {"polygon": {"vertices": _wavy(MAX_VERTICES + 1)}}}
    with monkeypatch.context() as patch:  # refused before the polygon is built
        patch.setattr(geometry, "Polygon", None)
        patch.setattr(geometry, "_ring", None)
        with pytest.raises(sph.SpecError, match="more than the 100000") as err:
            sph.run(many)
    assert err.value.key == "domain.polygon.vertices"
    parts = {**many, "domain": {"polygon": {"vertices": _wavy(MAX_PARTS + 1)}}}
    with pytest.raises(sph.SpecError, match="wall parts") as err:
        sph.run(parts)
    assert err.value.key == "domain.polygon"
    n = MAX_PARTS + 1  # the same edges named in two groups: two parts
    named = {"vertices": _wavy(n), "names": ["a"] * (n // 2) + ["b"] * (n - n // 2)}
    problem = sph.parse_problem({**SHAPES[2], "domain": {"polygon": named}})
    assert problem.sides == ("a", "b")


@pytest.mark.slow  # the relaxation's first compile and 100 steps: ~10 s
def test_a_relaxed_run_on_a_polygon_of_4000_vertices_measures_few_edges(monkeypatch):
    """The reproducer of a relaxed run that searched every edge for every particle at every
    step: it finishes, measuring a few edges per particle and step."""
    from sph.discretise.particles import RELAX_STEPS
    from sph.problem import geometry

    measured = []
    on_edges = geometry.Polygon._on_edges

    def counted(self, x, edges):
        measured.append(len(edges))
        return on_edges(self, x, edges)

    monkeypatch.setattr(geometry.Polygon, "_on_edges", counted)
    named = {"vertices": _wavy(4000), "names": ["wall"] * 4000}
    spec = {**DISK, "domain": {"polygon": named}, "nx": 16, "particles": "relaxed"}
    result = sph.run({**spec, "t_end": 0.001})
    assert result.status == "ok"
    # measured: 3.4 edges per particle and step; a search of every edge: 4000
    assert sum(measured) <= 100 * result.meta["n_particles"] * RELAX_STEPS, sum(measured)


CYLINDER = {
    "dim": 3,
    "diffusivity": 1.0,
    "initial": 0,
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 0.01,
    "nx": 8,
}


@pytest.mark.parametrize(
    "domain,key",
    [
        ({"cylinder": {"center": [1.0e308, 0, 0], "radius": 0.5, "length": 1}}, "domain.cylinder"),
        ({"cylinder": {"center": [0, 0, 0], "radius": 0.5, "length": 1.0e300}}, "nx"),
        ({"cylinder": {"center": [0, 0, 0], "radius": 1e200, "length": 1e200}}, "domain.cylinder"),
        ({"sphere": {"center": [0, 0, 0], "radius": 5e-324}}, "domain.sphere"),
        ({"sphere": {"center": [0, 0, 0], "radius": 1e-120}}, "domain.sphere"),
        ({"box": [[0, 1], [0, 1], [-1e308, 1e308]]}, "domain.box"),
        (
            {"cylinder": {"center": [0, 0, 0], "radius": 1, "length": 1, "axis": ["z"]}},
            "domain.cylinder.axis",
        ),
        (
            {"cylinder": {"center": [0, 0, 0], "radius": 1, "length": 1, "axis": "xy"}},
            "domain.cylinder.axis",
        ),
        (
            {"cylinder": {"center": [0, 0, 0], "radius": 1, "length": 1, "axis": ""}},
            "domain.cylinder.axis",
        ),
    ],
)
def test_extreme_shape_sizes_are_refused_naming_the_key(domain, key):
    with pytest.raises(sph.SpecError) as err:
        sph.run({**CYLINDER, "domain": domain})
    assert err.value.key == key, err.value


@pytest.mark.parametrize(
    "domain,key",
    [
        (
            {
                "difference": [
                    {"box": [[0, 1], [0, 1.0e308]]},
                    {"disk": {"center": [0.5, 0.5], "radius": 0.1}},
                ]
            },
            "nx",
        ),
        ([[0, 1], [0, 1.0e308]], "nx"),
        ([[0, 5e-324], [0, 5e-324]], "nx"),
        ([[-1e308, 1e308], [0, 1]], "domain.x"),
        ({"disk": {"center": [1e300, 0], "radius": 1}}, "domain.disk"),
    ],
)
def test_extreme_domains_in_2d_are_refused_naming_the_key(domain, key):
    spec = {
        **sine_mode(2, 8),
        "domain": domain,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }
    with pytest.raises(sph.SpecError) as err:
        sph.run(spec)
    assert err.value.key == key, err.value


def test_a_tensor_with_a_diffusivity_is_refused():
    spec = {**sine_mode(2, 8), "conductivity": [[1, 0], [0, 2]], "operator": "corrected"}
    with pytest.raises(sph.SpecError, match="not both") as err:
        sph.run({**spec, "diffusivity": 50})  # was accepted, the diffusivity ignored
    assert err.value.key == "conductivity"
    tensor = {**spec, "diffusivity": {"principal": [1, 2], "angle": 0}, "density": 2}
    del tensor["conductivity"]
    with pytest.raises(sph.SpecError, match="not both"):
        sph.run(tensor)
    with pytest.raises(sph.SpecError, match="not both") as err:
        sph.run({**spec, "materials": [{"name": "a", "conductivity": 1}]})
    assert err.value.key == "materials"


def test_two_derivatives_reports_no_heat_flow_and_says_why(tmp_path):
    spec = {
        **sine_mode(2, 8),
        "operator": "two_derivatives",
        "boundary": {"default": {"type": "periodic"}},
    }
    result = sph.run(spec)
    assert result.status == "ok" and result.heat_flow == {}
    assert math.isnan(result.meta["heat_imbalance"])
    assert "two_derivatives" in result.meta["heat_flow_note"]
    again = sph.Result.load(result.save(tmp_path / "r.npz"))
    assert again.meta["heat_flow_note"] == result.meta["heat_flow_note"]
    assert "heat_flow_note" not in sph.run({**spec, "operator": "gradient"}).meta


def test_a_long_run_is_announced_and_bounded_by_max_wall(tmp_path, monkeypatch):
    _no_work(monkeypatch)
    text = BASE_YAML + "dt: 1.0e-12\nmax_steps: 1000000000000\n"  # 1e10 steps: hours
    code, err = _cli(tmp_path, text, "--max-wall", "5")
    _refused(code, err, "max_wall_s")
    path = tmp_path / "spec.yaml"
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["run", str(path), "--max-wall", "5"]) == 2  # not quiet: announced
    first = err.getvalue().splitlines()[0]
    assert first.startswith("sph: 1e+10 steps, about ") and " s expected" in first
    size = sph.estimate(yaml.safe_load(text))
    assert size.steps == 10**10 and size.seconds > 3600
    with pytest.raises(sph.SpecError) as refused:
        sph.run({**yaml.safe_load(text), "max_wall_s": 5})
    assert refused.value.key == "max_wall_s"


def test_a_run_past_max_wall_stops_with_status_failed(monkeypatch):
    """A run the estimate underrates is stopped between two steps (on a clock that
    advances 0.1 s each time it is read)."""
    import types

    from sph import sizing, solver

    monkeypatch.setattr(sizing, "PASS_OVERHEAD_S", 0.0)
    monkeypatch.setattr(sizing, "PAIR_UPDATES_PER_S", 1e30)
    monkeypatch.setattr(sizing, "BUILD_S_PER_PAIR", 0.0)
    reads = []
    clock = types.SimpleNamespace(perf_counter=lambda: 0.1 * len(reads.append(1) or reads))
    monkeypatch.setattr(solver, "time", clock)
    spec = {**sine_mode(1, 8, t_end=1.0), "dt": 1e-6, "max_steps": 10**7, "max_wall_s": 0.5}
    result = sph.run(spec)
    assert result.status == "failed" and result.meta["message"].startswith("max_wall_s: stopped")
    step = int(result.meta["message"].split(" at step ")[1].split(" of ")[0])
    assert step < 10 and "of 1000000 " in result.meta["message"]


def test_max_wall_s_is_a_documented_method_key():
    assert METHOD_DEFAULTS["max_wall_s"] is None
    docs = (Path(__file__).parents[2] / "docs" / "run-spec.md").read_text()
    assert "| `max_wall_s` | number > 0 or null | null |" in docs
    assert "heat_flow_note" in docs and "--max-wall" in docs


def test_the_estimate_knows_the_solver_s_direct_limits():
    from sph import sizing, solver

    assert sizing.STEADY_DIRECT_LIMIT == solver.DIRECT_LIMIT


MEMORY_FACTOR = 3  # the estimate is an upper bound of the measured peak, within this factor
MEASURE = """
import json, sys
import sph
spec = json.loads(sys.argv[1])
size = sph.estimate(spec)
result = sph.run(spec, progress=False)
# VmHWM, the peak of this process's own memory: ru_maxrss survives exec, so it would be
# the forking test process's size when that is larger
status = open("/proc/self/status").read().split("VmHWM:")[1].split()
peak = int(status[0]) * 1024  # kB
print(json.dumps([size.n_particles, size.memory_bytes, peak, result.status]))
"""


@pytest.mark.slow  # a process per size, up to 1e5 particles: ~40 s
@pytest.mark.parametrize(
    "dim,nx,keys",
    [
        (2, 32, {}),
        (2, 100, {}),
        (2, 316, {}),
        (2, 100, {"t_end": "steady"}),  # a sparse LU factorisation
        (3, 10, {"integrator": "crank_nicolson", "operator": "corrected"}),
        (3, 22, {"integrator": "crank_nicolson", "operator": "corrected"}),  # LU fill in 3D
        (3, 46, {}),
    ],
)
def test_the_memory_estimate_bounds_the_measured_peak(dim, nx, keys):
    spec = {**sine_mode(dim, nx, t_end=1e-5, integrator="heun"), **keys}
    out = subprocess.run(
        [sys.executable, "-c", MEASURE, json.dumps(spec)],
        capture_output=True,
        text=True,
        check=True,
        env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)},
    )
    n, estimate, peak, status = json.loads(out.stdout.splitlines()[-1])
    print(
        f"{dim}D nx={nx} {keys}: {n} particles, estimate {estimate / 1e6:.0f} MB, peak {peak / 1e6:.0f} MB"
    )
    assert status == "ok" and 1e3 <= n <= 1.1e5
    assert peak <= estimate <= MEMORY_FACTOR * peak
