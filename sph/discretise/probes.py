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
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from sph.discretise.ghosts import Ghosts
from sph.discretise.kernels import Kernel
from sph.discretise.mls import mls_weights


def probe_map(
    names,
    points: np.ndarray,
    real: np.ndarray,
    ghosts: Ghosts,
    kernel: Kernel,
    h: float | np.ndarray,
    materials=None,
) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(P, Q) with u(points) = P u + Q ghosts.offsets(t), P of shape (len(points), len(real));
    ``materials`` = (k at the points, k of the real particles): each probe fits only the
    particles (and their ghosts) of its own material. ``h`` may be one per point (graded
    particles: the smoothing length of the particle nearest each point)."""
    n_real = len(real)
    if not names:
        return sp.csr_matrix((0, n_real)), sp.csr_matrix((0, len(ghosts)))
    groups = None
    if materials is not None:
        at_points, at_real = materials
        groups = (at_points, np.concatenate([at_real, at_real[ghosts.source]]))
    W = mls_weights(points, np.vstack([real, ghosts.x]), kernel, h, names, groups=groups)
    Q = W[:, n_real:].tocsr()
    return (W[:, :n_real] + Q @ ghosts.rule).tocsr(), Q
