"""What a run will cost, before any of it is built: ``sph.estimate(spec)`` (this module).

On the cell-centred lattice everything but the time loop has a closed form:

* particles: prod_a n_a with n_a = L_a / dx (a shape: its lattice points inside, counted);
* ghosts: mirror images of the particles within the reach of each side, m_a =
  min(n_a, ceil(reach / dx - 1/2)) rows (or ``ghost_layers``), by repeated reflection
  prod_a (n_a + 2 m_a) - prod_a n_a; phantoms likewise with m_a = the layer count;
* neighbour pairs: N times the lattice offsets v != 0 with |v| dx < support * h (exact on
  the lattice when the ghosts cover the support; for a treatment that does not,
  ``covers_support`` False, an estimate, measured within -1 % and +13 % on coarse boxes;
  jitter changes it by a few per cent);
* the explicit step limit: the integrator's real-axis limit over the Gershgorin bound
  |A_ii| + sum_j |A_ij| of one interior row, computed by the registered operator on the
  stencil with the largest diffusivity of the material. Ghost rules have |scale| <= 1, so
  no wall row exceeds it: the estimate is a lower bound of the solver's limit on a lattice;
* graded particles (``resolution``): the particles and ghosts counted on the graded axes,
  the pairs from each particle's own support (``_graded_counts``), and the step limit
  from the interior row at the finest local spacing, where the explicit step is smallest;
* memory: the peak of a run, an upper bound of the peak resident memory measured
  (tests/sph/test_bad_input.py): BASE_BYTES for the interpreter and its libraries (174 to
  226 MB measured at 1e3 particles), BYTES_PER_PAIR (145 bytes a pair measured at 2e6
  pairs in 2D and 5e6 in 3D, 200 to 310 for the corrected operator at 3.2e6 pairs) and
  BYTES_PER_PARTICLE, and for a sparse LU factorisation (crank_nicolson up to
  IMPLICIT_DIRECT_LIMIT particles, a direct steady solve) its fill (``_factor``): 2.1 GB
  measured for 46656 particles in 3D, 0.19 GB for 49729 in 2D;
* time: ``seconds``, the wall time expected, from the pairs (assembly, the stability
  estimate, the matrix passes at PAIR_UPDATES_PER_S), a Python call per stage and the
  factorisation; within a factor of a few (it is what ``max_wall_s`` compares).

Past STENCIL_LIMIT lattice offsets per particle (an enormous h_factor) the pair count is
the volume of the support, and no step limit is estimated (``dt_limit`` is NaN): such a
run is refused for its size by ``sph.run`` before anything is built.

The workflow sizes its jobs from these numbers (threads, memory, run time).
"""

from __future__ import annotations

import math
import weakref
from dataclasses import asdict, dataclass
from typing import Any, Mapping

import numpy as np
from numba import njit

from sph.discretise.ghosts import GHOSTS, auto_layers
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS, Pairs
from sph.discretise.particles import clipped_lattice
from sph.integrate.sparse import THREADED_MIN_NNZ
from sph.method import RunSpec, parse_spec, steps_to, time_step
from sph.problem.errors import SpecError
from sph.problem.lattice import lattice_points
from sph.problem.resolution import graded_axes, wall_planes
from sph.problem.spec import Problem

