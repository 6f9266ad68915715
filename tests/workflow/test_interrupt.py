"""No data lost: a sweep killed half-way and restarted finishes with every result valid and
solves again only what is missing (a real snakemake process is killed, SIGKILL, mid-sweep;
its runs share one chunk job, whose finished runs the restart takes from the run cache)."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from workflow_helpers import SNAKEFILE, SNAKEMAKE, snakemake

import sph

pytestmark = pytest.mark.workflow  # every test here runs Snakemake

SWEEP = {
    "problems": {
        "mode": {
            "dim": 2,
            "domain": [[0, 1], [0, 1]],
            "diffusivity": 1.0,
            "initial": "sin(pi*x)*sin(pi*y)",
            "t_end": 0.02,
            "boundary": {"default": {"type": "dirichlet", "value": 0}},
        }
    },
    "problem_catalogue": "",
    "studies": {
        "sweep": {
            "problem": "mode",
            "reference": "analytic",
            "fixed": {"integrator": "rk4", "dt": 2.0e-6},
            "sweep": {"nx": [12, 16, 20, 24, 28, 32], "operator": ["gradient", "corrected"]},
        }
    },
    "paper_figures": {},
}


def runs(work: Path) -> dict[str, float]:
    folder = work / "results" / "runs" / "sweep"
    return {p.name: p.stat().st_mtime for p in folder.glob("*.npz")} if folder.exists() else {}


def test_killed_sweep_restarts_and_completes(tmp_path):
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "config.yaml").write_text(yaml.safe_dump(SWEEP))
    target = "results/tables/sweep.csv"
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    proc = subprocess.Popen(
        [SNAKEMAKE, "-s", str(SNAKEFILE), "-d", str(tmp_path), "-c1", target],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        env=env,
        start_new_session=True,
    )
    deadline = time.time() + 240
    while len(runs(tmp_path)) < 3 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)  # snakemake and the job it is running
    proc.wait()
    before = runs(tmp_path)
    assert 3 <= len(before) < 12, "the kill must land mid-sweep"
    folder = tmp_path / "results" / "runs" / "sweep"
    kept = {}
    for name in before:  # atomic writes: whatever exists is a whole, loadable result
        kept[name] = sph.Result.load(folder / name)
        assert kept[name].status == "ok"
    assert not list(folder.glob(".*"))  # no temporaries left
    snakemake(tmp_path, "--unlock", target)  # the killed process could not release its lock
    snakemake(tmp_path, "-c2", "--rerun-incomplete", target)
    after = runs(tmp_path)
    assert len(after) == 12
    # a job that had finished is kept; a job in flight at the kill ran again, taking the
    # runs it had finished from the run cache (the same results): only the runs missing at
    # the kill were solved again
    logs = tmp_path / "results" / "logs" / "runs" / "sweep"
    for name, result in kept.items():
        log = (logs / name.replace(".npz", ".log")).read_text()
        assert after[name] == before[name] or "from the run cache" in log, name
        assert (sph.Result.load(folder / name).u == result.u).all()
    solved = [n for n in after if n not in before or after[n] != before[n]]
    solved = [
        n
        for n in solved
        if "from the run cache" not in (logs / n.replace(".npz", ".log")).read_text()
    ]
    assert sorted(solved) == sorted(set(after) - set(before))
    table = __import__("pandas").read_csv(tmp_path / target)
    assert len(table) == 12 and (table.status == "ok").all()
