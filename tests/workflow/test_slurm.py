"""Cluster execution through Snakemake's SLURM executor plugin and ``profiles/slurm``.

* ``test_profile_groups_small_runs``: a dry run of a 500-run sweep through the profile
  is at most a few dozen SLURM submissions (needs the plugin, not a cluster).
* ``test_study_through_slurm``: a real single-node SLURM (``.ci/slurm-up.sh``: munged,
  slurmctld, slurmd, and by default MariaDB + slurmdbd so that the plugin's default
  ``sacct`` status check works) runs ``tests/workflow/slurm_config.yaml`` through the profile;
  its tables must equal those of a local ``snakemake -c2`` run, the runs must have gone
  to the cluster as group jobs of one CPU each, and every daemon is stopped by its PID at
  the end, pass or fail.

The real-SLURM test installs system packages and starts daemons as root, so it runs
only where asked: ``SPH_TEST_SLURM=1`` (CI sets it; marker ``slurm``). There a reason not
to start SLURM (not root, no apt-get and no SLURM installed) is a failure.
``SPH_SLURM_ACCOUNTING=none`` uses no database (status by ``squeue``, about 30 s less to
install).
"""

from __future__ import annotations

import importlib.util
import math
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import yaml

pytestmark = pytest.mark.workflow  # every test here runs Snakemake

ROOT = Path(__file__).resolve().parents[2]
UP = ROOT / ".ci" / "slurm-up.sh"
DOWN = ROOT / ".ci" / "slurm-down.sh"
PROFILE = ROOT / "profiles" / "slurm"
CONFIG = Path(__file__).with_name("slurm_config.yaml")
STUDY = "slurm_smoke"
TARGETS = [f"results/tables/{STUDY}.csv", f"results/tables/{STUDY}_convergence.csv"]
GROUP = "sph_small"
GROUP_SIZE = 2  # 6 runs in chunks of 2 (slurm_config.yaml) -> 3 chunks -> 2 group jobs
# the only columns that may differ between the runs: a run's wall time, and in a
# convergence table each nx's (wall_s@nx=...)
WALL_CLOCK = re.compile(r"wall_s(@.*)?")
STATE = Path(os.environ.get("SPH_SLURM_DIR", "/tmp/sph-slurm-pytest"))
ACCOUNTING = os.environ.get("SPH_SLURM_ACCOUNTING", "slurmdbd")
SNAKEMAKE_TIMEOUT = 300  # `timeout -k 10 300`: a stuck status check never ends


def _cannot(reason: str):
    """Asked for (SPH_TEST_SLURM=1) and impossible here: a failure with the reason."""
    pytest.fail(f"SLURM cannot be started here: {reason}")


def _need_plugin():
    assert importlib.util.find_spec("snakemake_executor_plugin_slurm") is not None, (
        'snakemake-executor-plugin-slurm is not installed (pip install -e ".[slurm]")'
    )


def _env(**extra) -> dict:
    env = {
        k: v
        for k, v in os.environ.items()
        if not k.startswith(("SLURM_", "SBATCH_", "SRUN_")) and k != "SNAKEMAKE_PROFILE"
    }
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env.update(extra)
    return env


def _workdir(path: Path, config: dict | None = None) -> Path:
    """A fresh working directory whose config/config.yaml (read by the Snakefile) is the
    smoke-study config, or ``config``."""
    (path / "config").mkdir(parents=True)
    text = CONFIG.read_text() if config is None else yaml.safe_dump(config)
    (path / "config" / "config.yaml").write_text(text)
    return path


def _snakemake(workdir: Path, *args: str, env: dict, timeout: int = SNAKEMAKE_TIMEOUT):
    cmd = [
        sys.executable,
        "-m",
        "snakemake",
        *args,
        "--snakefile",
        str(ROOT / "Snakefile"),
        "--directory",
        str(workdir),
    ]
    if shutil.which("timeout"):
        cmd = ["timeout", "-k", "10", str(timeout)] + cmd
    started = time.monotonic()
    proc = subprocess.run(
        cmd,
        cwd=workdir,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        timeout=timeout + 30,
    )
    return proc, time.monotonic() - started


