"""Every example in examples/ runs and gives the numbers it promises (examples/README.md).

The scripts are imported by path and their ``main()`` called, so the numbers can be
checked; each is also run once as ``python examples/<script>.py``, as a user would. A
kernel or operator that an example registers is removed again afterwards. The workflow
example runs in a temporary working directory (as in tests/test_workflow.py), with a copy
of the default config that Snakemake merges it over, so the repository's results/ is
never touched. The bounds are about twice the measured errors (noted beside each)."""

import importlib.util
import itertools
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from workflow_helpers import snakemake

import reference
import sph
from analysis.measure.norms import error_norms
from analysis.workflow.config import ConfigError, make_plan
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.problem import catalogue

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def load_example(name: str):
    """Import examples/<name>.py as a fresh module (its registrations happen here)."""
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def registered(request):
    """Import an example that registers ``name`` in ``registry``; unregister it afterwards."""
    module_name, registry, name = request.param
    assert name not in registry, f"{name} is registered before the example ran"
    try:
        yield load_example(module_name)
    finally:
        if name in registry:
            registry.remove(name)


def run_script(*args, cwd=ROOT, timeout=300) -> subprocess.CompletedProcess:
    proc = subprocess.run(
        [sys.executable, *map(str, args)],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )
    assert proc.returncode == 0, f"{args} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


# -- run_from_python.py -------------------------------------------------------------------


@pytest.mark.slow
def test_run_from_python_matches_the_exact_solution(tmp_path, capsys):
    example = load_example("run_from_python")
    out = example.main(tmp_path / "mode.npz")
    assert out["status"] == "ok"
    assert out["n_particles"] == 400 and out["n_pairs"] == 8000
    assert out["l2_rel"] < 1.1e-2  # measured 5.45e-3 (corrected, nx = 20)
    printed = capsys.readouterr().out
    assert "particles 400" in printed and f"l2_rel = {out['l2_rel']:.3e}" in printed

    saved = sph.Result.load(out["path"])
    assert out["path"] == tmp_path / "mode.npz" and saved.status == "ok"
    exact = reference.solve(example.PROBLEM, saved.x, [0.05], "analytic").u[-1]
    assert error_norms(saved.u, exact, saved.volume)["l2_rel"] == pytest.approx(out["l2_rel"])

    coarse = example.main(tmp_path / "coarse.npz", nx=10)  # the corrected operator is 2nd order
    assert 3.0 < coarse["l2_rel"] / out["l2_rel"] < 5.5  # measured 4.14


@pytest.mark.slow
def test_run_from_python_as_a_script(tmp_path):
    proc = run_script(EXAMPLES / "run_from_python.py", tmp_path / "out.npz")
    assert "status ok" in proc.stdout and "l2_rel = " in proc.stdout
    assert sph.Result.load(tmp_path / "out.npz").ok


# -- add_kernel.py ------------------------------------------------------------------------


@pytest.mark.parametrize("registered", [("add_kernel", KERNELS, "lucy_quartic")], indirect=True)
def test_add_kernel_is_normalised_and_converges(registered):
    example = registered
    kernel = KERNELS["lucy_quartic"]
    assert kernel.support == 2.0 and kernel.description.startswith("Lucy's quartic")
    out = example.main()
    for dim in (1, 2, 3):
        # the derived sigma_d against the closed form, and int W = 1 by a lattice sum
        assert out["sigma"][dim] == pytest.approx(example.SIGMA_EXACT[dim], rel=1e-12)
        assert abs(out["integral"][dim] - 1) < 1e-6  # measured 3e-10 or less
    runs = out["runs"]
    assert all(run["status"] == "ok" for run in runs.values())
    coarse, fine = (runs["corrected", "lucy_quartic", nx]["l2_rel"] for nx in (20, 40))
    assert coarse < 3.6e-3  # measured 1.78e-3
    assert 3.5 < coarse / fine < 4.5  # measured 4.03: second order
    # like the built-in kernels: within 50 % of the cubic spline's error (measured +20 %)
    assert fine < 1.5 * runs["corrected", "cubic_spline", 40]["l2_rel"]


