"""Run jobs (analysis.workflow.chunks) and the run cache (analysis.workflow.runcache): how
runs are packed, what a job does when one of its runs raises, and the code version in
both directions (an edit outside the solver keeps every key, an edit of the solver makes
every key new), at the function level and through Snakemake."""

import re
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from workflow_helpers import ROOT, snakemake

import sph
from analysis.workflow import chunks, runcache
from sph.sizing import Estimate

SPEC = {
    **sph.parse_spec(
        {
            "dim": 1,
            "domain": [[0, 1]],
            "diffusivity": 0.1,
            "initial": "sin(pi*x)",
            "t_end": 0.05,
            "nx": 16,
            "boundary": {"default": {"type": "dirichlet", "value": 0}},
        }
    ).mapping
}


def planned(study, run_id, work, threads=1):
    size = Estimate(
        n_particles=10,
        n_ghosts=2,
        n_pairs=10,
        dx=0.1,
        h=0.12,
        dt_limit=1.0,
        dt=1.0,
        steps=1,
        matrix_passes=1,
        memory_bytes=1e6,
    )
    run = chunks.planned(study, run_id, SPEC, "results", size, 8)
    return chunks.PlannedRun(**{**run.__dict__, "work": work, "threads": threads})


def test_runs_are_packed_by_study_count_and_work():
    runs = [planned("a", f"r{i}", 10.0) for i in range(7)]
    runs += [planned("a", "big", 1e12, threads=2), planned("b", "s0", 10.0)]
    runs += [planned("b", f"w{i}", 60.0) for i in range(3)]
    jobs = chunks.pack(runs, small_work=1e10, chunk_runs=3, chunk_work=100.0)
    layout = {job.name: job.run_ids for job in jobs}
    assert layout == {
        "runs_a_1": ["r0", "r1", "r2"],
        "runs_a_2": ["r3", "r4", "r5"],
        "run_a_1": ["big"],
        "runs_a_3": ["r6"],
        "runs_b_1": ["s0", "w0"],  # 70 pair products; a third would make 130 > 100
        "runs_b_2": ["w1"],
        "runs_b_3": ["w2"],
    }
    assert [job.group for job in jobs if job.name == "run_a_1"] == [None]
    assert {job.group for job in jobs if job.name.startswith("runs_")} == {chunks.SMALL_GROUP}
    assert jobs[0].threads == 1 and [j for j in jobs if j.name == "run_a_1"][0].threads == 2


def _runs(tmp_path, ids, specs=None):
    specs = specs or {}
    return [
        {
            "study": "s",
            "run_id": i,
            "spec": specs.get(i, SPEC),
            "output": str(tmp_path / f"runs/{i}.npz"),
            "log": str(tmp_path / f"logs/{i}.log"),
        }
        for i in ids
    ]


def test_a_run_that_raises_fails_its_job_and_the_others_are_kept(tmp_path, monkeypatch, capfd):
    real = chunks.run_one

    def run_one(spec, output, study, run_id):
        if run_id == "b":
            raise TypeError("a defect")
        return real(spec, output, study, run_id)

    monkeypatch.setattr(chunks, "run_one", run_one)
    cache = tmp_path / "cache"
    runs = _runs(tmp_path, ["a", "b", "c"], {"b": {**SPEC, "nx": 17}})  # c's spec is a's
    assert chunks.run_job(runs, cache) == 1
    assert "s/b" in capfd.readouterr().err
    assert (tmp_path / "runs/a.npz").exists() and (tmp_path / "runs/c.npz").exists()
    assert not (tmp_path / "runs/b.npz").exists()
    assert "TypeError: a defect" in (tmp_path / "logs/b.log").read_text()
    assert "from the run cache" in (tmp_path / "logs/c.log").read_text()
    assert len(list(cache.glob("*.npz"))) == 1  # a and c share a key
    # the rerun takes a and c from the cache and solves b alone
    monkeypatch.setattr(chunks, "run_one", real)
    assert chunks.run_job(runs, cache) == 0
    assert "from the run cache" in (tmp_path / "logs/a.log").read_text()
    assert "from the run cache" not in (tmp_path / "logs/b.log").read_text()
    assert len(list(cache.glob("*.npz"))) == 2
    a, c = sph.Result.load(tmp_path / "runs/a.npz"), sph.Result.load(tmp_path / "runs/c.npz")
    assert np.array_equal(a.u, c.u) and (a.meta["run_id"], c.meta["run_id"]) == ("a", "c")
    assert sph.Result.load(tmp_path / "runs/b.npz").meta["n_particles"] == 17


