"""SPH discretisations of the conduction term (1 / (rho C)) div(k grad u).

Every operator is a small named unit in the registry ``OPERATORS``: given the fixed pair
geometry its ``weights`` return the linear map du_i/dt = diag_i u_i + sum_j w_ij u_j (j over
real and ghost particles), with V_j = m_j / rho_j the particle volume and
lambda_i = k_i / (rho_i C_i). Particles do not move, so this map is built once per run
(``sph.discretise.assembly``). Register a new one with ``@OPERATORS.register(name, ...)``; the first
line of its docstring is its description (an installed distribution adds operators through
the entry-point group ``sph.operators``, docs/extending.md). Equation numbers are the paper's
(docs/paper-notes.md).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.sparse as sp
from numba import njit

from sph.discretise.conditioning import condition_numbers
from sph.discretise.kernels import Kernel
from sph.problem.errors import SpecError
from sph.problem.registry import Entry, Registry


@dataclass(frozen=True)
class Pairs:
    """Neighbour pairs (row i real, col j real-or-ghost) with x_ij = x_i - x_j, r_ij."""

    row: np.ndarray
    col: np.ndarray
    xij: np.ndarray
    r: np.ndarray
    n_real: int
    volume: np.ndarray  # V_j of every particle, real then ghost
    conductivity: np.ndarray  # k_j, likewise
    density: np.ndarray
    heat_capacity: np.ndarray
    kernel: Kernel
    h: float
    dim: int
    pair_conductivity: np.ndarray | None = (
        None  # k_ij per pair (sph.discretise.interfaces); None: harmonic mean
    )
    tensor: np.ndarray | None = (
        None  # K (dim x dim) of an anisotropic material (sph.problem.anisotropy)
    )
    ghost_source: np.ndarray | None = None  # the real particle each ghost copies (periodic sides)
    wanted_rows: np.ndarray | None = (
        None  # a matrix operator's rows that are read (None: all; others may be empty)
    )
    h_particle: np.ndarray | None = None  # h_j of every particle, real then ghost (graded)
    pair_kernel: str = "mean_h"  # how a pair shares a kernel when h_i != h_j

    def h_pair(self) -> float | np.ndarray:
        """h_ij = (h_i + h_j) / 2 per pair on graded particles, else the one h."""
        if self.h_particle is None:
            return self.h
        return (self.h_particle[self.row] + self.h_particle[self.col]) / 2

    def _kernel(self, term: Callable) -> np.ndarray:
        """A kernel term of each pair: term(r, h) for one h; with an h per particle the
        symmetric pair form ``pair_kernel``, W(r, (h_i + h_j) / 2) (``mean_h``) or
        (W(r, h_i) + W(r, h_j)) / 2 (``mean_kernel``; Hernquist & Katz 1989, eq. 2.13)."""
        if self.h_particle is None:
            return term(self.r, self.h, self.dim)
        if self.pair_kernel == "mean_h":
            return term(self.r, self.h_pair(), self.dim)
        hi, hj = self.h_particle[self.row], self.h_particle[self.col]
        return (term(self.r, hi, self.dim) + term(self.r, hj, self.dim)) / 2

    def dw(self) -> np.ndarray:
        """dW/dr of each pair (``_kernel``)."""
        return self._kernel(self.kernel.dw)

    def laplacian(self) -> np.ndarray:
        """The kernel's Laplacian of each pair (``_kernel``)."""
        return self._kernel(self.kernel.laplacian)

    def k_pair(self) -> np.ndarray:
        """k_ij of each pair: ``pair_conductivity``, or the harmonic mean 2 k_i k_j / (k_i + k_j)."""
        if self.pair_conductivity is not None:
            return self.pair_conductivity
        k = self.conductivity
        return 2 * k[self.row] * k[self.col] / (k[self.row] + k[self.col])

    def per_row(self, values: np.ndarray) -> np.ndarray:
        """sum over j of values_ij, per real particle i."""
        return np.bincount(self.row, weights=values, minlength=self.n_real)


Weights = Callable[[Pairs], "tuple[np.ndarray, np.ndarray] | sp.csr_matrix"]  # see pairwise


