"""Run jobs: the plan's runs packed into jobs of the workflow, and one job's runs.

A job costs a process: the interpreter, numpy, scipy and numba's start-up and the loading
of its compiled functions, about a second (docs/performance.md), more than most runs
take. So the small runs (one thread and at most ``resources.small_run_work`` pair
products, ``sph.Estimate``) are packed, in plan order, into chunk jobs of at most
``resources.chunk_runs`` runs and ``resources.chunk_work`` pair products; a large run is a
job of its own, with the threads its size can use. A job still writes one result and one
log per run, and takes a run's result from the run cache (``analysis.workflow.runcache``)
when the same spec was solved by the same code before.

A run whose solver refuses it or fails numerically is a result (status ``failed``,
``analysis.workflow.runner``). An error that escapes a run (a defect) is logged in its run's
log; the job goes on with its other runs, which are cached, and then fails naming the runs
that raised, so that a rerun redoes those alone.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Sequence

import sph
from analysis.workflow import runcache
from analysis.workflow.jobs import log_to
from analysis.workflow.runner import run_one

log = logging.getLogger(__name__)

# Cluster sizing (profiles/slurm): a run's work is its pair count times its matrix passes
# (integrator stages x steps, plus ~300 for the stability estimate); runtime and threads
# follow it.
PAIR_PASSES_PER_S = 1e8  # one core; 2-3e8 measured on the 2D plate, kept prudent
STABILITY_PASSES = 300
SMALL_GROUP = "sph_small"  # the group of chunk jobs on a cluster (profiles/slurm)
_UNSAFE = re.compile(r"[^A-Za-z0-9_]")


@dataclass(frozen=True)
class PlannedRun:
    """A run of the plan with what its job needs: where it goes and what it costs."""

    study: str
    run_id: str
    spec: dict  # as the study expanded it (sph.parse_spec fills the defaults)
    output: str
    log: str
    work: float  # pair products, stability estimate included
    memory_bytes: float
    threads: int  # the threads its size can use (1: a small run)


@dataclass(frozen=True)
class RunJob:
    """One job of the workflow: a chunk of small runs, or one large run."""

    name: str  # the rule's name
    runs: tuple[PlannedRun, ...]
    chunk: bool  # small runs packed together (else one large run)

    @property
    def threads(self) -> int:
        return max(r.threads for r in self.runs)

    @property
    def work(self) -> float:
        return sum(r.work for r in self.runs)

    @property
    def group(self) -> str | None:
        """Chunks share cluster jobs (profiles/slurm: group-components); a large run does not."""
        return SMALL_GROUP if self.chunk else None

    def mem_mb(self, floor_mb: int, attempt: int = 1) -> int:
        """The largest run's memory: the runs run one after another."""
        return int(max(floor_mb, max(r.memory_bytes for r in self.runs) / 1e6) * attempt)

    def runtime_min(self, floor_min: int, attempt: int = 1) -> int:
        minutes = 2 + 2 * self.work / (PAIR_PASSES_PER_S * 60 * self.threads)
        return int(math.ceil(max(floor_min, minutes) * attempt))

    def priority(self, ceiling: int) -> int:
        """The decimal order of the job's work, below ``ceiling``: the largest jobs start
        first, so that the last to finish is a short one."""
        return min(int(math.log10(max(self.work, 1.0))), ceiling - 1)

    @property
    def study(self) -> str:
        return self.runs[0].study

    @property
    def run_ids(self) -> list[str]:
        return [r.run_id for r in self.runs]

    @property
    def digest(self) -> str:
        """A hash of the job's specs (a Snakemake parameter: a changed spec reruns the job;
        the job makes the specs again from the config, ``job_runs``)."""
        return spec_digest({r.run_id: r.spec for r in self.runs})


def spec_digest(specs: Mapping[str, Mapping]) -> str:
    return hashlib.sha256(json.dumps(specs, sort_keys=True).encode()).hexdigest()[:24]


