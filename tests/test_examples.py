"""Every example in examples/ runs and gives the numbers it promises (examples/README.md).

The scripts are imported by path and their ``main()`` called, so the numbers can be
checked; each is also run once as ``python examples/<script>.py``, as a user would. A
kernel or operator that an example registers is removed again afterwards. The workflow
example runs in a temporary working directory (as in tests/test_workflow.py), with a copy
of the default config that Snakemake merges it over, so the repository's results/ is
never touched. The bounds are about twice the measured errors (noted beside each)."""

import importlib.util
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
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS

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


def test_add_operator_as_a_script():
    proc = run_script(EXAMPLES / "add_operator.py")
    assert "brookshaw_eta001 nx = 20: mode l2_rel" in proc.stdout


# -- paper_2d.yaml ------------------------------------------------------------------------


def test_paper_2d_spec_runs_from_the_command_line(tmp_path):
    run_script("-m", "sph", "run", EXAMPLES / "paper_2d.yaml", "-o", tmp_path / "plate.npz", "-q")
    result = sph.Result.load(tmp_path / "plate.npz")
    spec = sph.parse_spec(yaml.safe_load((EXAMPLES / "paper_2d.yaml").read_text()))
    assert result.ok and result.meta["steps"] == 1000 and len(result.u) == 1600
    exact = reference.solve(spec.problem, result.x, [0.05], "analytic").u[-1]
    assert error_norms(result.u, exact, result.volume)["l2_rel"] < 0.15  # measured 7.4e-2


# -- my_study.yaml ------------------------------------------------------------------------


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
    assert not (results / "tables" / "bench.csv").exists()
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
        if path.suffix in (".py", ".yaml"):
            assert f'"{path.name}"' in source or f'"{path.stem}"' in source, path.name