@dataclass(frozen=True)
class Operator(Entry):
    """A registered discrete conduction operator and what a user must know to choose it."""

    name: str
    description: str
    weights: Weights
    constant_conductivity: bool = False  # discretises k Laplacian(u): needs a constant k
    conservative: bool = False  # antisymmetric pair fluxes: heat conserved (uniform material)
    tensor: bool = False  # discretises div(K grad u) for a conductivity tensor K
    periodic_only: bool = False  # needs the gradient at its ghosts: every side periodic
    self_adjoint: bool = False  # V A symmetric non-positive on any particles: no growing mode
    pairwise: bool = True  # weights are pair terms (w_ij, diag); False: a matrix over the reals
    source: str = ""  # where the operator comes from: its reference (the report names it)


OPERATORS: Registry[Operator] = Registry("operator", Operator, "weights", group="sph.operators")


def _lam(p: Pairs) -> np.ndarray:
    n = p.n_real
    return p.conductivity[:n] / (p.density[:n] * p.heat_capacity[:n])


@OPERATORS.register(
    "laplace_naive",
    constant_conductivity=True,
    source="the paper's eq. (20)/(26): the kernel Laplacian applied to u_j itself",
)
def laplace_naive(p: Pairs):
    """Kernel Laplacian applied to u_j itself, eq. (20)/(26): inconsistent, loses heat.

    du_i/dt = lambda_i sum_j V_j u_j Laplacian(W_ij), self term j = i included."""
    lam = _lam(p)
    w = lam[p.row] * p.volume[p.col] * p.laplacian()
    h_self = p.h if p.h_particle is None else p.h_particle[: p.n_real]
    self_term = p.kernel.laplacian(np.zeros(p.n_real), h_self, p.dim)
    return w, lam * p.volume[: p.n_real] * self_term


@OPERATORS.register(
    "laplace",
    constant_conductivity=True,
    conservative=True,
    source="the paper's eq. (22)/(28): the kernel Laplacian applied to u_j - u_i",
)
def laplace(p: Pairs):
    """Kernel Laplacian applied to differences u_j - u_i, eq. (22)/(28).

    du_i/dt = lambda_i sum_j m_j / rho_ij (u_j - u_i) Laplacian(W_ij),
    with the harmonic-mean density rho_ij = 2 rho_i rho_j / (rho_i + rho_j), m_j = rho_j V_j."""
    lam, rho = _lam(p), p.density
    ratio = (rho[p.row] + rho[p.col]) / (2 * rho[p.row])  # m_j / rho_ij / V_j
    w = lam[p.row] * p.volume[p.col] * ratio * p.laplacian()
    return w, -p.per_row(w)


@OPERATORS.register(
    "gradient",
    conservative=True,
    source="Brookshaw 1985; Cleary & Monaghan 1999 (J. Comput. Phys. 148, 227): the paper's "
    "eq. (30), the conduction term the PySPH comparison also runs",
)
def gradient(p: Pairs):
    """First kernel derivative over r, eq. (30) read as Brookshaw / Cleary & Monaghan.

    Eq. (30) in the Brookshaw (1985) / Cleary & Monaghan (1999) form (docs/paper-notes.md):

    du_i/dt = 1/C_i sum_j 4 m_j / (rho_i rho_j) k_i k_j / (k_i + k_j) (u_i - u_j)
              x_ij . grad_i W_ij / (r_ij^2 + eta^2),   eta = 0.1 h,
    where x_ij . grad_i W_ij = r_ij dW/dr; 2 k_i k_j / (k_i + k_j) is k_ij, across the
    regions of ``materials:`` the series conductance of the pair (sph.discretise.interfaces).
    """
    rho, C = p.density, p.heat_capacity
    i, j = p.row, p.col
    eta2 = (0.1 * p.h_pair()) ** 2
    k, k_ij = p.conductivity, p.pair_conductivity
    k_mean = k[i] * k[j] / (k[i] + k[j]) if k_ij is None else k_ij / 2  # k_ij / 2
    w = 4 * p.volume[j] / (rho[i] * C[i]) * k_mean * (-p.r * p.dw()) / (p.r**2 + eta2)
    return w, -p.per_row(w)


FULL_RANK_LIMIT = 1e12  # a moment matrix beyond this condition number: too few neighbours


