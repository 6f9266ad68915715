"""reference.anisotropic: exact solutions under a conductivity tensor K, each checked against
the PDE by independent centred differences (with error bounds from the steps), the periodic
pulse's conservation, periodicity, truncation bound and agreement with its Fourier series, the
isotropic limit, and the refusal of bad tensors."""

import itertools
import math

import numpy as np
import pytest

from reference import anisotropic as A

EPS_U = 1e-14  # bound of the relative rounding error of one value of a solution
K2 = A.tensor([2.0, 0.5], 30.0)
K3 = A.tensor(
    [2.0, 0.5, 1.2],
    0.0,
    rotation=np.linalg.qr(np.array([[1.0, 0.3, -0.2], [0.4, 1.0, 0.1], [-0.3, 0.2, 1.0]]))[0],
)
TENSORS = {2: K2, 3: K3}


def flipped(K):
    """K with its off-diagonal entries negated (the rotation mirrored): the same principal
    values and diagonal, so only the cross derivatives tell it from K."""
    return 2 * np.diag(np.diag(K)) - K


# -- centred differences ------------------------------------------------------------------


def div_K_grad(u, x, K, h):
    """sum_ab K_ab d_a d_b u by the 3-point second difference (error <= h^2 M4 / 12) and the
    4-point mixed difference (odd-odd, so the third-order terms cancel: error <= 2/3 h^2 M4),
    M4 a bound of the 4th partial derivatives of u near x."""
    d = x.shape[1]
    e = np.eye(d) * h
    u0 = u(x)
    out = np.zeros(len(x))
    for a in range(d):
        out += K[a, a] * (u(x + e[a]) - 2 * u0 + u(x - e[a])) / h**2
    for a, b in itertools.combinations(range(d), 2):
        mixed = (
            u(x + e[a] + e[b]) - u(x + e[a] - e[b]) - u(x - e[a] + e[b]) + u(x - e[a] - e[b])
        ) / (4 * h**2)
        out += 2 * K[a, b] * mixed
    return out


def space_bound(K, h, M4, umax):
    """The truncation bound of :func:`div_K_grad` plus its rounding (EPS_U of each value)."""
    d = len(K)
    diag = sum(K[a, a] for a in range(d))
    cross = sum(2 * abs(K[a, b]) for a, b in itertools.combinations(range(d), 2))
    return (diag / 12 + cross * 2 / 3) * h**2 * M4 + (4 * diag + cross) * EPS_U * umax / h**2


def time_derivative(u, t, tau):
    """(u(t + tau) - u(t - tau)) / (2 tau): error <= tau^2 M3 / 6 + EPS_U umax / tau."""
    return (u(t + tau) - u(t - tau)) / (2 * tau)


def cloud(dim, n=40, seed=1, lo=0.0, hi=1.0):
    return np.random.default_rng(seed).uniform(lo, hi, (n, dim))


# -- tensors ------------------------------------------------------------------------------


def test_tensor_has_the_given_principal_axes_and_values():
    a = math.radians(30)
    first, second = np.array([math.cos(a), math.sin(a)]), np.array([-math.sin(a), math.cos(a)])
    np.testing.assert_allclose(K2 @ first, 2.0 * first, rtol=0, atol=1e-15)
    np.testing.assert_allclose(K2 @ second, 0.5 * second, rtol=0, atol=1e-15)
    assert K2[0, 1] == pytest.approx(1.5 * math.sin(a) * math.cos(a), rel=1e-14)
    K = A.tensor([3.0, 1.0, 0.25], 30.0)  # about z: the xy block as in 2D, z the third axis
    np.testing.assert_allclose(K[:2, :2], A.tensor([3.0, 1.0], 30.0), atol=1e-15)
    np.testing.assert_allclose(K[2], [0, 0, 0.25], atol=1e-15)
    np.testing.assert_allclose(np.linalg.eigvalsh(K3), [0.5, 1.2, 2.0], rtol=1e-14)
    np.testing.assert_allclose(A.tensor([0.7, 0.7], 63.0), 0.7 * np.eye(2), atol=1e-15)
    assert A.tensor([4.0], 0.0).tolist() == [[4.0]]
    assert np.array_equal(A.check_tensor(K3, 3), K3)