# A second thread speeds up the time loop only; the assembly is serial, 0.6 us a pair for
# gradient and 2.1 us for corrected (cube_3d, nx = 40, 3.6e6 pairs: built in 2.1 s and
# 7.6 s, then 150 matrix passes in 0.8 s). Below 4000 passes the loop (at 0.7e9 pair
# updates/s) is under three quarters of such a run, the second core would save it less
# than 3/8 of its time, and it runs more runs side by side instead (measured: 9.2 s on one
# thread and 8.4 s on two for the corrected cube, 21.4 s and 23.2 s for the steady
# ISO 10211 case 4 at nx = 80).
THREADED_MIN_PASSES = 4000
BYTES_PER_PAIR = 400  # above the 145 to 310 measured (the module docstring)
BYTES_PER_PARTICLE = 200  # positions, volumes, material, ghost rules
BASE_BYTES = 250e6  # the interpreter, numpy, scipy and numba: 174 to 226 MB measured
# a direct steady solve's particles at most by dimension (as sph.solver.DIRECT_LIMIT, which
# this layer cannot import; a test holds them equal)
STEADY_DIRECT_LIMIT = {1: 50_000, 2: 50_000, 3: 2_000}
# the wall time: the assembly (0.35 to 1.4 us a pair measured), the stability estimate
# (Lanczos or ARPACK, in matrix passes), a matrix pass at PAIR_UPDATES_PER_S (as the
# progress bar assumes) and a Python call per stage (3 to 8 us measured on small runs)
BUILD_S_PER_PAIR = 1e-6
STABILITY_PASSES = 1000
PAIR_UPDATES_PER_S = 5e8
PASS_OVERHEAD_S = 5e-6
# a shape's particles are the points of its bounding box's lattice that lie inside it:
# up to SHAPE_COUNTED of them are built and counted by the estimate (as the run builds
# them), beyond that the counts come from the shape's measure (``_shape_sizes``); testing
# them takes BYTES_PER_LATTICE_POINT each while they are built
SHAPE_COUNTED = 2_000_000
BYTES_PER_LATTICE_POINT = 200
MATERIAL_SAMPLES = 9  # points per axis where the largest diffusivity is looked for
GRADED_AXIS_LIMIT = 1e7  # cells of one graded axis at most (its size field is sampled 8x finer)
GRADED_BUILD_LIMIT = 5 * 10**7  # graded particles built to count their pairs, at most


@dataclass(frozen=True)
class Estimate:
    """The size and cost of one run (see the module docstring for how each is found)."""

    n_particles: int
    n_ghosts: int
    n_pairs: int | float  # from the support's volume beyond STENCIL_LIMIT; a float (inf) past 2**63
    dx: float
    h: float
    dt_limit: float  # lower estimate of the explicit stability limit (inf implicit, NaN unknown)
    dt: float  # the step the run will take (given, or dt_safety * dt_limit)
    steps: int | float  # inf when t_end / dt overflows, NaN when dt_limit is not estimated
    matrix_passes: int | float  # integrator stages x steps: products with A
    memory_bytes: float
    seconds: float = math.nan  # the wall time expected (the module docstring)

    @property
    def work(self) -> float:
        """Pair updates of the time loop."""
        return float(self.n_pairs) * self.matrix_passes

    def threads(self, max_threads: int) -> int:
        """Threads the time loop can use: 1 below THREADED_MIN_NNZ entries (the threaded
        kernels lose to the serial ones there) and below THREADED_MIN_PASSES products with A
        (a steady run has none: the serial assembly and solve are the run), then doubling
        with the pairs."""
        if self.n_pairs < THREADED_MIN_NNZ or not self.matrix_passes >= THREADED_MIN_PASSES:
            return 1
        threads = 2 ** math.ceil(math.log2(self.n_pairs / THREADED_MIN_NNZ))
        return int(min(max_threads, max(2, threads)))

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


STENCIL_LIMIT = 10**6  # lattice offsets enumerated at most; beyond, the count is a volume


def _stencil(dim: int, radius_cells: float) -> np.ndarray | None:
    """Integer lattice offsets v != 0 with |v| < radius_cells, (m, dim); None when there
    would be more than STENCIL_LIMIT to enumerate."""
    reach = int(math.ceil(radius_cells))
    if (2 * reach + 1) ** dim > STENCIL_LIMIT:
        return None
    grid = lattice_points(np.full(dim, -0.5), 1.0, [(-reach, reach + 1)] * dim)
    r = np.sqrt((grid**2).sum(axis=1))
    return grid[(r < radius_cells) & (r > 0)]


def _as_float(count: int) -> float:
    """A count as a float, inf past floating point (an absurd nx or h_factor)."""
    return float(count) if count < 10**300 else math.inf


def _neighbours(stencil: np.ndarray | None, dim: int, radius_cells: float) -> float:
    """Neighbours of an interior particle: counted on the lattice, or the ball's volume."""
    if stencil is not None:
        return float(len(stencil))
    try:
        return math.pi ** (dim / 2) / math.gamma(dim / 2 + 1) * radius_cells**dim
    except OverflowError:
        return math.inf


