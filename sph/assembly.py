"""Fold the ghosts into a fixed affine system du/dt = A u + b over the real particles.

An operator gives du_i/dt = diag_i u_i + sum_j w_ij u_j over real and ghost j. With each
ghost's rule u_g = s_g u_{src(g)} + c_g (``sph.boundaries``), a ghost term w_ig u_g adds
w_ig s_g to A[i, src(g)] and w_ig c_g to b_i. A is a CSR matrix (N x N), built once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class LinearSystem:
    """du/dt = A u + b; ``A`` CSR (float64, sorted indices), ``b`` (N,)."""

    A: sp.csr_matrix
    b: np.ndarray

    @property
    def n(self) -> int:
        return self.A.shape[0]


def fold_ghosts(row, col, w, diag, n_real, ghost_source, ghost_scale, ghost_offset) -> LinearSystem:
    """Assemble A and b from pair weights (col >= n_real names ghost col - n_real)."""
    ghost = col >= n_real
    g = col[ghost] - n_real
    cols = col.copy()
    cols[ghost] = ghost_source[g]
    data = w.copy()
    data[ghost] *= ghost_scale[g]
    b = np.bincount(row[ghost], weights=w[ghost] * ghost_offset[g], minlength=n_real)
    keep = data != 0
    rows = np.concatenate([row[keep], np.arange(n_real)])
    cols = np.concatenate([cols[keep], np.arange(n_real)])
    data = np.concatenate([data[keep], diag])
    A = sp.csr_matrix((data, (rows, cols)), shape=(n_real, n_real))
    A.sum_duplicates()
    A.sort_indices()
    return LinearSystem(A=A, b=b)
