"""The disorder of a particle distribution, measured by the kernel's zeroth and first
moments (e.g. Quinlan, Basa & Lastiwka 2006, eqs. 10-11):

    S_i = sum_j V_j W_ij,     M_i = sum_j V_j (x_j - x_i) W_ij / h_i,

over the real particles and the ghosts within the support. On a lattice far from the
walls S_i = 1 and M_i = 0 up to the kernel's quadrature error (with the mirror ghosts
also beside a wall); particles carried by a flow drift from both. ``measure`` gives the
largest and the mean of |S_i - 1| and |M_i|.
"""

from __future__ import annotations

import numpy as np

from sph.discretise.ghosts import Ghosts
from sph.discretise.kernels import Kernel
from sph.discretise.neighbours import neighbour_lists
from sph.problem.geometry import norm

FIELDS = ("sum_max", "sum_mean", "moment_max", "moment_mean")


def measure(
    x: np.ndarray, volume: np.ndarray, ghosts: Ghosts, kernel: Kernel, h: float
) -> dict[str, float]:
    """max and mean over the real particles of |S_i - 1| and |M_i| (module docstring)."""
    sources = np.vstack([x, ghosts.x])
    volumes = np.concatenate([volume, volume[ghosts.source]])
    indptr, col = neighbour_lists(x, sources, kernel.support * h, exclude_self=False)
    row = np.repeat(np.arange(len(x)), np.diff(indptr))
    offset = sources[col] - x[row]
    weight = volumes[col] * kernel.w(norm(offset), h, x.shape[1])
    total = np.bincount(row, weight, minlength=len(x))
    moment = np.column_stack(
        [np.bincount(row, weight * offset[:, a], minlength=len(x)) for a in range(x.shape[1])]
    )
    deviation, first = np.abs(total - 1.0), norm(moment) / h
    return {
        "sum_max": float(deviation.max()),
        "sum_mean": float(deviation.mean()),
        "moment_max": float(first.max()),
        "moment_mean": float(first.mean()),
    }
