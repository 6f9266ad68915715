"""The command line: summary, exit codes, overrides, user errors without a traceback."""

import os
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


def listed_sections(stdout: str) -> dict[str, dict[str, tuple[str, str]]]:
    """``list``'s output as heading -> entry name -> (description, facts), each of its
    wrapped lines joined (the problems have no facts)."""
    sections: dict[str, dict[str, list[list[str]]]] = {}
    entry: list[list[str]] = [[], []]
    heading = ""
    for line in stdout.splitlines():
        if not line.startswith(" "):  # a heading: "kernel (plugins: ...):"
            heading = line.split(" (")[0].rstrip(":")
            section = sections.setdefault(heading, {})
        elif line[2] != " ":  # an entry: its name in the column, its description after it
            name, _, text = line.strip().partition(" ")
            entry = section.setdefault(name, [[text.strip()], []])
        elif heading != "problems" and (line.strip().startswith("[") or entry[1]):  # facts
            entry[1].append(line.strip())
        else:  # the description's next line
            entry[0].append(line.strip())
    return {
        heading: {name: (" ".join(d), " ".join(f)) for name, (d, f) in entries.items()}
        for heading, entries in sections.items()
    }


def docstring_paragraph(obj) -> str:
    import inspect

    return " ".join(inspect.cleandoc(obj.__doc__ or "").split("\n\n")[0].split())


def test_list_wraps_whole_sentences_to_the_terminal(tmp_path):
    """Every description of ``list`` ends with its sentence's end (the first docstring line
    carried on to it) or is its docstring's whole first paragraph, the catalogue's
    problems whole, every line within the terminal's width, indented under the name."""
    from sph.cli import listed
    from sph.problem import catalogue

    env = {**os.environ, "COLUMNS": "80"}
    proc = subprocess.run(
        [sys.executable, "-m", "sph", "list"], capture_output=True, text=True, env=env
    )
    assert proc.returncode == 0, proc.stderr
    for line in proc.stdout.splitlines():
        assert len(line) <= 80 or " " not in line.strip(), line
    sections = listed_sections(proc.stdout)
    for key, registry in listed().items():
        for entry in registry.entries():
            shown, facts = sections[key][entry.name]
            whole = docstring_paragraph(getattr(entry, registry.implementation))
            assert whole.startswith(shown) or shown == entry.description, (entry.name, shown)
            ends = shown.rstrip(")\"'").endswith((".", "!", "?"))
            assert ends or shown == whole, f"{key} {entry.name}: cut mid-sentence: {shown!r}"
            assert facts.startswith("[") == bool(entry.constraints() or registry.origin(entry.name))
    assert sections["operator"]["brookshaw_tensor"][0].endswith("directional diffusion.")
    problems = sections["problems"]
    for name, problem in catalogue.load().items():
        assert problems[name][0] == " ".join(problem.get("description", "").split()), name


@pytest.mark.parametrize("name", ["out.csv", "out.vtu", "OUT.VTK"])
def test_run_writes_the_format_of_the_output_extension(tmp_path, name):
    """``-o`` writes CSV or VTK by the file's extension: the run's particles and their
    values, the same as ``Result.to_csv`` and ``Result.to_vtk`` of its ``.npz``."""
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(sine_mode(2, 10, output_times=[0.01])))
    out, npz = tmp_path / name, tmp_path / "out.npz"
    for path in (out, npz):
        proc = cli("run", str(spec), "-q", "-o", str(path))
        assert proc.returncode == 0, proc.stderr
    result = sph.Result.load(npz)
    if out.suffix == ".csv":
        table = np.genfromtxt(out, delimiter=",", names=True)
        assert table.dtype.names == ("x", "y", "volume", "ut001", "ut002")  # u@t=0.01, u@t=0.02
        assert len(table) == 100
        np.testing.assert_array_equal(table["x"], result.x[:, 0])
        np.testing.assert_array_equal(table["ut002"], result.u)
    else:
        import meshio

        mesh = meshio.read(out)
        np.testing.assert_array_equal(mesh.points[:, :2], result.x)
        np.testing.assert_allclose(mesh.point_data["u@t=0.02"], result.u, rtol=1e-12)


def test_an_unknown_output_extension_is_refused_before_the_run(tmp_path):
    spec = tmp_path / "spec.yaml"
    spec.write_text(yaml.safe_dump(sine_mode(2, 10)))
    for name in ("out.txt", "out"):
        proc = cli("run", str(spec), "-o", str(tmp_path / name))
        assert proc.returncode == 2 and proc.stdout == "", proc.stdout  # no run, no summary
        (line,) = proc.stderr.splitlines()
        assert line.startswith("error: -o: ") and "valid: .npz, .csv, .vtu, .vtk" in line, line
        assert not (tmp_path / name).exists()
    # before the spec is read, let alone run: a run of 10^10 particles is refused for its -o
    proc = cli("run", str(spec), "--set", "nx=100000", "-o", str(tmp_path / "out.txt"))
    assert proc.returncode == 2 and proc.stderr.startswith("error: -o: "), proc.stderr
