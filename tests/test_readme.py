"""The README's set-up: its first command installs what the main job needs and runs it, its
second installs the test extra and runs the tests, and its Dependencies table names, for
every package that ``pyproject.toml`` declares, the command that installs it."""

import re
import tomllib
from pathlib import Path

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
PROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def test_the_first_commands_install_the_main_job_alone_then_the_tests():
    block = re.search(r"```bash\n(.*?)```", README, re.S)
    assert block, "the README has no bash block"
    commands = [line for line in block.group(1).splitlines() if not line.startswith("#")]
    main, tests = commands[:2]
    # the main job: the package without extras, then the whole default workflow
    installs = re.findall(r"pip install (.*?) &&", main)
    assert installs == ["-e ."], main
    assert main.endswith("&& snakemake -c2"), main
    # the tests: the test extra, then pytest
    assert re.findall(r"pip install (.*?) &&", tests) == ['-e ".[test]"'], tests
    assert tests.endswith("&& python -m pytest -q"), tests


def _table() -> dict[str, set[str]]:
    """The Dependencies table: package -> the commands of its "installed by" column."""
    section = README.split("## Dependencies", 1)[1].split("\n## ", 1)[0]
    rows = [line for line in section.splitlines() if line.startswith("| ")][1:]  # not the header
    table: dict[str, set[str]] = {}
    for row in rows:
        packages, installed_by, why = (cell.strip() for cell in row.strip("|").split("|")[:3])
        assert why, row
        for package in packages.split(","):
            table[canonicalize_name(package.strip())] = {
                cell.strip(" `") for cell in installed_by.split(",")
            }
    return table


def test_the_dependencies_table_says_what_installs_each_package():
    def names(requirements):
        return {canonicalize_name(Requirement(r).name) for r in requirements}

    extras = PROJECT["optional-dependencies"]
    own = canonicalize_name(PROJECT["name"])
    expected: dict[str, set[str]] = {}
    for name in names(PROJECT["dependencies"]):
        expected.setdefault(name, set()).add("pip install -e .")
    for extra, requirements in extras.items():
        for name in names(requirements) - names(PROJECT["dependencies"]) - {own}:
            expected.setdefault(name, set()).add(f".[{extra}]")
        for requirement in map(Requirement, requirements):  # "sph-diffusion[slurm]"
            if canonicalize_name(requirement.name) == own:
                for other in requirement.extras:
                    for name in names(extras[other]) - names(PROJECT["dependencies"]):
                        expected.setdefault(name, set()).add(f".[{extra}]")
    assert _table() == expected
