"""What a build plans beside its studies, through the Snakefile (rules/common.smk, the
target all and the report's inputs): examples/my_study.yaml over the project's default
config plans its own study alone; the default config alone plans every extra
(docs/workflow-config.md, "A config of your own"; the rule itself:
tests/analysis/test_extras.py)."""

import re
import shutil
from pathlib import Path

import pytest
from workflow_helpers import snakemake

pytestmark = pytest.mark.workflow  # runs Snakemake

ROOT = Path(__file__).resolve().parents[2]
DEFAULT = ROOT / "config" / "config.yaml"


def dry_run_jobs(work: Path, *args) -> dict[str, int]:
    proc = snakemake(work, "-n", *args)
    return {k: int(v) for k, v in re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.M)}


def test_my_study_plans_only_its_own_jobs(tmp_path):
    """examples/my_study.yaml over the project's default config: its study and report,
    none of the default's maps, symbols, scorecard, standard cases, figures or bench."""
    (tmp_path / "config").mkdir()
    shutil.copy(DEFAULT, tmp_path / "config" / "config.yaml")
    jobs = dry_run_jobs(tmp_path, "--configfile", str(ROOT / "examples" / "my_study.yaml"))
    assert set(jobs) == {
        "compile_solver",
        "runs_my_mode_2d_1",
        "study_table_and_plot",
        "report",
        "all",
        "total",
    }, jobs
    # the default config alone keeps them
    jobs = dry_run_jobs(tmp_path)
    for rule in (
        "maps",
        "symbol",
        "scorecard",
        "bench_part",
        "wall_accuracy",
        "domain_figure",
        "standard_check",
        "standard_precision",
    ):
        assert jobs.get(rule), rule