def _submissions(dry_run_log: str) -> tuple[int, int, int]:
    """(group jobs, ungrouped run jobs, run jobs) in a dry run: the first two are the
    SLURM submissions of the runs."""
    groups = len(re.findall(r"^\[[^\]]*\] Group job ", dry_run_log, flags=re.M))
    run_jobs = re.findall(r"^(\s*)rule (runs?_\w+):", dry_run_log, flags=re.M)
    single = sum(1 for indent, _name in run_jobs if not indent)
    return groups, single, len(run_jobs)


# ----------------------------------------------------------------------------- dry run
def test_profile_groups_small_runs(tmp_path):
    """500 small runs through the profile: 10 chunk jobs of 50 runs, 3 group jobs of up to
    4 chunks: 3 SLURM submissions, not 500."""
    _need_plugin()
    sweep = {
        "nx": list(range(10, 30, 2)),
        "jitter": [round(0.01 * i, 2) for i in range(10)],
        "seed": list(range(5)),
    }
    config = yaml.safe_load(CONFIG.read_text())
    config.pop("resources")
    config["studies"] = {
        "sweep500": {
            "problem": "slurm_bar",
            "fixed": {"dt": "auto"},
            "sweep": sweep,
            "plot": {"kind": "none"},
        }
    }
    n_runs = math.prod(len(v) for v in sweep.values())
    assert n_runs == 500
    work = _workdir(tmp_path / "work", config)
    grouped, _ = _snakemake(
        work,
        "results/tables/sweep500.csv",
        "--dry-run",
        "--workflow-profile",
        str(PROFILE),
        env=_env(),
    )
    assert grouped.returncode == 0, grouped.stdout[-3000:]
    groups, single, run_jobs = _submissions(grouped.stdout)
    profile = yaml.safe_load((PROFILE / "profile.yaml").read_text())
    chunk_runs = 50  # resources.chunk_runs's default (config/schema.yaml)
    assert run_jobs == math.ceil(n_runs / chunk_runs) == 10, run_jobs
    size = profile["group-components"][GROUP]
    assert groups + single == math.ceil(run_jobs / size) == 3, (groups, single)