def test_failed_runs_are_not_cached(tmp_path):
    spec = sph.parse_spec({**SPEC, "operator": "corrected", "h_factor": 0.5}).mapping
    assert chunks.run_job(_runs(tmp_path, ["f"], {"f": spec}), tmp_path / "cache") == 0
    assert sph.Result.load(tmp_path / "runs/f.npz").status == "failed"  # too few neighbours
    assert not list((tmp_path / "cache").glob("*.npz"))


@pytest.fixture
def package_copy(tmp_path):
    copy = tmp_path / "sph"
    shutil.copytree(ROOT / "sph", copy, ignore=shutil.ignore_patterns("__pycache__"))
    return copy


def test_the_code_version_follows_the_solver_files_only(package_copy, tmp_path):
    before = runcache.code_version.__wrapped__(package_copy)
    assert before == runcache.code_version.__wrapped__(package_copy)
    (tmp_path / "notes.py").write_text("# outside the package\n")
    assert runcache.code_version.__wrapped__(package_copy) == before
    solver = package_copy / "solver.py"
    solver.write_text(solver.read_text() + "\n# an edit\n")
    assert runcache.code_version.__wrapped__(package_copy) != before
    solver.write_text(solver.read_text().removesuffix("\n# an edit\n"))
    assert runcache.code_version.__wrapped__(package_copy) == before
    (package_copy / "problem" / "problems.yaml").write_text("{}\n")
    assert runcache.code_version.__wrapped__(package_copy) != before


def test_a_job_takes_the_planned_version_while_the_files_are_untouched(package_copy):
    planned = (runcache.code_version.__wrapped__(package_copy), runcache.code_stamp(package_copy))
    assert runcache.code_stamp(package_copy) == planned[1]
    solver = package_copy / "solver.py"
    solver.write_text(solver.read_text() + "\n# an edit after planning\n")
    assert runcache.code_stamp(package_copy) != planned[1]
    # the package of this process is untouched: its planned version is taken as it is
    here = (runcache.code_version(), runcache.code_stamp())
    assert runcache.job_code(here) == here[0]
    assert runcache.job_code(("made up", here[1])) == "made up"
    assert runcache.job_code(("made up", "another stamp")) == runcache.code_version()


def test_the_code_version_holds_the_solver_dependencies():
    dists = runcache._imported_distributions(runcache._package_files())
    assert {"numpy", "numba", "scipy", "shapely", "pyamg"} <= {d.lower() for d in dists}
    assert "pandas" not in dists and "matplotlib" not in dists


# -- through Snakemake ------------------------------------------------------------------

CONFIG = yaml.safe_load(Path(__file__).with_name("workflow_config.yaml").read_text())


def _project(tmp_path: Path) -> Path:
    """A copy of the project (numba's caches kept, with their sources' times) and a work
    folder with the small workflow config."""
    project = tmp_path / "project"
    for part in ("sph", "reference", "analysis", "rules", "config", "profiles"):
        shutil.copytree(ROOT / part, project / part, copy_function=shutil.copy2)
    shutil.copy2(ROOT / "Snakefile", project / "Snakefile")
    config = {**CONFIG, "only": ["heat"], "claims": {}}
    (project / "work" / "config").mkdir(parents=True)
    (project / "work" / "config" / "config.yaml").write_text(yaml.safe_dump(config))
    return project


def _solved(work: Path) -> dict[str, bool]:
    """run id -> whether its last job solved it (False: taken from the run cache)."""
    logs = sorted((work / "results/logs/runs/heat").glob("*.log"))
    return {p.stem: "from the run cache" not in p.read_text() for p in logs}


@pytest.mark.workflow
def test_an_edit_outside_the_solver_reruns_no_run_and_an_edit_of_it_reruns_every_run(tmp_path):
    project = _project(tmp_path)
    work = project / "work"
    run = dict(snakefile=project / "Snakefile", env={"PYTHONPATH": str(project)})
    snakemake(work, "results/tables/heat.csv", "-c2", "-q", **run)
    assert _solved(work) == {r: True for r in _solved(work)} and len(_solved(work)) == 3

    style = project / "analysis" / "figures" / "style.py"
    style.write_text(style.read_text() + "\n# an edit outside the solver\n")
    proc = snakemake(work, "-n", "results/tables/heat.csv", **run)
    assert "Nothing to be done" in proc.stdout + proc.stderr
    snakemake(work, "results/tables/heat.csv", "-c2", "-q", "--forceall", **run)
    assert not any(_solved(work).values())  # every run from the cache

    solver = project / "sph" / "solver.py"
    solver.write_text(solver.read_text() + "\n# an edit of the solver\n")
    proc = snakemake(work, "-n", "results/tables/heat.csv", **run)
    assert re.search(r"runs_heat_1\s+1", proc.stdout), proc.stdout[-2000:]
    snakemake(work, "results/tables/heat.csv", "-c2", "-q", **run)
    assert all(_solved(work).values())  # every run solved again
