"""Fold the ghosts into a fixed affine system du/dt = A u + b over the real particles.

An operator gives du_i/dt = diag_i u_i + sum_j w_ij u_j over real and ghost j. With each
ghost's rule u_g = s_g u_{src(g)} + c_g(t) (``sph.discretise.ghosts``), a ghost term w_ig u_g adds
w_ig s_g to A[i, src(g)] and w_ig c_g to b_i. A is a CSR matrix (N x N), built once; the
offsets are c(t) = G d(t), linear in the wall data d, so b(t) = (B G) d(t) (B_ig = w_ig)
plus the source, b constant unless a datum or the source depends on t.

The heat leaving through the wall is the sum of the two-point fluxes of the pairs of a real
particle and a ghost (``boundary_flow``):
    Q = -sum_{i, g} rho_i C_i V_i w_ig (u_g - u_i),
again affine in u (and linear in the wall data), each pair's share booked to the parts
whose conditions carry it (``_booking``: a corner ghost's jump across a heated wall to
that wall, not to the insulated wall it was reflected across last). For an operator whose real pairs exchange heat antisymmetrically
(``conservative`` in the registry) the real pairs cancel in d/dt sum_i rho_i C_i V_i u_i,
so the stored heat and the flows balance to round-off.
"""

from __future__ import annotations

import math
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
    """The affine map of the heat leaving through each part (module docstring), each pair
    flux booked to the parts whose conditions carry it (``_booking``); an operator whose
    map is not a sum of pair fluxes (``known`` False) reports NaN."""
    ghost = col >= n_real
    i, g = row[ghost], col[ghost] - n_real
    c = capacity[i] * w[ghost]
    F, Fd = _booking(i, g, c, n_real, ghosts, len(sides))
    return BoundaryFlow(
        tuple(sides), F.tocsr(), Fd.tocsr(), ghosts.data.values, capacity, heating, known
    )


def _booking(i, g, c, n_real, ghosts, n_parts) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """(F, Fd) of the flows Q = F u + Fd d of the pair fluxes -c (u_g - u_i), c = rho_i C_i
    V_i w_ig, each booked to the parts whose conditions carry it:

    * a box's mirror ghost (``ghosts.reflections``): u_g - u_i = sum over its chain of
      reflections r of J_r = u_r - u_parent(r), plus u_s - u_i (s the real particle at
      the chain's root). Each jump J_r goes to the part of reflection r, so an insulated
      wall (J = 0) gets nothing from the corner ghosts beyond it. u_s - u_i goes half to
      the ghost's part and half to that of the mirrored pair (s, the same images of i),
      whose term is its opposite: for a symmetric operator they cancel in each part, also
      across the junction of two patches;
    * a ghost that holds wall data alone, u_g = sum_k G_gk d_k (phantoms, wall particles on
      a dirichlet wall): -c (G_gk d_k - u_i G_gk / sum_k G_gk) to the part of datum k (a
      corner phantom, the mean of two walls, half to each);
    * any other ghost: all to its part (``ghosts.side``); but a shape's edge or corner
      ghost reflected across several faces (``ghosts.jumps``): each jump of its chain but
      the last, u(x_k-1) - u(x_k), to the part of the face it crosses, the rest,
      u(x_last) - u_i, to its part.
    """
    n_g, side = len(ghosts), ghosts.side
    rule, G = ghosts.rule.tocsr(), ghosts.G.tocsr()
    matrix = lambda values, rows, cols, width: sp.csr_matrix(
        (values, (rows, cols)), shape=(n_parts, width)
    )
    chain = ghosts.reflections
    if chain is not None:
        parent = chain.parent
        # b[r]: the pairs' -c summed over the ghosts whose chains include r
        b = _chain_sums(np.bincount(g, weights=-c, minlength=n_g), parent - n_real)
        before = sp.vstack([sp.identity(n_real, format="csr"), rule]).tocsr()[parent]
        G_before = sp.vstack([sp.csr_matrix((n_real, G.shape[1])), G]).tocsr()[parent]
        jumps = matrix(b, side, np.arange(n_g), n_g)  # b_r at part(r)
        mirrored = _mirrored(i, g, ghosts.source, chain.walls)
        other = np.where(mirrored >= 0, side[np.maximum(mirrored, 0)], side[g])
        s = ghosts.source[g]
        F = jumps @ (rule - before)
        for part in (side[g], other):  # u_s - u_i, half to each
            F = F + matrix(-0.5 * c, part, s, n_real) + matrix(0.5 * c, part, i, n_real)
        return F, jumps @ (G - G_before)
    data_only = (np.diff(rule.indptr) == 0) & (np.asarray(G.sum(axis=1)).ravel() != 0)
    pick = data_only[g]
    # every other pair: -c (rule_g u + G_g d - u_i), all to side(g)
    Fo = matrix(-c[~pick], side[g[~pick]], g[~pick], n_g)
    F = Fo @ rule + matrix(c[~pick], side[g[~pick]], i[~pick], n_real)
    Fd = Fo @ G
    # the data-only pairs, datum by datum: -c G_gk d_k + c u_i G_gk / sum_k G_gk at part(k)
    Gp = G[g[pick]].tocoo()  # a row per pair
    total = np.asarray(G.sum(axis=1)).ravel()[g[pick]][Gp.row]
    part, cp = ghosts.data.part[Gp.col], c[pick][Gp.row]
    Fd = Fd + matrix(-cp * Gp.data, part, Gp.col, G.shape[1])
    F = F + matrix(cp * Gp.data / total, part, i[pick][Gp.row], n_real)
    jumps = ghosts.jumps
    if jumps is not None and len(jumps.ghost):  # each jump moved from side(g) to its face
        b = np.bincount(g[~pick], weights=-c[~pick], minlength=n_g)[jumps.ghost]
        count = np.arange(len(jumps.ghost))
        move = matrix(b, jumps.part, count, len(count)) - matrix(
            b, side[jumps.ghost], count, len(count)
        )
        F, Fd = F + move @ jumps.S, Fd + move @ jumps.G
    return F, Fd


