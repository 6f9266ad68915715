"""The command line: summary, exit codes, overrides, user errors without a traceback."""

import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import numpy as np
import pytest
import yaml
from helpers import sine_mode

import sph

ROOT = Path(__file__).resolve().parents[2]


def cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "sph", *args], capture_output=True, text=True, cwd=cwd
    )


def test_run_prints_summary_and_writes_result(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(sine_mode(2, 8)))
    out = tmp_path / "out.npz"
    proc = cli("run", str(spec), "-o", str(out), "--set", "nx=10", "--set", "operator=corrected")
    assert proc.returncode == 0, proc.stderr
    assert "status      ok" in proc.stdout and "particles   100" in proc.stdout
    assert "l2_rel err" in proc.stdout  # the sine mode has an analytic solution
    result = sph.Result.load(out)
    assert result.meta["spec"]["operator"] == "corrected" and len(result.u) == 100
    assert np.all(np.isfinite(result.u))


# records each step on stderr, then runs the command line
STEPS_SHOWN = (
    "import sys, sph.integrate.integrators as i; step = i.RK4.step; "
    "i.RK4.step = lambda self, u: print('STEP', file=sys.stderr) or step(self, u); "
    "from sph.cli import main; sys.exit(main(sys.argv[1:]))"
)


@pytest.mark.parametrize("operator", ["laplace", "gradient"])
def test_a_growing_mode_is_printed_once_before_the_first_step(tmp_path, operator):
    """laplace with the cubic spline in 3D has a growing mode: one line on stderr before
    any step and before the summary; gradient has none, and prints no warning."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(sine_mode(3, 8, operator=operator, dt=1e-3)))
    proc = subprocess.run(
        [sys.executable, "-c", STEPS_SHOWN, "run", str(spec)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    lines = proc.stdout.splitlines()
    said = [k for k, line in enumerate(lines) if "growing eigenmode:" in line]
    first_step = lines.index("STEP")
    summary = next(k for k, line in enumerate(lines) if line.startswith("status "))
    assert first_step < summary
    if operator == "gradient":
        assert proc.returncode == 0 and not [x for x in lines if "warning" in x.lower()]
        return
    assert proc.returncode == 1 and len(said) == 1 and said[0] < first_step
    assert lines[said[0]].startswith("WARNING: operator laplace has a growing eigenmode:")


@pytest.mark.slow
def test_non_ok_status_exits_1(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump({**sine_mode(2, 20), "dt": 2e-3, "integrator": "euler"}))
    proc = cli("run", str(spec), "-q")
    assert proc.returncode == 1 and proc.stdout == ""


@pytest.mark.slow
def test_user_errors_exit_2_without_traceback(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("dim: [2\n")
    for args in (
        ("run", str(bad)),
        ("run", str(tmp_path / "missing.yaml")),
        ("run", str(bad).replace("bad", "x"), "--set", "nx"),
    ):
        proc = cli(*args)
        assert proc.returncode == 2
        assert "Traceback" not in proc.stderr and proc.stderr.startswith("error:")
    good = tmp_path / "good.yaml"
    good.write_text(yaml.safe_dump(sine_mode(2, 8)))
    proc = cli("run", str(good), "--set", "initial=__import__('os').getcwd()")
    assert proc.returncode == 2 and "initial" in proc.stderr and "Traceback" not in proc.stderr


def test_list_names_the_registries():
    proc = cli("list")
    assert proc.returncode == 0
    for name in ("cubic_spline", "muller", "corrected", "crank_nicolson", "phantom", "neumann"):
        assert name in proc.stdout


def test_list_names_the_registries_of_the_layers_above():
    """The reference methods and the standard cases come through the project's entry-point
    group sph.registries, read from its installed metadata."""
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["entry-points"]
    installed = {
        (p.group, p.name, p.value) for p in metadata.distribution("sph-diffusion").entry_points
    }
    missing = [
        f"{group}: {name} = {value}"
        for group, points in declared.items()
        for name, value in points.items()
        if (group, name, value) not in installed
    ]
    assert not missing, (
        f"the installed metadata lacks {missing} of pyproject.toml: reinstall the project "
        "(pip install --no-deps -e .)"
    )
    proc = cli("list")
    assert proc.returncode == 0 and proc.stderr == ""
    for line in (
        "reference (plugins: entry-point group reference.methods):",
        "  analytic ",
        "  fem ",
        "standard case (plugins: entry-point group analysis.standard_cases):",
        "  nafems_t4 ",
    ):
        assert line in proc.stdout