def _require_full_rank(matrices: np.ndarray, what: str) -> None:
    """Refuse a neighbourhood too small to fit the corrected operator's moments."""
    cond = condition_numbers(matrices, FULL_RANK_LIMIT)
    if not np.all(np.isfinite(cond)) or cond.max() > FULL_RANK_LIMIT:
        raise SpecError(
            "h_factor",
            f"the corrected operator's {what} matrix is singular "
            f"(condition {cond.max():.1e}): the kernel support holds "
            "too few neighbours; raise h_factor",
        )


def _sym_components(dim: int) -> list[tuple[int, int]]:
    return [(a, b) for a in range(dim) for b in range(a, dim)]


@OPERATORS.register(
    "corrected",
    tensor=True,
    source="after Fatehi & Manzari 2011 (Comput. Math. Appl. 61, 482), on the corrected "
    "gradient of Bonet & Lok 1999",
)
def corrected(p: Pairs):
    """Consistent Laplacian, exact for quadratic fields on any particle set (second order).

    A consistent Laplacian exact for quadratic fields on any particle set, in the spirit of
    Fatehi & Manzari (2011, Comput. Math. Appl. 61, 482), built from a corrected gradient.

    With x_ji = x_j - x_i, u_ji = u_j - u_i and psi_ij = dW/dr x_ji / r:
    1. corrected gradient (Bonet & Lok 1999): g_i = sum_j V_j u_ji B_i^-1 psi_ij,
       B_i = sum_j V_j psi_ij x_ji^T, exact for linear u;
    2. Hessian fit: sum_j V_j (u_ji - x_ji . g_i) phi_ij = M_i : H_i with the weights
       phi_ij = F_ij e_ji e_ji^T, F_ij = -dW/dr / r; M_i is the same sum for the quadratics,
       so H_i is exact for quadratic u;
    3. tr(H_i) = sum_j c_ij u_ji is linear in u_ji; since the c_ij reproduce tr(H) for every
       quadratic, sum_j c_ij x_ji x_ji^T = 2 I, and with the pairwise harmonic mean
       k_ij = 2 k_i k_j / (k_i + k_j) = k_i + x_ji . grad k / 2 + O(r^2),
       div(k grad u)_i = sum_j c_ij k_ij u_ji + O(h), exact for constant k; divided by
       rho_i C_i. Across the regions of ``materials:`` k_ij is the series conductance of
       the pair (sph.discretise.interfaces), with which a field linear in each region across a planar
       interface is exact.
    The map is fixed and sparse; it is not symmetric, so it conserves heat only to
    truncation error.

    The sums over j are compiled loops over the pairs (``_first_moments``,
    ``_second_moments``, ``_corrected_weights``), each summed in pair order from zero as
    ``per_row`` sums; the small products B_i^-1 psi_ij, T_i G_ij and y_i . resid_ij in
    index order (numpy's einsum summed them in its own order: equal to round-off).
    """
    i, n = p.row, p.n_real
    comps = np.array(_sym_components(p.dim), dtype=np.int64)
    xji = -p.xij
    dw = p.dw()
    V = p.volume[p.col]
    B, T = _first_moments(i, xji, p.r, dw, V, comps, n)
    _require_full_rank(B, "gradient moment")
    Binv = np.linalg.inv(B)
    M, resid = _second_moments(i, xji, p.r, dw, V, comps, Binv, T)
    _require_full_rank(M, "second-moment")
    if p.tensor is None:  # tr(H), times k_ij
        target, k = np.array([1.0 if a == b else 0.0 for a, b in comps]), p.k_pair()
    else:  # K : H = sum_a K_aa H_aa + 2 sum_{a<b} K_ab H_ab
        target = np.array([p.tensor[a, b] * (1.0 if a == b else 2.0) for a, b in comps])
        k = np.ones(len(i))  # K is in the target
    y = np.linalg.solve(np.swapaxes(M, 1, 2), np.broadcast_to(target, (n, len(comps)))[..., None])[
        ..., 0
    ]
    w = _corrected_weights(i, resid, V, y, k, p.density[:n] * p.heat_capacity[:n])
    return w, -p.per_row(w)


