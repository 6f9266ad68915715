"""The start of every script job in rules/scripts/ (Snakemake puts this folder on sys.path):
the project's root on sys.path, so that a conda or cluster job that has the dependencies
but not the project installed still imports ``sph``, ``reference`` and ``analysis``; then
the job's threads and log (``analysis.workflow.jobs.start``)."""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from analysis.workflow.jobs import start  # noqa: E402

__all__ = ["ROOT", "start"]
