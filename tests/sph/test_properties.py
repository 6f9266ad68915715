"""Property tests (hypothesis, small N): conservation, the discrete maximum principle and
exact save/load, over random kernels, resolutions, jitter and seeds."""

import numpy as np
import pytest
from helpers import INSULATED
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sph
from sph.discretise.kernels import KERNELS
from sph.result import Result

# kernels whose support (2h or more) holds enough neighbours at the default h = 1.2 dx
WIDE_KERNELS = [name for name in KERNELS if KERNELS[name].support >= 2]
FAST = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def box(dim, nx, kernel, jitter, seed, boundary, operator="gradient"):
    return dict(
        dim=dim,
        domain=[[0, 1]] * dim,
        diffusivity=0.7,
        boundary=boundary,
        initial="where(x < 0.4, 2, -1) + 0.3*sin(7*x)",
        t_end=0.005,
        nx=nx,
        kernel=kernel,
        jitter=jitter,
        seed=seed,
        operator=operator,
        integrator="euler",
        output_times=[0.0],
    )


@FAST
@given(
    dim=st.integers(1, 2),
    nx=st.integers(8, 14),
    kernel=st.sampled_from(WIDE_KERNELS),
    jitter=st.floats(0, 0.3),
    seed=st.integers(0, 1000),
)
@pytest.mark.slow
def test_insulated_box_keeps_its_heat(dim, nx, kernel, jitter, seed):
    result = sph.run(box(dim, nx, kernel, jitter, seed, INSULATED))
    assert result.status == "ok"
    before, after = result.volume @ result.snapshots[0], result.volume @ result.u
    assert abs(after - before) <= 1e-10 * np.abs(result.volume @ np.abs(result.snapshots[0]))


@FAST
@given(
    dim=st.integers(1, 2),
    nx=st.integers(8, 14),
    kernel=st.sampled_from(WIDE_KERNELS),
    jitter=st.floats(0, 0.3),
    seed=st.integers(0, 1000),
    wall=st.floats(-1, 2),
)
def test_discrete_maximum_principle(dim, nx, kernel, jitter, seed, wall):
    """Positive weights (gradient), phantom walls and forward Euler with dt <= 1 / max|A_ii|
    (dt_safety 0.45 gives dt = 0.9 / rho(A), and rho(A) >= max|A_ii| for this symmetric A):
    each step is a convex combination, so u stays within [min(u0, v), max(u0, v)]."""
    dirichlet = {"default": {"type": "dirichlet", "value": wall}}
    spec = {**box(dim, nx, kernel, jitter, seed, dirichlet), "ghosts": "phantom", "dt_safety": 0.45}
    result = sph.run(spec)
    assert result.status == "ok"
    lo, hi = min(result.snapshots[0].min(), wall), max(result.snapshots[0].max(), wall)
    tol = 1e-12 * (hi - lo)
    assert result.u.min() >= lo - tol and result.u.max() <= hi + tol
    assert np.ptp(result.u) < np.ptp(result.snapshots[0])  # and something happened


@FAST
@given(nx=st.integers(4, 10), seed=st.integers(0, 1000), jitter=st.floats(0, 0.4))
def test_save_load_round_trips_exactly(tmp_path_factory, nx, seed, jitter):
    result = sph.run(box(2, nx, "cubic_spline", jitter, seed, INSULATED))
    path = result.save(tmp_path_factory.mktemp("rt") / "r.npz")
    back = Result.load(path)
    assert np.array_equal(back.u, result.u) and np.array_equal(back.x, result.x)
    assert back.meta == result.meta and back.status == result.status
