"""The rate du/dt = A(x) u + b(x, t) of moving particles at one stage, without a matrix.

``sph.discretise.system.assemble`` builds A as a scipy CSR matrix: the ghosts, the
neighbour lists, the pair weights, the ghosts folded into A and b, the heat-flow map. A
stage of a moving run (``sph.motion.lagrangian``) needs only the product A u + b at the
stage's positions, once; here it is computed directly:

1. the box's mirror ghosts at the current positions (``mirror_state``: the same images,
   in the same order, as ``sph.discretise.ghosts.mirror_ghosts``, with their rule
   u_g = scale_g u_src(g) + offset_g(t), the offsets from the wall data at t);
2. one compiled pass (``_stage_pairs``): the real particles and their ghosts binned into
   cells of half the support radius (a counting sort, as ``sph.discretise.neighbours``),
   each pair of points within the support taken once, in cell order, its weights w_ij
   and w_ji evaluated as the operator's ``weights`` evaluate them, and summed into

       du_i/dt = sum_j w_ij (u_j - u_i)  (+ s_i / (rho_i C_i)),

   u_j a ghost's value by its rule: this is A u + b with the ghosts folded in
   (``sph.discretise.assembly``), and A_ii = -sum_j w_ij plus the terms w_ig scale_g
   of the ghosts g of i itself. ``laplace_naive`` sums its self term diag_i u_i +
   sum_j w_ij u_j. ``corrected`` (``_stage_corrected``) takes each real particle's pairs
   in turn and solves its moment systems from them, as the operator does.

Nothing is stored per pair. The sums run over the pairs in another order than the
assembled CSR product, so the two agree to round-off (tests/sph/test_fused.py: within
1e-14 of the largest sum_j |w_ij u_j| + |b_i|, 1e-12 of the largest rate).

Covered (``fused_rates`` returns None otherwise, and the run assembles): a box (no shape)
with ``ghosts: mirror``, uniform particles, the operators of ``OPERATORS_FUSED`` and the
kernels of ``KERNEL_CODES``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from sph.discretise import kernels as K
from sph.discretise import operators as O
from sph.discretise.conditioning import SCREEN_MARGIN
from sph.discretise.ghosts import auto_layers
from sph.discretise.neighbours import SUBCELLS
from sph.problem.errors import SpecError
from sph.problem.method_keys import Method
from sph.problem.spec import Problem, sides_of
from sph.problem.validate import shown

# the operators computed here, by their weights function: their code in the kernels
OPERATORS_FUSED = {
    O.laplace_naive: 0,
    O.laplace: 1,
    O.gradient: 2,
    O.brookshaw_tensor: 3,
    O.corrected: 4,
}
NAIVE, LAPLACE, GRADIENT, TENSOR, CORRECTED = range(5)
# the kernels compiled here, by their profile: the code of ``_profile``
KERNEL_CODES = {
    K._cubic_spline: 0,
    K._quintic_spline: 1,
    K._wendland_c2: 2,
    K._wendland_c4: 3,
    K._gaussian: 4,
    K._muller: 5,
}


def unfused_reason(problem: Problem, method: Method) -> str | None:
    """Why a stage of this run is assembled, not fused (None: it is fused)."""
    from sph.discretise.kernels import KERNELS
    from sph.discretise.operators import OPERATORS

    if problem.shape is not None:
        return "a shape's ghosts (a fit over several particles)"
    if method.ghosts != "mirror":
        return f"ghosts: {method.ghosts}"
    if method.resolution is not None and not method.resolution.uniform:
        return "graded particles"
    if method.pair_conductivity != "harmonic":
        return f"pair_conductivity: {method.pair_conductivity}"
    if OPERATORS[method.operator].weights not in OPERATORS_FUSED:
        return f"operator {method.operator} has no compiled stage"
    if KERNELS[method.kernel].profile not in KERNEL_CODES:
        return f"kernel {method.kernel} has no compiled profile"
    return None


@dataclass(frozen=True)
class GhostState:
    """A box's mirror ghosts at one stage: positions, source, u_g = scale u_src + offset."""

    x: np.ndarray
    source: np.ndarray
    scale: np.ndarray
    offset: np.ndarray


def mirror_state(
    problem: Problem, x: np.ndarray, conductivity: np.ndarray, reach: float, t: float
) -> GhostState:
    """The mirror ghosts of the points ``x`` of a box (``sph.discretise.ghosts.mirror_ghosts``:
    the same images in the same order, by repeated reflection), their rule and their
    offsets at time t: a ghost of point p (real or ghost) has scale factor s_p and offset
    factor offset_p + coefficient datum, the condition's rule at the wall point between
    them, its datum there (at the nearest point of the side where it is not finite)."""
    n_real, dim = x.shape
    # the ghosts so far (the points are the real particles, then these), grown per axis
    gx, source = np.zeros((0, dim)), np.zeros(0, np.int64)
    scale, offset = np.zeros(0), np.zeros(0)
    for axis, (lo, hi) in enumerate(problem.domain):
        if reach > hi - lo:
            raise SpecError(
                "nx",
                f"the kernel support ({reach:g}) is wider than the domain "
                f"along {'xyz'[axis]} ({hi - lo:g}); refine nx or lower h_factor",
            )
        real_sides = _near_sides(x[:, axis], lo, hi, reach)
        ghost_sides = _near_sides(gx[:, axis], lo, hi, reach)
        new = []
        for (index, wall, sign), near, near_g in zip(
            ((2 * axis, lo, 1.0), (2 * axis + 1, hi, -1.0)), real_sides, ghost_sides
        ):
            condition = problem.boundary[sides_of(dim)[index]]
            image = np.concatenate([x[near], gx[near_g]])  # the points near, in order
            src = np.concatenate([near, source[near_g]])
            s_near = np.concatenate([np.ones(len(near)), scale[near_g]])
            o_near = np.concatenate([np.zeros(len(near)), offset[near_g]])
            if condition.periodic:
                image[:, axis] += sign * (hi - lo)
                new.append((image, src, s_near, o_near))
                continue
            dn = sign * (image[:, axis] - wall)
            foot = image.copy()
            foot[:, axis] = wall  # the wall point between the point and its image
            image[:, axis] = 2 * wall - image[:, axis]
            k = conductivity[src]
            inside = np.clip(foot, [a for a, _ in problem.domain], [b for _, b in problem.domain])
            inside[:, axis] = wall
            patch = condition.select(inside)
            factor, add = np.empty(len(src)), np.empty(len(src))
            for p, part in enumerate(condition.patches):
                at = patch == p if len(condition.patches) > 1 else slice(None)
                f, c = part.rule(dn[at], k[at])
                datum = _datum(part, foot[at], inside[at], t)
                factor[at], add[at] = f, c * datum
            new.append((image, src, factor * s_near, factor * o_near + add))
        gx = np.concatenate([gx] + [image for image, *_ in new])
        source = np.concatenate([source] + [src for _, src, *_ in new])
        scale = np.concatenate([scale] + [s for *_, s, _ in new])
        offset = np.concatenate([offset] + [o for *_, o in new])
    return GhostState(gx, source, scale, offset)


