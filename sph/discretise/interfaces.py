"""Material interfaces: the conductivity of a pair of particles, k_ij in the operators'
two-point fluxes, and the heat capacity of a cell that an interface cuts
(``cell_material``).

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


def box_fold(problem):
    """The map that folds a point beyond a box's wall back into the box, the way its ghosts
    were made: by reflection in a wall, by a period's translation on a periodic axis; None
    for a shape. The regions along a ghost pair's segment are read at the folded points,
    so that the segment from i to the image of j sees the materials of the path from i to
    the wall and back to j, and the pair (j, image of i) the same path reversed: their
    series conductances are equal and an insulated mirror wall passes no heat, also where
    an interface meets it at an angle (read beyond the wall, as the regions' ``where``
    extends them, the two differed: heat drifted by 1e-6 to 1e-5 through an insulated wall
    at a tilted interface)."""
    if problem.shape is not None:
        return None
    lo = np.array([a for a, _ in problem.domain])
    length = np.array([b - a for a, b in problem.domain])
    periodic = np.array(
        [problem.boundary[f"{'xyz'[a]}-"].periodic for a in range(problem.dim)], dtype=bool
    )

    def fold(points: np.ndarray) -> np.ndarray:
        s = points - lo
        wrapped = np.mod(s, length)
        mirrored = np.mod(s, 2 * length)
        mirrored = np.where(mirrored > length, 2 * length - mirrored, mirrored)
        return lo + np.where(periodic, wrapped, mirrored)

    return fold


def pair_rule(
    rule: str, ki: np.ndarray, kj: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """k_ij of the pairs by the mean ``rule`` of the ends' k (the method key
    ``pair_conductivity``) and its derivatives (dk_ij/dk_i, dk_ij/dk_j): ``harmonic``
    2 k_i k_j / (k_i + k_j), ``arithmetic`` (k_i + k_j) / 2. (``kirchhoff`` integrates k
    over temperature: ``sph.nonlinear.conductivity``.)"""
    if rule == "harmonic":
        total = ki + kj
        return 2 * ki * kj / total, 2 * (kj / total) ** 2, 2 * (ki / total) ** 2
    if rule == "arithmetic":
        half = np.full(len(ki), 0.5)
        return (ki + kj) / 2, half, half
    raise ValueError(f"pair rule {rule!r} is not a mean of the ends' conductivities")


def pair_conductivity(
    regions,
    x: np.ndarray,
    row: np.ndarray,
    col: np.ndarray,
    k: np.ndarray,
    fold=None,
) -> np.ndarray | None:
    """k_ij for the pairs (row i real, col j real or ghost, positions ``x`` of both, k of
    both) with ``regions`` (a Regions field): the harmonic mean of the ends, and the series
    conductance for each pair that joins two regions, the regions read at the points
    ``fold`` maps them to (``box_fold``; None: where they are). None without regions: the
    operators take the harmonic mean themselves."""
    if regions is None:
        return None
    if fold is not None:
        regions = _Folded(regions, fold)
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


class _Folded:
    """A Regions field read at folded points (``box_fold``)."""

    def __init__(self, regions, fold):
        self.regions, self.fold = regions, fold

    def index(self, points):
        return self.regions.index(self.fold(np.asarray(points, dtype=np.float64)))

    def holds(self, number, points):
        return self.regions.holds(number, self.fold(np.asarray(points, dtype=np.float64)))

    def __call__(self, points, t=0.0):
        return self.regions(self.fold(np.asarray(points, dtype=np.float64)), t)


def _region_at(regions, a: np.ndarray, ab: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The region index at a + t (b - a), one t per segment (a and ``ab`` = b - a as
    (dim, segment) arrays)."""
    return regions.index((a + t * ab).T)


# -- the material of a cut cell ---------------------------------------------------------