def _largest_diffusivity(spec: RunSpec) -> float:
    problem = spec.problem
    if problem.lam is not None:
        return problem.lam
    axes = [np.linspace(lo, hi, MATERIAL_SAMPLES) for lo, hi in problem.domain]
    points = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
    # a material of T at the initial temperatures (the nonlinear run re-estimates its step)
    T = problem.initial_values(points) if problem.nonlinear else None
    k, rho, c = problem.material(points, T)
    return float(np.max(k / (rho * c)))


def interior_row(
    operator: str, kernel: str, dim: int, h: float, dx: float = 1.0, lam: float = 1.0
) -> tuple[np.ndarray, np.ndarray, float]:
    """One interior row of A on the infinite lattice of spacing dx, smoothing length h,
    for a uniform material of diffusivity lam (rho = C = 1): the neighbours' offsets
    x_j - x_i (m, dim), their weights w_j and the diagonal, du_i/dt = diag u_i +
    sum_j w_j u_j. A SpecError when the operator refuses the support (``corrected`` with
    too few neighbours)."""
    stencil = _stencil(dim, KERNELS[kernel].support * h / dx)
    assert stencil is not None  # a support of at most STENCIL_LIMIT lattice offsets
    if not OPERATORS[operator].pairwise:
        return _non_pairwise_row(operator, kernel, dim, h, dx, lam, stencil)
    offsets = stencil * dx
    m = len(offsets)
    ones = np.ones(m + 1)
    pairs = Pairs(
        row=np.zeros(m, dtype=np.int64),
        col=np.arange(1, m + 1),
        xij=-offsets,
        r=np.sqrt((offsets**2).sum(axis=1)),
        n_real=1,
        volume=ones * dx**dim,
        conductivity=ones * lam,
        density=ones,
        heat_capacity=ones,
        kernel=KERNELS[kernel],
        h=h,
        dim=dim,
    )
    w, diag = OPERATORS[operator].weights(pairs)
    return offsets, w, float(diag[0])


def _non_pairwise_row(
    operator: str, kernel: str, dim: int, h: float, dx: float, lam: float, stencil: np.ndarray
) -> tuple[np.ndarray, np.ndarray, float]:
    """``interior_row`` of an operator whose map is not pairwise, a product of two pair maps
    (it reaches two supports): the centre row of its matrix on a lattice of 4 reach + 1
    cells a side (reach the stencil's largest offset), none wrapping round; its entries in
    the matrix's order (sums over the row, as the symbol's, follow it). From
    ``LATTICE_ROWS`` where the operator has a closed form there, else from the operator's
    matrix (``_matrix_row``)."""
    stencil = np.rint(stencil).astype(np.int64)
    if not len(stencil):  # a support within the particle's own cell: no neighbours
        return stencil * dx, np.zeros(0), 0.0
    reach = int(np.abs(stencil).max())
    shape = (4 * reach + 1,) * dim
    centre = int(np.ravel_multi_index((2 * reach,) * dim, shape))
    if operator in LATTICE_ROWS:
        cols, vals = LATTICE_ROWS[operator](kernel, dim, h, dx, lam, stencil, shape)
    else:
        cols, vals = _matrix_row(operator, kernel, dim, h, dx, lam, stencil, shape)
    off = np.stack(np.unravel_index(cols, shape), axis=1) - 2 * reach
    others = cols != centre
    return off[others] * dx, vals[others], float(vals[~others].sum())