@njit(cache=True, inline="always")
def _psi_phi(x, r, dw, comps, psi, phi):
    """psi_ij = dW/dr x_ji / r and phi_ij = F_ij e_ji e_ji^T (components ``comps``,
    F_ij = -dW/dr / r) of one pair, x = x_ji, into ``psi`` and ``phi`` (e_ji in ``psi``
    first)."""
    for a in range(len(psi)):
        psi[a] = x[a] / r
    F = -(dw / r)
    for q in range(len(phi)):
        phi[q] = F * psi[comps[q, 0]] * psi[comps[q, 1]]
    for a in range(len(psi)):
        psi[a] = dw / r * x[a]


@njit(cache=True, inline="always")
def _residual(x, r, dw, comps, Binv, T, i, psi, g, phi):
    """phi_ij - T_i G_ij of one pair, with the gradient weights G_ij = B_i^-1 psi_ij (in
    ``g``), into ``phi``."""
    _psi_phi(x, r, dw, comps, psi, phi)
    d = len(psi)
    for a in range(d):
        g[a] = 0.0
        for b in range(d):
            g[a] += Binv[i, a, b] * psi[b]
    for q in range(len(phi)):
        tg = 0.0
        for a in range(d):
            tg += T[i, q, a] * g[a]
        phi[q] -= tg


@njit(cache=True)
def _first_moments(row, xji, r, dw, V, comps, n):
    """B_i = sum_j V_j psi_ij x_ji^T (d, d) and T_i = sum_j V_j phi_ij x_ji^T (m, d),
    summed in pair order (as per_row)."""
    d, m = xji.shape[1], len(comps)
    B, T = np.zeros((n, d, d)), np.zeros((n, m, d))
    psi, phi = np.empty(d), np.empty(m)
    for k in range(len(row)):
        i = row[k]
        _psi_phi(xji[k], r[k], dw[k], comps, psi, phi)
        for a in range(d):
            for b in range(d):
                B[i, a, b] += V[k] * psi[a] * xji[k, b]
        for q in range(m):
            for a in range(d):
                T[i, q, a] += V[k] * phi[q] * xji[k, a]
    return B, T


@njit(cache=True)
def _second_moments(row, xji, r, dw, V, comps, Binv, T):
    """M_i = sum_j V_j resid_ij quad_ji^T (m, m), quad_ji the quadratics x_a x_b (halved
    for a = b), summed in pair order, and resid_ij = phi_ij - T_i G_ij (nnz, m)."""
    d, m = xji.shape[1], len(comps)
    M, resid = np.zeros((Binv.shape[0], m, m)), np.empty((len(row), m))
    psi, g, quad = np.empty(d), np.empty(d), np.empty(m)
    for k in range(len(row)):
        i = row[k]
        _residual(xji[k], r[k], dw[k], comps, Binv, T, i, psi, g, resid[k])
        for s in range(m):
            a, b = comps[s, 0], comps[s, 1]
            quad[s] = xji[k, a] * xji[k, b] * (0.5 if a == b else 1.0)
        for q in range(m):
            v = V[k] * resid[k, q]
            for s in range(m):
                M[i, q, s] += v * quad[s]
    return M, resid


@njit(cache=True)
def _corrected_weights(row, resid, V, y, k, rho_c):
    """w_ij = V_j c_ij k_ij / (rho_i C_i), c_ij = y_i . resid_ij."""
    w = np.empty(len(row))
    for j in range(len(row)):
        i = row[j]
        c = 0.0
        for q in range(resid.shape[1]):
            c += y[i, q] * resid[j, q]
        w[j] = V[j] * c * k[j] / rho_c[i]
    return w


def _tensor_or_isotropic(p: Pairs) -> np.ndarray:
    """K per pair, (nnz, dim, dim): the tensor, or k_ij I for a scalar conductivity."""
    if p.tensor is not None:
        return np.broadcast_to(p.tensor, (len(p.row), p.dim, p.dim))
    return p.k_pair()[:, None, None] * np.eye(p.dim)


