"""The spectrum estimates of sph.integrate.stability against exact eigenvalues: the Lanczos path
for symmetric matrices, ARPACK's for the others."""

import numpy as np
import pytest
import scipy.sparse as sp

from sph.integrate import stability


def dirichlet_laplacian(n: int) -> tuple[sp.csr_matrix, float]:
    """The 1D second difference on n points with zero ends, and its exact spectral radius
    4 (n + 1)^2 sin^2(n pi / (2 (n + 1)))."""
    h = 1.0 / (n + 1)
    A = sp.diags([np.ones(n - 1), -2 * np.ones(n), np.ones(n - 1)], [-1, 0, 1], format="csr") / h**2
    return A, 4 / h**2 * np.sin(n * np.pi / (2 * (n + 1))) ** 2


@pytest.mark.parametrize("n", [1000, 20000])
def test_lanczos_radius_is_within_its_tolerance_and_below_the_radius(n):
    A, rho = dirichlet_laplacian(n)
    found = stability.lanczos_radius(A, stability.RHO_TOL)
    assert found is not None
    assert (
        rho * (1 - stability.RHO_TOL) <= found <= rho * (1 + 1e-12)
    )  # a Ritz value lies in the spectrum


def test_a_symmetric_matrix_takes_lanczos_and_the_bound_covers_the_radius():
    A, rho = dirichlet_laplacian(5000)
    estimate, growth = stability.spectrum_bounds(A, nonpositive=True)
    assert rho <= estimate <= rho * (1 + 2 * stability.RHO_TOL)
    assert growth == 0.0


@pytest.mark.slow
def test_a_non_symmetric_matrix_takes_arpack():
    """An upwinded operator (not symmetric): its radius from ARPACK, against dense eigenvalues."""
    n = 600
    A = sp.diags(
        [1.5 * np.ones(n - 1), -2 * np.ones(n), 0.5 * np.ones(n - 1)], [-1, 0, 1], format="csr"
    )
    assert abs(A - A.T).max() > 0
    rho = np.abs(np.linalg.eigvals(A.toarray())).max()
    estimate, _growth = stability.spectrum_bounds(A)
    assert rho <= estimate <= rho * (1 + 2 * stability.RHO_TOL)


def test_lanczos_stops_at_a_breakdown():
    """beta = 0 (the start vector spans an invariant subspace, whose Ritz values need not
    hold the extreme eigenvalue): None, not a division by zero, and the estimate is the
    Gershgorin bound. Near breakdowns in floating point carry on to the right radius."""
    zero = sp.csr_matrix((600, 600))
    assert stability.lanczos_radius(zero, 1e-3) is None
    assert stability.spectrum_bounds(zero)[0] == 0.0
    two_values = sp.diags([np.r_[np.full(300, 3.0), np.full(300, -2.0)]], [0], format="csr")
    assert stability.lanczos_radius(two_values, 1e-3) == pytest.approx(3.0, rel=1e-12)


def test_the_screened_condition_numbers_decide_as_numpy_does():
    """sph.discretise.conditioning: a Frobenius bound stands for cond_2 where it is a hundredth of the
    limit below it; the refusals (cond >= 1e12) must be numpy's on graded matrices from
    well conditioned to singular, and a bound must never be below cond_2."""
    from sph.discretise.conditioning import SCREEN_MARGIN, condition_numbers

    rng = np.random.default_rng(3)
    limit, matrices = 1e12, []
    for m in (2, 3, 6, 10):
        for log_cond in np.linspace(0, 18, 37):
            q1, _ = np.linalg.qr(rng.standard_normal((m, m)))
            q2, _ = np.linalg.qr(rng.standard_normal((m, m)))
            s = np.logspace(0, -log_cond, m) * 10.0 ** rng.uniform(-4, 4)
            matrices.append(q1 @ np.diag(s) @ q2)
        singular = rng.standard_normal((m, m))
        singular[-1] = singular[0]
        matrices.append(singular)
    matrices = np.array(
        [
            np.pad(a, (0, 10 - len(a)), constant_values=0)
            + np.diag([0.0] * len(a) + [1.0] * (10 - len(a)))
            for a in matrices
        ]
    )
    exact = np.linalg.cond(matrices)
    screened = condition_numbers(matrices, limit)
    assert np.array_equal(screened < limit, exact < limit)
    bounded = screened < limit / SCREEN_MARGIN
    assert 0 < bounded.sum() < len(matrices) and np.all(
        screened[bounded] >= exact[bounded] * (1 - 1e-9)
    )
    assert np.array_equal(screened[~bounded], exact[~bounded], equal_nan=True)