def test_add_kernel_as_a_script():
    proc = run_script(EXAMPLES / "add_kernel.py")
    assert "lucy_quartic" in proc.stdout and "int W = 1.000000" in proc.stdout
    assert "lucy_quartic" not in KERNELS  # registered in that process only


# -- add_operator.py ----------------------------------------------------------------------


@pytest.mark.parametrize(
    "registered", [("add_operator", OPERATORS, "brookshaw_eta001")], indirect=True
)
@pytest.mark.slow
def test_add_operator_beats_gradient_and_conserves_heat(registered):
    entry = OPERATORS["brookshaw_eta001"]
    assert entry.conservative and not entry.constant_conductivity
    out = registered.main(nx=20)
    new, builtin = out["brookshaw_eta001"], out["gradient"]
    for run in (new, builtin):
        assert run["status"] == "ok" and run["insulated_status"] == "ok"
        assert abs(run["heat_drift"]) < 1e-12  # measured 1e-14 or less
    assert builtin["l2_rel"] == pytest.approx(0.0247, rel=0.05)  # the built-in, as documented
    assert new["l2_rel"] < 0.75 * builtin["l2_rel"]  # measured 1.47e-2 against 2.47e-2


@pytest.mark.slow
def test_add_operator_as_a_script():
    proc = run_script(EXAMPLES / "add_operator.py")
    assert "brookshaw_eta001 nx = 20: mode l2_rel" in proc.stdout


# -- plugin/: a kernel and an operator of an installed distribution ----------------------

MODE = catalogue.problem("mode_2d")  # u = exp(-2 pi^2 t) sin(pi x) sin(pi y), t_end 0.05


@pytest.fixture(scope="module")
def plugin_env(tmp_path_factory):
    """examples/plugin installed by pip into a folder of its own (no network, nothing into
    the environment); the environment of a process that has that folder on PYTHONPATH."""
    target = tmp_path_factory.mktemp("plugin")
    command = [sys.executable, "-m", "pip", "install", "-q", "--target", str(target)]
    command += ["--no-deps", "--no-build-isolation", "--no-index", str(EXAMPLES / "plugin")]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    paths = [str(ROOT), str(target), os.environ.get("PYTHONPATH", "")]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}


