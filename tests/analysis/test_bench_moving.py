"""The moving-run benchmark's helpers (analysis.bench.spectral, analysis.bench.moving,
analysis.bench.pysph_moving): the Fourier reference against closed forms, and PySPH's
run against ours where PySPH is installed. Nothing about speed is asserted."""

import math

import numpy as np
import pytest

import sph
from analysis.bench import moving, spectral

POINTS = np.random.default_rng(0).random((500, 2))


def _mode(x, y):
    return np.sin(2 * math.pi * x) * np.cos(2 * math.pi * y) + 1


def test_the_fourier_reference_carries_a_decaying_mode_at_a_uniform_velocity():
    """u = e^{-8 pi^2 kappa t} u0(x - U t) + 1 - 1: translated and decayed."""
    kappa, t, (ux, uy) = 0.01, 0.2, (0.7, -0.3)
    c = spectral.solve(_mode, lambda x, y: (ux + 0 * x, uy + 0 * y), kappa, t, m=32, steps=200)
    exact = math.exp(-8 * math.pi**2 * kappa * t) * (
        _mode(POINTS[:, 0] - ux * t, POINTS[:, 1] - uy * t) - 1
    )
    assert np.abs(spectral.evaluate(c, POINTS) - (exact + 1)).max() < 1e-11


def test_the_fourier_reference_of_the_taylor_green_cells_is_resolved():
    run = lambda m, steps: spectral.evaluate(
        spectral.solve(_mode, spectral.taylor_green(), 0.01, 0.1, m=m, steps=steps), POINTS
    )
    coarse, fine = run(48, 100), run(96, 200)
    assert np.abs(coarse - fine).max() < 1e-8
    assert np.abs(fine - _mode(*POINTS.T)).max() > 1e-2  # the flow has moved the field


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
