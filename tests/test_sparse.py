"""The fast paths against simple reference implementations, to round-off: the fused CSR
stage kernels (serial and threaded builds) against scipy's product, and each explicit
stepper against the same scheme written with plain scipy products."""

import numpy as np
import pytest
import scipy.sparse as sp

from sph import sparse
from sph.assembly import LinearSystem
from sph.integrators import INTEGRATORS


def random_system(n=300, density=0.05, seed=1) -> LinearSystem:
    rng = np.random.default_rng(seed)
    A = sp.random(n, n, density=density, random_state=seed, format="csr") - 3 * sp.identity(n)
    return LinearSystem(A=A.tocsr(), b=rng.standard_normal(n))


@pytest.mark.parametrize("threaded", [False, True])
def test_stage_kernel_equals_scipy(threaded):
    system = random_system()
    v, u = np.random.default_rng(2).standard_normal((2, system.n))
    acc, nxt, first = np.ones(system.n), np.empty(system.n), np.empty(system.n)
    indptr, indices, data = sparse.csr_arrays(system.A)
    sparse.STAGE[threaded](indptr, indices, data, system.b, v, u, acc, nxt, 0.3, 0.7, False, True)
    sparse.STAGE[threaded](indptr, indices, data, system.b, v, u, first, first, 0.0, 0.7, True, False)
    k = system.A @ v + system.b
    assert np.allclose(acc, 1 + 0.7 * k, rtol=1e-14, atol=1e-14)
    assert np.allclose(nxt, u + 0.3 * k, rtol=1e-14, atol=1e-14)
    assert np.allclose(first, u + 0.7 * k, rtol=1e-14, atol=1e-14)
    out = np.empty(system.n)
    sparse.RATE[threaded](indptr, indices, data, system.b, v, out)
    assert np.allclose(out, k, rtol=1e-14, atol=1e-14)


def test_serial_and_threaded_builds_agree_bitwise():
    system = random_system(n=2000, density=0.01)
    v = np.random.default_rng(3).standard_normal(system.n)
    outs = []
    for threaded in (False, True):
        out = np.empty(system.n)
        sparse.RATE[threaded](*sparse.csr_arrays(system.A), system.b, v, out)
        outs.append(out)
    assert np.array_equal(*outs)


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
    k1 = D(u)  # as_printed
    return previous + dt / 2 * (k1 + D(u + dt * k1))


@pytest.mark.parametrize("name", ["euler", "heun", "rk4", "as_printed"])
def test_steppers_equal_the_plain_schemes(name):
    system = random_system()
    dt = 0.05
    u0 = np.random.default_rng(4).standard_normal(system.n)
    stepper = INTEGRATORS[name].stepper(system, dt)
    fast, slow, previous = u0.copy(), u0.copy(), u0.copy()
    for _ in range(5):
        fast = stepper.step(fast)
        slow, previous = reference_step(name, system.A, system.b, slow, dt, previous), slow
    assert np.allclose(fast, slow, rtol=1e-12, atol=1e-12 * np.abs(slow).max())