@OPERATORS.register(
    "brookshaw_tensor",
    conservative=True,
    tensor=True,
    source="Espanol & Revenga 2003 (Phys. Rev. E 67, 026705): Brookshaw's form for a tensor "
    "K, as in SPHinXsys's directional diffusion",
)
def brookshaw_tensor(p: Pairs):
    """Brookshaw's operator for a tensor K (Espanol & Revenga 2003), as SPHinXsys's
    directional diffusion.

    From the kernel's second moments, sum_j V_j F_ij [(d + 2) e_ij e_ij^T - I] (u_j - u_i)
    approximates the Hessian (Espanol & Revenga 2003, Phys. Rev. E 67, 026705, eq. 28), so

    du_i/dt = 1/(rho_i C_i) sum_j V_j [(d + 2) e_ij . K e_ij - tr K] F_ij (u_j - u_i),
    F_ij = -r_ij dW/dr / (r_ij^2 + eta^2), eta = 0.1 h,

    with K = k_ij I for a scalar conductivity, where it is ``gradient`` (eq. 30) to round-off.
    The bracket is negative for pairs across the strong axis when the anisotropy exceeds
    d + 1: the weights are then not all positive and the maximum principle can fail.
    """
    rho, C = p.density, p.heat_capacity
    i, j = p.row, p.col
    K = _tensor_or_isotropic(p)
    e = p.xij / p.r[:, None]
    bracket = (p.dim + 2) * np.einsum("na,nab,nb->n", e, K, e) - np.trace(K, axis1=1, axis2=2)
    F = -p.r * p.dw() / (p.r**2 + (0.1 * p.h_pair()) ** 2)
    w = p.volume[j] / (rho[i] * C[i]) * bracket * F
    return w, -p.per_row(w)


@OPERATORS.register(
    "two_derivatives",
    conservative=True,
    tensor=True,
    periodic_only=True,
    constant_conductivity=True,
    self_adjoint=True,
    pairwise=False,
    source="Biriukov & Price 2019 (MNRAS 483, 4901): two first derivatives",
)
def two_derivatives(p: Pairs):
    """Two first derivatives (Biriukov & Price 2019, MNRAS 483, 4901): a gradient, then the
    divergence of its flux.

    g_i = sum_j V_j (u_j - u_i) grad_i W_ij,
    du_i/dt = 1/(rho_i C_i) sum_j V_j (K g_i + K g_j) . grad_i W_ij,

    grad_i W_ij = dW/dr x_ij / r_ij. The pair flux is antisymmetric (heat conserved). With
    P_ij = V_j grad_i W_ij, V_i P_ij = -V_j P_ji, so the divergence is minus the adjoint of
    the gradient in the volume inner product: V A = -G^T V K G (rho C = 1), symmetric and
    non-positive for any particle set; no mode grows (``self_adjoint``, tested on jittered
    particles). The map couples particles up to two supports apart, so it is returned as
    a matrix over the real particles. A ghost's gradient is its source's, exact for the
    translated copies of periodic sides only (``periodic_only``).
    """
    n, i, j = p.n_real, p.row, p.col
    src = np.concatenate([np.arange(n), p.ghost_source])[j]  # the real particle j stands for
    K = p.tensor if p.tensor is not None else np.eye(p.dim) * p.conductivity[0]
    grad_w = (p.dw() / p.r)[:, None] * p.xij  # grad_i W_ij
    V = p.volume[j]
    pair = lambda values, cols: sp.csr_matrix((values, (i, cols)), shape=(n, n))
    # G_b u = sum_j V_j (u_src(j) - u_i) dW_b: gradient component b over the real particles
    G = [pair(V * grad_w[:, b], src) - sp.diags(p.per_row(V * grad_w[:, b])) for b in range(p.dim)]
    # divergence of the flux F = K g: sum_j V_j (F_i + F_src(j)) . grad_i W_ij, on the
    # wanted rows only (the product with G costs the divergence's entries times a support)
    keep = np.ones(len(i), bool) if p.wanted_rows is None else np.isin(i, p.wanted_rows)
    D_pair = [
        sp.csr_matrix(((V * grad_w[:, a])[keep], (i[keep], src[keep])), shape=(n, n))
        for a in range(p.dim)
    ]
    D_self = [
        sp.diags(np.bincount(i[keep], weights=(V * grad_w[:, a])[keep], minlength=n))
        for a in range(p.dim)
    ]
    A = sum(
        (sum(K[a, b] * (D_pair[a] + D_self[a]) for a in range(p.dim)) @ G[b]).tocsr()
        for b in range(p.dim)
    )
    scale = 1.0 / (p.density[:n] * p.heat_capacity[:n])
    return (sp.diags(scale) @ A).tocsr()