CELL_SUBDIVISIONS = 4  # sub-cells per axis of a cut cell (1D: 4 x 4 sub-segments)
INSET = 1e-9  # the cut test's points lie this fraction of the side inside the cell


def cell_material(
    problem, particles, rho: np.ndarray, C: np.ndarray, sources: np.ndarray, row, col
) -> tuple[np.ndarray, np.ndarray]:
    """rho and C of each particle averaged over its cell where a region's interface cuts
    the cell (``materials:``), the particle's own region's values elsewhere.

    A particle i stands for its cell Omega_i (``Particles.cells``: a box of the
    particle's widths along each axis, a cube on a uniform lattice), and its heat is
    rho_i C_i V_i u_i. With the region of its centre for the whole cell, a cell that the
    interface cuts carries the wrong heat capacity: an O(1) error in a layer of cells
    one spacing thick, which makes the transient first order when rho C jumps (the
    steady state does not see it). The cell's own averages,

        <rho>_i = sum_r f_ir rho_r,   <rho C>_i = sum_r f_ir rho_r C_r,
        C_i = <rho C>_i / <rho>_i,     f_ir = |Omega_i ∩ region r| / |Omega_i|,

    (the volume-fraction rule of volume-of-fluid and cut-cell methods, Hirt & Nichols
    1981, J. Comput. Phys. 39, 201; the region values read at the particle) give each
    cell the heat capacity of its contents, to O(dx) in a layer of cells O(dx) thick:
    second order. The operators keep their pair fluxes, so the conservative ones conserve
    sum_i <rho C>_i V_i u_i. (The solver skips this for a steady run, whose solution rho C
    does not enter.)

    The volume fractions f_ir: only particles with a neighbour (real or ghost) in another
    region are candidates (a region thinner than the spacing that holds no particle is not
    seen). Of those, a cell whose 3^dim points (corners, edge and face middles, centre,
    drawn in by INSET of its width along each axis) lie in one region is whole: a plane
    that cuts the cell separates its corners, and an interface on a face of the cell does
    not cut it. In 1D the cell is cut into 16 segments, each interface placed by
    bisection: exact. In 2D the cell is cut into CELL_SUBDIVISIONS^2 boxes (a fraction
    1 / CELL_SUBDIVISIONS of the cell's width along each axis) whose corners are read, each
    change of region along an edge placed by bisection, and each region's part of a box is
    the polygon of its corners and crossings (marching squares with exact crossings):
    exact for a planar interface, O(dx^2) of the cell for a curved one. In 3D the same on
    CELL_SUBDIVISIONS slices, each taken at its mid-plane, across the axis along which the
    interface turns least (the smallest component of its normal, estimated from the
    3^3 points): for a plane the slices' areas are then smooth in the slice coordinate,
    and the midpoint rule leaves O(1 / CELL_SUBDIVISIONS^2) of the part of the cell near
    its edges, errors that cancel over the cells when they all slice across one axis."""
    regions = problem.conductivity
    index = regions.index(sources)
    near = np.unique(row[index[row] != index[col]])
    if len(near) == 0:
        return rho, C
    centres, widths = particles.cells
    dim = problem.dim
    fractions = _fractions(regions, centres[near], widths[near], dim)  # (cell, region)
    at = particles.x[near]
    mean_rho = np.zeros(len(near))
    mean_rho_c = np.zeros(len(near))
    for r, (_name, _where, _value) in enumerate(regions.regions):
        hit = fractions[:, r] > 0
        if not hit.any():
            continue
        rho_r = problem.density.regions[r][2](at[hit])
        c_r = problem.heat_capacity.regions[r][2](at[hit])
        mean_rho[hit] += fractions[hit, r] * rho_r
        mean_rho_c[hit] += fractions[hit, r] * rho_r * c_r
    rho, C = rho.copy(), C.copy()
    rho[near], C[near] = mean_rho, mean_rho_c / mean_rho
    return rho, C


