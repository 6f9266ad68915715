"""Glue between Snakemake jobs and the analysis modules: logging to the rule's log file,
thread settings, and the project root on sys.path (so a conda or cluster job that has the
dependencies but not the project installed still imports ``sph``, ``reference``, ``analysis``).
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def start(smk, threads_env: bool = True, start_worker: bool = False) -> logging.Logger:
    """Configure a Snakemake script job: log file, numba threads, import path.

    A one-thread job is first handed to the machine's warm worker (``analysis.workflow.warm``,
    unless ``resources.warm_worker`` is false), which runs the same script in a fork with
    the heavy imports done; this process then exits with the fork's code. In that fork,
    and wherever no worker takes the job, the script goes on here. A job that would
    compile what the worker's warm-up compiles passes ``start_worker``: it starts the
    worker if none runs (or waits for one starting), so the compiling is done once."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    from analysis.workflow import warm

    in_worker = os.environ.get(warm.IN_WORKER) == "1"
    if (
        not in_worker
        and int(smk.threads) == 1
        and smk.config.get("resources", {}).get("warm_worker", True)
    ):
        warm.run_script(smk.log[0] if len(smk.log) else None, start=start_worker)
    if threads_env:
        thread_env(int(smk.threads))
    if in_worker:
        fork_log(smk.log[0] if len(smk.log) else None, "script")
    else:
        log_to(smk.log[0] if len(smk.log) else None)
    return logging.getLogger(f"analysis.rule.{smk.rule}")


def fork_log(log_path: str | Path | None, what: str) -> None:
    """``log_to`` in a fork of the warm worker, whose file descriptors 1 and 2 (the output
    of compiled code) then write to the same log, and a line saying so."""
    log_to(log_path)
    os.dup2(sys.stderr.fileno(), 1)
    os.dup2(sys.stderr.fileno(), 2)
    logging.getLogger("analysis.workflow.warm").info(
        "%s in fork %d of the warm worker %d", what, os.getpid(), os.getppid()
    )


def thread_env(threads: int) -> None:
    """One numba (and BLAS) thread per declared rule thread: -c2 runs two jobs side by
    side. Set before numba is imported."""
    os.environ["NUMBA_NUM_THREADS"] = str(max(1, threads))
    os.environ.setdefault("OMP_NUM_THREADS", str(max(1, threads)))
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(max(1, threads)))


def log_to(log_path: str | Path | None) -> None:
    """Logging (and warnings, and the job's tracebacks on stderr) to the rule's log file."""
    handlers: list[logging.Handler] = [logging.StreamHandler(sys.stderr)]
    if log_path is not None:
        log_path = Path(log_path)
        log_path.parent.mkdir(parents=True, exist_ok=True)
        stream = open(log_path, "w", buffering=1)
        sys.stderr = stream  # warnings and tracebacks of the job go to its log too
        handlers = [logging.StreamHandler(stream)]
    logging.basicConfig(
        level=logging.INFO,
        handlers=handlers,
        force=True,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    logging.captureWarnings(True)
