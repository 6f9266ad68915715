"""The layers run one way: contracts in pyproject.toml, checked by import-linter, and the
problem layer importable without numba (what the reference solvers build on)."""

import ast
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_import_contracts_are_kept():
    command = Path(sys.executable).with_name("lint-imports")  # installed with the test extra
    proc = subprocess.run(
        [str(command), "--config", str(ROOT / "pyproject.toml")],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "0 broken" in proc.stdout


def test_the_problem_layer_and_the_references_load_no_numba():
    code = (
        "import sys, sph.problem.spec, sph.problem.catalogue, reference; "
        "assert 'numba' not in sys.modules and 'sph.solver' not in sys.modules, "
        "sorted(m for m in sys.modules if m.startswith(('numba', 'sph.')))"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_no_module_of_sph_imports_the_judges():
    offenders = {
        p.name: _imports(p) & {"reference", "analysis"} for p in (ROOT / "sph").glob("*.py")
    }
    assert not any(offenders.values()), offenders


def _main_job_imports() -> dict[str, set[str]]:
    """Top-level module -> the files of the main job (``snakemake -c2``: the Snakefile, the
    rules and their scripts, and the packages they run) that import it."""
    import re

    found: dict[str, set[str]] = {}
    for package in ("sph", "reference", "analysis", "rules", "snakemake_logger_plugin_sph"):
        for path in (ROOT / package).rglob("*.py"):
            for name in _imports(path):
                found.setdefault(name, set()).add(str(path.relative_to(ROOT)))
    for path in [ROOT / "Snakefile", *(ROOT / "rules").glob("*.smk")]:  # Python, not parsed
        for match in re.finditer(r"^\s*(?:from|import)\s+(\w+)", path.read_text(), re.M):
            found.setdefault(match.group(1), set()).add(str(path.relative_to(ROOT)))
    return found


def test_the_main_job_imports_nothing_of_the_test_extra():
    """``pip install -e .`` is enough for ``snakemake -c2``: no code the main job runs
    imports a package that only the ``test`` extra installs (pytest, hypothesis, ruff,
    mypy, html5lib, import-linter, the SLURM plugin)."""
    import tomllib
    from importlib import metadata

    from packaging.requirements import Requirement

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    main = {Requirement(r).name.lower() for r in project["dependencies"]}
    extra = {
        Requirement(r).name.lower()
        for group in ("test", "slurm")
        for r in project["optional-dependencies"][group]
    }
    test_only = extra - main - {project["name"]}
    assert {"pytest", "hypothesis", "html5lib", "ruff", "mypy"} <= test_only
    modules = {  # the import names of the test-only distributions (installed here)
        module
        for module, dists in metadata.packages_distributions().items()
        if {d.lower() for d in dists} & test_only
    } | {"pytest", "hypothesis", "html5lib", "ruff", "mypy", "importlinter"}
    offenders = {m: sorted(files) for m, files in _main_job_imports().items() if m in modules}
    assert not offenders, f"the main job imports packages of the test extra: {offenders}"


def test_every_package_the_main_job_imports_is_installed_by_pip_install_e():
    """The other half: every module outside the standard library and the project that the
    main job imports comes from a distribution ``pip install -e .`` installs (the declared
    dependencies, with their extras, and what they require in turn), but PySPH and its
    compiler, which only the bench imports, lazily, with the extra ``peers``."""
    import tomllib
    from importlib import metadata

    from packaging.requirements import Requirement
    from packaging.utils import canonicalize_name

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    installed: dict[str, set[str]] = {}  # distribution -> the extras asked of it
    todo = [Requirement(r) for r in project["dependencies"]]
    while todo:
        requirement = todo.pop()
        name = canonicalize_name(requirement.name)
        if name in installed and requirement.extras <= installed[name]:
            continue
        installed[name] = installed.get(name, set()) | requirement.extras
        for line in metadata.requires(requirement.name) or []:
            needed = Requirement(line)
            extras = installed[name] | {""}
            if needed.marker is None or any(needed.marker.evaluate({"extra": e}) for e in extras):
                todo.append(needed)
    distributions = metadata.packages_distributions()
    own = {"sph", "reference", "analysis", "rules", "snakemake_logger_plugin_sph", "__future__"}
    own |= {path.stem for path in (ROOT / "rules" / "scripts").glob("*.py")}  # script_job
    peers = {"pysph", "compyle", "cyarray", "Cython"}
    missing = {}
    for module, files in _main_job_imports().items():
        if module in sys.stdlib_module_names or module in own:
            continue
        if module in peers:
            assert all(f.startswith("analysis/bench/") for f in files), (module, files)
            continue
        if not {canonicalize_name(d) for d in distributions.get(module, [])} & set(installed):
            missing[module] = sorted(files)
    assert not missing, f"the main job imports what pip install -e . does not install: {missing}"
