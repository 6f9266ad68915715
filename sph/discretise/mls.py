"""Moving-least-squares interpolation: the field at points as a sparse linear map of its
values at scattered sources (Lancaster & Salkauskas 1981).

With weights w_j = W(|x_j - p|, h) of a kernel and the linear basis b_j = (1, (x_j - p) / h),

    u(p) = sum_j w_j b_j . M^-1 e_0 u_j,   M = sum_j w_j b_j b_j^T,

exact for fields linear in x (first-order consistent); with the quadratic basis (the
products (x_j - p)_a (x_j - p)_b / h^2 added) exact for quadratic fields. Probes use the
linear fit (``sph.discretise.probes``); the ghosts of a curved flux or robin wall take their image's
value from the quadratic one (``sph.discretise.ghosts``), whose O(h^3) error keeps the wall's flux
second order where the linear fit's O(h^2) left it first order.

``constrained_weights`` fits the quadratic under one linear condition at the point itself,
alpha p(x_w) + beta n . grad p(x_w) = r (a flux or robin wall: the wall particles of
``ghosts: wall`` take the fit's value p(x_w)); the weighted least squares with a
Lagrange multiplier (Lawson & Hanson 1974, ch. 20) gives, with y = M^-1 e_0,
z = M^-1 c, c = (alpha, beta n / h, 0, ...) and gamma = c . y / c . z,

    p(x_w) = sum_j w_j b_j . (y - gamma z) u_j + gamma r,

exact for quadratic fields that satisfy the condition.

``junction_weights`` fits a point p where materials meet (a probe on an interface, or at
a junction of several) with the leading terms of the field's expansion there (Kellogg
1975, Applicable Anal. 4, 101): about p, in polar coordinates (r, theta), a field that
satisfies div(k grad u) = 0 with k constant in each sector of the junction, u and the
normal flux k (1/r) du/dtheta continuous across each ray between sectors, is

    u = a + sum_lambda c_lambda r^lambda Phi_lambda(theta),
    Phi_lambda = A_s cos(lambda theta) + B_s sin(lambda theta) in sector s,

the exponents lambda > 0 those for which the 2m conditions on the (A_s, B_s) of the m
sectors have a solution (``junction_modes``: the zeros of the smallest singular value of
their matrix). The fit takes a and every mode of 0 < lambda < 2, the analogue of the
linear fit's 1 and x (error O(r^2) for a smooth field): across a straight interface
lambda = 1 twice, and the modes are the fields linear on either side with the
temperature and the normal flux continuous (each region's own linear fit, with the
interface conditions); at a junction of three regions the exponents move off 1 (at ISO
10211 case 2's point G, 0.798 and 1.202: the gradient is singular there, and no linear
fit of one region can follow it). The weighted least squares over the sources of the
junction's materials with the basis b_j = (1, (r_j / h)^lambda Phi_lambda(theta_j), ...)
gives

    u(p) = a = sum_j w_j b_j . M^-1 e_0 u_j,   M = sum_j w_j b_j b_j^T,

exact for every field that is a sum of these modes, so for every field linear in each
material that satisfies the interface conditions (it is a mode of lambda = 1). In 1D the
one mode is u = a + c x / k_side (k du/dx = c on both sides).
"""

from __future__ import annotations

import numpy as np
import scipy.optimize
import scipy.sparse as sp
from numba import njit

from sph.discretise.conditioning import condition_numbers
from sph.discretise.kernels import Kernel
from sph.discretise.neighbours import neighbour_lists
from sph.problem.errors import SpecError
from sph.problem.geometry import norm

CONDITION_LIMIT = 1e12  # a moment matrix M beyond this condition number has too few sources
MODE_GRID = 4000  # exponents scanned in (0, 2) for a junction's modes
MODE_TOLERANCE = 1e-8  # a mode's conditions singular to this (relative): the rays' angles
# are placed to 1e-10 rad