def _fractions(regions, centres: np.ndarray, widths, dim: int) -> np.ndarray:
    """f_ir (cell, region): the fraction of each box (its centre, and its widths along
    each axis: an (cell, dim) array, or one side for cubes) in each region. A box whose
    3^dim points (corners, edge and face middles, centre; drawn in by INSET of its width
    along each axis) lie in one region is taken as whole (a plane through it would
    separate some of its corners)."""
    n_regions = len(regions.regions)
    widths = np.broadcast_to(np.asarray(widths, dtype=np.float64), centres.shape)
    inset = 0.5 - INSET  # an interface on a face of the cell does not cut it
    grid = np.stack(np.meshgrid(*[[-inset, 0.0, inset]] * dim, indexing="ij"), -1)
    grid = grid.reshape(-1, dim)
    index = regions.index((centres[:, None, :] + widths[:, None, :] * grid).reshape(-1, dim))
    index = index.reshape(len(centres), -1)
    one = np.all(index == index[:, :1], axis=1)
    out = np.zeros((len(centres), n_regions))
    out[np.flatnonzero(one), index[one, 0]] = 1.0
    cut = np.flatnonzero(~one)
    if len(cut):
        out[cut] = _cut_fractions(regions, centres[cut], widths[cut], dim, n_regions)
    return out


def _cut_fractions(
    regions, centres: np.ndarray, widths: np.ndarray, dim: int, n_regions: int
) -> np.ndarray:
    """f_ir of boxes (centres, widths: (cell, dim)) that an interface cuts."""
    if dim == 1:
        return _fractions_1d(regions, centres[:, 0], widths[:, 0], n_regions)
    if dim == 2:
        return _fractions_2d(regions, centres, widths, n_regions)
    # 3D: slices across the axis along which the interface turns least (the smallest
    # component of its normal: the first moment of the centre's region over the 3^3
    # points of the box scaled to a unit cube, over the box's widths), so that each
    # slice's area varies smoothly from slice to slice; the cut cells of a plane then
    # slice across one axis, and along a row of boxes that share their widths on it the
    # midpoint rule's errors cancel (the section of the plane is linear in the slice)
    grid = np.stack(np.meshgrid(*[[-0.5, 0.0, 0.5]] * 3, indexing="ij"), -1).reshape(-1, 3)
    index = regions.index((centres[:, None, :] + widths[:, None, :] * grid).reshape(-1, 3))
    inside = index.reshape(len(centres), -1) == index.reshape(len(centres), -1)[:, 13:14]
    across = np.argmin(np.abs(inside.astype(float) @ grid) / widths, axis=1)
    q = CELL_SUBDIVISIONS
    out = np.zeros((len(centres), n_regions))
    for axis in range(3):
        mine = np.flatnonzero(across == axis)
        if len(mine) == 0:
            continue
        plane_axes = tuple(a for a in range(3) if a != axis)
        for m in range(q):
            plane = centres[mine].copy()
            plane[:, axis] += ((m + 0.5) / q - 0.5) * widths[mine, axis]
            out[mine] += _fractions_2d(regions, plane, widths[mine], n_regions, plane_axes) / q
    return out


def _crossings(regions, a: np.ndarray, b: np.ndarray, start: np.ndarray) -> np.ndarray:
    """The point on each segment a -> b (rows) where the region changes from ``start``
    (the region at a), to 2^-BISECTIONS of the segment, by bisection."""
    lo, hi = np.zeros(len(a)), np.ones(len(a))
    order = np.argsort(start, kind="stable")
    a, b, start = a[order], b[order], start[order]
    first, begin = np.unique(start, return_index=True)
    groups = [(r, slice(s, e)) for r, s, e in zip(first, begin, [*begin[1:], len(a)])]
    for _ in range(BISECTIONS):
        mid = (lo + hi) / 2
        point = a + mid[:, None] * (b - a)
        same = np.concatenate(
            [regions.holds(int(r), point[g]) for r, g in groups] or [np.zeros(0, dtype=bool)]
        )
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    t = np.empty(len(a))
    t[order] = (lo + hi) / 2
    return t


