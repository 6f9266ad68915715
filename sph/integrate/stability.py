"""Spectrum estimates of the assembled operator A (du/dt = A u + b).

* rho(A) = max |lambda| bounds the explicit step, dt <= limit / rho(A) with the
  integrator's real-axis limit. Estimated by ARPACK (implicitly restarted Arnoldi), never
  above the Gershgorin bound max_i sum_j |A_ij|.
* max Re(lambda) > 0 means growing eigenmodes (``operator_unstable``). When every
  Gershgorin disc lies in Re <= 0 (A_ii <= -sum_{j != i} |A_ij|, true of the symmetric
  operators with positive weights) the operator is stable without an eigenvalue solve.

  The largest real part is sought on A + c I, c = LR_SHIFT x the Gershgorin bound: a
  conservative operator on periodic sides has the eigenvalue 0 (the constant), which
  ARPACK's relative tolerance cannot reach, so the search ran to its iteration limit
  (64 s at 4096 particles; 0.2 s shifted, the answer within 1e-9 of the bound).

* A symmetric A (to 1e-14 of its largest entry: the lattice operators with equal
  volumes) has real eigenvalues, and rho(A) is found by the Lanczos recurrence instead
  (Golub & Van Loan, Matrix Computations, 4th ed., Alg. 10.1.1: three vectors, no
  reorthogonalisation, which only duplicates converged Ritz values), stopped by ARPACK's
  own test, |beta_k s_k| <= tol |theta| for the extreme Ritz pair (theta, s) of the
  tridiagonal T_k (Paige's bound on the distance of theta to an eigenvalue). ARPACK's
  implicit restarts moved an n x 40 basis: 1.1 s of its 1.4 s at n = 1e5, where the 100
  products took 0.3 s.

Small systems (n <= DENSE_LIMIT) get exact dense eigenvalues, computed once.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

DENSE_LIMIT = 400
LR_SHIFT = 1e-3
RHO_TOL = 1e-3  # the estimate's relative tolerance, and the margin added to it
LANCZOS_MAXITER = 3000


def gershgorin(A: sp.csr_matrix) -> tuple[float, float]:
    """(max_i sum_j |A_ij|, max_i (A_ii + sum_{j != i} |A_ij|)): bounds on |lambda|, Re(lambda)."""
    absrow = np.asarray(abs(A).sum(axis=1)).ravel()
    diag = A.diagonal()
    return float(absrow.max()), float(np.max(diag + absrow - np.abs(diag)))


def _arpack(A, which: str, tol: float):
    """The extreme eigenvalue ``which`` ('LM' or 'LR') by ARPACK, or None if it fails."""
    import scipy.sparse.linalg as spla  # imported only for large systems

    v0 = np.random.default_rng(12345).standard_normal(A.shape[0])
    try:
        return spla.eigs(
            A,
            k=1,
            which=which,
            tol=tol,
            ncv=min(A.shape[0], 40),
            v0=v0,
            maxiter=3000,
            return_eigenvectors=False,
        )
    except spla.ArpackNoConvergence as err:
        return err.eigenvalues if len(err.eigenvalues) else None


def symmetric(A: sp.csr_matrix) -> bool:
    """Whether A equals its transpose to 1e-14 of its largest entry (an empty A is)."""
    return not A.nnz or abs(A - A.T).max() <= 1e-14 * abs(A).max()


def lanczos_radius(A: sp.csr_matrix, tol: float, maxiter: int = LANCZOS_MAXITER) -> float | None:
    """max |lambda| of a symmetric A by the Lanczos recurrence (module docstring), or None
    if it has not met the test within ``maxiter`` steps (or breaks down: an invariant
    subspace, whose Ritz values need not hold the extreme eigenvalue)."""
    from scipy.linalg import eigh_tridiagonal

    q = np.random.default_rng(12345).standard_normal(A.shape[0])
    q /= np.linalg.norm(q)
    previous, beta = np.zeros_like(q), 0.0
    alphas, betas = [], []
    for k in range(1, min(maxiter, A.shape[0]) + 1):
        w = A @ q - beta * previous
        alpha = float(q @ w)
        w -= alpha * q
        beta = float(np.linalg.norm(w))
        alphas.append(alpha)
        betas.append(beta)
        if k % 10 == 0 or k == maxiter:
            radius = 0.0
            for end in (0, k - 1):  # the smallest and the largest Ritz value, each O(k)
                theta, s = eigh_tridiagonal(alphas, betas[:-1], select="i", select_range=(end, end))
                if abs(theta[0]) >= radius:
                    radius, residual = abs(theta[0]), beta * abs(s[-1, 0])
            if residual <= tol * radius:
                return radius
        if beta == 0.0:
            return None
        previous, q = q, w / beta
    return None


def spectrum_bounds(A: sp.csr_matrix, nonpositive: bool = False) -> tuple[float, float]:
    """(rho(A), max Re(lambda(A))), exact for small A, estimated for large; ``nonpositive``:
    the operator is known to have real eigenvalues <= 0 (a proof, as for a self-adjoint
    operator, sph.discretise.operators), so with its constant mode max Re(lambda) = 0 without a search."""
    rho_bound, re_bound = gershgorin(A)
    if nonpositive:
        re_bound = 0.0
    if A.shape[0] <= DENSE_LIMIT:
        eig = np.linalg.eigvals(A.toarray())
        return float(np.abs(eig).max()), float(eig.real.max())
    if symmetric(A):
        found = lanczos_radius(A, RHO_TOL)
    else:
        found = _arpack(A, "LM", RHO_TOL)
    rho = rho_bound if found is None else float(min(np.abs(found).max() * (1 + RHO_TOL), rho_bound))
    if re_bound <= 1e-12 * rho_bound:
        return rho, re_bound
    shift = LR_SHIFT * rho_bound
    found = _arpack(A + shift * sp.identity(A.shape[0], format="csr"), "LR", 1e-6)
    return rho, re_bound if found is None else float(found.real.max()) - shift