def _chain_sums(a: np.ndarray, up: np.ndarray) -> np.ndarray:
    """b[r] = sum of a[g] over the ghosts g whose chain of parents (``up``: the parent's
    ghost index, negative for a real particle) includes r, g itself included."""
    b, at = a.copy(), up.copy()
    while True:
        mine = at >= 0
        if not mine.any():
            return b
        np.add.at(b, at[mine], a[mine])
        at = np.where(mine, up[np.maximum(at, 0)], -1)


def _mirrored(i, g, source, walls) -> np.ndarray:
    """For each pair (i, g), the ghost of i by the same reflections as g (the mirrored
    pair is (source of g, that ghost)), or -1 where i has none (fewer ghost layers than
    the support)."""
    if not len(g):
        return np.zeros(0, np.int64)
    width = int(walls.max()) + 1
    keys = source * width + walls  # unique: one image of a particle per set of sides
    order = np.argsort(keys)
    wanted = i * width + walls[g]
    found = order[np.minimum(np.searchsorted(keys[order], wanted), len(keys) - 1)]
    return np.where(keys[found] == wanted, found, -1)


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


def heat_flows(
    system: LinearSystem, snapshots: np.ndarray, times: np.ndarray
) -> tuple[dict[str, np.ndarray], float]:
    """The heat leaving through each boundary part at each stored time, and the largest
    imbalance |d/dt stored heat + sum of flows - heat made by the source| relative to the
    largest term or the heat moving inside, sum_i |rho_i C_i V_i du_i/dt| (round-off for a
    conservative operator, also where no heat crosses the walls)."""
    flow = system.flow
    if snapshots.size == 0 or not np.all(np.isfinite(snapshots)):
        return {}, math.nan
    assert flow is not None  # build_system gives every system its flow map
    if not flow.known:  # not a sum of pair fluxes: no flows (meta["heat_flow_note"] says why)
        return {}, math.nan
    steady = len(times) == 1 and times[0] == math.inf
    at = [0.0 if steady else t for t in times]
    rates = np.column_stack([flow.rates(u, t) for u, t in zip(snapshots, at)])
    change = [flow.capacity * (system.A @ u + system.b_at(t)) for u, t in zip(snapshots, at)]
    stored = np.array([c.sum() for c in change])
    moving = max(np.abs(c).sum() for c in change)
    heating = np.array([flow.heating(t) for t in at])
    scale = max(np.abs(rates).max(), np.abs(stored).max(), np.abs(heating).max(), moving, 1e-300)
    imbalance = float(np.abs(stored + rates.sum(axis=0) - heating).max() / scale)
    flows: dict[str, np.ndarray] = {}
    for k, name in enumerate(flow.sides):  # patches that share a name report their sum
        flows[name] = flows.get(name, 0.0) + rates[k]
    return flows, imbalance
