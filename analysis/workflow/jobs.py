"""A workflow job's process: its numba threads and its log file."""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

_opened: list = []  # the log file log_to opened last (closed when it opens the next)


def start(smk) -> logging.Logger:
    """Configure a Snakemake script job: one numba thread per declared rule thread, and
    logging to the rule's log file. Call before numba is imported."""
    thread_env(int(smk.threads))
    log_to(smk.log[0] if len(smk.log) else None)
    return logging.getLogger(f"analysis.rule.{smk.rule}")


def thread_env(threads: int) -> None:
    """One numba (and BLAS) thread per declared rule thread: -c2 runs two jobs side by
    side. Set before numba is imported."""
    os.environ["NUMBA_NUM_THREADS"] = str(max(1, threads))
    os.environ.setdefault("OMP_NUM_THREADS", str(max(1, threads)))
    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(max(1, threads)))


def log_to(log_path: str | Path | None) -> None:
    """Logging (and warnings, and the job's tracebacks on stderr) to ``log_path``, or to
    stderr; a job of several runs calls it once a run, each with the run's own log. The
    log file it opened before is closed."""
    while _opened:
        _opened.pop().close()
    stream = sys.stderr
    if log_path is not None:
        log_path = Path(log_path)
        log_path.parent.mkdir(parents=True, exist_ok=True)
        stream = open(log_path, "w", buffering=1)
        _opened.append(stream)
        sys.stderr = stream  # warnings and tracebacks of the job go to its log too
    logging.basicConfig(
        level=logging.INFO,
        handlers=[logging.StreamHandler(stream)],
        force=True,
        format="%(asctime)s %(levelname)s %(name)s: %(message)s",
    )
    logging.captureWarnings(True)