@njit(cache=True)
def _near_sides(column, lo, hi, reach):
    """The points within ``reach`` of each side of an axis (0 <= d < reach, d = x - lo and
    hi - x), in order: what ``mirror_ghosts`` selects, in one pass."""
    n = len(column)
    low, high = np.empty(n, np.int64), np.empty(n, np.int64)
    a = b = 0
    for i in range(n):
        d = column[i] - lo
        if d >= 0 and d < reach:
            low[a] = i
            a += 1
        d = -(column[i] - hi)
        if d >= 0 and d < reach:
            high[b] = i
            b += 1
    return low[:a], high[:b]


def _datum(condition, points: np.ndarray, inside: np.ndarray, t: float) -> np.ndarray:
    """The condition's datum at the wall points, at ``inside`` where it is not finite there
    (``sph.discretise.ghosts.WallData.values``)."""
    if condition.datum is None:
        return np.zeros(len(points))
    if condition.datum.constant is not None:
        return np.full(len(points), condition.datum.constant)
    out = condition.data(points, t)
    bad = ~np.isfinite(out)
    if bad.any():
        out[bad] = condition.data(inside[bad], t)
        if not np.all(np.isfinite(out)):
            raise SpecError(
                f"boundary.{condition.datum_key}",
                f"{shown(condition.datum.text)} is not finite on the wall at t = {t:g}",
            )
    return out