# ------------------------------------------------------------------------- real SLURM
@pytest.fixture(scope="module")
def slurm_cluster():
    """A single-node SLURM started by .ci/slurm-up.sh; stopped by PID at the end."""
    _need_plugin()
    if not hasattr(os, "geteuid") or os.geteuid() != 0:
        _cannot("starting SLURM needs root (apt-get install slurm-wlm munge, daemons as root)")
    if shutil.which("bash") is None:
        _cannot("no bash to run .ci/slurm-up.sh")
    if (
        not shutil.which("apt-get")
        and not shutil.which("slurmctld")
        and not Path("/usr/sbin/slurmctld").exists()
    ):
        _cannot("SLURM is not installed and there is no apt-get to install it")
    env = _env(SPH_SLURM_ACCOUNTING=ACCOUNTING)
    started = time.monotonic()
    try:
        proc = subprocess.run(
            ["bash", str(UP), str(STATE)],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            timeout=600,
        )
        bring_up = time.monotonic() - started
        if proc.returncode == 3:
            why = (proc.stderr.strip().splitlines() or ["slurm-up.sh exited 3"])[-1]
            _cannot(f"SLURM cannot be started here: {why}")
        assert proc.returncode == 0, f"slurm-up.sh failed:\n{proc.stderr[-4000:]}"
        print(f"SLURM bring-up: {bring_up:.1f} s\n{proc.stderr}")
        yield {"bring_up_s": bring_up, "accounting": ACCOUNTING}
    finally:
        down = subprocess.run(
            ["bash", str(DOWN), str(STATE)],
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
        print(down.stderr)
        left = [p.name for p in (STATE / "pids").glob("*.pid")] if (STATE / "pids").exists() else []
        assert down.returncode == 0 and not left, f"daemons left running: {left}\n{down.stderr}"


def _slurm_jobs(job_ids: list[str]) -> dict[str, dict]:
    """scontrol's view of finished jobs (kept for MinJobAge = 300 s)."""
    out = {}
    for job_id in job_ids:
        text = subprocess.run(
            ["scontrol", "-o", "show", "job", job_id], capture_output=True, text=True, timeout=30
        ).stdout
        out[job_id] = dict(re.findall(r"(\w+)=(\S*)", text))
    return out


def _read_table(path: Path) -> pd.DataFrame:
    table = pd.read_csv(path)
    return (
        table.drop(columns=[c for c in table.columns if WALL_CLOCK.fullmatch(c)])
        .sort_values(list(table.columns[:2]))
        .reset_index(drop=True)
    )


@pytest.mark.slurm
def test_study_through_slurm(slurm_cluster, tmp_path):
    common = TARGETS
    local_dir, slurm_dir = _workdir(tmp_path / "local"), _workdir(tmp_path / "slurm")

    # The local reference run first (it also fills numba's cache for the cluster jobs).
    local, local_s = _snakemake(local_dir, *common, "-c2", "--workflow-profile", "none", env=_env())
    assert local.returncode == 0, local.stdout[-4000:]

    site = {"SPH_SLURM_PARTITION": "debug"}
    extra = [
        "--slurm-init-seconds-before-status-checks",
        "2",
        "--group-components",
        f"{GROUP}={GROUP_SIZE}",
    ]
    if slurm_cluster["accounting"] == "slurmdbd":
        site["SPH_SLURM_ACCOUNT"] = "root"  # validated by the plugin with sacctmgr
    else:
        extra += ["--slurm-status-command", "squeue", "--slurm-no-account"]
    cluster, cluster_s = _snakemake(
        slurm_dir, *common, "--workflow-profile", str(PROFILE), *extra, env=_env(**site)
    )
    log = cluster.stdout
    print(f"local run {local_s:.1f} s, through SLURM {cluster_s:.1f} s")
    assert cluster.returncode == 0, (
        f"snakemake through SLURM failed ({cluster_s:.0f} s):\n{log[-6000:]}"
    )

    # The same numbers.
    for target in TARGETS:
        pd.testing.assert_frame_equal(
            _read_table(slurm_dir / target), _read_table(local_dir / target), check_exact=True
        )

    # They came from the cluster: the runs as group jobs of one CPU, the table job alone.
    submitted = re.findall(
        r"has been submitted with SLURM jobid (\d+) \(log: (\S+?)\)\.?$", log, flags=re.M
    )
    n_runs = len(list((slurm_dir / "results" / "runs" / STUDY).glob("*.npz")))
    assert n_runs == 6
    group_jobs = [job for job, path in submitted if f"group_{GROUP}_" in path]
    chunks = math.ceil(n_runs / yaml.safe_load(CONFIG.read_text())["resources"]["chunk_runs"])
    assert len(group_jobs) == math.ceil(chunks / GROUP_SIZE), submitted
    assert not [path for _job, path in submitted if "rule_runs_" in path], submitted
    assert len(submitted) <= len(group_jobs) + 1, submitted  # + study_table; the rest is local
    jobs = _slurm_jobs([job for job, _ in submitted])
    for job_id, info in jobs.items():
        assert info.get("JobState") == "COMPLETED", (job_id, info)
        assert info.get("Partition") == "debug", (job_id, info)
    for job_id in group_jobs:
        assert jobs[job_id].get("NumCPUs") == "1", (job_id, jobs[job_id])
    if slurm_cluster["accounting"] == "slurmdbd":
        sacct = subprocess.run(
            ["sacct", "-X", "-n", "-P", "-o", "JobID,State", "-j", ",".join(jobs)],
            capture_output=True,
            text=True,
            timeout=30,
        )
        states = dict(line.split("|") for line in sacct.stdout.split())
        assert states == {job: "COMPLETED" for job in jobs}, sacct.stdout + sacct.stderr