def with_plugin(env, *args) -> subprocess.CompletedProcess:
    """``python *args`` with the plugin installed; it must succeed."""
    proc = subprocess.run(
        [sys.executable, *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        check=False,
    )
    assert proc.returncode == 0, f"{args} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def printed_error(stdout: str) -> float:
    """The l2_rel error against the analytic solution that ``python -m sph run`` prints."""
    (line,) = [line for line in stdout.splitlines() if line.startswith("l2_rel err")]
    return float(line.split()[2])


def exact_error(result) -> float:
    exact = reference.solve(MODE, result.x, [MODE["t_end"]], "analytic").u[-1]
    return error_norms(result.u, exact, result.volume)["l2_rel"]


def test_plugin_entries_are_listed_with_their_distribution(plugin_env):
    listed = with_plugin(plugin_env, "-m", "sph", "list")
    assert listed.stderr == ""
    lines = listed.stdout.splitlines()
    for name, description in (
        (
            "quintic_2h",
            "Quintic B-spline on the support 2h: W(r, h) = quintic_spline's W(r, 2h/3).",
        ),
        (
            "gradient_x2",
            "Twice the gradient form (a toy): runs as gradient at twice the diffusivity.",
        ),
    ):
        (at,) = [i for i, line in enumerate(lines) if line.split()[:1] == [name]]
        entry = [lines[at]]  # its lines as wrapped to the terminal, up to the next entry
        entry += itertools.takewhile(lambda line: line.startswith("   "), lines[at + 1 :])
        text = " ".join(" ".join(entry).split())
        assert description in text, entry
        assert "plugin sph-plugin-example 0.1.0]" in text, entry
    assert "quintic_2h" not in KERNELS and "gradient_x2" not in OPERATORS  # not in this process


@pytest.mark.slow
def test_plugin_kernel_runs_as_the_quintic_spline_at_two_thirds_of_h(plugin_env, tmp_path):
    out = tmp_path / "quintic_2h.npz"
    args = ["--set", "nx=20", "--set", "kernel=quintic_2h", "--set", "h_factor=1.8"]
    ran = with_plugin(
        plugin_env, "-m", "sph", "run", "mode_2d", *args, "--set", "operator=corrected", "-o", out
    )
    plugin = sph.Result.load(out)
    builtin = sph.run(
        {**MODE, "nx": 20, "kernel": "quintic_spline", "h_factor": 1.2, "operator": "corrected"},
        progress=False,
    )
    assert plugin.ok and plugin.meta["spec"]["kernel"] == "quintic_2h"
    assert (
        plugin.meta["steps"] == builtin.meta["steps"]
        and plugin.meta["n_pairs"] == builtin.meta["n_pairs"]
    )
    assert np.allclose(plugin.u, builtin.u, rtol=1e-12, atol=1e-14)  # measured 1.2e-15
    assert printed_error(ran.stdout) == pytest.approx(exact_error(builtin), rel=1e-3)
    assert exact_error(builtin) < 1.7e-2  # measured 8.63e-3


def test_plugin_operator_runs_as_gradient_at_twice_the_diffusivity(plugin_env, tmp_path):
    out = tmp_path / "gradient_x2.npz"
    args = ["--set", "nx=20", "--set", "operator=gradient_x2", "--set", "dt=1e-4"]
    ran = with_plugin(plugin_env, "-m", "sph", "run", "mode_2d", *args, "-o", out)
    plugin = sph.Result.load(out)
    doubled = sph.run({**MODE, "nx": 20, "diffusivity": 2.0, "dt": 1e-4}, progress=False)
    assert plugin.ok and plugin.meta["spec"]["operator"] == "gradient_x2"
    assert np.allclose(plugin.u, doubled.u, rtol=1e-12, atol=1e-14)  # measured: bitwise
    # the mode decays as exp(-4 pi^2 t), not exp(-2 pi^2 t): l2_rel = 1 - exp(-2 pi^2 t_end)
    # but for the gradient form's own error
    error = printed_error(ran.stdout)
    assert error == pytest.approx(exact_error(doubled), rel=1e-3)  # measured 0.6087
    assert error == pytest.approx(1 - np.exp(-2 * np.pi**2 * MODE["t_end"]), abs=0.03)  # 0.6273


PLUGIN_STUDY = {
    "problem_catalogue": "builtin",
    "studies": {
        "plugin_mode": {
            "problem": "mode_2d",
            "fixed": {"kernel": "quintic_2h", "h_factor": 1.8},
            "sweep": {"nx": [8], "operator": ["gradient_x2", "corrected"]},
            "plot": {"kind": "none"},
        }
    },
}


def test_a_workflow_config_may_name_the_plugin_entries(plugin_env):
    script = (
        "import json, sys; from analysis.workflow.config import make_plan; "
        "plan = make_plan(json.loads(sys.argv[1])); print(plan.run_ids('plugin_mode'))"
    )
    checked = with_plugin(plugin_env, "-c", script, json.dumps(PLUGIN_STUDY))
    assert checked.stdout.split() == ["['nx=8_operator=gradient_x2',", "'nx=8_operator=corrected']"]
    with pytest.raises(ConfigError) as err:  # this process has not the plugin
        make_plan(PLUGIN_STUDY)
    assert "unknown kernel 'quintic_2h'" in str(err.value)


@pytest.mark.workflow
def test_a_workflow_run_job_runs_with_the_plugin_entries(plugin_env, tmp_path):
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(PLUGIN_STUDY))
    run = tmp_path / "results" / "runs" / "plugin_mode" / "nx=8_operator=gradient_x2.npz"
    snakemake(tmp_path, str(run.relative_to(tmp_path)), "-c1", "-q", env=plugin_env)
    result = sph.Result.load(run)
    assert result.ok and len(result.u) == 64
    assert (result.meta["spec"]["kernel"], result.meta["spec"]["operator"]) == (
        "quintic_2h",
        "gradient_x2",
    )


# -- paper_2d.yaml ------------------------------------------------------------------------