def _fractions_1d(regions, centres: np.ndarray, widths: np.ndarray, n_regions: int) -> np.ndarray:
    """f_ir of 1D cells (centres, widths: (cell,)), each cut into 4 CELL_SUBDIVISIONS
    segments of equal length, an interface in a segment placed by bisection."""
    n = 4 * CELL_SUBDIVISIONS
    s = centres[:, None] + widths[:, None] * (np.arange(n + 1) / n - 0.5)  # (cell, n + 1)
    index = regions.index(s.reshape(-1, 1)).reshape(s.shape)
    out = np.zeros((len(centres), n_regions))
    cells = np.arange(len(centres))
    for m in range(n):
        left, right = index[:, m], index[:, m + 1]
        t = np.ones(len(centres))
        change = np.flatnonzero(left != right)
        if len(change):
            t[change] = _crossings(
                regions, s[change, m, None], s[change, m + 1, None], left[change]
            )
        np.add.at(out, (cells, left), t / n)
        np.add.at(out, (cells, right), (1 - t) / n)
    return out


def _fractions_2d(
    regions,
    centres: np.ndarray,
    widths: np.ndarray,
    n_regions: int,
    axes: tuple[int, int] = (0, 1),
) -> np.ndarray:
    """f_ir of the rectangle of each cell (centres, widths: (cell, dim)) in the plane of
    ``axes`` (x-y by default) through its centre, by marching squares with exact crossings
    on CELL_SUBDIVISIONS^2 sub-rectangles: one whose corners lie in one region is that
    region's; the others are clipped along their edges' crossings, each part's area that
    of its polygon over the cell's area."""
    q, n, dim = CELL_SUBDIVISIONS, len(centres), centres.shape[1]
    base = np.arange(q + 1) / q - 0.5
    offsets = np.zeros((n, q + 1, q + 1, dim))
    offsets[..., axes[0]] = (widths[:, axes[0], None] * base)[:, :, None]
    offsets[..., axes[1]] = (widths[:, axes[1], None] * base)[:, None, :]
    index = regions.index((centres[:, None, None, :] + offsets).reshape(-1, dim))
    index = index.reshape(n, q + 1, q + 1)
    # the sub-squares' corners c0..c3 counter-clockwise: (i, j), (i+1, j), (i+1, j+1), (i, j+1)
    steps = ((0, 0), (1, 0), (1, 1), (0, 1))
    ic = np.stack([index[:, a : a + q, b : b + q] for a, b in steps], axis=-1)  # (n, q, q, 4)
    out = np.zeros((n, n_regions))
    whole = np.all(ic == ic[..., :1], axis=-1)
    cell = np.broadcast_to(np.arange(n)[:, None, None], whole.shape)
    np.add.at(out, (cell[whole], ic[..., 0][whole]), 1.0 / q**2)
    cut_cell, ci, cj = np.nonzero(~whole)
    if len(cut_cell) == 0:
        return out
    ic = ic[cut_cell, ci, cj]  # (m, 4)
    corner = np.stack(
        [centres[cut_cell] + offsets[cut_cell, ci + a, cj + b] for a, b in steps], axis=1
    )  # (m, 4, dim)
    crossing = corner.copy()  # on edge c_k -> c_k+1 where its ends' regions differ
    nxt = [1, 2, 3, 0]
    square, edge = np.nonzero(ic != ic[:, nxt])  # every changing edge, one bisection
    a, b = corner[square, edge], corner[square, np.take(nxt, edge)]
    t = _crossings(regions, a, b, ic[square, edge])
    crossing[square, edge] = a + t[:, None] * (b - a)
    w0, w1 = widths[cut_cell, axes[0]], widths[cut_cell, axes[1]]
    # the cell's area: a square's as pow(side, 2) (the cubes' value, bit for bit)
    measure = np.where(w0 == w1, np.float_power(w0, 2.0), w0 * w1)
    for r in np.unique(ic):
        P = np.empty((len(ic), 8, 2))
        ok = np.empty((len(ic), 8), dtype=bool)
        for k in range(4):
            nxt = (k + 1) % 4
            P[:, 2 * k], P[:, 2 * k + 1] = corner[:, k, axes], crossing[:, k, axes]
            ok[:, 2 * k] = ic[:, k] == r
            ok[:, 2 * k + 1] = (ic[:, k] != ic[:, nxt]) & ((ic[:, k] == r) | (ic[:, nxt] == r))
        for _ in range(2):  # an invalid vertex takes the next valid one (adds no area)
            for k in reversed(range(8)):
                k1 = (k + 1) % 8
                P[:, k] = np.where(ok[:, k, None], P[:, k], P[:, k1])
                ok[:, k] |= ok[:, k1]
        Q = np.roll(P, -1, axis=1)
        area = 0.5 * np.sum(P[..., 0] * Q[..., 1] - Q[..., 0] * P[..., 1], axis=1)
        np.add.at(out[:, r], cut_cell, np.where(ok[:, 0], area, 0.0) / measure)
    return out / out.sum(axis=1, keepdims=True)


