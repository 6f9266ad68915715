"""Spectrum estimates of the assembled operator A (du/dt = A u + b).

* ``spectral_radius``: rho(A) = max |lambda|, which bounds the explicit step,
  dt <= limit / rho(A) with the integrator's real-axis limit. Estimated by ARPACK
  (implicitly restarted Arnoldi) and never above the Gershgorin bound max_i sum_j |A_ij|.
* ``rightmost_real_part``: max Re(lambda). An operator with Re(lambda) > 0 has growing
  eigenmodes (``operator_unstable``). When every Gershgorin disc lies in Re <= 0 (diagonal
  A_ii <= -sum_{j != i} |A_ij|, true of the symmetric operators with positive weights) the
  operator is stable without any eigenvalue solve.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

DENSE_LIMIT = 1500  # below this size, exact dense eigenvalues are cheap


def gershgorin(A: sp.csr_matrix) -> tuple[float, float]:
    """(max_i sum_j |A_ij|, max_i (A_ii + sum_{j != i} |A_ij|)): bounds on |lambda|, Re(lambda)."""
    absrow = np.asarray(abs(A).sum(axis=1)).ravel()
    diag = A.diagonal()
    return float(absrow.max()), float(np.max(diag + absrow - np.abs(diag)))


def _start_vector(n: int) -> np.ndarray:
    return np.random.default_rng(12345).standard_normal(n)


def spectral_radius(A: sp.csr_matrix) -> float:
    """max |lambda(A)|, estimated (exact below DENSE_LIMIT)."""
    bound, _ = gershgorin(A)
    if A.shape[0] <= DENSE_LIMIT:
        return float(np.abs(np.linalg.eigvals(A.toarray())).max())
    import scipy.sparse.linalg as spla  # ARPACK; imported only for large systems

    try:
        value = spla.eigs(A, k=1, which="LM", tol=1e-3, ncv=min(A.shape[0], 40),
                          v0=_start_vector(A.shape[0]), maxiter=3000, return_eigenvectors=False)
        return float(min(np.abs(value).max() * (1 + 1e-3), bound))
    except spla.ArpackNoConvergence:
        return bound


def rightmost_real_part(A: sp.csr_matrix) -> float:
    """max Re(lambda(A)); 0 or below means no growing eigenmode."""
    _, re_bound = gershgorin(A)
    if re_bound <= 1e-12 * abs(A.diagonal()).max():
        return re_bound
    if A.shape[0] <= DENSE_LIMIT:
        return float(np.linalg.eigvals(A.toarray()).real.max())
    import scipy.sparse.linalg as spla

    try:
        value = spla.eigs(A, k=1, which="LR", tol=1e-6, v0=_start_vector(A.shape[0]),
                          maxiter=5000, return_eigenvectors=False)
        return float(value.real.max())
    except spla.ArpackNoConvergence as err:
        found = err.eigenvalues
        return float(found.real.max()) if len(found) else re_bound
