"""Fold the ghosts into a fixed affine system du/dt = A u + b over the real particles.

An operator gives du_i/dt = diag_i u_i + sum_j w_ij u_j over real and ghost j. With each
ghost's rule u_g = s_g u_{src(g)} + c_g (``sph.boundaries``), a ghost term w_ig u_g adds
w_ig s_g to A[i, src(g)] and w_ig c_g to b_i. A is a CSR matrix (N x N), built once.

The heat leaving through a side is the sum of the two-point fluxes of the pairs of a real
particle and a ghost beyond that side (``boundary_flow``):
    Q_s = -sum_{i, g beyond s} rho_i C_i V_i w_ig (u_g - u_i),
again affine in u. For an operator whose real pairs exchange heat antisymmetrically
(``conservative`` in the registry) the real pairs cancel in d/dt sum_i rho_i C_i V_i u_i,
so the stored heat and the flows balance to round-off.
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
    flow: "BoundaryFlow | None" = None  # heat leaving through each side (build_system)

    @property
    def n(self) -> int:
        return self.A.shape[0]


@dataclass(frozen=True)
class BoundaryFlow:
    """Heat leaving through each side, Q = F u + f (rows in ``sides`` order), and the
    heat capacity rho C V of each particle (stored heat = capacity . u)."""

    sides: tuple[str, ...]
    F: sp.csr_matrix
    f: np.ndarray
    capacity: np.ndarray
    heating: float = 0.0  # heat the volumetric source makes per unit time

    def rates(self, u: np.ndarray) -> np.ndarray:
        """(n_sides, ...) heat flows for u of shape (N,) or (N, n_times)."""
        return self.F @ u + (self.f if u.ndim == 1 else self.f[:, None])


def boundary_flow(row, col, w, n_real, ghost_source, ghost_scale, ghost_offset, ghost_side,
                  capacity, sides, heating: float = 0.0) -> BoundaryFlow:
    """The affine map of the heat leaving through each side (module docstring)."""
    ghost = col >= n_real
    i, g = row[ghost], col[ghost] - n_real
    c = capacity[i] * w[ghost]
    side = ghost_side[g]
    rows = np.concatenate([side, side])
    cols = np.concatenate([ghost_source[g], i])
    data = np.concatenate([-c * ghost_scale[g], c])
    F = sp.csr_matrix((data, (rows, cols)), shape=(len(sides), n_real))
    f = np.bincount(side, weights=-c * ghost_offset[g], minlength=len(sides))
    return BoundaryFlow(tuple(sides), F, f, capacity, heating)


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