def _matrix_row(
    operator: str,
    kernel: str,
    dim: int,
    h: float,
    dx: float,
    lam: float,
    stencil: np.ndarray,
    shape: tuple[int, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """The centre row (lattice indices, values) of the operator's matrix on the lattice
    ``shape``, where only the centre and its neighbours have pairs (what that row reads)."""
    centre_cell = np.array(shape) // 2
    centre = int(np.ravel_multi_index(tuple(centre_cell), shape))
    rows = np.ravel_multi_index(
        tuple((np.vstack([np.zeros((1, dim), np.int64), stencil]) + centre_cell).T), shape
    )
    cells = np.stack(np.unravel_index(rows, shape), axis=1)
    n = math.prod(shape)
    neighbours = (cells[:, None, :] + stencil[None, :, :]).reshape(-1, dim)
    col = np.ravel_multi_index(tuple(neighbours.T), shape)
    xij = -np.tile(stencil, (len(rows), 1)) * dx
    ones = np.ones(n)
    pairs = Pairs(
        row=np.repeat(rows, len(stencil)),
        col=col,
        xij=xij,
        r=np.sqrt((xij**2).sum(axis=1)),
        n_real=n,
        volume=ones * dx**dim,
        conductivity=ones * lam,
        density=ones,
        heat_capacity=ones,
        kernel=KERNELS[kernel],
        h=h,
        dim=dim,
        ghost_source=np.zeros(0, dtype=np.int64),
        wanted_rows=np.array([centre]),
    )
    matrix = OPERATORS[operator].weights(pairs)
    assert not isinstance(matrix, tuple)  # not pairwise: a matrix, not pair weights
    A = matrix.tocsr()
    entries = slice(A.indptr[centre], A.indptr[centre + 1])
    return A.indices[entries], A.data[entries]


def _two_derivatives_row(
    kernel: str,
    dim: int,
    h: float,
    dx: float,
    lam: float,
    stencil: np.ndarray,
    shape: tuple[int, ...],
) -> tuple[np.ndarray, np.ndarray]:
    """The centre row of ``two_derivatives`` (Biriukov & Price 2019) on the lattice as
    ``_matrix_row`` finds it, bit for bit and in its order, from the kernel gradient at the
    m stencil offsets instead of scipy's sparse products over (m + 1) m pairs.

    With P_s = V grad_i W_ij for the neighbour j at offset s (x_ij = -s dx, V = dx^dim) and
    S = sum_s P_s (summed as ``per_row`` sums it), every row of the gradient G_b is the same
    stencil, g_s = P_s,b and g_0 = -S_b, and the centre row of the divergence D_b is
    d_s = P_s,b, d_0 = S_b (K = lam I, rho C = 1), so the centre row of A = sum_b D_b lam G_b
    is a discrete convolution,

        A_0k = sum_b sum_{t + u = k} lam d_t,b g_u,b,   t, u in {0} and the stencil,

    each product summed and listed as scipy's csr_matmat does (``_product_row``), their sum
    as its csr_plus_csr (``_sparse_sum``), then listed backwards as the final product with
    diag(1 / (rho C)) lists it. (In 1D scipy keeps an entry lam P_s that underflows to 0,
    skipped here: for lam below ~1e-300 / |P_s| the order could differ.)"""
    m = len(stencil)
    xij = -stencil * dx
    r = np.sqrt((xij**2).sum(axis=1))
    pair = dx**dim * ((KERNELS[kernel].dw(r, h, dim) / r)[:, None] * xij)  # P_s
    size = math.prod(shape)
    # the centre and the stencil in column order, as lattice index steps from the centre
    step = np.concatenate([[0], stencil @ (shape[0] ** np.arange(dim - 1, -1, -1))])
    order = np.argsort(step)
    row: tuple[np.ndarray, np.ndarray] | None = None
    for b in range(dim):
        total = np.bincount(np.zeros(m, np.int64), weights=pair[:, b])[0]  # S_b
        g = np.concatenate([[-total], pair[:, b]])[order]
        d = lam * np.concatenate([[total], pair[:, b]])[order]
        product = _product_row(step[order], d, g, size // 2, size)
        row = product if row is None else _sparse_sum(row, product, size)
    assert row is not None  # dim >= 1
    cols, vals = row
    return cols[::-1], vals[::-1]


@njit(cache=True)
def _product_row(
    step: np.ndarray, d: np.ndarray, g: np.ndarray, centre: int, size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Row ``centre`` of D G as scipy's csr_matmat forms it, D's row d and every row of G
    the same g, on the lattice index steps ``step`` (in column order) from the row's own
    index: for D's entries in column order, G's in column order, zero entries skipped,
    sums[k] += d_t g_u; the columns listed last touched first, zero sums dropped."""
    sums = np.zeros(size)
    touched = np.zeros(size, np.bool_)
    first = np.empty(size, np.int64)  # the columns in the order first touched
    n = 0
    for t in range(len(step)):
        if d[t] == 0.0:
            continue
        for u in range(len(step)):
            if g[u] == 0.0:
                continue
            k = centre + step[t] + step[u]
            sums[k] += d[t] * g[u]
            if not touched[k]:
                touched[k] = True
                first[n] = k
                n += 1
    cols = np.empty(n, np.int64)
    kept = 0
    for q in range(n - 1, -1, -1):
        if sums[first[q]] != 0.0:
            cols[kept] = first[q]
            kept += 1
    return cols[:kept], sums[cols[:kept]]


def _sparse_sum(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], size: int
) -> tuple[np.ndarray, np.ndarray]:
    """Row a + row b (columns, values) as scipy's csr_plus_csr sums rows that are not
    sorted: a_k + b_k (0 where a row has no entry), the columns listed last seen first
    (a's, then b's), zeros dropped. (Sorted rows it merges in column order, but a
    product's row is never sorted: its smallest column, D's first plus G's first, is the
    first it touches, listed last.)"""
    dense = np.zeros((2, size))
    dense[0, a[0]], dense[1, b[0]] = a[1], b[1]
    cols = np.concatenate([a[0], b[0]])
    cols = cols[np.sort(np.unique(cols, return_index=True)[1])][::-1]
    vals = dense[0, cols] + dense[1, cols]
    return cols[vals != 0], vals[vals != 0]


# non-pairwise operators whose lattice centre row has a closed form (else ``_matrix_row``)
LATTICE_ROWS = {"two_derivatives": _two_derivatives_row}


def _row_bound(spec: RunSpec, dx: float, h: float, lam: float) -> float:
    """Gershgorin bound of one interior row of A for a uniform material of diffusivity lam."""
    method = spec.method
    _offsets, w, diag = interior_row(method.operator, method.kernel, spec.problem.dim, h, dx, lam)
    return float(abs(diag) + np.abs(w).sum())


def _graded_counts(
    spec: RunSpec, stencil: np.ndarray | None, radius_cells: float
) -> tuple[int, int, float, float]:
    """Particles, mirror ghosts, pairs and the finest local spacing of a graded lattice
    (``resolution``): the particles and ghosts counted on its axes (the ghosts of an axis
    are the images of the coordinates within the largest support of each side, by
    repeated reflection prod_a (n_a + m_a- + m_a+) - prod_a n_a), the pairs as each
    particle's own support on a lattice of its cell's volume, sum_i m s_i^d / V_i (m the
    uniform lattice's neighbours; the pairs that the larger support of a pair adds where
    the spacing grows are not counted). A union or difference of boxes: its particles
    and its ghosts (the cells of the continued lattice within a real particle's support,
    ``sph.discretise.ghosts.graded_outside``) built and counted as the run builds them;
    beyond GRADED_BUILD_LIMIT cells of the bounding box, its particles from the shape's
    share of the box's measure and its ghosts as the box's."""
    from sph.discretise.ghosts import graded_outside
    from sph.discretise.particles import graded_particles

    problem, method = spec.problem, spec.method
    resolution = method.resolution
    assert resolution is not None
    dx, counts = problem.lattice(method.nx)
    if problem.shape is not None:
        resolution = wall_planes(resolution, problem.shape, problem.domain)
    if max(counts) / resolution.finest > GRADED_AXIS_LIMIT:
        raise SpecError(
            "nx",
            f"a graded axis of about {max(counts) / resolution.finest:.3g} cells is beyond "
            f"{GRADED_AXIS_LIMIT:.0e}; lower nx or raise resolution.finest",
        )
    edges = graded_axes(problem.domain, dx, counts, resolution)
    n = math.prod(len(e) - 1 for e in edges)
    widths = [np.diff(e) for e in edges]
    largest = max(float(w.max()) for w in widths)
    finest = max(float(w.min()) for w in widths)  # the finest cell's largest width
    reach = KERNELS[method.kernel].support * method.h_factor * largest
    images = []
    for e in edges:
        centres = (e[1:] + e[:-1]) / 2
        ends = int(np.sum(centres - e[0] < reach)) + int(np.sum(e[-1] - centres < reach))
        images.append(len(centres) + ends)
    n_ghosts = math.prod(images) - n
    if n <= GRADED_BUILD_LIMIT:
        particles = graded_particles(problem, method.nx, resolution)
        assert particles.spacing is not None
        per_volume = float(np.sum(particles.spacing**problem.dim / particles.volume))
        finest = float(particles.spacing.min())
        if problem.shape is not None:
            n = len(particles.x)
            per_spacing = KERNELS[method.kernel].support * method.h_factor
            n_ghosts = len(graded_outside(problem, particles, per_spacing)[0])
    else:  # beyond any machine's memory: an upper bound, s_i^d / V_i <= largest^d / min V
        if problem.shape is not None:
            share = getattr(problem.shape, "measure") / math.prod(problem.lengths)
            n = _as_count(n * share)
        per_volume = n * largest**problem.dim / math.prod(float(w.min()) for w in widths)
    n_pairs = per_volume * _neighbours(stencil, problem.dim, radius_cells)
    return n, n_ghosts, n_pairs, finest


WALL_SAMPLES = {1: 1, 2: 400, 3: 100}  # samples across a shape's extent that measure its wall


def _shape_sizes(problem: Problem, dx: float, depth: float, ghosts: str) -> tuple[int, int]:
    """Particles and ghosts of a shape from its measure and its wall's, without a lattice:
    measure / dx^dim particles; ghosts in a layer ``depth`` deep beyond the wall (wall
    measure x depth / dx^dim) for a treatment that covers the support, one layer on it
    (wall measure / dx^(dim - 1)) for one that does not. The wall's measure comes from its
    samples at a spacing of 1/WALL_SAMPLES of the shape's extent (points in 1D)."""
    shape, dim = problem.shape, problem.dim
    assert shape is not None  # a domain other than a box
    measure: float = getattr(shape, "measure")  # an attribute, or a composite's property
    spacing = shape.scale / WALL_SAMPLES[dim]
    samples = len(shape.samples(spacing)[0])
    wall = samples * spacing ** (dim - 1) if dim > 1 else float(samples)
    with np.errstate(over="ignore"):
        n = measure / dx**dim
        if GHOSTS[ghosts].covers_support:
            n_ghosts = wall * depth / dx**dim
        else:
            n_ghosts = wall / dx ** (dim - 1)
    return _as_count(n), _as_count(n_ghosts)


def _factor(dim: int, n: float) -> tuple[float, float]:
    """Bytes and seconds of a sparse LU factorisation (SuperLU, its default ordering) of
    the operator of n particles: its fill grows as n^2 in 3D (2.1 GB and 480 s measured at
    46656 particles, 0.11 GB at 10648) and about as n^1.5 in 2D (0.19 GB and ~10 s at
    49729, 28 MB at 1e4), both taken with some margin; in 1D it is banded."""
    if dim == 3:
        return 1.2 * n * n, 480.0 * (n / 46656) ** 3
    if dim == 2:
        return 5000.0 * n * max(1.0, n / 5e4) ** 0.5, 10.0 * (n / 5e4) ** 1.5
    return 200.0 * n, 1e-6 * n


def _seconds(n_pairs: float, passes: float, steady: bool, factor_s: float) -> float:
    """The wall time expected of a run (the module docstring)."""
    pairs = float(n_pairs)
    spectrum = 0.0 if steady else STABILITY_PASSES * pairs / PAIR_UPDATES_PER_S
    with np.errstate(over="ignore", invalid="ignore"):
        loop = float(passes) * (PASS_OVERHEAD_S + pairs / PAIR_UPDATES_PER_S)
    return BUILD_S_PER_PAIR * pairs + spectrum + loop + factor_s


def _as_count(value: float) -> int:
    """A count from a measure: an integer (inf past floating point stays a huge integer)."""
    return int(round(value)) if math.isfinite(value) else 2**63


def _uniform_counts(
    spec: RunSpec, counts: tuple[int, ...], layers: int, reach: float, lattice: int
) -> tuple[int, int]:
    """Particles and ghosts of one spacing: a box's lattice, a shape's clipped lattice
    counted as the run builds it (up to SHAPE_COUNTED points tested), beyond that from the
    shape's measure and its wall's (``_shape_sizes``)."""
    problem, method = spec.problem, spec.method
    dx = problem.lattice(method.nx)[0]
    if problem.shape is not None and lattice > SHAPE_COUNTED:
        return _shape_sizes(problem, dx, min(layers * dx, reach), method.ghosts)
    n = math.prod(counts) if problem.shape is None else len(clipped_lattice(problem, method.nx))
    return n, GHOSTS[method.ghosts].count(problem, counts, layers, reach, dx)


def estimate(spec: Mapping | RunSpec) -> Estimate:
    """Particles, ghosts, pairs, step limit, steps and memory of the run ``spec``, without
    building it. A SpecError for a run the solver would refuse (a support wider than the
    domain for mirror ghosts, too few neighbours for ``corrected``, a material that is not
    positive)."""
    if isinstance(spec, RunSpec) and _last is not None and _last[0]() is spec:
        return _last[1]  # the same parsed spec as the last call (the command line's, then run's)
    parsed = parse_spec(spec)
    size = _estimate(parsed)
    if isinstance(spec, RunSpec):
        globals()["_last"] = (weakref.ref(spec), size)
    return size


_last: tuple[weakref.ref, Estimate] | None = None  # the last RunSpec estimated, and its size


def _estimate(spec: RunSpec) -> Estimate:
    from sph.integrate.integrators import IMPLICIT_DIRECT_LIMIT, INTEGRATORS

    problem, method = spec.problem, spec.method
    dx, counts = problem.lattice(method.nx)
    h = method.h_factor * dx
    reach = KERNELS[method.kernel].support * h
    layers = method.ghost_layers or auto_layers(reach, dx)
    lattice = math.prod(c + 2 * layers for c in counts)  # the points a shape's lattice tests
    stencil = _stencil(problem.dim, reach / dx)
    if method.resolution is not None:
        n, n_ghosts, n_pairs, finest = _graded_counts(spec, stencil, reach / dx)
    else:
        n, n_ghosts = _uniform_counts(spec, counts, layers, reach, lattice)
        n_pairs = _as_float(n) * _neighbours(stencil, problem.dim, reach / dx)
        finest = dx
    integrator = INTEGRATORS[method.integrator]
    factorised = (  # a sparse LU factorisation of the operator
        (integrator.implicit and not problem.steady and n <= IMPLICIT_DIRECT_LIMIT)
        or (problem.steady and method.steady_solver == "direct")
        or (
            problem.steady
            and method.steady_solver == "auto"
            and n <= STEADY_DIRECT_LIMIT[problem.dim]
        )
    )
    factor_bytes, factor_s = _factor(problem.dim, _as_float(n)) if factorised else (0.0, 0.0)
    memory = (
        BASE_BYTES
        + BYTES_PER_PAIR * n_pairs
        + BYTES_PER_PARTICLE * (_as_float(n) + _as_float(n_ghosts))
        + (BYTES_PER_LATTICE_POINT * _as_float(lattice) if problem.shape is not None else 0.0)
        + factor_bytes
    )
    dt_limit = math.nan  # not estimated for a run too large to build
    steps: int | float
    if memory < 2**50 and n_pairs > 0 and stencil is not None:
        with np.errstate(over="ignore", invalid="ignore"):
            rho = _row_bound(spec, finest, method.h_factor * finest, _largest_diffusivity(spec))
        if not math.isfinite(rho):  # the weights overflow floating point
            dt_limit = 0.0
        else:
            dt_limit = integrator.real_axis_limit / rho if rho > 0 else math.inf
    if problem.steady:  # one sparse solve, no steps
        dt, steps = math.nan, 0
    else:
        dt = (
            math.nan
            if method.dt is None and math.isnan(dt_limit)
            else time_step(method, dt_limit, spec.t_end)
        )
        ratio = spec.t_end / dt if dt > 0 else math.inf if dt == 0 else math.nan
        steps = max(1, math.ceil(ratio * (1 - 1e-12))) if math.isfinite(ratio) else ratio
        if math.isfinite(ratio) and ratio < 2**53:  # the solver's steps, landing on each time
            steps = steps_to(spec.t_end, dt, problem.output_times).steps
    return Estimate(
        n_particles=n,
        n_ghosts=n_ghosts,
        n_pairs=int(n_pairs) if n_pairs < 2**63 else n_pairs,
        dx=dx,
        h=h,
        dt_limit=dt_limit,
        dt=dt,
        steps=steps,
        matrix_passes=integrator.stages * steps,
        memory_bytes=memory,
        seconds=_seconds(n_pairs, integrator.stages * steps, problem.steady, factor_s),
    )