@pytest.mark.parametrize(
    "K, dim, message",
    [
        ([[1.0, 0.2], [0.3, 1.0]], 2, "not symmetric, K[0, 1] = 0.2 but K[1, 0] = 0.3"),
        ([[1.0, 1.0 + 1e-11], [1.0, 1.0]], 2, "not symmetric"),
        ([[1.0, 2.0], [2.0, 1.0]], 2, "not positive definite, smallest eigenvalue -1"),
        ([[1.0, 1.0], [1.0, 1.0]], 2, "not positive definite, smallest eigenvalue 0"),
        (-np.eye(3), 3, "smallest eigenvalue -1"),
        (np.eye(3), 2, "expected a 2 x 2 matrix, got shape (3, 3)"),
        (np.ones((2, 3)), 2, "got shape (2, 3)"),
        ([1.0, 1.0], 2, "got shape (2,)"),
        ([[1.0, np.nan], [np.nan, 1.0]], 2, "finite"),
    ],
)
def test_bad_tensors_are_refused(K, dim, message):
    with pytest.raises(ValueError, match="conductivity tensor") as info:
        A.check_tensor(K, dim)
    assert message in str(info.value)


def test_symmetry_is_checked_to_a_relative_1e_12():
    K = np.array([[1e6, 3e5], [3e5 * (1 + 1e-13), 2e6]])  # within 1e-12 of the largest entry
    assert A.check_tensor(K, 2)[0, 1] == A.check_tensor(K, 2)[1, 0]
    with pytest.raises(ValueError, match="not symmetric"):
        A.check_tensor(K * [[1, 1], [1 + 1e-8, 1]], 2)


def test_bad_tensor_arguments_are_refused():
    for principal in ([1.0, 0.0], [1.0, -2.0], [1.0] * 4, []):
        with pytest.raises(ValueError, match="principal values"):
            A.tensor(principal, 0.0)
    with pytest.raises(ValueError, match="not orthogonal"):
        A.tensor([1.0, 2.0], rotation=[[1.0, 0.1], [0.0, 1.0]])
    with pytest.raises(ValueError, match="either angle_deg or rotation"):
        A.tensor([1.0, 2.0], 10.0, rotation=np.eye(2))
    with pytest.raises(ValueError, match="not positive definite"):
        A.pulse([[0.0, 0.0]], 0.1, [[1.0, 2.0], [2.0, 1.0]], [0.0, 0.0])
    with pytest.raises(ValueError, match="t \\+ t0 > 0"):
        A.pulse([[0.0, 0.0]], 0.0, K2, [0.0, 0.0])
    with pytest.raises(ValueError, match="integers"):
        A.mode([[0.0, 0.0]], 0.1, K2, 0, 1, [1, 0.5])


# -- the Gaussian pulse -------------------------------------------------------------------


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_isotropic_tensor_gives_the_isotropic_gaussian(dim):
    k, rho_c, M, t, t0 = 1.7, 2.5, 3.0, 0.04, 0.01
    x0 = np.full(dim, 0.3)
    x = cloud(dim, 50, lo=-0.5, hi=1.0)
    lam, s = k / rho_c, t + t0
    exact = (
        M * (4 * math.pi * lam * s) ** (-dim / 2) * np.exp(-((x - x0) ** 2).sum(1) / (4 * lam * s))
    )
    u = A.pulse(x, t, k * np.eye(dim), x0, mass=M, rho_c=rho_c, t0=t0)
    np.testing.assert_allclose(u, exact, rtol=1e-13, atol=0)
    K = A.tensor([k] * dim, 40.0 if dim > 1 else 0.0)  # rotated isotropic: the same
    np.testing.assert_allclose(A.pulse(x, t, K, x0, M, rho_c, t0), exact, rtol=1e-13)


def pulse_M4(t, K, rho_c=1.0):
    """Any 4th partial of the pulse is at most 3 peak / sigma^4, sigma^2 = 2 s lambda_min(D):
    along a line it is a 1D Gaussian of variance >= sigma^2, whose 4th derivative is at most
    3 / sigma^4 of its top, and a symmetric 4-tensor's largest entry is at most its largest
    value on unit vectors (Banach 1938)."""
    sigma2 = 2 * t * np.linalg.eigvalsh(np.asarray(K) / rho_c)[0]
    return 3 * A.peak(t, K, rho_c=rho_c) / sigma2**2


