"""Condition numbers of many small moment matrices, for the checks that refuse a fit
(``sph.discretise.mls``, the corrected operator).

A check asks only whether cond_2(A) = ||A||_2 ||A^-1||_2 is below a limit (1e12), and
np.linalg.cond's SVD costs several times an inverse. Since

    cond_2(A) <= ||A||_F ||A^-1||_F <= m cond_2(A)   (A of m x m),

the Frobenius bound, from an inverse by Gauss-Jordan elimination with partial pivoting,
stands for cond_2 where it is below the screen, a hundredth of the caller's limit;
elsewhere (and where a pivot is zero or the bound not finite) np.linalg.cond gives cond_2
itself. A computed inverse is accurate to about m eps cond_2 relative, so a matrix near
or beyond the limit has a bound near or beyond it too, not below the screen: every
comparison with the limit came out as with np.linalg.cond (observed on the moment
matrices of the standard cases and on 3e5 random graded matrices of cond 1e8 to 1e18;
tests/test_stability.py checks random ones).
"""

from __future__ import annotations

import numpy as np
from numba import njit

SCREEN_MARGIN = 100.0  # a Frobenius bound below limit / this stands for cond_2 (module docstring)


@njit(cache=True)
def _frobenius_bounds(matrices):
    """||A||_F ||A^-1||_F of each (m, m) matrix, inf where a pivot is zero."""
    n, m = matrices.shape[0], matrices.shape[1]
    out = np.empty(n)
    a = np.empty((m, 2 * m))  # [A | I], reduced to [I | A^-1]
    for k in range(n):
        norm = 0.0
        for i in range(m):
            for j in range(m):
                a[i, j] = matrices[k, i, j]
                a[i, m + j] = 1.0 if i == j else 0.0
                norm += a[i, j] * a[i, j]
        out[k] = np.inf
        for c in range(m):
            p = c
            for i in range(c + 1, m):
                if abs(a[i, c]) > abs(a[p, c]):
                    p = i
            if a[p, c] == 0.0:
                break
            for j in range(2 * m):
                a[c, j], a[p, j] = a[p, j], a[c, j]
            pivot = a[c, c]
            for j in range(2 * m):
                a[c, j] /= pivot
            for i in range(m):
                if i != c:
                    f = a[i, c]
                    for j in range(2 * m):
                        a[i, j] -= f * a[c, j]
        else:
            inverse = 0.0
            for i in range(m):
                for j in range(m, 2 * m):
                    inverse += a[i, j] * a[i, j]
            out[k] = np.sqrt(norm * inverse)
    return out


def condition_numbers(matrices: np.ndarray, limit: float) -> np.ndarray:
    """cond_2 of each matrix of ``matrices`` (n, m, m) as np.linalg.cond gives it, or,
    where that is certainly below ``limit / SCREEN_MARGIN``, a bound between cond_2 and
    that screen: good for comparisons with ``limit``, not for the value itself."""
    out = _frobenius_bounds(np.ascontiguousarray(matrices, dtype=np.float64))
    exact = ~(out < limit / SCREEN_MARGIN)
    if np.any(exact):
        with np.errstate(all="ignore"):
            out[exact] = np.linalg.cond(matrices[exact])
    return out