@njit(cache=True)
def _basis(d, degree):
    """The monomials of the offsets d / h up to ``degree`` (1: 1, d; 2: also d_a d_b, a <= b)."""
    n, dim = d.shape
    out = np.empty((n, 1 + dim + (dim * (dim + 1) // 2 if degree == 2 else 0)))
    for j in range(n):
        out[j, 0] = 1.0
        k = 1
        for a in range(dim):
            out[j, k] = d[j, a]
            k += 1
        if degree == 2:
            for a in range(dim):
                for b in range(a, dim):
                    out[j, k] = d[j, a] * d[j, b]
                    k += 1
    return out


@njit(cache=True)
def _moments(rows, basis, w, n_points):
    """M_p = sum_j w_j b_j b_j^T over the pairs j of point p = rows[j], summed in pair
    order (as np.add.at); the upper triangle, then mirrored (b_a b_b = b_b b_a exactly)."""
    m = basis.shape[1]
    M = np.zeros((n_points, m, m))
    for j in range(len(rows)):
        p = rows[j]
        for a in range(m):
            for b in range(a, m):
                M[p, a, b] += basis[j, a] * basis[j, b] * w[j]
    for p in range(n_points):
        for a in range(m):
            for b in range(a):
                M[p, a, b] = M[p, b, a]
    return M


def _pairs(points, sources, radius, groups=None):
    """(rows, cols, d): every point-source pair within ``radius`` (one per point, or one for
    all), d = x_source - x_point; with ``groups`` = (group of each point, group of each
    source), only the pairs of one group."""
    if np.ndim(radius) == 1:
        indptr, cols = neighbour_lists(
            points, sources, radius, exclude_self=False, source_radius=np.zeros(len(sources))
        )
    else:
        indptr, cols = neighbour_lists(points, sources, radius, exclude_self=False)
    rows = np.repeat(np.arange(len(points)), np.diff(indptr))
    cols = cols.astype(np.int64)
    if groups is not None:
        same = groups[0][rows] == groups[1][cols]
        rows, cols = rows[same], cols[same]
    return rows, cols, sources[cols] - points[rows]


def mls_weights(
    points: np.ndarray,
    sources: np.ndarray,
    kernel: Kernel,
    h: float | np.ndarray,
    names=None,
    key: str = "probes",
    groups=None,
    degree: int = 1,
    fallback: bool = False,
) -> sp.csr_matrix:
    """W (len(points), len(sources)) with u(points) = W u(sources): the MLS fit of the
    module docstring (linear, or with ``degree`` 2 quadratic: exact for quadratic fields)
    over the sources within the kernel support of each point (with
    ``groups`` = (group of each point, group of each source), only the sources of the
    point's group: a fit that does not straddle a material interface, where the field has a
    kink). A point with too few sources for the fit is a SpecError on ``key``
    (``probes.<name>``), or, with ``fallback``, fitted one degree lower. ``h`` may be one
    per point (graded particles: the support and the basis scale of each point's own)."""
    dim = sources.shape[1]
    per_point = np.ndim(h) == 1
    if per_point:
        h = np.asarray(h, dtype=float)
    rows, cols, d = _pairs(points, sources, kernel.support * h, groups)
    h_pair = h[rows] if per_point else h  # type: ignore[index]
    w = kernel.w(norm(d), h_pair, dim)
    basis = _basis(d / (h_pair[:, None] if per_point else h_pair), degree)
    m = basis.shape[1]
    M = _moments(rows, basis, w, len(points))
    count = np.bincount(rows, minlength=len(points))
    bad = (count < m) | ~(condition_numbers(M, CONDITION_LIMIT) < CONDITION_LIMIT)
    if np.any(bad) and fallback and degree > 1:
        M[bad] = np.eye(m)  # solved, then replaced by the lower-degree fit
    if np.any(bad) and not (fallback and degree > 1):
        first = int(np.argmax(bad))
        where = f"{key}.{names[first]}" if names is not None else key
        raise SpecError(
            where,
            "too few particles within the kernel support of "
            f"{'this point' if names is not None else points[first].tolist()} "
            "to fit the field",
        )
    e0 = np.linalg.solve(M, np.broadcast_to(np.eye(m)[0], (len(points), m))[..., None])[..., 0]
    weight = w * np.einsum("pk,pk->p", basis, e0[rows])
    W = sp.csr_matrix((weight, (rows, cols)), shape=(len(points), len(sources)))
    if np.any(bad) and fallback and degree > 1:
        lower = mls_weights(
            points[bad],
            sources,
            kernel,
            h[bad] if per_point else h,  # type: ignore[index]
            None,
            key,
            None if groups is None else (groups[0][bad], groups[1]),
            degree - 1,
            fallback,
        )
        keep = sp.diags((~bad).astype(float))
        W = (
            keep @ W
            + sp.csr_matrix(
                (np.ones(bad.sum()), (np.flatnonzero(bad), np.arange(bad.sum()))),
                shape=(len(points), bad.sum()),
            )
            @ lower
        ).tocsr()
    return W


def constrained_weights(
    points: np.ndarray,
    normals: np.ndarray,
    alpha: np.ndarray,
    beta: np.ndarray,
    sources: np.ndarray,
    kernel: Kernel,
    h: float,
    groups=None,
) -> tuple[sp.csr_matrix, np.ndarray, np.ndarray]:
    """(W, gamma, bad): the value p(points) = W u(sources) + gamma r of the quadratic MLS fit
    constrained by alpha p + beta n . grad p = r at each point (module docstring), and the
    points with too few sources for the quadratic (their rows are left empty)."""
    dim = sources.shape[1]
    rows, cols, d = _pairs(points, sources, kernel.support * h, groups)
    w = kernel.w(norm(d), h, dim)
    basis = _basis(d / h, 2)
    m = basis.shape[1]
    M = _moments(rows, basis, w, len(points))
    count = np.bincount(rows, minlength=len(points))
    bad = (count < m) | ~(condition_numbers(M, CONDITION_LIMIT) < CONDITION_LIMIT)
    M[bad] = np.eye(m)
    c = np.zeros((len(points), m))
    c[:, 0] = alpha
    c[:, 1 : 1 + dim] = beta[:, None] * normals / h
    y = np.linalg.solve(M, np.broadcast_to(np.eye(m)[0], (len(points), m))[..., None])[..., 0]
    z = np.linalg.solve(M, c[..., None])[..., 0]
    gamma = np.einsum("pk,pk->p", c, y) / np.einsum("pk,pk->p", c, z)
    gamma[bad] = 0.0
    v = y - gamma[:, None] * z
    weight = w * np.einsum("pk,pk->p", basis, v[rows])
    weight[bad[rows]] = 0.0
    W = sp.csr_matrix((weight, (rows, cols)), shape=(len(points), len(sources)))
    W.eliminate_zeros()
    return W, gamma, bad


def _junction_matrix(lam: np.ndarray, sectors) -> np.ndarray:
    """The conditions on (A_0, B_0, A_1, ...) of the modes of exponents ``lam`` (one
    matrix each): u and k dPhi/dtheta continuous across the ray at the end of each sector
    (the flux rows scaled by the larger k)."""
    m = len(sectors)
    out = np.zeros((len(lam), 2 * m, 2 * m))
    for i, (_start, end, ki) in enumerate(sectors):
        j = (i + 1) % m
        start_j, kj = sectors[j][0], sectors[j][2]  # each sector in its own angles
        scale = max(ki, kj)
        for col, angle, sign, kk in ((2 * i, end, 1.0, ki), (2 * j, start_j, -1.0, kj)):
            c, s = np.cos(lam * angle), np.sin(lam * angle)
            out[:, 2 * i, col] += sign * c
            out[:, 2 * i, col + 1] += sign * s
            out[:, 2 * i + 1, col] -= sign * kk * s / scale
            out[:, 2 * i + 1, col + 1] += sign * kk * c / scale
    return out


def junction_modes(sectors) -> list[tuple[float, np.ndarray]]:
    """The modes r^lambda Phi(theta) of 0 < lambda < 2 of a 2D junction (module docstring;
    ``sectors`` from ``sph.discretise.interfaces.sectors_at``): (lambda, (A_s, B_s) of each
    sector as an (m, 2) array) each, lambda repeated with its multiplicity. The smallest
    singular value of the conditions' matrix over its largest is scanned at MODE_GRID
    exponents, each local minimum refined (Brent) and kept where it falls below
    MODE_TOLERANCE; lambda = 1 is taken exactly where it is a zero (a straight
    interface, and every field linear on each side that satisfies the conditions)."""
    ratio = lambda lam: (lambda s: s[:, -1] / s[:, 0])(  # noqa: E731
        np.linalg.svd(_junction_matrix(np.atleast_1d(lam), sectors), compute_uv=False)
    )
    grid = np.linspace(0.0, 2.0, MODE_GRID + 1)[1:-1]
    values = ratio(grid)
    roots = [1.0] if ratio(1.0)[0] < MODE_TOLERANCE else []
    for g in np.flatnonzero((values[1:-1] <= values[:-2]) & (values[1:-1] <= values[2:])) + 1:
        found = scipy.optimize.minimize_scalar(
            lambda lam: ratio(lam)[0],
            bounds=(grid[g - 1], grid[g + 1]),
            method="bounded",
            options={"xatol": 1e-14},
        )
        if found.fun < MODE_TOLERANCE and not any(abs(found.x - r) < 1e-6 for r in roots):
            roots.append(float(found.x))
    out = []
    for lam in sorted(roots):
        _u, sigma, vt = np.linalg.svd(_junction_matrix(np.array([lam]), sectors)[0])
        for v in vt[sigma < MODE_TOLERANCE * sigma[0]]:
            out.append((lam, v.reshape(-1, 2)))
    return out


def junction_weights(
    point: np.ndarray,
    sectors,
    sources: np.ndarray,
    k_sources: np.ndarray,
    kernel: Kernel,
    h: float,
) -> tuple[np.ndarray, np.ndarray] | None:
    """(columns, weights) with u(point) = sum weights u(sources[columns]): the fit of the
    module docstring at one point where materials meet, ``sectors`` the materials about it
    (``sph.discretise.interfaces.sectors_at``), ``k_sources`` the k of each source (its
    material). Only the sources within the kernel support whose k is that of the sector
    (1D: the side) they lie in take part. None where they are too few for the fit (the
    moment matrix singular beyond CONDITION_LIMIT)."""
    dim = len(point)
    _rows, cols, d = _pairs(point[None, :], sources, kernel.support * h)
    k = k_sources[cols]
    if dim == 1:
        kl, kr = sectors[0]
        side = np.where(d[:, 0] < 0, kl, kr)
        mine = k == side
        basis = np.stack([np.ones(mine.sum()), d[mine, 0] / (h * side[mine])], axis=1)
    else:
        start = np.array([s[0] for s in sectors])
        theta = start[0] + np.mod(np.arctan2(d[:, 1], d[:, 0]) - start[0], 2 * np.pi)
        sector = np.clip(np.searchsorted(start, theta, side="right") - 1, 0, len(sectors) - 1)
        mine = k == np.array([s[2] for s in sectors])[sector]
        r, theta, sector = norm(d[mine]) / h, theta[mine], sector[mine]
        columns = [np.ones(mine.sum())]
        for lam, ab in junction_modes(sectors):
            columns.append(
                r**lam * (ab[sector, 0] * np.cos(lam * theta) + ab[sector, 1] * np.sin(lam * theta))
            )
        basis = np.stack(columns, axis=1)
    cols, d = cols[mine], d[mine]
    w = kernel.w(norm(d), h, dim)
    M = (basis * w[:, None]).T @ basis
    if not condition_numbers(M[None], CONDITION_LIMIT)[0] < CONDITION_LIMIT:
        return None
    return cols, w * (basis @ np.linalg.solve(M, np.eye(len(M))[0]))