def pulse_M3t(x, t, tau, K, x0, rho_c=1.0, images=None, L=None):
    """A bound of |u_ttt| on [t - tau, t + tau]: each image is f(s) = C s^(-d/2) exp(-q / (4 s)),
    f''' = f (g^3 + 3 g g' + g''), g = -d / (2 s) + q / (4 s^2), summed in absolute value over
    the images, at the three times, doubled (tau / t <= 1e-3: f''' varies by far less)."""
    D = np.asarray(K) / rho_c
    d = len(D)
    shifts = (
        [np.zeros(d)]
        if images is None
        else [np.array(n) * L for n in itertools.product(*(range(-c, c + 1) for c in images))]
    )
    y = x - x0
    if L is not None:
        y = y - L * np.round(y / L)
    worst = np.zeros(len(x))
    for s in (t - tau, t, t + tau):
        total = np.zeros(len(x))
        for shift in shifts:
            r = y - shift
            q = np.einsum("pa,pa->p", r, np.linalg.solve(D, r.T).T)
            f = A.peak(s, K, rho_c=rho_c) * np.exp(-q / (4 * s))
            g, g1, g2 = (
                -d / (2 * s) + q / (4 * s**2),
                d / (2 * s**2) - q / (2 * s**3),
                -d / s**3 + 3 * q / (2 * s**4),
            )
            total += np.abs(f * (g**3 + 3 * g * g1 + g2))
        worst = np.maximum(worst, total)
    return 2 * worst.max()


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("rho_c", [1.0, 2.0])
def test_pulse_satisfies_the_pde_by_centred_differences(dim, rho_c):
    K, x0, t = TENSORS[dim], np.full(dim, 0.5), 0.02
    x = x0 + cloud(dim, 30, lo=-0.4, hi=0.4)
    h, tau = 3e-4, 1e-5
    u = lambda p, s=t: A.pulse(p, s, K, x0, rho_c=rho_c)
    ut = time_derivative(lambda s: u(x, s), t, tau)
    space = div_K_grad(u, x, K, h)
    umax = A.peak(t - tau, K, rho_c=rho_c)
    bound = space_bound(K, h, pulse_M4(t - tau, K, rho_c), umax) + rho_c * (
        tau**2 * pulse_M3t(x, t, tau, K, x0, rho_c) / 6 + EPS_U * umax / tau
    )
    residual = np.abs(rho_c * ut - space)
    assert residual.max() <= bound
    assert bound <= 1e-3 * np.abs(space).max()  # the check is sharp...
    wrong = np.abs(rho_c * ut - div_K_grad(u, x, flipped(K), h))
    assert wrong.max() > 100 * bound  # ...enough to see the cross terms


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_pulse_satisfies_the_pde_by_centred_differences(dim):
    K, x0, t, rho_c = TENSORS[dim], np.full(dim, 0.2), 0.06, 1.5
    lo, hi = np.zeros(dim), np.ones(dim)
    images, _ = A.image_counts(t, K, lo, hi, rho_c)
    x = cloud(dim, 30)
    h, tau = 3e-4, 2e-5
    u = lambda p, s=t: A.pulse_periodic(p, s, K, x0, lo, hi, rho_c=rho_c, images=images)
    ut = time_derivative(lambda s: u(x, s), t, tau)
    space = div_K_grad(u, x, K, h)
    count = np.prod(2 * images + 1)  # each image's 4th derivatives, as for the pulse
    umax = count * A.peak(t - tau, K, rho_c=rho_c)
    M3t = pulse_M3t(x, t, tau, K, x0, rho_c, images, hi - lo)
    bound = space_bound(K, h, count * pulse_M4(t - tau, K, rho_c), umax) + rho_c * (
        tau**2 * M3t / 6 + EPS_U * umax / tau
    )
    assert np.abs(rho_c * ut - space).max() <= bound
    assert bound <= 1e-2 * np.abs(space).max()
    assert np.abs(rho_c * ut - div_K_grad(u, x, flipped(K), h)).max() > 10 * bound


def periodic_grid(dim, n, lo, hi):
    """Cell centres of an n^dim grid: the periodic midpoint (= trapezoid) rule, exact up to
    the Fourier coefficients at wavenumbers 2 pi n / L, here exp(-lambda_min (2 pi n)^2 s)."""
    axes = [lo[a] + (np.arange(n) + 0.5) * (hi[a] - lo[a]) / n for a in range(dim)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)


