"""Fold the ghosts into a fixed affine system du/dt = A u + b over the real particles.

An operator gives du_i/dt = diag_i u_i + sum_j w_ij u_j over real and ghost j. With each
ghost's rule u_g = s_g u_{src(g)} + c_g(t) (``sph.discretise.ghosts``), a ghost term w_ig u_g adds
w_ig s_g to A[i, src(g)] and w_ig c_g to b_i. A is a CSR matrix (N x N), built once; the
offsets are c(t) = G d(t), linear in the wall data d, so b(t) = (B G) d(t) (B_ig = w_ig)
plus the source, b constant unless a datum or the source depends on t.

The heat leaving through a side is the sum of the two-point fluxes of the pairs of a real
particle and a ghost beyond that side (``boundary_flow``):
    Q_s = -sum_{i, g beyond s} rho_i C_i V_i w_ig (u_g - u_i),
again affine in u (and linear in the wall data). For an operator whose real pairs exchange heat antisymmetrically
(``conservative`` in the registry) the real pairs cancel in d/dt sum_i rho_i C_i V_i u_i,
so the stored heat and the flows balance to round-off.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class Forcing:
    """b(t) = D d(t) + s(t) / (rho C): the wall data d(t) through the ghosts and the source."""

    D: sp.csr_matrix
    data: Callable[[float], np.ndarray]
    source: Callable[[float], np.ndarray]

    def __call__(self, t: float) -> np.ndarray:
        return self.D @ self.data(t) + self.source(t)


@dataclass(frozen=True)
class LinearSystem:
    """du/dt = A u + b; ``A`` CSR (float64, sorted indices), ``b`` (N,) at t = 0, and, when
    wall data or the source depend on t, ``forcing`` giving b(t)."""

    A: sp.csr_matrix
    b: np.ndarray
    flow: "BoundaryFlow | None" = None  # heat leaving through each side (build_system)
    forcing: Forcing | None = None

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def b_at(self, t: float) -> np.ndarray:
        return self.b if self.forcing is None else self.forcing(t)


@dataclass(frozen=True)
class BoundaryFlow:
    """Heat leaving through each boundary part, Q = F u + Fd d(t) (rows in ``sides``
    order, d the wall data), the heat capacity rho C V of each particle (stored heat =
    capacity . u) and the heat the volumetric source makes per unit time at t."""

    sides: tuple[str, ...]
    F: sp.csr_matrix
    Fd: sp.csr_matrix
    data: Callable[[float], np.ndarray]
    capacity: np.ndarray
    heating: Callable[[float], float]
    known: bool = True  # False: the operator's fluxes are not pairwise (flows are NaN)

    def rates(self, u: np.ndarray, t: float = 0.0) -> np.ndarray:
        """(n_sides,) heat flows for u of shape (N,) at time t."""
        if not self.known:
            return np.full(len(self.sides), np.nan)
        return self.F @ u + self.Fd @ self.data(t)


def boundary_flow(
    row, col, w, n_real, ghosts, capacity, sides, heating, known: bool = True
) -> BoundaryFlow:
    """The affine map of the heat leaving through each part (module docstring); an operator
    whose map is not a sum of pair fluxes (``known`` False) reports NaN."""
    ghost = col >= n_real
    i, g = row[ghost], col[ghost] - n_real
    c = capacity[i] * w[ghost]
    side = ghosts.side[g]
    Fo = sp.csr_matrix((-c, (side, g)), shape=(len(sides), len(ghosts)))
    F = Fo @ ghosts.rule + sp.csr_matrix((c, (side, i)), shape=(len(sides), n_real))
    return BoundaryFlow(
        tuple(sides),
        F.tocsr(),
        (Fo @ ghosts.G).tocsr(),
        ghosts.data.values,
        capacity,
        heating,
        known,
    )


def fold_ghosts(row, col, w, diag, n_real, ghosts) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """A, and B with b = B offsets(t), from pair weights (col >= n_real names ghost
    col - n_real with u_g = (S u)_g + offset_g, S = ``ghosts.rule``): A = W_real + B S."""
    ghost = col >= n_real
    real = ~ghost & (w != 0)
    B = sp.csr_matrix((w[ghost], (row[ghost], col[ghost] - n_real)), shape=(n_real, len(ghosts)))
    rows = np.concatenate([row[real], np.arange(n_real)])
    cols = np.concatenate([col[real], np.arange(n_real)])
    A = sp.csr_matrix((np.concatenate([w[real], diag]), (rows, cols)), shape=(n_real, n_real))
    A = (A + B @ ghosts.rule).tocsr()
    A.sum_duplicates()
    A.sort_indices()
    return A, B
