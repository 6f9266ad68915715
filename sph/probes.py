"""Probes: the field at given points, as a fixed affine map of the particle values.

At a probe point p the value is the linear moving-least-squares fit of the particles and
ghosts within the kernel support (Lancaster & Salkauskas 1981): with weights
w_j = W(|x_j - p|, h) and the basis (1, x_j - p),

    u(p) = sum_j w_j [1, 0] M^-1 [1, x_j - p]^T u_j,   M = sum_j w_j [1, x_j - p][1, x_j - p]^T,

exact for linear fields. Ghost values are affine in the real ones (``sph.boundaries``), so
the map folds into u(p) = P u + Q c(t) over the real particles, c(t) the ghosts' offsets. On a wall the ghosts carry the
condition (a mirror image of a robin side holds the value its flux balance implies), so a
probe there gives the surface value that the wall condition implies, not the nearest
particle's.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .boundaries import Ghosts
from .errors import SpecError
from .kernels import Kernel
from .neighbours import neighbour_lists


def probe_map(names, points: np.ndarray, real: np.ndarray, ghosts: Ghosts, kernel: Kernel,
              h: float) -> tuple[sp.csr_matrix, np.ndarray]:
    """(P, Q) with u(points) = P u + Q ghosts.offsets(t), P of shape (len(points), len(real))."""
    n_real, dim = len(real), real.shape[1]
    sources = np.vstack([real, ghosts.x])
    indptr, cols = neighbour_lists(points, sources, kernel.support * h, exclude_self=False)
    rows, data, ghost_rows, ghost_data = [], [], [], []
    for p, name in enumerate(names):
        j = cols[indptr[p]:indptr[p + 1]].astype(np.int64)
        d = sources[j] - points[p]
        w = kernel.w(np.sqrt((d ** 2).sum(axis=1)), h, dim)
        basis = np.hstack([np.ones((len(j), 1)), d / h])
        M = (basis * w[:, None]).T @ basis
        if len(j) <= dim or np.linalg.cond(M) > 1e12:
            raise SpecError(f"probes.{name}", "too few particles within the kernel support of "
                                              "this point to fit the field")
        weight = w * (basis @ np.linalg.solve(M, np.eye(dim + 1)[0]))
        ghost = j >= n_real
        g = j[ghost] - n_real
        target = j.copy()
        target[ghost] = ghosts.source[g]
        weight_real = weight.copy()
        weight_real[ghost] *= ghosts.scale[g]
        ghost_rows.append(np.full(len(g), p))
        ghost_data.append((g, weight[ghost]))
        rows.append(np.full(len(j), p))
        data.append((target, weight_real))
    if not names:
        return sp.csr_matrix((0, n_real)), sp.csr_matrix((0, len(ghosts)))
    P = sp.csr_matrix((np.concatenate([w for _t, w in data]),
                       (np.concatenate(rows), np.concatenate([t for t, _w in data]))),
                      shape=(len(points), n_real))
    Q = sp.csr_matrix((np.concatenate([w for _g, w in ghost_data]),
                       (np.concatenate(ghost_rows), np.concatenate([g for g, _w in ghost_data]))),
                      shape=(len(points), len(ghosts)))
    return P, Q
