"""Glue between Snakemake jobs and the analysis modules: logging to the rule's log file,
thread settings, and the project root on sys.path (so a conda or cluster job that has the
dependencies but not the project installed still imports ``sph``, ``reference``, ``analysis``).
"""

from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def start(smk, threads_env: bool = True) -> logging.Logger:
    """Configure a Snakemake script job: log file, numba threads, import path."""
    if threads_env:
        thread_env(int(smk.threads))
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    log_to(smk.log[0] if len(smk.log) else None)
    return logging.getLogger(f"analysis.rule.{smk.rule}")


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
    logging.basicConfig(level=logging.INFO, handlers=handlers, force=True,
                        format="%(asctime)s %(levelname)s %(name)s: %(message)s")
    logging.captureWarnings(True)
