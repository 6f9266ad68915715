"""The conductivity of a pair of particles: k_ij in the operators' two-point fluxes.

A pair whose ends hold the same k takes it. Otherwise the operators take the harmonic mean
of the two ends, k_ij = 2 k_i k_j / (k_i + k_j) (Cleary & Monaghan 1999), which is the
conductance of the segment between them only when a jump in k splits it in halves. With
material regions (``materials:``, docs/run-spec.md) a pair whose ends lie in different
regions (a ghost holds the k of the particle it stands for, and the regions extend beyond
the wall as their ``where`` does) takes instead the series conductance of its segment,

    k_ij = r_ij / integral_0^r_ij ds / k(s) = 1 / (t / k_i + (1 - t) / k_j),

with t the fraction of the segment from x_i to the interface (found by bisection on the
region index, to 2^-30 of r_ij, when the index changes once along the segment; a segment
that crosses several interfaces takes 1 / mean(1 / k) over SAMPLES midpoints). A field
that is linear in each region across a planar interface, with the flux continuous, then
has k_ij (u_j - u_i) = q . x_ji on every pair: it is the discrete steady state wherever
the constant-k operator is exact for linear fields, instead of an O(dx) error in the
first rows beside the interface. A conductivity given by an expression (a smooth k, or a
jump written with where()) keeps the harmonic mean, equal to the series value to O(r^2)
where k is smooth.
"""

from __future__ import annotations

import numpy as np

SAMPLES = 16  # points along a segment at which the region index is read
BISECTIONS = 30  # halvings of the sub-interval where the index changes


def pair_conductivity(
    regions, x: np.ndarray, row: np.ndarray, col: np.ndarray, k: np.ndarray
) -> np.ndarray | None:
    """k_ij for the pairs (row i real, col j real or ghost, positions ``x`` of both, k of
    both) with ``regions`` (a Regions field): the harmonic mean of the ends, and the series
    conductance for each pair that joins two regions. None without regions: the
    operators take the harmonic mean themselves."""
    if regions is None:
        return None
    ki, kj = k[row], k[col]
    k_pair = 2 * ki * kj / (ki + kj)
    pair = np.flatnonzero(ki != kj)
    a = np.ascontiguousarray(
        x[row[pair]].T
    )  # (dim, pair): the expressions read contiguous coordinates
    ab = np.ascontiguousarray(x[col[pair]].T) - a  # b - a
    t = np.linspace(0, 1, SAMPLES + 1)
    index = np.stack(
        [_region_at(regions, a, ab, np.full(len(pair), s)) for s in t]
    )  # (sample, pair)
    step = index[1:] != index[:-1]
    changes = step.sum(axis=0)
    once = np.flatnonzero(changes == 1)
    once = once[np.argsort(index[0, once], kind="stable")]  # grouped by the region at x_i
    lo = t[np.argmax(step[:, once], axis=0)]
    hi = lo + 1 / SAMPLES
    a_once, ab_once = a[:, once], ab[:, once]
    first, start = np.unique(index[0, once], return_index=True)
    groups = [(r, slice(s, e)) for r, s, e in zip(first, start, [*start[1:], len(once)])]
    for _ in range(BISECTIONS):  # keep the change of region inside [lo, hi]
        mid = (lo + hi) / 2
        same = np.concatenate(
            [regions.holds(r, (a_once[:, g] + mid[g] * ab_once[:, g]).T) for r, g in groups]
            or [np.zeros(0, dtype=bool)]
        )
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    cross = (lo + hi) / 2
    k_pair[pair[once]] = 1 / (cross / ki[pair[once]] + (1 - cross) / kj[pair[once]])
    several = np.flatnonzero(changes > 1)
    if len(several):
        mids = (np.arange(SAMPLES) + 0.5) / SAMPLES
        resistance = np.mean(
            [1 / regions((a[:, several] + m * ab[:, several]).T) for m in mids], axis=0
        )
        k_pair[pair[several]] = 1 / resistance
    return k_pair


def _region_at(regions, a: np.ndarray, ab: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The region index at a + t (b - a), one t per segment (a and ``ab`` = b - a as
    (dim, segment) arrays)."""
    return regions.index((a + t * ab).T)
