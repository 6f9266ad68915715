"""The moving-run benchmark's helpers (analysis.bench.moving, analysis.bench.pysph_moving):
its error against the Fourier reference, and PySPH's run against ours where PySPH is
installed. Nothing about speed is asserted."""

import numpy as np
import pytest

import sph
from analysis.bench import moving


def test_the_benchmark_run_converges_to_the_fourier_reference():
    """Ours against the reference at its own particles: the error is SPH's, not the
    reference's, and falls with nx (corrected, whose error is second order)."""
    errors = []
    for nx in (20, 40):
        run = {**moving.spec(quick=True), "nx": nx, "t_end": 0.05, "operator": "corrected"}
        run["dt"] = 1e-3
        result = sph.run(run)
        assert result.ok
        errors.append(moving.reference_error(result.x, result.u, run)["l2"])
    assert errors[1] < errors[0] / 2.5, errors


def test_pysph_runs_the_benchmark_as_we_do():
    """Same particles, kernel, conduction term, periodic copies and Heun steps: the same
    positions and values to round-off (PySPH installed with the extra ``peers``)."""
    pytest.importorskip("pysph")
    from analysis.bench.pysph_moving import run_moving

    peer = run_moving(nx=16, steps=10, dt=2e-3)
    ours = sph.run({**moving.spec(quick=True), "nx": 16, "t_end": 0.02, "dt": 2e-3})
    assert np.abs(peer["x"] - ours.x).max() < 1e-13
    assert np.abs(peer["u"] - ours.u).max() < 1e-12
