"""The fast paths against simple reference implementations: the fused CSR stage kernels
(every layout, serial and threaded builds) against scipy's product, the layouts against
each other bitwise, the choice of layout, and each explicit stepper against the same
scheme written with plain scipy products."""

import numpy as np
import pytest
import scipy.sparse as sp
from helpers import DIRICHLET0

from sph.discretise.assembly import LinearSystem
from sph.integrate import sparse
from sph.integrate.integrators import INTEGRATORS
from sph.method import parse_spec
from sph.solver import build_system

BUILDS = [(layout, threaded) for layout in sparse.LAYOUTS for threaded in (False, True)]


def random_system(n=300, density=0.05, seed=1, values=None) -> LinearSystem:
    """A random sparse system; ``values``: draw A's off-diagonal values from this many."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=seed, format="csr")
    if values is not None:
        A.data = rng.integers(1, values + 1, A.nnz) / values
    A = (A - 3 * sp.identity(n)).tocsr()
    A.sort_indices()
    return LinearSystem(A=A, b=rng.standard_normal(n))


def plate_system(jitter=0.0, nx=24, dim=2, ghosts="phantom", operator="gradient") -> LinearSystem:
    """A lattice (or jittered) plate with dirichlet walls: its boundary rows differ from
    the interior ones. At nx = 24 its rows share too few patterns for the stencil layout
    (the translation layout holds)."""
    spec = dict(
        dim=dim,
        domain=[[0, 2]] * dim,
        diffusivity=1.0,
        initial=1,
        boundary=DIRICHLET0,
        t_end=0.01,
        nx=nx,
        operator=operator,
        ghosts=ghosts,
        jitter=jitter,
    )
    return build_system(parse_spec(spec))[2]


def stencil_system() -> LinearSystem:
    """A 2D lattice plate the stencil and translation layouts hold for (some hundreds of
    patterns: the rounding of positions makes interior rows differ in their last bits)."""
    return plate_system(nx=96)


def alternating_system(delta: float, n: int = 2000) -> LinearSystem:
    """A banded matrix whose odd rows are its even rows' stencil (offsets -2 .. 2) with
    values scaled by 1 + delta: two patterns, in runs of one row, unless merged."""
    base = np.array([0.5, 1.25, -3.5, 1.0, 0.75])
    scale = np.where(np.arange(n) % 2, 1.0 + delta, 1.0)
    A = sp.diags(
        [base[k] * scale[max(0, 2 - k) : n + min(0, 2 - k)] for k in range(5)],
        range(-2, 3),
        format="csr",
    )
    A.sort_indices()
    return LinearSystem(A=A, b=np.random.default_rng(6).standard_normal(n))


SYSTEMS = {
    "plain": random_system,
    "lattice": lambda: random_system(values=50),
    "stencil": lambda: alternating_system(1e-6),
    "translation": stencil_system,
}


def arrays(system, layout):
    matrix = sparse.kernel_matrix(system.A)
    assert matrix.layout == layout
    return matrix.arrays


@pytest.mark.parametrize("layout, threaded", BUILDS)
def test_stage_kernel_equals_scipy(layout, threaded):
    system = SYSTEMS[layout]()
    v, u = np.random.default_rng(2).standard_normal((2, system.n))
    acc, nxt, first = np.ones(system.n), np.empty(system.n), np.empty(system.n)
    csr = arrays(system, layout)
    sparse.STAGE[layout, threaded](*csr, system.b, v, u, acc, nxt, 0.3, 0.7, False, True)
    sparse.STAGE[layout, threaded](*csr, system.b, v, u, first, first, 0.0, 0.7, True, False)
    if layout == "translation":  # its products are those of its merged matrix (tested below)
        system = LinearSystem(A=sparse.merged_matrix(sparse.kernel_matrix(system.A)), b=system.b)
    k = system.A @ v + system.b
    # scipy sums in another order: round-off within 1e-14 of each row's sum of |terms|
    # (the bound n eps sum |a_ij v_j| of a sum of n <= 45 terms in any order)
    atol = 1e-14 * (abs(system.A) @ abs(v) + abs(system.b)) + 1e-14
    assert np.all(abs(acc - (1 + 0.7 * k)) <= atol + 1e-14 * abs(acc))
    assert np.all(abs(nxt - (u + 0.3 * k)) <= atol + 1e-14 * abs(nxt))
    assert np.all(abs(first - (u + 0.7 * k)) <= atol + 1e-14 * abs(first))
    out = np.empty(system.n)
    sparse.RATE[layout, threaded](*csr, system.b, v, out)
    assert np.all(abs(out - k) <= atol + 1e-14 * abs(out))


def test_every_build_and_layout_agree_bitwise():
    """Plain and lattice on a random matrix (the stencil layout: on lattices, below)."""
    system = random_system(n=2000, density=0.01, values=200)
    lattice = sparse.kernel_matrix(system.A).arrays
    A = system.A
    plain = sparse.plain_matrix(A).arrays
    v = np.random.default_rng(3).standard_normal(system.n)
    outs = []
    for layout, threaded in [
        (layout, threaded) for layout, threaded in BUILDS if layout in ("plain", "lattice")
    ]:
        out = np.empty(system.n)
        sparse.RATE[layout, threaded](
            *(lattice if layout == "lattice" else plain), system.b, v, out
        )
        outs.append(out)
    assert all(np.array_equal(outs[0], out) for out in outs[1:])


@pytest.mark.parametrize(
    "system",
    [stencil_system, lambda: plate_system(nx=16, dim=3, ghosts="mirror")],
    ids=["2d phantom", "3d mirror"],
)
def test_stencil_layout_agrees_bitwise_with_plain(system):
    """Every layout that holds, serial and threaded, STAGE (both modes) and RATE, bitwise."""
    system = system()
    A = system.A
    lattice = sparse.lattice_matrix(A)
    matrices = [sparse.plain_matrix(A), lattice, sparse.stencil_matrix(lattice)]
    assert [m.layout for m in matrices if m is not None] == ["plain", "lattice", "stencil"]
    results, v = all_products(matrices, system.b)
    assert all(np.array_equal(x, y) for other in results[1:] for x, y in zip(results[0], other))
    assert np.allclose(results[0][0], A @ v + system.b, rtol=1e-13, atol=1e-13 * abs(A).max())


def all_products(matrices, b):
    """(RATE, STAGE's acc and nxt, STAGE's first stage) of each matrix, serial and threaded,
    for the same random vectors, and the vector v of the products."""
    n = len(b)
    v, u, acc0 = np.random.default_rng(5).standard_normal((3, n))
    results = []
    for matrix in matrices:
        for threaded in (False, True):
            out, acc, nxt, first = np.empty(n), acc0.copy(), np.empty(n), np.empty(n)
            sparse.RATE[matrix.layout, threaded](*matrix.arrays, b, v, out)
            sparse.STAGE[matrix.layout, threaded](
                *matrix.arrays, b, v, u, acc, nxt, 0.3, 0.7, False, True
            )
            sparse.STAGE[matrix.layout, threaded](
                *matrix.arrays, b, v, u, first, first, 0.0, 0.7, True, False
            )
            results.append((out, acc, nxt, first))
    return results, v


@pytest.mark.parametrize(
    "system",
    [
        stencil_system,
        lambda: plate_system(nx=32, dim=3, ghosts="mirror"),
        lambda: alternating_system(1e-13),
        plate_system,
        lambda: plate_system(operator="corrected", nx=48),
    ],
    ids=[
        "2d phantom",
        "3d mirror",
        "merged alternation",
        "too many for stencil",
        "corrected: too many values for lattice",
    ],
)
def test_translation_layout_is_its_merged_matrix_bitwise(system):
    """The translation layout, serial and threaded, STAGE (both modes) and RATE, bitwise
    the plain layout of its merged matrix; that matrix is A with the same columns and
    values within MERGE_RTOL of the largest of their row; runs cover the rows it needs."""
    system = system()
    A = system.A
    translation = sparse.kernel_matrix(A)
    assert translation.layout == "translation"
    merged = sparse.merged_matrix(translation)
    assert np.array_equal(merged.indptr, A.indptr) and np.array_equal(merged.indices, A.indices)
    row_max = abs(A).max(axis=1).toarray().ravel()
    change = abs(merged - A).max(axis=1).toarray().ravel()
    assert np.all(change <= sparse.MERGE_RTOL * row_max)
    results, _v = all_products([sparse.plain_matrix(merged), translation], system.b)
    assert all(np.array_equal(x, y) for other in results[1:] for x, y in zip(results[0], other))

    _row_ptr, _cols, _vals, _pattern_ptr, _offsets, _values, seg_start, seg_pattern = (
        translation.arrays
    )
    lengths = np.diff(seg_start)
    assert (
        seg_start[0] == 0
        and seg_start[-1] == system.n
        and np.all((1 <= lengths) & (lengths <= sparse.BLOCK))
    )
    in_runs = lengths[seg_pattern >= 0].sum()
    assert in_runs >= sparse.MIN_RUN_SHARE * system.n
    for g in np.flatnonzero(seg_pattern >= 0):  # a run's rows: its first row's values
        first = merged[seg_start[g]]
        rows = merged[seg_start[g] : seg_start[g + 1]]
        assert np.array_equal(rows.data, np.tile(first.data, rows.shape[0]))
    assert len(_vals) + len(_values) <= A.nnz / 2  # the rows outside runs, and one row per run


@pytest.mark.parametrize("delta, merged", [(1e-13, True), (1e-9, False)])
def test_patterns_merge_only_within_the_tolerance(delta, merged):
    """Two stencils 1e-13 apart (relative) are one; 1e-9 apart they stay two, and their
    rows, which alternate, form no runs: the stencil layout."""
    system = alternating_system(delta)
    matrix = sparse.kernel_matrix(system.A)
    assert matrix.layout == ("translation" if merged else "stencil")
    if merged:
        interior = sparse.merged_matrix(matrix)[2:-2]  # rows with all five offsets
        assert len(np.unique(interior.data)) == 5  # the even rows' values, for every row


def test_stencil_layout_is_exact_and_compact():
    system = stencil_system()
    A = system.A
    row_pattern, pattern_ptr, offsets, values = sparse.stencil_matrix(
        sparse.lattice_matrix(A)
    ).arrays
    assert row_pattern.dtype == np.uint16 and offsets.dtype == np.int16
    patterns = len(pattern_ptr) - 1
    assert 1 < patterns <= sparse.MAX_PATTERNS and len(values) * sparse.MIN_SHARE <= A.nnz
    assert len(np.unique(row_pattern)) == patterns  # every pattern is some row's
    lengths = np.diff(pattern_ptr)[row_pattern]
    assert np.array_equal(lengths, np.diff(A.indptr))
    entry = np.concatenate([np.arange(pattern_ptr[q], pattern_ptr[q + 1]) for q in row_pattern])
    rows = np.repeat(np.arange(system.n), lengths)
    assert np.array_equal(rows + offsets[entry], A.indices)
    assert np.array_equal(values[entry].view(np.int64), A.data.view(np.int64))  # bitwise
    assert sparse.kernel_matrix(A).nbytes < A.nnz  # under a byte per entry


def test_lattice_layout_is_exact_and_compact():
    system = plate_system()
    offsets, codes, table = sparse.lattice_matrix(system.A).arrays[1:]
    assert offsets.itemsize + codes.itemsize == 4
    rows = np.repeat(np.arange(system.n), np.diff(system.A.indptr))
    assert np.array_equal(rows + offsets, system.A.indices)
    assert np.array_equal(table[codes], system.A.data)
    assert len(table) == len(np.unique(system.A.data)) <= sparse.MAX_CODES


@pytest.mark.parametrize("case", ["small lattice", "few values"])
def test_lattice_layout_where_the_stencil_layout_does_not_hold(case):
    """Rows that share too few patterns (each stored pattern entry read by fewer than
    MIN_SHARE rows on average) and form no runs of MIN_RUN rows (a 3D lattice of 12 a
    side) keep the lattice layout."""
    system = (
        plate_system(nx=12, dim=3)
        if case == "small lattice"
        else random_system(n=2000, density=0.01, values=20)
    )
    assert sparse.stencil_matrix(sparse.lattice_matrix(system.A)) is None
    assert sparse.kernel_matrix(system.A).layout == "lattice"


@pytest.mark.parametrize("case", ["jitter", "many values", "far column"])
def test_plain_layout_where_the_lattice_layout_does_not_hold(case):
    if case == "jitter":
        system = plate_system(jitter=0.1)
    elif case == "many values":
        system = random_system(n=2000, density=0.01, values=sparse.MAX_CODES + 1000)
    else:
        n = sparse.MAX_OFFSET + 2
        A = sp.diags(
            [-1.0 - np.arange(n) % 2, [1.0]], [0, n - 1], format="csr"
        )  # rows alternate: no runs
        system = LinearSystem(A=A, b=np.zeros(n))
    assert sparse.kernel_matrix(system.A).layout == "plain"


def reference_step(name, A, b, u, dt, previous):
    """The schemes of sph.integrate.integrators with plain scipy products."""
    D = lambda v: A @ v + b  # noqa: E731
    if name == "euler":
        return u + dt * D(u)
    if name == "heun":
        k1 = D(u)
        return u + dt / 2 * (k1 + D(u + dt * k1))
    if name == "rk4":
        k1 = D(u)
        k2 = D(u + dt / 2 * k1)
        k3 = D(u + dt / 2 * k2)
        k4 = D(u + dt * k3)
        return u + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert name == "as_printed", f"no plain scheme for {name}: add one here"
    k1 = D(u)
    return previous + dt / 2 * (k1 + D(u + dt * k1))


@pytest.mark.parametrize("values", [None, 20, "lattice"])
@pytest.mark.parametrize("name", [n for n in INTEGRATORS if not INTEGRATORS[n].implicit])
def test_steppers_equal_the_plain_schemes(name, values):
    system = stencil_system() if values == "lattice" else random_system(values=values)
    dt = 0.05 if values != "lattice" else 1e-5
    u0 = np.random.default_rng(4).standard_normal(system.n)
    stepper = INTEGRATORS[name].stepper(system, dt)
    assert stepper.layout == {None: "plain", 20: "lattice", "lattice": "translation"}[values]
    fast, slow, previous = u0.copy(), u0.copy(), u0.copy()
    for _ in range(5):
        fast = stepper.step(fast)
        slow, previous = reference_step(name, system.A, system.b, slow, dt, previous), slow
    assert np.allclose(fast, slow, rtol=1e-12, atol=1e-12 * np.abs(slow).max())


@pytest.mark.parametrize("special", [None, np.nan, np.inf, -np.inf, -1e300, 5e-324, -0.0])
def test_max_abs_is_numpys_or_inf_where_not_finite(special):
    u = np.random.default_rng(7).standard_normal(1001)
    if special is not None:
        u[500] = special
    expected = np.inf if not np.all(np.isfinite(u)) else np.abs(u).max()
    assert sparse.max_abs(u) == expected
    assert sparse.max_abs(u[:0]) == 0.0