# -- the interfaces through a point -----------------------------------------------------

RAY_SAMPLES = 360  # directions about a point at which the region's k is read (2D)
RAY_BISECTIONS = 52  # halvings of the arc where k changes: the ray's angle to round-off
RAY_RADIUS = 1e-3  # the circle's radius, a fraction of the point's smoothing length: the
# round-off of an expression's coordinates (1e-17 m of 0.05 m) moves a ray's angle by
# their ratio to it, 1e-10 rad at h = 1e-4 m


def sectors_at(regions, point: np.ndarray, radius: float, fold=None) -> list[tuple]:
    """The materials that meet at ``point`` of the field ``regions`` (a Regions
    conductivity, read at the points ``fold`` maps them to, ``box_fold``: beyond a mirror
    wall the materials of the mirror image); empty where one k holds all about it. In 1D
    [(k_left, k_right)], read at point -+ radius. In 2D the sectors (start, end, k), angles
    increasing from start to end and the last sector's end the first one's start + 2 pi:
    k is read on a circle of ``radius`` about the point at RAY_SAMPLES directions, and each
    change of k between neighbouring directions is a ray of an interface from the point,
    its angle placed by bisection (a straight interface through the point gives two rays,
    a junction of m regions m). A region narrower than the arc between two directions is
    not seen. 3D is not read: no sectors (its probes keep the fit of one material)."""
    dim = len(point)
    k = regions if fold is None else _Folded(regions, fold)
    if dim == 1:
        kl, kr = k(np.array([[point[0] - radius], [point[0] + radius]]))
        return [] if kl == kr else [(float(kl), float(kr))]
    if dim != 2:
        return []
    ring = lambda phi: point + radius * np.stack([np.cos(phi), np.sin(phi)], axis=1)
    phi = 2 * np.pi * np.arange(RAY_SAMPLES) / RAY_SAMPLES
    values = k(ring(phi))
    change = np.flatnonzero(values != np.roll(values, -1))
    if not len(change):
        return []
    lo, hi = phi[change], phi[change] + 2 * np.pi / RAY_SAMPLES
    before = values[change]
    for _ in range(RAY_BISECTIONS):
        mid = (lo + hi) / 2
        same = k(ring(mid)) == before
        lo, hi = np.where(same, mid, lo), np.where(same, hi, mid)
    rays, after = (lo + hi) / 2, k(ring(hi))
    ends = np.append(rays[1:], rays[0] + 2 * np.pi)
    return [(float(a), float(b), float(kk)) for a, b, kk in zip(rays, ends, after)]