@pytest.mark.slow
@pytest.mark.parametrize("dim, n", [(2, 96), (3, 40)])
@pytest.mark.parametrize("t", [0.005, 0.3])
def test_periodic_pulse_integrates_to_its_mass(dim, n, t):
    # the midpoint rule's error exp(-0.5 (2 pi 40)^2 0.015) ~ 1e-206 at worst; the pulse's
    # tail outside the box (t = 0.3: most of the mass) comes back as images
    K, M, rho_c, t0 = TENSORS[dim], 2.5, 0.8, 0.01
    lo, hi = np.array([-1.0, 0.0, 0.5][:dim]), np.array([1.0, 1.5, 1.5][:dim])
    x0 = np.array([0.9, 0.1, 0.6][:dim])  # near a corner: the images carry part of the mass
    x = periodic_grid(dim, n, lo, hi)
    u = A.pulse_periodic(x, t, K, x0, lo, hi, mass=M, rho_c=rho_c, t0=t0)
    total = u.sum() * np.prod(hi - lo) / n**dim
    assert abs(total - M) <= 1e-10 * M
    free = A.pulse(x, t, K, x0, mass=M, rho_c=rho_c, t0=t0).sum() * np.prod(hi - lo) / n**dim
    assert free < M * (1 - 1e-4)  # without images the box misses mass: they matter here


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_pulse_is_periodic_and_agrees_with_its_fourier_series(dim):
    K, x0, t = TENSORS[dim], np.array([0.1, 0.8, 0.45][:dim]), 0.04
    lo, hi = np.array([0.0, -0.5, 0.0][:dim]), np.array([1.0, 0.7, 1.3][:dim])
    L = hi - lo
    x = cloud(dim, 25, seed=3) * L + lo
    u = A.pulse_periodic(x, t, K, x0, lo, hi)
    top = A.peak(t, K)
    counts, _ = A.image_counts(t, K, lo, hi)
    for shift in [np.eye(dim)[0], -np.eye(dim)[-1], np.ones(dim), [2, -1, 3][:dim]]:
        moved = A.pulse_periodic(x + shift * L, t, K, x0, lo, hi)
        np.testing.assert_allclose(moved, u, rtol=0, atol=1e-13 * top)
        # the same shift by a lattice vector, summed without the reduction into the box
        unreduced = A.pulse_periodic(x + shift * L, t, K, x0 + shift * L, lo, hi, images=counts)
        np.testing.assert_allclose(unreduced, u, rtol=0, atol=1e-13 * top)
    # Poisson summation: sum_n G(y - n L) = (M / V) sum_k exp(-k^T D k s) cos(k . y), the terms
    # left out below exp(-40) each, fewer than (2 m + 1)^d of them beyond
    lam_min = np.linalg.eigvalsh(K)[0]
    m = int(np.ceil(np.sqrt(40 / (lam_min * t)) * L.max() / (2 * np.pi)))
    series = np.zeros(len(x))
    for n in itertools.product(range(-m, m + 1), repeat=dim):
        k = 2 * np.pi * np.array(n) / L
        series += np.exp(-k @ K @ k * t) * np.cos((x - x0) @ k)
    series /= np.prod(L)
    np.testing.assert_allclose(u, series, rtol=0, atol=1e-12 * top)


@pytest.mark.parametrize(
    "K, t",
    [
        (K2, 0.05),
        (K2, 0.3),
        (A.tensor([3.0, 0.2], 60.0), 0.3),
        (np.diag([2.0, 0.5]), 0.3),
        (K3, 0.1),
    ],
)
@pytest.mark.parametrize("rtol", [1e-3, 1e-6, 1e-10])
def test_image_truncation_bound_holds_and_is_not_loose(K, t, rtol):
    dim = len(K)
    lo, hi = np.zeros(dim), np.ones(dim)
    counts, bound = A.image_counts(t, K, lo, hi, rtol=rtol)
    assert bound <= rtol
    assert bound == A.image_bound(t, K, lo, hi, counts)
    g = np.linspace(0, 1, 21 if dim == 2 else 9)  # includes y = +-L/2, the worst points
    x = np.stack(np.meshgrid(*[g] * dim, indexing="ij"), -1).reshape(-1, dim)
    x0 = np.array([0.5, 0.5, 0.5][:dim])
    u = A.pulse_periodic(x, t, K, x0, lo, hi, images=counts)
    many = A.pulse_periodic(x, t, K, x0, lo, hi, images=counts + 8)
    error = np.abs(many - u).max() / A.peak(t, K)
    assert error <= bound
    if bound > 1e-12:  # above rounding: the actual error is within a factor 20 of the bound
        assert error >= bound / 20
    fewer = counts.copy()
    fewer[np.argmax(counts)] -= 1  # and the count is not larger than the bound needs
    assert A.image_bound(t, K, lo, hi, fewer) > rtol / dim


def test_image_count_is_capped():
    with pytest.raises(ValueError, match="image shifts"):
        A.image_counts(1e4, K3, 0, 0.1, rtol=1e-14)


# -- the Fourier mode ---------------------------------------------------------------------