def test_paper_2d_spec_runs_from_the_command_line(tmp_path):
    run_script("-m", "sph", "run", EXAMPLES / "paper_2d.yaml", "-o", tmp_path / "plate.npz", "-q")
    result = sph.Result.load(tmp_path / "plate.npz")
    spec = sph.parse_spec(yaml.safe_load((EXAMPLES / "paper_2d.yaml").read_text()))
    assert result.ok and result.meta["steps"] == 1000 and len(result.u) == 1600
    exact = reference.solve(spec.problem, result.x, [0.05], "analytic").u[-1]
    assert error_norms(result.u, exact, result.volume)["l2_rel"] < 0.15  # measured 7.4e-2


# -- my_study.yaml ------------------------------------------------------------------------


def test_my_study_states_a_measured_time():
    """Each time that my_study.yaml's header states is a wall time measured in
    docs/performance.md's section on it (no time asserted here: the figures are checked
    against their record)."""
    import re

    header = "".join(
        line[1:]
        for line in (EXAMPLES / "my_study.yaml").read_text().splitlines()
        if line[:1] == "#"
    )
    header = " ".join(header.split())
    stated = re.findall(r"\d+ min \d+ s|\d+(?= to \d+ s)|\d+ s\b", header)
    stated = [s if s.endswith(" s") else f"{s} s" for s in stated]
    assert stated, "my_study.yaml states no time"
    performance = (ROOT / "docs" / "performance.md").read_text()
    section = performance.split("a study of your own, `examples/my_study.yaml`", 1)[1]
    section = section.split("\n### ", 1)[0]
    table = [line for line in section.splitlines() if line.startswith("| ")]
    rows = [[cell.strip(" *") for cell in line.strip("|").split("|")] for line in table]
    wall = rows[0].index("wall time")
    measured = {row[wall] for row in rows[1:]}
    for time in stated:
        assert time in measured, f"my_study.yaml states {time!r}, not a measured wall time"


@pytest.mark.workflow
def test_my_study_builds_its_convergence_table(tmp_path):
    # what `snakemake -c2 --configfile examples/my_study.yaml` does in the project folder,
    # in a copy: the default config is read from <workdir>/config/config.yaml
    (tmp_path / "config").mkdir()
    shutil.copy(ROOT / "config" / "config.yaml", tmp_path / "config" / "config.yaml")
    snakemake(tmp_path, "-c2", "-q", "--configfile", str(EXAMPLES / "my_study.yaml"))

    assert not (tmp_path / "results" / "report.html").exists()  # the default results untouched
    results = tmp_path / "results" / "my_study"  # a --configfile's own outputs
    runs = sorted(p.stem for p in (results / "runs").rglob("*.npz"))
    assert runs == [
        f"nx={nx}_operator={op}" for nx in (10, 20, 40) for op in ("corrected", "gradient")
    ]  # only my study, nothing default
    # none of the default config's extras, which my_study.yaml does not set
    for table in ("bench", "error_map", "symbol", "scorecard", "standard_cases", "wall_accuracy"):
        assert not (results / "tables" / f"{table}.csv").exists(), table
    assert sorted(p.name for p in (results / "figures").glob("*.png")) == ["my_mode_2d.png"]
    assert (results / "figures" / "my_mode_2d.png").stat().st_size > 0
    assert "My study: the smooth 2D mode" in (results / "report.html").read_text()

    table = pd.read_csv(results / "tables" / "my_mode_2d.csv")
    assert (table["status"] == "ok").all() and len(table) == 6
    conv = pd.read_csv(results / "tables" / "my_mode_2d_convergence.csv").set_index("operator")
    assert conv.loc["corrected", "order_l2_rel"] > 1.8  # measured 2.03
    assert conv.loc["corrected", "l2_rel@nx=40"] < 2.7e-3  # measured 1.35e-3
    assert conv.loc["gradient", "order_l2_rel"] < 1.0  # measured 0.51: the lattice bias
    assert np.all(conv["n_fitted"] == 3)


def test_every_example_is_exercised_here():
    """A new file in examples/ needs its test in this module (its name appears above)."""
    source = Path(__file__).read_text()
    for path in EXAMPLES.iterdir():
        if path.suffix in (".py", ".yaml") or (path.is_dir() and not path.name.startswith(".")):
            assert f'"{path.name}"' in source or f'"{path.stem}"' in source, path.name
