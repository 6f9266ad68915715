"""Shared test settings: the markers that select parts of the suite.

``pytest -m "not slow"`` is the quick loop (no workflow builds, no long runs);
``pytest -m workflow`` runs the Snakemake builds alone. The real-SLURM test runs only
where ``SPH_TEST_SLURM=1`` is set (it installs and starts system daemons; CI sets it).
"""

import os

import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "slow: takes more than a few seconds")
    config.addinivalue_line("markers", "workflow: builds the Snakemake workflow (slow)")
    config.addinivalue_line("markers", "slurm: starts a real SLURM cluster (SPH_TEST_SLURM=1)")


def pytest_collection_modifyitems(config, items):
    for item in items:
        if "workflow" in item.keywords:
            item.add_marker(pytest.mark.slow)
    if os.environ.get("SPH_TEST_SLURM") == "1":
        return
    skip = pytest.mark.skip(
        reason="starts a SLURM cluster as root (apt-get, daemons): "
        "run with SPH_TEST_SLURM=1 python -m pytest -m slurm"
    )
    for item in items:
        if "slurm" in item.keywords:
            item.add_marker(skip)