@pytest.mark.parametrize("dim, m", [(2, [1, -2]), (2, [3, 1]), (3, [1, 2, -1])])
def test_mode_satisfies_the_pde_for_any_tensor(dim, m):
    K, rho_c, t, phase, amp = TENSORS[dim], 1.3, 0.01, 0.4, 2.0
    lo, hi = np.array([0.0, -1.0, 0.5][:dim]), np.array([1.0, 1.0, 2.0][:dim])
    x = cloud(dim, 30) * (hi - lo) + lo
    k = A.wavevector(lo, hi, m)
    rate = A.mode_rate(K, lo, hi, m, rho_c)
    assert rate == pytest.approx(k @ K @ k / rho_c, rel=1e-15)
    u = lambda p, s=t: A.mode(p, s, K, lo, hi, m, phase, amp, rho_c)
    h, tau = 1e-3, 1e-5
    umax = amp * np.exp(-rate * (t - tau))
    M4, M3t = umax * np.abs(k).max() ** 4, umax * rate**3  # |d^4 cos(k.x)| <= |k|_inf^4
    bound = space_bound(K, h, M4, umax) + rho_c * (tau**2 * M3t / 6 + EPS_U * umax / tau)
    ut = time_derivative(lambda s: u(x, s), t, tau)
    space = div_K_grad(u, x, K, h)
    assert np.abs(rho_c * ut - space).max() <= bound
    assert np.abs(rho_c * ut - div_K_grad(u, x, flipped(K), h)).max() > 100 * bound
    for a in range(dim):  # periodic in the box
        np.testing.assert_allclose(u(x + np.eye(dim)[a] * (hi - lo)), u(x), atol=1e-13)


# -- the linear steady state --------------------------------------------------------------


@pytest.mark.parametrize("dim", [2, 3])
def test_linear_field_is_steady_with_flux_minus_K_g(dim):
    K, g, c = TENSORS[dim], np.array([0.7, -1.3, 0.4][:dim]), 0.25
    x = cloud(dim, 20)
    u = lambda p: A.linear(p, g, c)
    np.testing.assert_allclose(u(x), x @ g + c, rtol=1e-15)
    h = 1e-2  # a linear field has no truncation error; rounding only
    assert np.abs(div_K_grad(u, x, K, h)).max() <= space_bound(K, h, 0.0, 3.0)
    gradient = np.column_stack([(u(x + e) - u(x - e)) / (2 * h) for e in np.eye(dim) * h])
    q = A.linear_flux(K, g)
    np.testing.assert_allclose(-gradient @ K, np.tile(q, (len(x), 1)), atol=1e-12)
    assert np.abs(q + np.diag(K) * g).max() > 0.1  # not along g: the cross terms carry flux


# -- the manufactured steady state --------------------------------------------------------


def test_manufactured_source_in_the_unit_square_is_the_stated_formula():
    x = cloud(2, 30)
    K = K2
    s = A.manufactured_source(x, K)
    sx, sy = np.sin(np.pi * x).T
    cx, cy = np.cos(np.pi * x).T
    expected = np.pi**2 * ((K[0, 0] + K[1, 1]) * sx * sy - 2 * K[0, 1] * cx * cy)
    np.testing.assert_allclose(s, expected, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("dim, m", [(2, None), (2, [2, 1]), (3, None), (3, [1, 2, 1])])
def test_manufactured_solution_is_steady_under_its_source(dim, m):
    K = TENSORS[dim]
    lo, hi = np.array([0.0, -1.0, 0.5][:dim]), np.array([1.0, 1.0, 2.0][:dim])
    x = cloud(dim, 40) * (hi - lo) + lo
    u = lambda p: A.manufactured(p, lo, hi, m)
    w = (np.ones(dim) if m is None else np.array(m)) * np.pi / (hi - lo)
    h = 1e-3
    bound = space_bound(K, h, w.max() ** 4, 1.0)
    residual = div_K_grad(u, x, K, h) + A.manufactured_source(x, K, lo, hi, m)
    assert np.abs(residual).max() <= bound
    # the source without its cross terms misses by far more than the bound
    diagonal = A.manufactured_source(x, np.diag(np.diag(K)), lo, hi, m)
    assert np.abs(div_K_grad(u, x, K, h) + diagonal).max() > 100 * bound
    # zero on the walls
    for a, side in itertools.product(range(dim), (lo, hi)):
        wall = x.copy()
        wall[:, a] = side[a]
        assert np.abs(u(wall)).max() <= 1e-15
    # the gradient by centred differences (error <= h^2 w^3 / 6 + rounding)
    gradient = np.column_stack([(u(x + e) - u(x - e)) / (2 * h) for e in np.eye(dim) * h])
    np.testing.assert_allclose(
        A.manufactured_gradient(x, lo, hi, m),
        gradient,
        rtol=0,
        atol=h**2 * w.max() ** 3 / 6 + 1e-13 / h,
    )
