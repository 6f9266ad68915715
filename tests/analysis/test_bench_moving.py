"""The moving-run benchmark's helper (analysis.bench.moving): its error against the Fourier
reference. PySPH's run against ours is the benchmark's own check (it needs the extra
``peers``). Nothing about speed is asserted."""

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
