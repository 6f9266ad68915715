"""Kernels: normalisation, closed forms, derivatives, support, Mueller's positive Laplacian."""

import numpy as np
import pytest

from sph.discretise.kernels import KERNELS
from sph.problem.errors import SpecError

SPEC_KERNELS = [
    "cubic_spline",
    "quintic_spline",
    "wendland_c2",
    "wendland_c4",
    "gaussian",
    "muller",
]
NAMES = list(KERNELS)
DIMS = [1, 2, 3]
H = 0.7  # not 1, so that the h scaling is exercised


def test_registry_has_the_spec_kernels():
    assert set(SPEC_KERNELS) <= set(KERNELS)
    for name in NAMES:
        assert KERNELS[name].name == name and KERNELS[name].description


def test_unknown_kernel_lists_valid_names():
    with pytest.raises(SpecError) as info:
        KERNELS["nope"]
    assert info.value.key == "kernel"
    assert "nope" in str(info.value)
    for name in NAMES:
        assert name in str(info.value)


def _cartesian_midpoint(kernel, dim, n):
    """Midpoint sum of W(|x|) over the cube [-R, R]^dim, n cells per axis (cell faces on 0, +-R)."""
    radius = kernel.support * H
    edges = np.linspace(-radius, radius, n + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    dx = edges[1] - edges[0]
    if dim == 1:
        r = np.abs(centres)
    else:
        x, y = np.meshgrid(centres, centres, indexing="ij")
        r = np.hypot(x, y)
    return kernel.w(r, H, dim).sum() * dx**dim


def _radial_gauss(kernel, dim, panels=50, order=10):
    """S_d int_0^R W(r) r^(d-1) dr by composite Gauss-Legendre on panels aligned with integer q.

    The substitution r = R t^2 (dr = 2 R t dt) removes Mueller's singularity at r = 0
    (q ln q in 2D becomes t^3 ln t, smooth enough for Gauss-Legendre).
    """
    radius = kernel.support * H
    nodes, weights = np.polynomial.legendre.leggauss(order)
    edges = np.linspace(0.0, 1.0, panels + 1)
    lo, hi = edges[:-1, None], edges[1:, None]
    t = (0.5 * (hi - lo) * nodes + 0.5 * (hi + lo)).ravel()
    wt = (0.5 * (hi - lo) * weights).ravel()
    if kernel.name == "muller":
        r, jac = radius * t**2, 2 * radius * t
    else:
        r, jac = radius * t, radius
    area = {1: 2.0, 2: 2 * np.pi, 3: 4 * np.pi}[dim]
    return area * np.sum(wt * jac * kernel.w(r, H, dim) * r ** (dim - 1))


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", DIMS)
def test_normalisation(name, dim):
    """The integral of W over its support is 1, computed independently of sigma's quadrature.

    1D and 2D: Cartesian midpoint sums (the 2D Mueller kernel has a log singularity at the
    origin that the Cartesian sum resolves too slowly, so it uses the radial rule). 3D: radial
    composite Gauss-Legendre, with a square-root substitution for the singular Mueller kernel.
    """
    kernel = KERNELS[name]
    if dim == 3 or (dim == 2 and name == "muller"):
        total = _radial_gauss(kernel, dim)
    else:
        total = _cartesian_midpoint(kernel, dim, n=20_000 if dim == 1 else 1000)
    assert total == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize(
    "name, dim, sigma",
    [
        ("cubic_spline", 1, 1.0),
        ("cubic_spline", 2, 15 / (7 * np.pi)),
        ("cubic_spline", 3, 3 / (2 * np.pi)),
        ("quintic_spline", 1, 1 / 120),
        ("quintic_spline", 2, 7 / (478 * np.pi)),
        # int_0^3 f q^2 dq = (3^8 - 6 * 2^8 + 15) / 168 = 30, so 1 / (4 pi 30) = 1/(120 pi);
        # the 3/(359 pi) of the literature is 0.28 % too large
        ("quintic_spline", 3, 1 / (120 * np.pi)),
        ("wendland_c2", 1, 3 / 4),
        ("wendland_c2", 2, 7 / (4 * np.pi)),
        ("wendland_c2", 3, 21 / (16 * np.pi)),
        ("wendland_c4", 2, 9 / (4 * np.pi)),
        ("wendland_c4", 3, 495 / (256 * np.pi)),
        ("muller", 1, 2.0),
        ("muller", 2, 40 / np.pi),
        ("muller", 3, 15 / (2 * np.pi)),
    ],
)
def test_sigma_closed_forms(name, dim, sigma):
    assert KERNELS[name].sigma(dim) == pytest.approx(sigma, rel=1e-12)


def test_quintic_3d_is_not_the_often_quoted_constant():
    assert KERNELS["quintic_spline"].sigma(3) != pytest.approx(3 / (359 * np.pi), rel=1e-3)


def _sample_q(kernel, n=40, seed=0):
    """q in (0.2, 0.97 support), away from the knots at integer q and Mueller's singularity."""
    q = np.random.default_rng(seed).uniform(0.2, 0.97 * kernel.support, 4 * n)
    return q[np.abs(q - np.round(q)) > 0.02][:n]


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", DIMS)
def test_dw_matches_finite_difference(name, dim):
    kernel = KERNELS[name]
    r = _sample_q(kernel) * H
    step = 1e-5 * H
    fd = (kernel.w(r + step, H, dim) - kernel.w(r - step, H, dim)) / (2 * step)
    dw = kernel.dw(r, H, dim)
    np.testing.assert_allclose(dw, fd, rtol=1e-6, atol=1e-6 * np.abs(dw).max())


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", DIMS)
def test_laplacian_matches_cartesian_finite_difference(name, dim):
    """Sum over axes of second central differences of W(|x|) at random points x."""
    kernel = KERNELS[name]
    rng = np.random.default_rng(1)
    r = _sample_q(kernel) * H
    direction = rng.normal(size=(r.size, dim))
    x = r[:, None] * direction / np.linalg.norm(direction, axis=1, keepdims=True)
    step = 1e-4 * H
    w0 = kernel.w(r, H, dim)
    fd = np.zeros_like(r)
    for axis in range(dim):
        e = np.zeros(dim)
        e[axis] = step
        plus = kernel.w(np.linalg.norm(x + e, axis=1), H, dim)
        minus = kernel.w(np.linalg.norm(x - e, axis=1), H, dim)
        fd += (plus - 2 * w0 + minus) / step**2
    lap = kernel.laplacian(r, H, dim)
    np.testing.assert_allclose(lap, fd, rtol=1e-5, atol=1e-5 * np.abs(lap).max())


@pytest.mark.parametrize("name", [n for n in NAMES if n != "muller"])
@pytest.mark.parametrize("dim", DIMS)
def test_laplacian_at_origin_is_the_limit(name, dim):
    kernel = KERNELS[name]
    at_zero = kernel.laplacian(np.array([0.0]), H, dim)
    assert np.isfinite(at_zero).all()
    np.testing.assert_allclose(at_zero, kernel.laplacian(np.array([1e-6 * H]), H, dim), rtol=1e-5)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("dim", DIMS)
def test_compact_support(name, dim):
    kernel = KERNELS[name]
    edge = kernel.support * H
    outside = edge * np.array([1.0, 1.0 + 1e-12, 1.3, 5.0])
    for values in (
        kernel.w(outside, H, dim),
        kernel.dw(outside, H, dim),
        kernel.laplacian(outside, H, dim),
    ):
        np.testing.assert_array_equal(values, 0.0)
    assert kernel.w(np.array([0.99 * edge]), H, dim)[0] > 0


@pytest.mark.parametrize("dim", DIMS)
def test_muller_laplacian_positive_on_support(dim):
    kernel = KERNELS["muller"]
    r = np.linspace(0.0, H, 2001)[1:-1]
    lap = kernel.laplacian(r, H, dim)
    assert (lap > 0).all()
    # and proportional to (1 - q), finite at the origin
    ratio = lap / (1 - r / H)
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-12)
    assert kernel.laplacian(np.array([0.0]), H, dim)[0] == pytest.approx(ratio[0], rel=1e-12)
