"""The fast paths against simple reference implementations: the fused CSR stage kernels
(both layouts, serial and threaded builds) against scipy's product, the layouts against
each other bitwise, and each explicit stepper against the same scheme written with plain
scipy products."""

import numpy as np
import pytest
import scipy.sparse as sp

from sph import sparse
from sph.assembly import LinearSystem
from sph.integrators import INTEGRATORS
from sph.solver import build_system
from sph.method import parse_spec

from helpers import DIRICHLET0

BUILDS = [(layout, threaded) for layout in sparse.ROWS for threaded in (False, True)]


def random_system(n=300, density=0.05, seed=1, values=None) -> LinearSystem:
    """A random sparse system; ``values``: draw A's off-diagonal values from this many."""
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=seed, format="csr")
    if values is not None:
        A.data = rng.integers(1, values + 1, A.nnz) / values
    A = (A - 3 * sp.identity(n)).tocsr()
    A.sort_indices()
    return LinearSystem(A=A, b=rng.standard_normal(n))


def plate_system(jitter=0.0) -> LinearSystem:
    spec = dict(dim=2, domain=[[0, 2], [0, 2]], diffusivity=1.0, initial=1, boundary=DIRICHLET0,
                t_end=0.01, nx=24, operator="gradient", ghosts="phantom", jitter=jitter)
    return build_system(parse_spec(spec))[2]


def arrays(system, layout):
    matrix = sparse.kernel_matrix(system.A)
    assert matrix.layout == layout
    return matrix.arrays


@pytest.mark.parametrize("layout, threaded", BUILDS)
def test_stage_kernel_equals_scipy(layout, threaded):
    system = random_system(values=50) if layout == "lattice" else random_system()
    v, u = np.random.default_rng(2).standard_normal((2, system.n))
    acc, nxt, first = np.ones(system.n), np.empty(system.n), np.empty(system.n)
    csr = arrays(system, layout)
    sparse.STAGE[layout, threaded](*csr, system.b, v, u, acc, nxt, 0.3, 0.7, False, True)
    sparse.STAGE[layout, threaded](*csr, system.b, v, u, first, first, 0.0, 0.7, True, False)
    k = system.A @ v + system.b
    assert np.allclose(acc, 1 + 0.7 * k, rtol=1e-14, atol=1e-14)
    assert np.allclose(nxt, u + 0.3 * k, rtol=1e-14, atol=1e-14)
    assert np.allclose(first, u + 0.7 * k, rtol=1e-14, atol=1e-14)
    out = np.empty(system.n)
    sparse.RATE[layout, threaded](*csr, system.b, v, out)
    assert np.allclose(out, k, rtol=1e-14, atol=1e-14)


def test_every_build_and_layout_agree_bitwise():
    system = random_system(n=2000, density=0.01, values=200)
    lattice = sparse.kernel_matrix(system.A).arrays
    A = system.A
    plain = sparse.plain_matrix(A).arrays
    v = np.random.default_rng(3).standard_normal(system.n)
    outs = []
    for layout, threaded in BUILDS:
        out = np.empty(system.n)
        sparse.RATE[layout, threaded](*(lattice if layout == "lattice" else plain), system.b, v, out)
        outs.append(out)
    assert all(np.array_equal(outs[0], out) for out in outs[1:])


def test_lattice_layout_is_exact_and_compact():
    system = plate_system()
    offsets, codes, table = arrays(system, "lattice")[1:]
    assert offsets.itemsize + codes.itemsize == 4
    rows = np.repeat(np.arange(system.n), np.diff(system.A.indptr))
    assert np.array_equal(rows + offsets, system.A.indices)
    assert np.array_equal(table[codes], system.A.data)
    assert len(table) == len(np.unique(system.A.data)) <= sparse.MAX_CODES


@pytest.mark.parametrize("case", ["jitter", "many values", "far column"])
def test_plain_layout_where_the_lattice_layout_does_not_hold(case):
    if case == "jitter":
        system = plate_system(jitter=0.1)
    elif case == "many values":
        system = random_system(n=2000, density=0.01, values=sparse.MAX_CODES + 1000)
    else:
        n = sparse.MAX_OFFSET + 2
        A = sp.diags([-np.ones(n), [1.0]], [0, n - 1], format="csr")
        system = LinearSystem(A=A, b=np.zeros(n))
    assert sparse.kernel_matrix(system.A).layout == "plain"


def reference_step(name, A, b, u, dt, previous):
    """The schemes of sph.integrators with plain scipy products."""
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


@pytest.mark.parametrize("values", [None, 20])
@pytest.mark.parametrize("name", [n for n in INTEGRATORS if not INTEGRATORS[n].implicit])
def test_steppers_equal_the_plain_schemes(name, values):
    system = random_system(values=values)
    dt = 0.05
    u0 = np.random.default_rng(4).standard_normal(system.n)
    stepper = INTEGRATORS[name].stepper(system, dt)
    assert stepper.layout == ("plain" if values is None else "lattice")
    fast, slow, previous = u0.copy(), u0.copy(), u0.copy()
    for _ in range(5):
        fast = stepper.step(fast)
        slow, previous = reference_step(name, system.A, system.b, slow, dt, previous), slow
    assert np.allclose(fast, slow, rtol=1e-12, atol=1e-12 * np.abs(slow).max())
