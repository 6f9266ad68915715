"""The Snakemake workflow end to end on a tiny study config (tests/workflow/workflow_config.yaml), in a
temporary working directory: every target built, tables with the expected columns and
falling errors, the report with its figures and claims table, Snakemake's own report, and
configs that must fail before any job runs."""

import re
import shutil
from pathlib import Path

import pandas as pd
import pytest
import yaml
from workflow_helpers import snakemake

pytestmark = pytest.mark.workflow  # every test here runs Snakemake

CONFIG = Path(__file__).with_name("workflow_config.yaml")


def workdir_with(tmp: Path, config: dict | None = None) -> Path:
    (tmp / "config").mkdir(parents=True, exist_ok=True)
    if config is None:
        shutil.copy(CONFIG, tmp / "config" / "config.yaml")
    else:
        (tmp / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    return tmp


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    work = workdir_with(tmp_path_factory.mktemp("workflow"))
    snakemake(work, "-c2", "-q")
    return work


@pytest.fixture(scope="module")
def config():
    return yaml.safe_load(CONFIG.read_text())


def test_every_target_is_built(built, config):
    for study in config["studies"]:
        for target in (
            f"results/tables/{study}.csv",
            f"results/tables/{study}_convergence.csv",
            f"results/tables/{study}_convergence.md",
            f"results/figures/{study}.png",
            f"results/figures/{study}.svg",
        ):
            assert (built / target).stat().st_size > 0, target
    for fig in config["paper_figures"]:
        assert (built / f"results/figures/{fig}.png").exists()
        assert (built / f"results/figures/{fig}.svg").exists()
    assert len(list((built / "results/runs/plate").glob("*.npz"))) == 4
    assert (built / "results/tables/claims.csv").exists()
    assert (built / "results/report.html").exists()
    for log in ("results/logs/report.log", "results/logs/tables/conv_1d.log"):
        assert (built / log).exists()
    proc = snakemake(built, "-n")  # nothing left to do
    assert "Nothing to be done" in proc.stdout + proc.stderr


def test_tables_have_the_columns_and_errors_fall(built):
    table = pd.read_csv(built / "results/tables/conv_1d.csv")
    for column in (
        "run_id",
        "status",
        "n_particles",
        "l1",
        "l2",
        "linf",
        "l2_rel",
        "l2_tmax",
        "l2_rel_vs_fd",
        "heat_drift",
        "wall_s",
        "dt_used",
        "nx",
        "operator",
        "kernel",
        "h_factor",
        "ghosts",
        "integrator",
        "jitter",
        "diffusivity",
    ):
        assert column in table, column
    corrected = table[table["operator"] == "corrected"].sort_values("nx")
    assert (corrected["status"] == "ok").all()
    assert corrected["l2_rel"].is_monotonic_decreasing
    assert corrected["l2_rel"].iloc[-1] < 0.25 * corrected["l2_rel"].iloc[0]
    conv = pd.read_csv(built / "results/tables/conv_1d_convergence.csv")
    row = conv[conv["operator"] == "corrected"].iloc[0]
    assert 1.7 < row["order_l2_rel"] < 2.3
    for column in ("l2_rel@nx=10", "l2_rel@nx=20", "l2_rel@nx=40", "order_linf", "note"):
        assert column in conv
    time = pd.read_csv(built / "results/tables/time.csv")
    assert "l2_rel_semi" in time
    heat = pd.read_csv(built / "results/tables/heat.csv").set_index("operator")
    assert abs(heat.loc["laplace", "heat_drift"]) < 1e-12
    assert abs(heat.loc["laplace_naive", "heat_drift"]) > 1e-3


def test_report_holds_figures_and_claims(built, config):
    html = (built / "results/report.html").read_text()
    n_figures = len(config["studies"]) + len(config["paper_figures"])
    assert html.count("data:image/png;base64,") >= n_figures
    assert "http://" not in html.replace("http://www.w3.org", "") and "<script src" not in html
    claims_table = re.search(r'<table id="claims">(.*?)</table>', html, re.S)
    assert claims_table and claims_table.group(1).count("<tr>") == 1 + 6
    for caption in ("Figure 1 (tiny)", "Figure 5 (tiny)"):
        assert caption in html
    assert "Assumptions" in html
    claims = pd.read_csv(built / "results/tables/claims.csv", dtype={"claim": str}).set_index(
        "claim"
    )
    verdicts = {"supported", "partly", "refuted", "not evaluated"}
    assert set(claims["as_printed_verdict"]) <= verdicts
    assert claims.loc["5", "as_printed_verdict"] == "supported"  # laplace conserves heat
    assert claims.loc["6", "as_printed_verdict"] == "refuted"  # eq. 24 as printed
    assert claims.loc["6", "done_right_verdict"] == "supported"  # heun is second order


def test_snakemake_report_and_lint(built):
    snakemake(built, "--report", "results/snakemake-report.html", timeout=300)
    assert (built / "results/snakemake-report.html").stat().st_size > 10_000
    proc = snakemake(built, "--lint", check=False)
    assert "Congratulations, your workflow is in a good condition" in proc.stdout + proc.stderr


def planned_runs(stdout: str) -> set[str]:
    """The run files a dry run's jobs would write."""
    return set(re.findall(r"results/(?:\w+/)?runs/(\S+?)\.npz", stdout))


def test_a_single_study_table_builds_only_its_runs(tmp_path):
    work = workdir_with(tmp_path)
    proc = snakemake(work, "-n", "results/tables/heat.csv")
    jobs = dict(re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.M))
    assert planned_runs(proc.stdout) == {
        "heat/operator=laplace_naive",
        "heat/operator=laplace",
        "heat/operator=gradient",
    }
    assert jobs.get("runs_heat_1") == "1" and jobs.get("study_table_and_plot") == "1"
    assert "report" not in jobs