def job_runs(
    specs: Mapping[str, Mapping],
    study: str,
    run_ids: Sequence[str],
    digest: str,
    outputs: Sequence[str],
    logs: Sequence[str],
) -> list[dict]:
    """The runs of a job (``run_job``'s input) from its study's specs (``study_specs``),
    checked against the digest the job was planned with."""
    mine = {run_id: specs[run_id] for run_id in run_ids}
    if spec_digest(mine) != digest:
        raise RuntimeError(f"the specs of {study}'s runs {', '.join(run_ids)} differ from the plan")
    return [
        {"study": study, "run_id": run_id, "spec": mine[run_id], "output": output, "log": log}
        for run_id, output, log in zip(run_ids, outputs, logs, strict=True)
    ]


def is_small(run: PlannedRun, small_work: float) -> bool:
    return run.threads == 1 and run.work <= small_work


def pack(
    runs: Iterable[PlannedRun], small_work: float, chunk_runs: int, chunk_work: float
) -> list[RunJob]:
    """The run jobs of ``runs``, study by study (a study's table then needs no other
    study's runs): each large run alone, then the small ones in their order, a chunk closed
    when it holds ``chunk_runs`` runs or the next run would take its work past
    ``chunk_work`` (a run larger than that is a chunk of its own)."""
    by_study: dict[str, list[PlannedRun]] = {}
    for run in runs:
        by_study.setdefault(run.study, []).append(run)
    jobs: list[RunJob] = []
    counts: dict[str, int] = {}

    def add(chunk: bool, study: str, members: list[PlannedRun]) -> None:
        stem = f"{'runs' if chunk else 'run'}_{_safe(study)}"  # two studies may share a stem
        counts[stem] = counts.get(stem, 0) + 1
        jobs.append(RunJob(f"{stem}_{counts[stem]}", tuple(members), chunk))

    for study, members in by_study.items():
        chunk: list[PlannedRun] = []
        for run in members:
            if not is_small(run, small_work):
                add(False, study, [run])
                continue
            if chunk and (
                len(chunk) >= chunk_runs or sum(r.work for r in chunk) + run.work > chunk_work
            ):
                add(True, study, chunk)
                chunk = []
            chunk.append(run)
        if chunk:
            add(True, study, chunk)
    return jobs


def _safe(name: str) -> str:
    return _UNSAFE.sub("_", name)[:40]


def planned(
    study: str,
    run_id: str,
    spec: Mapping,
    root: str,
    size: sph.Estimate,
    max_threads: int,
    memory_bytes: float | None = None,
) -> PlannedRun:
    """A run of study ``study`` placed under ``root``, sized by its estimate (``memory_bytes``
    overrides the estimate's memory)."""
    return PlannedRun(
        study=study,
        run_id=run_id,
        spec=dict(spec),
        output=f"{root}/runs/{study}/{run_id}.npz",
        log=f"{root}/logs/runs/{study}/{run_id}.log",
        work=size.work + size.n_pairs * STABILITY_PASSES,
        memory_bytes=size.memory_bytes if memory_bytes is None else memory_bytes,
        threads=size.threads(max_threads),
    )


def run_job(
    runs: Sequence[Mapping], cache: str | Path | None, code: tuple[str, str] | None = None
) -> int:
    """Run a job's runs (``job_runs``) one after another, each logged to its own log and
    taken from (or put in) the run cache, keyed by the code version (``code``: the
    planned version and stamp, ``runcache.job_code``); 0, or 1 naming the runs that
    raised."""
    here = runcache.job_code(code)
    raised = []
    stderr = sys.stderr
    for run in runs:
        log_to(run["log"])
        study, run_id, output = run["study"], run["run_id"], Path(run["output"])
        key = runcache.run_key(run["spec"], here)
        try:
            if cache is None:
                run_one(run["spec"], output, study, run_id)
            elif runcache.fetch(Path(cache), key, output, study, run_id):
                log.info("%s/%s: from the run cache (%s)", study, run_id, key)
            else:
                staged = runcache.staging(Path(cache), key)
                result = run_one(run["spec"], staged, study, run_id)
                runcache.keep(Path(cache), key, result, staged, output)
        except Exception:  # a defect: this run's log has it, the job's other runs go on
            log.exception("run %s/%s raised", study, run_id)
            raised.append(f"{study}/{run_id}")
    sys.stderr = stderr
    log_to(None)  # closes the last run's log
    if raised:
        log.error("runs that raised (see their logs): %s", ", ".join(raised))
        return 1
    return 0
