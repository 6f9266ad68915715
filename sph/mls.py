"""Moving-least-squares interpolation: the field at points as a sparse linear map of its
values at scattered sources (Lancaster & Salkauskas 1981).

With weights w_j = W(|x_j - p|, h) of a kernel and the linear basis b_j = (1, (x_j - p) / h),

    u(p) = sum_j w_j b_j . M^-1 e_0 u_j,   M = sum_j w_j b_j b_j^T,

exact for fields linear in x (first-order consistent). Used for probes (``sph.probes``) and
for the ghosts of a curved wall, whose values come from the image point inside
(``sph.boundaries``).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .errors import SpecError
from .kernels import Kernel
from .neighbours import neighbour_lists

CONDITION_LIMIT = 1e12  # a moment matrix M beyond this condition number has too few sources


def mls_weights(points: np.ndarray, sources: np.ndarray, kernel: Kernel, h: float,
                names=None, key: str = "probes", groups=None) -> sp.csr_matrix:
    """W (len(points), len(sources)) with u(points) = W u(sources): the linear MLS fit of
    the module docstring over the sources within the kernel support of each point (with
    ``groups`` = (group of each point, group of each source), only the sources of the
    point's group: a fit that does not straddle a material interface, where the field has a
    kink). A point with too few sources for the fit is a SpecError on ``key``
    (``probes.<name>``)."""
    dim = sources.shape[1]
    indptr, cols = neighbour_lists(points, sources, kernel.support * h, exclude_self=False)
    rows = np.repeat(np.arange(len(points)), np.diff(indptr))
    cols = cols.astype(np.int64)
    if groups is not None:
        same = groups[0][rows] == groups[1][cols]
        rows, cols = rows[same], cols[same]
        indptr = np.concatenate([[0], np.cumsum(np.bincount(rows, minlength=len(points)))])
    d = sources[cols] - points[rows]
    w = kernel.w(np.sqrt((d ** 2).sum(axis=1)), h, dim)
    basis = np.hstack([np.ones((len(cols), 1)), d / h])
    M = np.zeros((len(points), dim + 1, dim + 1))
    np.add.at(M, rows, basis[:, :, None] * basis[:, None, :] * w[:, None, None])
    count = np.diff(indptr)
    with np.errstate(all="ignore"):
        bad = (count <= dim) | ~(np.linalg.cond(M) < CONDITION_LIMIT)
    if np.any(bad):
        first = int(np.argmax(bad))
        where = f"{key}.{names[first]}" if names is not None else key
        raise SpecError(where, "too few particles within the kernel support of "
                               f"{'this point' if names is not None else points[first].tolist()} "
                               "to fit the field")
    e0 = np.linalg.solve(M, np.broadcast_to(np.eye(dim + 1)[0], (len(points), dim + 1))[..., None])[..., 0]
    weight = w * np.einsum("pk,pk->p", basis, e0[rows])
    return sp.csr_matrix((weight, (rows, cols)), shape=(len(points), len(sources)))
