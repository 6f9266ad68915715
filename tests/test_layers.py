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