class FusedRates:
    """du/dt = A(x) u + b(x, t) at a stage, and the diagonal of A (module docstring)."""

    def __init__(self, problem: Problem, method: Method, dx: float, volume: np.ndarray):
        from sph.discretise.kernels import KERNELS
        from sph.discretise.operators import OPERATORS

        kernel = KERNELS[method.kernel]
        self.problem, self.dim = problem, problem.dim
        self.h = method.h_factor * dx
        self.radius = kernel.support * self.h
        layers = method.ghost_layers or auto_layers(self.radius, dx)
        self.reach = min(layers * dx, self.radius)
        self.op = OPERATORS_FUSED[OPERATORS[method.operator].weights]
        self.kernel = KERNEL_CODES[kernel.profile]
        sigma = kernel.sigma(self.dim)
        self.scale0 = sigma / self.h**self.dim
        self.scale1 = sigma / self.h ** (self.dim + 1)
        self.w_dx = float(kernel.w(np.array([dx]), self.h, self.dim)[0])  # the shift's W(dx)
        self.scale2 = sigma / self.h ** (self.dim + 2)
        # laplace_naive's self term lambda_i V_i Laplacian(W)(0)
        self.lap0 = float(kernel.laplacian(np.zeros(1), self.h, self.dim)[0])
        self.volume = volume
        comps = O._sym_components(self.dim)
        self.comps = np.array(comps, dtype=np.int64)
        K3 = np.zeros((3, 3))
        tensor = problem.K
        if tensor is not None:
            K3[: self.dim, : self.dim] = tensor
            target = [tensor[a, b] * (1.0 if a == b else 2.0) for a, b in comps]
        else:
            target = [1.0 if a == b else 0.0 for a, b in comps]
        self.tensor, self.K3 = tensor is not None, K3
        self.target = np.array(target)
        # a homogeneous material's k, rho, C, evaluated (and checked) once
        self._constant = problem.material(np.zeros((1, self.dim))) if problem.homogeneous else None
        self.uniform = 0.0  # the constant factor of w_ij = w_ji (_weight_uniform), or 0
        if self._constant is not None and np.all(volume == volume[0]):
            k, rho, C = (float(v[0]) for v in self._constant)
            V = float(volume[0])
            if self.op == GRADIENT:  # 4 V_j / (rho_i C_i) k_i k_j / (k_i + k_j)
                self.uniform = 4 * V / (rho * C) * (k * k / (k + k))
            elif self.op == LAPLACE:  # lambda_i V_j (rho_i + rho_j) / (2 rho_i)
                self.uniform = k / (rho * C) * V * ((rho + rho) / (2 * rho))
            elif self.op == NAIVE:
                self.uniform = k / (rho * C) * V

    def material(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k, rho, C at the positions x (``Problem.material``)."""
        if self._constant is None:
            return self.problem.material(x)
        k, rho, C = (np.full(len(x), v[0]) for v in self._constant)
        return k, rho, C

    def __call__(self, x: np.ndarray, u: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(du/dt, diag A) at positions ``x`` (in the box) and values ``u`` at time t."""
        problem, n = self.problem, len(x)
        k, rho, C = self.material(x)
        ghosts = mirror_state(problem, x, k, self.reach, t)
        rate, diag = np.empty(n), np.empty(n)
        common = (
            x,
            ghosts.x,
            u,
            ghosts.source,
            ghosts.scale,
            ghosts.offset,
            self.volume,
            k,
            rho,
            C,
        )
        common += (self.radius, self.h, self.scale1)
        if self.op != CORRECTED:
            _stage_pairs(
                self.op, self.kernel, self.dim, *common, self.scale2, self.lap0, self.tensor,
                self.K3, self.uniform, rate, diag,
            )  # fmt: skip
        else:
            d, m = self.dim, len(self.comps)
            B, M = np.empty((n, d, d)), np.empty((n, m, m))
            flags = np.zeros(n, np.int64)
            _stage_corrected(
                d, self.kernel, *common, self.comps, self.target, self.tensor,
                O.FULL_RANK_LIMIT / SCREEN_MARGIN, rate, diag, B, M, flags,
            )  # fmt: skip
            for bit, matrices, what in ((1, B, "gradient moment"), (2, M, "second-moment")):
                flagged = (flags & bit) != 0  # refused as the assembled operator refuses them
                if flagged.any():
                    O._require_full_rank(matrices[flagged], what)
        if problem.source is not None:
            rate += problem.source_values(x, t) / (rho * C)
        return rate, diag

    def shift(
        self, x: np.ndarray, u: np.ndarray, t: float, distance: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """The Fickian shift of ``sph.motion.shifting.shift`` at positions x (in the box)
        and values u at time t, ``distance`` = |v|_max dt, in one compiled pass over each
        particle's pairs: (shifted positions, the field carried to them)."""
        from sph.motion import shifting as S

        k = self.material(x)[0]
        ghosts = mirror_state(self.problem, x, k, self.radius, t)  # the support's ghosts
        n, dim = x.shape
        delta, grad_u = np.empty((n, dim)), np.empty((n, dim))
        shift_data = (self.scale0, self.scale1, self.w_dx, S.SHIFT_R, S.SHIFT_N)
        shift_data += (-S.SHIFT_A * self.h * distance, S.SHIFT_CAP * self.h)
        _shift_rows(
            self.kernel, dim, x, ghosts.x, u, ghosts.source, ghosts.scale, ghosts.offset,
            self.volume, self.radius, self.h, shift_data, delta, grad_u,
        )  # fmt: skip
        return x + delta, u + np.sum(delta * grad_u, axis=1)


def fused_rates(problem: Problem, method: Method, dx: float, volume: np.ndarray):
    """The stage evaluator of this run, or None where a stage is assembled
    (``unfused_reason``)."""
    if unfused_reason(problem, method) is not None:
        return None
    return FusedRates(problem, method, dx, volume)


# -- compiled ---------------------------------------------------------------------------


@njit(cache=True, inline="always")
def _truncated(q, power, c, a):
    """f' and f'' of c (a - q)_+^power, power 3 or 5 (``kernels._truncated_powers``)."""
    s = max(a - q, 0.0)
    if power == 3:
        return -(c * 3) * (s * s), (c * 6) * s
    s2 = s * s
    return -(c * 5) * (s2 * s2), (c * 20) * (s2 * s)


@njit(cache=True, inline="always")
def _profile(kernel, q, dim):
    """(f'(q), Laplacian of f(|x|)) of the kernel profile (``sph.discretise.kernels``)."""
    if kernel == 0 or kernel == 1:  # cubic and quintic B-splines
        if kernel == 0:
            d1, e1 = _truncated(q, 3, 1 / 6, 2.0)
            d2, e2 = _truncated(q, 3, -4 / 6, 1.0)
            df, d2f = 0.0 + d1 + d2, 0.0 + e1 + e2
        else:
            d1, e1 = _truncated(q, 5, 1.0, 3.0)
            d2, e2 = _truncated(q, 5, -6.0, 2.0)
            d3, e3 = _truncated(q, 5, 15.0, 1.0)
            df, d2f = 0.0 + d1 + d2 + d3, 0.0 + e1 + e2 + e3
    elif kernel == 2:  # Wendland C2
        s = 1.0 - q / 2
        df = -5 * q * s**3
        d2f = -5 * s**2 * (1 - 2 * q)
    elif kernel == 3:  # Wendland C4
        s = 1.0 - q / 2
        df = -14 / 3 * q * s**5 * (1 + 5 * q / 2)
        d2f = -14 / 3 * s**4 * (1 + 2 * q - 35 * q**2 / 4)
    elif kernel == 4:  # Gaussian
        f = math.exp(-(q**2))
        df = -2 * q * f
        d2f = (4 * q**2 - 2) * f
    else:  # Mueller: the Laplacian is given
        if dim == 1:
            return -3 * (1 - q) ** 2, 6 * (1 - q)
        if dim == 2:
            return q / 2 - q**2 / 3 - 1 / (6 * q), 1 - q
        return -1.5 * q**2 + 2 * q - 1 / (2 * q**2), 6 * (1 - q)
    if q > 0:
        return df, d2f + (dim - 1) * df / q
    return df, dim * d2f


@njit(cache=True, inline="always")
def _cell_of(p, lo, inv_size, ncell):
    return (
        min(max(int((p[0] - lo[0]) * inv_size), 0), ncell[0] - 1),
        min(max(int((p[1] - lo[1]) * inv_size), 0), ncell[1] - 1),
        min(max(int((p[2] - lo[2]) * inv_size), 0), ncell[2] - 1),
    )


@njit(cache=True)
def _invert(a, inverse, m, w):
    """inverse = a^-1 (m x m) by Gauss-Jordan with partial pivoting (``w``: m x 2m work
    space); the Frobenius bound ||a||_F ||a^-1||_F (``sph.discretise.conditioning``), inf
    where a pivot is zero."""
    norm = 0.0
    for i in range(m):
        for j in range(m):
            w[i, j] = a[i, j]
            w[i, m + j] = 1.0 if i == j else 0.0
            norm += a[i, j] * a[i, j]
    for c in range(m):
        p = c
        for i in range(c + 1, m):
            if abs(w[i, c]) > abs(w[p, c]):
                p = i
        if w[p, c] == 0.0:
            return np.inf
        for j in range(2 * m):
            w[c, j], w[p, j] = w[p, j], w[c, j]
        pivot = w[c, c]
        for j in range(2 * m):
            w[c, j] /= pivot
        for i in range(m):
            if i != c:
                f = w[i, c]
                for j in range(2 * m):
                    w[i, j] -= f * w[c, j]
    total = 0.0
    for i in range(m):
        for j in range(m):
            inverse[i, j] = w[i, m + j]
            total += inverse[i, j] * inverse[i, j]
    return math.sqrt(norm * total)


@njit(cache=True)
def _bin(points, radius, dim):
    """Cells of at least radius / SUBCELLS over ``points`` (n, 3) and a counting sort of
    the points by cell (``sph.discretise.neighbours.neighbour_lists``): (lo, inv_size,
    ncell, start, order), the points of cell c at order[start[c]:start[c + 1]]."""
    n_all = points.shape[0]
    lo, hi = points[0].copy(), points[0].copy()
    for j in range(1, n_all):
        for a in range(3):
            lo[a] = min(lo[a], points[j, a])
            hi[a] = max(hi[a], points[j, a])
    cell = radius / SUBCELLS
    ncell = np.ones(3, np.int64)
    cap = max(1, int(round(n_all ** (1.0 / dim)))) * 2
    size = 0.0
    for a in range(dim):
        ncell[a] = min(max(1, int(math.floor((hi[a] - lo[a]) / cell))), cap)
        size = max(size, (hi[a] - lo[a]) / ncell[a])
    inv_size = 1.0 / max(size, cell)
    total = ncell[0] * ncell[1] * ncell[2]
    cellof = np.empty(n_all, np.int64)
    start = np.zeros(total + 1, np.int64)
    for j in range(n_all):
        c = _cell_of(points[j], lo, inv_size, ncell)
        cellof[j] = (c[0] * ncell[1] + c[1]) * ncell[2] + c[2]
        start[cellof[j] + 1] += 1
    for q in range(total):
        start[q + 1] += start[q]
    fill = start[:-1].copy()
    order = np.empty(n_all, np.int64)
    for j in range(n_all):
        order[fill[cellof[j]]] = j
        fill[cellof[j]] += 1
    return lo, inv_size, ncell, start, order


@njit(cache=True, inline="always")
def _runs(c, ncell, dim):
    """The blocks of cells within SUBCELLS of cell c, as runs of consecutive cells: the
    outer ranges (a0, a1) and, per block, the run along the last axis (``_run``)."""
    reach = SUBCELLS
    a0 = (max(c[0] - reach, 0), min(c[0] + reach + 1, ncell[0])) if dim >= 2 else (0, 1)
    a1 = (max(c[1] - reach, 0), min(c[1] + reach + 1, ncell[1])) if dim == 3 else (0, 1)
    return a0, a1


@njit(cache=True, inline="always")
def _run(c, x0, x1, ncell, start, dim):
    """The sorted points of the run of cells at outer position (x0, x1) around cell c."""
    reach = SUBCELLS
    if dim == 3:
        base = (x0 * ncell[1] + x1) * ncell[2]
        return start[base + max(c[2] - reach, 0)], start[base + min(c[2] + reach + 1, ncell[2])]
    if dim == 2:
        base = x0 * ncell[1]
        return start[base + max(c[1] - reach, 0)], start[base + min(c[1] + reach + 1, ncell[1])]
    return start[max(c[0] - reach, 0)], start[min(c[0] + reach + 1, ncell[0])]


@njit(cache=True)
def _points(x, ghost_x):
    """The real particles' and then the ghosts' positions, (n_all, 3) (zeros beyond dim)."""
    n, dim = x.shape
    out = np.zeros((n + len(ghost_x), 3))
    for i in range(n):
        for a in range(dim):
            out[i, a] = x[i, a]
    for g in range(len(ghost_x)):
        for a in range(dim):
            out[n + g, a] = ghost_x[g, a]
    return out


@njit(cache=True)
def _sorted(
    points, order, u, ghost_source, ghost_scale, ghost_offset, volume, conductivity, density,
    capacity,
):  # fmt: skip
    """The points' data in cell order, a row each: positions (3, n) and (u, V, k, rho,
    rho C) (5, n); a ghost's u by its rule, scale u_src + offset, its material and volume
    its source's."""
    n_all, n_real = len(order), len(u)
    X = np.empty((3, n_all))
    data = np.empty((5, n_all))
    for s in range(n_all):
        j = order[s]
        X[0, s], X[1, s], X[2, s] = points[j, 0], points[j, 1], points[j, 2]
        if j < n_real:
            i = j
            data[0, s] = u[i]
        else:
            g = j - n_real
            i = ghost_source[g]
            data[0, s] = ghost_scale[g] * u[i] + ghost_offset[g]
        data[1, s], data[2, s], data[3, s] = volume[i], conductivity[i], density[i]
        data[4, s] = density[i] * capacity[i]
    return X, data


@njit(cache=True, error_model="numpy")
def _weights(op, kernel, dim, r, d0, d1, d2, inv_h, scale1, scale2, eta2, tensor, K3, data, s, t):
    """(w_st, w_ts) of the pair of sorted points s and t at distance r, x_s - x_t =
    (d0, d1, d2), ``data`` the points' (u, V, k, rho, rho C): the operator's weights
    (``sph.discretise.operators``) of the pair read both ways."""
    dwq, lapq = _profile(kernel, r * inv_h, dim)
    Vs, ks, rhos, rcs = data[1, s], data[2, s], data[3, s], data[4, s]
    Vt, kt, rhot, rct = data[1, t], data[2, t], data[3, t], data[4, t]
    if op == GRADIENT:
        common = ks * kt / (ks + kt) * (-r * (scale1 * dwq)) / (r * r + eta2)
        return 4 * Vt / rcs * common, 4 * Vs / rct * common
    lap = scale2 * lapq
    if op == LAPLACE:
        return (
            ks / rcs * Vt * ((rhos + rhot) / (2 * rhos)) * lap,
            kt / rct * Vs * ((rhot + rhos) / (2 * rhot)) * lap,
        )
    if op == NAIVE:
        return ks / rcs * Vt * lap, kt / rct * Vs * lap
    # brookshaw_tensor: [(d + 2) e . K e - tr K] F, K = k_ij I for a scalar k
    e0, e1, e2 = d0 / r, d1 / r, d2 / r
    if tensor:
        eKe, trace = 0.0, 0.0
        for a in range(dim):
            ea = e0 if a == 0 else (e1 if a == 1 else e2)
            trace += K3[a, a]
            for b in range(dim):
                eb = e0 if b == 0 else (e1 if b == 1 else e2)
                eKe += ea * K3[a, b] * eb
    else:
        kij = 2 * ks * kt / (ks + kt)
        eKe = (e0 * e0 + e1 * e1 + e2 * e2) * kij
        trace = dim * kij
    common = ((dim + 2) * eKe - trace) * (-r * (scale1 * dwq)) / (r * r + eta2)
    return Vt / rcs * common, Vs / rct * common


@njit(cache=True, inline="always", error_model="numpy")
def _weight_uniform(op, kernel, dim, r, inv_h, scale1, scale2, eta2, c):
    """w_ij = w_ji of a pair at distance r for one material and one volume: c K(r), with
    c the weights' constant factor (``FusedRates``) in the order the operator takes it."""
    dwq, lapq = _profile(kernel, r * inv_h, dim)
    if op == GRADIENT:
        return c * (-r * (scale1 * dwq)) / (r * r + eta2)
    return c * (scale2 * lapq)


@njit(cache=True, inline="always", error_model="numpy")
def _pass(op, kernel, dim, X0, X1, X2, U, data, grid, terms, acc, wsum, work):
    """The pairs of sorted points s < t within the support, each once: for each s, the
    candidates of its cells gathered without a branch (the index written, the count
    raised where r^2 < R^2), then their weights w_st and w_ts, then their sums into s
    and t (``_stage_pairs``)."""
    lo, inv_size, ncell, start = grid
    r2max, radius, inv_h, scale1, scale2, eta2, tensor, K3, uniform, keep = terms
    near, near_r2, w_st, w_ts = work
    for si in range(len(U)):
        s = np.uint64(si)
        c = _cell_of((X0[s], X1[s], X2[s]), lo, inv_size, ncell)
        a0, a1 = _runs(c, ncell, dim)
        us, xs0, xs1, xs2 = U[s], X0[s], X1[s], X2[s]
        k = 0
        for x0 in range(a0[0], a0[1]):
            for x1 in range(a1[0], a1[1]):
                first, last = _run(c, x0, x1, ncell, start, dim)
                for t in range(np.uint64(max(first, si + 1)), np.uint64(last)):
                    d0 = xs0 - X0[t]
                    r2 = d0 * d0
                    if dim >= 2:
                        d1 = xs1 - X1[t]
                        r2 += d1 * d1
                    if dim == 3:
                        d2 = xs2 - X2[t]
                        r2 += d2 * d2
                    near[k] = t
                    near_r2[k] = r2
                    k += r2 < r2max
        for p in range(k):
            r = math.sqrt(near_r2[p])
            if uniform != 0.0:
                w = _weight_uniform(op, kernel, dim, r, inv_h, scale1, scale2, eta2, uniform)
                w_st[p] = w_ts[p] = w if r < radius else 0.0
            else:
                t = near[p]
                a, b = _weights(
                    op, kernel, dim, r, xs0 - X0[t], xs1 - X1[t], xs2 - X2[t], inv_h, scale1,
                    scale2, eta2, tensor, K3, data, s, t,
                )  # fmt: skip
                w_st[p] = a if r < radius else 0.0
                w_ts[p] = b if r < radius else 0.0
        acc_s, wsum_s = 0.0, 0.0
        for p in range(k):
            t = near[p]
            ut = U[t]
            acc_s += w_st[p] * (ut - keep * us)
            wsum_s += w_st[p]
            acc[t] += w_ts[p] * (us - keep * ut)
            wsum[t] += w_ts[p]
        acc[s] += acc_s
        wsum[s] += wsum_s


@njit(cache=True, error_model="numpy")
def _stage_pairs(
    op,
    kernel,
    dim,
    x,
    ghost_x,
    u,
    ghost_source,
    ghost_scale,
    ghost_offset,
    volume,
    conductivity,
    density,
    capacity,
    radius,
    h,
    scale1,
    scale2,
    lap0,
    tensor,
    K3,
    uniform,
    rate,
    diag,
):
    """du/dt and diag A of the real particles for the pairwise operators but corrected
    (module docstring). ``points`` (n_all, 3) real then ghost, their ``values`` (a
    ghost's by its rule), volume, k, rho, C (a ghost's its source's); ghost g stands
    for real ``ghost_source[g]`` with ``ghost_scale[g]``.

    Each pair of sorted points s < t once, its weights both ways summed into both points'
    sums: a ghost's sums are not read, so a pair of two ghosts costs a little and needs
    no test. A_ii = -sum_j w_ij (laplace_naive: its self term) plus w_ig scale_g for
    the ghosts g of i itself, which a pass over the ghosts adds. ``uniform`` (a float,
    0 for none): the constant factor of w_ij = w_ji where every point has the same
    material and volume (``_weight_uniform``). The loops count with unsigned integers
    (no wrap-around test of negative indices, ``sph.integrate.sparse``)."""
    points = _points(x, ghost_x)
    n_real = len(x)
    lo, inv_size, ncell, start, order = _bin(points, radius, dim)
    X, data = _sorted(
        points, order, u, ghost_source, ghost_scale, ghost_offset, volume, conductivity,
        density, capacity,
    )  # fmt: skip
    n_all = len(order)
    acc, wsum = np.zeros(n_all), np.zeros(n_all)
    r2max = radius * radius
    inv_h, eta2 = 1.0 / h, (0.1 * h) ** 2
    keep = 0.0 if op == NAIVE else 1.0  # sum w (u_j - keep u_i)
    X0, X1, X2, U = X[0], X[1], X[2], data[0]
    work = (np.empty(n_all, np.uint64), np.empty(n_all), np.empty(n_all), np.empty(n_all))
    grid = (lo, inv_size, ncell, start)
    terms = (r2max, radius, 1.0 / h, scale1, scale2, eta2, tensor, K3, uniform, keep)
    # Brookshaw's form with the cubic spline in 2D compiled with its constants (no switch
    # in the pair loop: 30 % faster); every other case in one general pass
    if dim == 2 and op == GRADIENT and kernel == 0 and uniform != 0.0:
        _pass(GRADIENT, 0, 2, X0, X1, X2, U, data, grid, terms, acc, wsum, work)
    else:
        _pass(op, kernel, dim, X0, X1, X2, U, data, grid, terms, acc, wsum, work)
    where = np.empty(n_all, np.int64)  # the sorted position of each point
    for s in range(n_all):
        where[order[s]] = s
    for i in range(n_real):
        s = where[i]
        if op == NAIVE:  # the self term lambda_i V_i Laplacian(W)(0)
            self_term = data[2, s] / data[4, s] * data[1, s] * lap0
            rate[i] = self_term * data[0, s] + acc[s]
            diag[i] = self_term
        else:
            rate[i] = acc[s]
            diag[i] = -wsum[s]
    for g in range(len(ghost_source)):  # a ghost of i itself: w_ig scale_g in A_ii
        s, t = where[ghost_source[g]], where[n_real + g]
        d0, d1, d2 = X0[s] - X0[t], X1[s] - X1[t], X2[s] - X2[t]
        r2 = d0 * d0 + d1 * d1 + d2 * d2
        r = math.sqrt(r2)
        if r2 < r2max and r < radius:
            if uniform != 0.0:
                w_st = _weight_uniform(op, kernel, dim, r, inv_h, scale1, scale2, eta2, uniform)
            else:
                w_st = _weights(
                    op, kernel, dim, r, d0, d1, d2, inv_h, scale1, scale2, eta2, tensor, K3,
                    data, s, t,
                )[0]  # fmt: skip
            diag[ghost_source[g]] += w_st * ghost_scale[g]


@njit(cache=True, error_model="numpy")
def _stage_corrected(
    dim,
    kernel,
    x,
    ghost_x,
    u,
    ghost_source,
    ghost_scale,
    ghost_offset,
    volume,
    conductivity,
    density,
    capacity,
    radius,
    h,
    scale1,
    comps,
    target,
    tensor,
    screen,
    rate,
    diag,
    B_out,
    M_out,
    flags,
):
    """du/dt and diag A of the real particles for ``corrected``
    (``sph.discretise.operators.corrected``), row by row from the row's pairs; each
    row's moment matrices into B_out and M_out, and the rows whose Frobenius bound is not
    below ``screen`` flagged (1: B, 2: M)."""
    points = _points(x, ghost_x)
    n_real = len(x)
    lo, inv_size, ncell, start, order = _bin(points, radius, dim)
    X, data = _sorted(
        points, order, u, ghost_source, ghost_scale, ghost_offset, volume, conductivity,
        density, capacity,
    )  # fmt: skip
    n_all = len(order)
    X0, X1, X2, U = X[0], X[1], X[2], data[0]
    r2max = radius * radius
    inv_h = 1.0 / h
    m = comps.shape[0]
    most = 0  # the most points in any block of cells a row scans: a row's pairs fit
    for s in range(n_all):
        c = _cell_of((X0[s], X1[s], X2[s]), lo, inv_size, ncell)
        a0, a1 = _runs(c, ncell, dim)
        held = 0
        for x0 in range(a0[0], a0[1]):
            for x1 in range(a1[0], a1[1]):
                first, last = _run(c, x0, x1, ncell, start, dim)
                held += last - first
        most = max(most, held)
    rows = (np.empty(most, np.int64), np.empty((most, 3)), np.empty(most), np.empty(most))
    grid = (lo, inv_size, ncell, start)
    terms = (r2max, radius, inv_h, scale1, screen, tensor, n_real)
    out = (rate, diag, B_out, M_out, flags)
    # 2D compiled with its sizes (the moment loops unrolled); every other dimension general
    if dim == 2:
        _rows(2, 3, kernel, X0, X1, X2, U, data, order, grid, terms, comps, target,
              ghost_source, ghost_scale, rows, out)  # fmt: skip
    else:
        _rows(dim, m, kernel, X0, X1, X2, U, data, order, grid, terms, comps, target,
              ghost_source, ghost_scale, rows, out)  # fmt: skip


@njit(cache=True, inline="always", error_model="numpy")
def _rows(dim, m, kernel, X0, X1, X2, U, data, order, grid, terms, comps, target,
          ghost_source, ghost_scale, rows, out):  # fmt: skip
    """The corrected operator's rows (``_stage_corrected``), d = ``dim`` and m = d (d + 1) / 2
    moments, each row from its own pairs: psi and phi of each pair once, kept for the
    second moments."""
    lo, inv_size, ncell, start = grid
    r2max, radius, inv_h, scale1, screen, tensor, n_real = terms
    rate, diag, B_out, M_out, flags = out
    row_t, row_x, row_r, row_dw = rows
    most = len(row_t)
    psi_all, phi_all, resid = np.empty((most, dim)), np.empty((most, m)), np.empty((most, m))
    Bi, Binv = np.zeros((dim, dim)), np.zeros((dim, dim))
    Ti, Mi = np.zeros((m, dim)), np.zeros((m, m))
    MT, MTinv = np.zeros((m, m)), np.zeros((m, m))
    psi, phi, g, quad, y = np.empty(dim), np.empty(m), np.empty(dim), np.empty(m), np.empty(m)
    work_d, work_m = np.empty((dim, 2 * dim)), np.empty((m, 2 * m))
    for s in range(len(order)):
        i = order[s]
        if i >= n_real:
            continue
        c = _cell_of((X0[s], X1[s], X2[s]), lo, inv_size, ncell)
        a0, a1 = _runs(c, ncell, dim)
        xs0, xs1, xs2, us = X0[s], X1[s], X2[s], U[s]
        count = 0
        for x0 in range(a0[0], a0[1]):
            for x1 in range(a1[0], a1[1]):
                first, last = _run(c, x0, x1, ncell, start, dim)
                for t in range(first, last):  # gathered without a branch (_pass)
                    d0 = X0[t] - xs0
                    d1 = X1[t] - xs1
                    d2 = X2[t] - xs2
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    row_t[count] = t
                    row_r[count] = r2
                    count += (r2 < r2max) & (t != s)
        for p in range(count):
            t = row_t[p]
            row_x[p, 0], row_x[p, 1], row_x[p, 2] = X0[t] - xs0, X1[t] - xs1, X2[t] - xs2
            r = math.sqrt(row_r[p])
            row_r[p] = r
            # a pair on the support's edge (r rounds to R): dW/dr 0, a term of zero
            row_dw[p] = scale1 * _profile(kernel, r * inv_h, dim)[0] if r < radius else 0.0
        Bi[:] = 0.0
        Ti[:] = 0.0
        for p in range(count):
            V = data[1, row_t[p]]
            _psi_phi(row_x, p, row_r[p], row_dw[p], comps, psi, phi)
            for a in range(dim):
                psi_all[p, a] = psi[a]
                for b in range(dim):
                    Bi[a, b] += V * psi[a] * row_x[p, b]
            for q in range(m):
                phi_all[p, q] = phi[q]
                for a in range(dim):
                    Ti[q, a] += V * phi[q] * row_x[p, a]
        for a in range(dim):
            for b in range(dim):
                B_out[i, a, b] = Bi[a, b]
        if not _invert(Bi, Binv, dim, work_d) < screen:
            flags[i] = flags[i] | 1
        Mi[:] = 0.0
        for p in range(count):
            V = data[1, row_t[p]]
            for a in range(dim):
                g[a] = 0.0
                for b in range(dim):
                    g[a] += Binv[a, b] * psi_all[p, b]
            for q in range(m):
                tg = 0.0
                for a in range(dim):
                    tg += Ti[q, a] * g[a]
                resid[p, q] = phi_all[p, q] - tg
            for q in range(m):
                a, b = comps[q, 0], comps[q, 1]
                quad[q] = row_x[p, a] * row_x[p, b] * (0.5 if a == b else 1.0)
            for q in range(m):
                v = V * resid[p, q]
                for q2 in range(m):
                    Mi[q, q2] += v * quad[q2]
        for q in range(m):
            for q2 in range(m):
                M_out[i, q, q2] = Mi[q, q2]
                MT[q, q2] = Mi[q2, q]
        if not _invert(MT, MTinv, m, work_m) < screen:
            flags[i] = flags[i] | 2
        for q in range(m):  # y = M^-T target
            y[q] = 0.0
            for q2 in range(m):
                y[q] += MTinv[q, q2] * target[q2]
        ks, rcs = data[2, s], data[4, s]
        acc, wsum, own = 0.0, 0.0, 0.0
        for p in range(count):
            t = row_t[p]
            cij = 0.0
            for q in range(m):
                cij += y[q] * resid[p, q]
            kij = 1.0 if tensor else 2 * ks * data[2, t] / (ks + data[2, t])
            w = data[1, t] * cij * kij / rcs
            acc += w * (U[t] - us)
            wsum += w
            j = order[t] - n_real
            if j >= 0 and ghost_source[j] == i:
                own += w * ghost_scale[j]
        rate[i] = acc
        diag[i] = -wsum + own


@njit(cache=True, inline="always", error_model="numpy")
def _psi_phi(x, p, r, dw, comps, psi, phi):
    """psi_ij = dW/dr x_ji / r and phi_ij = F_ij e_ji e_ji^T (``operators._psi_phi``) of
    pair p, x_ji = x[p]."""
    for a in range(len(psi)):
        psi[a] = x[p, a] / r
    F = -(dw / r)
    for q in range(len(phi)):
        phi[q] = F * psi[comps[q, 0]] * psi[comps[q, 1]]
    for a in range(len(psi)):
        psi[a] = dw / r * x[p, a]


@njit(cache=True, inline="always")
def _value(kernel, q, dim):
    """f(q) of the kernel profile (``sph.discretise.kernels``), 0 beyond the support."""
    if kernel == 0:
        s1, s2 = max(2.0 - q, 0.0), max(1.0 - q, 0.0)
        return 0.0 + 1 / 6 * (s1 * s1 * s1) + -4 / 6 * (s2 * s2 * s2)
    if kernel == 1:
        s1, s2, s3 = max(3.0 - q, 0.0), max(2.0 - q, 0.0), max(1.0 - q, 0.0)
        return 0.0 + s1**5 + -6.0 * s2**5 + 15.0 * s3**5
    if kernel == 2:
        s = 1.0 - q / 2
        return s**4 * (2 * q + 1) if q < 2.0 else 0.0
    if kernel == 3:
        s = 1.0 - q / 2
        return s**6 * (35 * q**2 / 12 + 3 * q + 1) if q < 2.0 else 0.0
    if kernel == 4:
        return math.exp(-(q**2)) if q < 3.0 else 0.0
    if q >= 1.0:
        return 0.0
    if dim == 1:
        return (1 - q) ** 3
    if dim == 2:
        return q**2 / 4 - q**3 / 9 - math.log(q) / 6 - 5 / 36
    return -(q**3) / 2 + q**2 + 1 / (2 * q) - 1


@njit(cache=True, error_model="numpy")
def _shift_rows(
    kernel, dim, x, ghost_x, u, ghost_source, ghost_scale, ghost_offset, volume, radius, h,
    shift_data, delta, grad_u,
):  # fmt: skip
    """Each real particle's shift and corrected gradient of u (``sph.motion.shifting.shift``)
    from its pairs with the real particles and the ghosts: grad C_i = sum_j V_j (1 + R
    (W_ij / W(dx))^n) grad_i W_ij, delta_i = -A h |v| dt grad C_i capped at SHIFT_CAP h,
    grad u_i = L_i^-T b_i with b_i = sum_j V_j (u_j - u_i) grad_i W_ij and
    L_i = sum_j V_j (x_j - x_i) (x) grad_i W_ij. 2D is compiled with its size."""
    ones = np.ones(len(u))
    points = _points(x, ghost_x)
    lo, inv_size, ncell, start, order = _bin(points, radius, dim)
    X, data = _sorted(
        points, order, u, ghost_source, ghost_scale, ghost_offset, volume, ones, ones, ones
    )
    grid = (lo, inv_size, ncell, start)
    if dim == 2:
        _shift_pass(kernel, 2, X, data, order, len(x), grid, radius, h, shift_data, delta, grad_u)
    else:
        _shift_pass(kernel, dim, X, data, order, len(x), grid, radius, h, shift_data, delta, grad_u)


@njit(cache=True, inline="always", error_model="numpy")
def _shift_pass(kernel, dim, X, data, order, n_real, grid, radius, h, shift_data, delta, grad_u):
    """``_shift_rows`` over the sorted points (``dim`` a constant where it can be)."""
    scale0, scale1, w_dx, tension, power, factor, cap = shift_data
    lo, inv_size, ncell, start = grid
    X0, X1, X2, U = X[0], X[1], X[2], data[0]
    r2max = radius * radius
    inv_h = 1.0 / h
    near = np.empty(len(order), np.int64)
    near_r2 = np.empty(len(order))
    gc, b = np.empty(dim), np.empty(dim)
    L, LT, LTinv = np.empty((dim, dim)), np.empty((dim, dim)), np.empty((dim, dim))
    work = np.empty((dim, 2 * dim))
    xs, xij, grad = np.empty(3), np.empty(3), np.empty(3)
    for s in range(len(order)):
        i = order[s]
        if i >= n_real:
            continue
        c = _cell_of((X0[s], X1[s], X2[s]), lo, inv_size, ncell)
        a0, a1 = _runs(c, ncell, dim)
        xs[0], xs[1], xs[2], us = X0[s], X1[s], X2[s], U[s]
        count = 0
        for x0 in range(a0[0], a0[1]):
            for x1 in range(a1[0], a1[1]):
                first, last = _run(c, x0, x1, ncell, start, dim)
                for t in range(first, last):
                    d0 = xs[0] - X0[t]
                    d1 = xs[1] - X1[t]
                    d2 = xs[2] - X2[t]
                    r2 = d0 * d0 + d1 * d1 + d2 * d2
                    near[count] = t
                    near_r2[count] = r2
                    count += (r2 < r2max) & (t != s)
        gc[:] = 0.0
        b[:] = 0.0
        L[:] = 0.0
        for p in range(count):
            t = near[p]
            xij[0], xij[1], xij[2] = xs[0] - X0[t], xs[1] - X1[t], xs[2] - X2[t]
            r = math.sqrt(near_r2[p])
            if not r < radius:
                continue
            q = r * inv_h
            w = scale0 * _value(kernel, q, dim)
            dw = scale1 * _profile(kernel, q, dim)[0]
            V = data[1, t]
            ratio = w / w_dx
            if power == 4:  # Lind et al.'s n
                ratio *= ratio
                tensile = 1.0 + tension * (ratio * ratio)
            else:
                tensile = 1.0 + tension * ratio**power
            for a in range(dim):
                grad[a] = dw / (r if r > 0 else 1.0) * xij[a]
                gc[a] += V * tensile * grad[a]
                b[a] += V * (U[t] - us) * grad[a]
            for a in range(dim):
                for cc in range(dim):
                    L[a, cc] += V * -xij[a] * grad[cc]
        size = 0.0
        for a in range(dim):
            delta[i, a] = factor * gc[a]
            size += delta[i, a] * delta[i, a]
        size = math.sqrt(size)
        limit = min(1.0, cap / (size if size > 0 else 1.0))
        for a in range(dim):
            delta[i, a] *= limit
            for cc in range(dim):
                LT[a, cc] = L[cc, a]
        _invert(LT, LTinv, dim, work)
        for a in range(dim):
            g = 0.0
            for cc in range(dim):
                g += LTinv[a, cc] * b[cc]
            grad_u[i, a] = g
