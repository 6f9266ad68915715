"""Probes: the field at given points, as a fixed affine map of the particle values.

At a probe point p the value is the linear moving-least-squares fit (``sph.discretise.mls``) of the
particles and ghosts within the kernel support, exact for linear fields. Ghost values are
affine in the real ones, u_g = S u + c(t) (``sph.discretise.ghosts``), so the map folds into
u(p) = P u + Q c(t) over the real particles. On a wall the ghosts carry the
condition (a mirror image of a robin side holds the value its flux balance implies), so a
probe there gives the surface value that the wall condition implies, not the nearest
particle's. In a composite each probe fits only the particles of its own material (the
one the first matching region gives at the probe), since the field has a kink at an
interface that no linear fit across it can follow.

With every material's k a constant, a probe on an interface (materials of more than one
k on a small circle about it, ``sph.discretise.interfaces.sectors_at``, and particles of
more than one of them within its support) takes instead the junction fit (``sph.discretise.mls.junction_weights``):
the leading terms of the field's expansion about a junction, each continuous in the
temperature and the normal flux k du/dn across every interface through the probe, fitted
to the particles and ghosts of all the materials that meet there. It is exact for a
field linear in each material that satisfies the interface conditions, where the fit of
one material extrapolates that material's field to its boundary from one side. Where the
junction's sources are too few for it, the probe keeps the fit of its own material.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from sph.discretise.ghosts import Ghosts
from sph.discretise.kernels import Kernel
from sph.discretise.mls import junction_weights, mls_weights


def probe_map(
    names,
    points: np.ndarray,
    real: np.ndarray,
    ghosts: Ghosts,
    kernel: Kernel,
    h: float | np.ndarray,
    materials=None,
    sectors=None,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(P, Q) with u(points) = P u + Q ghosts.offsets(t), P of shape (len(points), len(real));
    ``materials`` = (k at the points, k of the real particles): each probe fits only the
    particles (and their ghosts) of its own material; ``sectors`` (one list per point,
    ``sectors_at``'s) the materials that meet at each point, where the junction fit
    applies (module docstring). ``h`` may be one per point (graded particles: the smoothing length
    of the particle nearest each point)."""
    n_real = len(real)
    if not names:
        return sp.csr_matrix((0, n_real)), sp.csr_matrix((0, len(ghosts)))
    sources = np.vstack([real, ghosts.x])
    h_points = np.broadcast_to(np.asarray(h, dtype=float), (len(points),))
    groups = None
    rows: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    if materials is not None:
        at_points, at_real = materials
        groups = (at_points, np.concatenate([at_real, at_real[ghosts.source]]))
        for p, about in enumerate(sectors or ()):
            if not about:
                continue
            fit = junction_weights(points[p], about, sources, groups[1], kernel, h_points[p])
            if fit is not None and len(np.unique(groups[1][fit[0]])) > 1:
                rows[p] = fit
    rest = np.array([p for p in range(len(points)) if p not in rows], dtype=int)
    W = sp.lil_matrix((len(points), len(sources)))
    if len(rest):
        fitted = mls_weights(
            points[rest],
            sources,
            kernel,
            h_points[rest] if np.ndim(h) else h,
            [names[p] for p in rest],
            groups=None if groups is None else (groups[0][rest], groups[1]),
        )
        W[rest] = fitted
    for p, (cols, weights) in rows.items():
        W[p, cols] = weights
    W = W.tocsr()
    Q = W[:, n_real:].tocsr()
    return (W[:, :n_real] + Q @ ghosts.rule).tocsr(), Q
