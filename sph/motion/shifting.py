"""Particle shifting: particles carried by a flow moved back towards a uniform spread.

Fickian shifting (Lind, Xu, Stansby & Rogers 2012, eqs. 13-15): after each step each
particle moves by

    delta r_i = -D grad C_i,   grad C_i = sum_j V_j (1 + R (W_ij / W(dx))^n) grad_i W_ij,
    D = A h |v|_max dt,        A = 2, R = 0.2, n = 4,

down the gradient of its kernel sum C_i (towards emptier space), the tensile term R
keeping close pairs apart, each step at most SHIFT_CAP h. The field is carried along to
first order, u_i <- u_i + delta r_i . grad u_i, with the corrected gradient
grad u_i = L_i^-1 sum_j V_j (u_j - u_i) grad_i W_ij, L_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij
(exact for a linear field; Bonet & Lok 1999), over the real particles and their ghosts.
The correction is not a sum of pair fluxes, so it does not conserve heat: the drift it
makes is the run's ``heat_drift``.
"""

from __future__ import annotations

import numpy as np

from sph.discretise.ghosts import Ghosts
from sph.discretise.kernels import Kernel
from sph.discretise.neighbours import neighbour_lists
from sph.problem.geometry import norm

SHIFT_A, SHIFT_R, SHIFT_N = 2.0, 0.2, 4  # Lind et al. 2012: A in [1, 6], R = 0.2, n = 4
SHIFT_CAP = 0.1  # the largest shift in a step, a fraction of h


def shift(
    x: np.ndarray,
    u: np.ndarray,
    ghost_u: np.ndarray,
    volume: np.ndarray,
    ghosts: Ghosts,
    kernel: Kernel,
    h: float,
    dx: float,
    distance: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The shifted positions and the field carried to them (module docstring); ``distance``
    is |v|_max dt, ``ghost_u`` the ghosts' values."""
    dim = x.shape[1]
    sources = np.vstack([x, ghosts.x])
    values = np.concatenate([u, ghost_u])
    volumes = np.concatenate([volume, volume[ghosts.source]])
    indptr, col = neighbour_lists(x, sources, kernel.support * h)
    row = np.repeat(np.arange(len(x)), np.diff(indptr))
    xij = x[row] - sources[col]
    r = norm(xij)
    w = kernel.w(r, h, dim)
    grad = (kernel.dw(r, h, dim) / np.where(r > 0, r, 1.0))[:, None] * xij  # grad_i W_ij
    tensile = 1.0 + SHIFT_R * (w / kernel.w(np.array([dx]), h, dim)[0]) ** SHIFT_N
    weighted = (volumes[col] * tensile)[:, None] * grad
    grad_c = np.column_stack([np.bincount(row, weighted[:, a], len(x)) for a in range(dim)])
    delta = -SHIFT_A * h * distance * grad_c
    size = norm(delta)
    cap = SHIFT_CAP * h
    delta *= np.minimum(1.0, cap / np.where(size > 0, size, 1.0))[:, None]
    L = np.zeros((len(x), dim, dim))
    b = np.zeros((len(x), dim))
    for a in range(dim):
        b[:, a] = np.bincount(row, volumes[col] * (values[col] - u[row]) * grad[:, a], len(x))
        for c in range(dim):
            L[:, a, c] = np.bincount(row, volumes[col] * -xij[:, a] * grad[:, c], len(x))
    grad_u = np.linalg.solve(np.transpose(L, (0, 2, 1)), b[..., None])[..., 0]
    return x + delta, u + np.sum(delta * grad_u, axis=1)