def test_a_config_with_an_unknown_problem_or_key_fails_at_once(tmp_path, config):
    bad = {**config, "studies": {"mine": {"problem": "no_such_problem", "sweep": {"nx": [10]}}}}
    proc = snakemake(workdir_with(tmp_path / "a", bad), "-n", check=False)
    assert proc.returncode != 0 and "no_such_problem" in proc.stdout + proc.stderr
    bad = {**config, "studies": {"mine": {"problem": "tiny_1d", "sweep": {"kernal": ["gaussian"]}}}}
    proc = snakemake(workdir_with(tmp_path / "b", bad), "-n", check=False)
    assert proc.returncode != 0 and "kernal" in proc.stdout + proc.stderr
    bad = {**config, "studies": {"mine": {"problem": "tiny_1d", "swep": {"nx": [10]}}}}
    proc = snakemake(workdir_with(tmp_path / "c", bad), "-n", check=False)
    assert proc.returncode != 0 and "swep" in proc.stdout + proc.stderr
    assert not (tmp_path / "a" / "results").exists()


def test_malformed_or_mistyped_config_fails_at_once(tmp_path, config):
    work = workdir_with(tmp_path / "yaml")
    (work / "config" / "config.yaml").write_text("studies: {mine: [1, 2\n")
    proc = snakemake(work, "-n", check=False)
    assert proc.returncode != 0 and "not valid JSON or YAML" in proc.stdout + proc.stderr
    bad = {**config, "studies": {"mine": {"problem": "tiny_1d", "sweep": {"nx": "ten"}}}}
    proc = snakemake(workdir_with(tmp_path / "type", bad), "-n", check=False)
    assert proc.returncode != 0 and "ten" in proc.stdout + proc.stderr
    bad = {**config, "studies": {"mine": {"problem": "tiny_1d", "fixed": {"diffusivity": -1}}}}
    proc = snakemake(workdir_with(tmp_path / "value", bad), "-n", check=False)
    assert proc.returncode != 0 and "diffusivity" in proc.stdout + proc.stderr
    for name in ("yaml", "type", "value"):
        assert not (tmp_path / name / "results").exists()


def test_a_user_configfile_adds_a_study_that_builds_alone(tmp_path):
    work = workdir_with(tmp_path)
    extra = {
        "studies": {
            "mine": {
                "problem": "tiny_1d",
                "fixed": {"operator": "gradient"},
                "sweep": {"nx": [10, 20], "h_factor": [1.2, 1.5]},
            }
        }
    }
    (work / "mine.yaml").write_text(
        yaml.safe_dump(extra, sort_keys=False)
    )  # sweep order = id order
    # --configfile takes several files: the target goes before it
    proc = snakemake(
        work,
        "-n",
        "results/mine/tables/mine_convergence.md",
        "--configfile",
        str(work / "mine.yaml"),
    )
    jobs = dict(re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.M))
    assert len(planned_runs(proc.stdout)) == 4 and jobs.get("study_table_and_plot") == "1"
    # a user's config has its own outputs: the default results are left alone
    assert "results/mine/runs/mine/nx=10_h_factor=1.2.npz" in proc.stdout + proc.stderr
    (work / "only.yaml").write_text(yaml.safe_dump({**extra, "only": ["mine"]}))
    proc = snakemake(work, "-n", "--configfile", str(work / "only.yaml"))
    jobs = dict(re.findall(r"^(\w+)\s+(\d+)$", proc.stdout, re.M))
    # (yaml.safe_dump sorted the sweep's keys: h_factor first)
    assert planned_runs(proc.stdout) == {
        f"mine/h_factor={h}_nx={n}" for h in (1.2, 1.5) for n in (10, 20)
    }
    assert jobs.get("report") == "1"
