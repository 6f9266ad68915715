"""Exact solutions of heat conduction with a constant symmetric positive-definite conductivity
tensor K (pure numpy; no solver and no problem layer):

    rho_c du/dt = div(K grad u) + s,        D = K / rho_c (the diffusivity tensor),

rho_c = rho c = 1 unless given. K = R diag(k) R^T, the columns of R its principal axes
(:func:`tensor`). The solutions (Carslaw & Jaeger 1959: section 1.17 reduces an anisotropic
body to an isotropic one by the linear change of variables x = D^(1/2) x', and ch. X gives
the instantaneous point source):

* the Gaussian pulse of heat content rho_c M (int u dx = M) released at x0 at t = 0,
      u = M / ((4 pi t)^(d/2) sqrt(det D)) exp(-(x - x0)^T D^-1 (x - x0) / (4 t)),
  in free space (:func:`pulse`) and, by the method of images, in the periodic box
  prod_a [lo_a, hi_a] (:func:`pulse_periodic`, the image count from a computed bound of the
  neglected terms, :func:`image_counts`). ``t0 > 0`` starts the clock when the pulse already
  has a smooth width: u(x, t) is the formula at t + t0, the practical test case;
* the Fourier mode of the periodic box, u = exp(-(k^T D k) t) cos(k . x + phase),
  k_a = 2 pi m_a / L_a (:func:`mode`), exact for any K;
* the linear field u = g . x + c, steady for constant K, of flux q = -K g (:func:`linear`,
  :func:`linear_flux`): with u = g . x + c on the walls of a box, the steady state is that
  field everywhere;
* the steady manufactured solution u = prod_a sin(m_a pi (x_a - lo_a) / L_a), zero on every
  wall of the box, with the source s = -div(K grad u) that includes the cross terms
  -2 K_ab w_a w_b cos cos (:func:`manufactured`, :func:`manufactured_source`).

Points are (n, d) arrays ((d,) is one point) and the values (n,) arrays.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

SYMMETRY_RTOL = 1e-12
ORTHOGONALITY_TOL = 1e-12
IMAGE_RTOL = 1e-14  # default bound of the neglected images, relative to the pulse's peak
MAX_IMAGES = 200_000  # image shifts summed at most (the product over the axes of 2 N_a + 1)


def tensor(principal, angle_deg: float = 0.0, rotation=None) -> np.ndarray:
    """K = R diag(principal) R^T for principal values (k1, k2) or (k1, k2, k3), all > 0.

    R is the rotation by ``angle_deg`` (counter-clockwise, degrees) about z: the first principal
    axis is (cos a, sin a[, 0]) and the second (-sin a, cos a[, 0]); in 3D the third is z. Or
    ``rotation``, an orthogonal d x d matrix whose columns are the principal axes (then
    ``angle_deg`` must be 0). In 1D, K = [[k1]]."""
    k = np.asarray(principal, dtype=float).ravel()
    d = len(k)
    if d not in (1, 2, 3) or not np.all(np.isfinite(k)) or np.any(k <= 0):
        raise ValueError(f"principal values: expected 1 to 3 positive numbers, got {k.tolist()}")
    if rotation is None:
        a = math.radians(angle_deg)
        R = np.eye(d)
        if d > 1:
            R[:2, :2] = [[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]]
        elif angle_deg:
            raise ValueError("angle_deg: a 1D tensor has no rotation")
    else:
        if angle_deg:
            raise ValueError("give either angle_deg or rotation, not both")
        R = np.asarray(rotation, dtype=float)
        if R.shape != (d, d):
            raise ValueError(f"rotation: expected a {d} x {d} matrix, got shape {R.shape}")
        off = np.abs(R.T @ R - np.eye(d)).max()
        if not off <= ORTHOGONALITY_TOL:
            raise ValueError(f"rotation: not orthogonal (|R^T R - I| = {off:.3g})")
    K = R @ np.diag(k) @ R.T
    return (K + K.T) / 2


def check_tensor(K, dim: int) -> np.ndarray:
    """K as a float (dim, dim) array, symmetrised; a ValueError if K is not square of size dim,
    not finite, not symmetric to a relative SYMMETRY_RTOL (of its largest entry), or not
    positive definite (the message gives the smallest eigenvalue)."""
    K = np.asarray(K, dtype=float)
    if K.ndim == 0 and dim == 1:
        K = K.reshape(1, 1)
    if K.shape != (dim, dim):
        raise ValueError(
            f"conductivity tensor: expected a {dim} x {dim} matrix, got shape {K.shape}"
        )
    if not np.all(np.isfinite(K)):
        raise ValueError("conductivity tensor: entries must be finite")
    asymmetry = np.abs(K - K.T).max()
    if asymmetry > SYMMETRY_RTOL * np.abs(K).max():
        i, j = np.unravel_index(np.argmax(np.abs(K - K.T)), K.shape)
        raise ValueError(
            f"conductivity tensor: not symmetric, K[{i}, {j}] = {K[i, j]:.6g} but "
            f"K[{j}, {i}] = {K[j, i]:.6g}"
        )
    K = (K + K.T) / 2
    smallest = float(np.linalg.eigvalsh(K)[0])
    if not smallest > 0:
        raise ValueError(
            f"conductivity tensor: not positive definite, smallest eigenvalue {smallest:.6g}"
        )
    return K


def _points(points, dim: int) -> np.ndarray:
    x = np.asarray(points, dtype=float)
    if x.ndim == 1 and x.shape == (dim,):
        x = x[None]
    if x.ndim != 2 or x.shape[1] != dim:
        raise ValueError(f"points: expected an (n, {dim}) array, got shape {x.shape}")
    return x


def _box(lo, hi, dim: int) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = (np.broadcast_to(np.asarray(v, dtype=float), (dim,)).copy() for v in (lo, hi))
    if not np.all(hi > lo):
        raise ValueError(f"box: expected hi > lo on every axis, got lo {lo} and hi {hi}")
    return lo, hi


def _diffusivity(K, rho_c: float) -> np.ndarray:
    K = np.asarray(K, dtype=float)
    if not rho_c > 0:
        raise ValueError(f"rho_c: expected a positive number, got {rho_c}")
    return check_tensor(K, K.shape[0] if K.ndim == 2 else 1) / rho_c


def _elapsed(t: float, t0: float) -> float:
    if not t + t0 > 0:
        raise ValueError(f"the pulse needs t + t0 > 0, got t = {t}, t0 = {t0}")
    return float(t + t0)


def peak(t: float, K, mass: float = 1.0, rho_c: float = 1.0, t0: float = 0.0) -> float:
    """The pulse's largest value M / ((4 pi (t + t0))^(d/2) sqrt(det D)), D = K / rho_c."""
    D = _diffusivity(K, rho_c)
    s = _elapsed(t, t0)
    return mass / ((4 * math.pi * s) ** (len(D) / 2) * math.sqrt(np.linalg.det(D)))


def _exponent(r: np.ndarray, D: np.ndarray, s: float) -> np.ndarray:
    """(r^T D^-1 r) / (4 s) for every row r."""
    return np.einsum("pa,pa->p", r, np.linalg.solve(D, r.T).T) / (4 * s)


def pulse(
    points, t: float, K, x0, mass: float = 1.0, rho_c: float = 1.0, t0: float = 0.0
) -> np.ndarray:
    """The free-space Gaussian M / ((4 pi s)^(d/2) sqrt(det D)) exp(-(x - x0)^T D^-1 (x - x0)
    / (4 s)), s = t + t0, D = K / rho_c (the point source of Carslaw & Jaeger 1959, ch. X, in
    x = D^(1/2) x'); int u dx = M. For D = lam I it is the isotropic M (4 pi lam s)^(-d/2)
    exp(-|x - x0|^2 / (4 lam s))."""
    D = _diffusivity(K, rho_c)
    x = _points(points, len(D))
    s = _elapsed(t, t0)
    r = x - np.asarray(x0, dtype=float)
    return peak(t, K, mass, rho_c, t0) * np.exp(-_exponent(r, D, s))


def _jacobi_weights(P: np.ndarray) -> np.ndarray:
    """w with diag(w) <= P (Loewner order), so r^T P r >= sum_a w_a r_a^2: w = lambda_min(C)
    diag(P), C = diag(P)^(-1/2) P diag(P)^(-1/2) (w = diag(P) for a diagonal P)."""
    scale = 1 / np.sqrt(np.diag(P))
    return np.linalg.eigvalsh(P * np.outer(scale, scale))[0] * np.diag(P)


def _image_tail(beta, counts) -> np.ndarray:
    """2 exp(-beta (N + 1/2)^2) / (1 - exp(-2 beta (N + 1/2))): a bound of sum_{|n| > N}
    exp(-beta (y / L - n)^2) for |y| <= L / 2 (|y / L - n| >= |n| - 1/2, then a geometric
    bound of the squares); with N = 0, 1 + tail bounds the sum over all n for any y."""
    h = np.asarray(counts) + 0.5
    return 2 * np.exp(-beta * h**2) / -np.expm1(-2 * beta * h)


def _image_rates(D: np.ndarray, s: float, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(beta, rest) of :func:`image_bound`: beta_a = L_a^2 / (4 s D_aa), the pulse's marginal
    width along axis a, and rest_a = prod_{b != a} (1 + tail_b(0)), a bound of the sum over the
    other axes' shifts, their rates from :func:`_jacobi_weights` of P = D^-1 without row and
    column a."""
    P = np.linalg.inv(D)
    P = (P + P.T) / 2
    beta = lengths**2 / (4 * s * np.diag(D))
    rest = np.ones(len(D))
    for a in range(len(D)):
        others = [b for b in range(len(D)) if b != a]
        if others:
            w = _jacobi_weights(P[np.ix_(others, others)])
            rest[a] = np.prod(1 + _image_tail(w * lengths[others] ** 2 / (4 * s), 0))
    return beta, rest


def image_bound(t: float, K, lo, hi, counts, rho_c: float = 1.0, t0: float = 0.0) -> float:
    """A bound, relative to :func:`peak`, of the images left out of :func:`pulse_periodic` when
    it sums the shifts n_a L_a with |n_a| <= counts[a] of y = x - x0 reduced into [-L/2, L/2]^d.

    Each term is exp(-Q(r) / (4 s)), r = y - n L, Q = r^T D^-1 r, s = t + t0. For r_a fixed,
    Q = r_a^2 / D_aa + (r' - c)^T P' (r' - c), r' the other components, P' the block of D^-1 on
    them and c a shift (the marginal of a Gaussian; Schur complement). A left-out term has
    |n_a| > N_a on some axis a, so (a union bound) the neglected sum is at most

        sum_a tail_a(N_a) rest_a,   tail_a(N) >= sum_{|n| > N} exp(-beta_a (y_a / L_a - n)^2),

    beta_a = L_a^2 / (4 s D_aa), tail as in :func:`_image_tail` and rest_a >= the sum over all
    the other shifts of exp(-(r' - c)^T P' (r' - c) / (4 s)) for any c (:func:`_image_rates`).
    For a diagonal K it is at most (1 + tail(0))^(d-1) times the exact neglected sum."""
    D = _diffusivity(K, rho_c)
    lo, hi = _box(lo, hi, len(D))
    counts = np.broadcast_to(np.asarray(counts, dtype=int), (len(D),))
    if np.any(counts < 0):
        raise ValueError(f"counts: expected numbers of images >= 0, got {counts.tolist()}")
    beta, rest = _image_rates(D, _elapsed(t, t0), hi - lo)
    return float(np.sum(_image_tail(beta, counts) * rest))


def image_counts(
    t: float, K, lo, hi, rho_c: float = 1.0, t0: float = 0.0, rtol: float = IMAGE_RTOL
) -> tuple[np.ndarray, float]:
    """The image counts N_a per axis for :func:`pulse_periodic` and their :func:`image_bound`
    (relative to the peak), at most ``rtol``: per axis the fewest N_a with tail_a(N_a) rest_a
    <= rtol / d. A ValueError if that takes more than MAX_IMAGES shifts (a pulse much wider
    than the box: sum :func:`mode` terms instead)."""
    D = _diffusivity(K, rho_c)
    lo, hi = _box(lo, hi, len(D))
    if not rtol > 0:
        raise ValueError(f"rtol: expected a positive number, got {rtol}")
    beta, rest = _image_rates(D, _elapsed(t, t0), hi - lo)
    counts = np.zeros(len(D), dtype=int)
    for a in range(len(D)):
        while _image_tail(beta[a], counts[a]) * rest[a] > rtol / len(D):
            counts[a] += 1
            if np.prod(2 * counts + 1) > MAX_IMAGES:
                raise ValueError(
                    f"the periodic pulse needs more than {MAX_IMAGES} image shifts "
                    f"for rtol {rtol:g} (it is much wider than the box at t + t0 = "
                    f"{t + t0:g})"
                )
    return counts, float(np.sum(_image_tail(beta, counts) * rest))


def pulse_periodic(
    points,
    t: float,
    K,
    x0,
    lo,
    hi,
    mass: float = 1.0,
    rho_c: float = 1.0,
    t0: float = 0.0,
    rtol: float = IMAGE_RTOL,
    images=None,
) -> np.ndarray:
    """The Gaussian :func:`pulse` in the periodic box prod_a [lo_a, hi_a] by the method of
    images, u(x) = sum_{n in Z^d} G(y - n L), y = x - x0 reduced into [-L/2, L/2]^d per axis,
    G the free-space pulse centred at 0; int over the box = M. The shifts |n_a| <= N_a are
    those of :func:`image_counts` for ``rtol`` (or ``images``, given N_a), so the neglected
    terms are at most rtol * :func:`peak`."""
    D = _diffusivity(K, rho_c)
    d = len(D)
    x = _points(points, d)
    lo, hi = _box(lo, hi, d)
    L = hi - lo
    s = _elapsed(t, t0)
    counts = (
        image_counts(t, K, lo, hi, rho_c, t0, rtol)[0]
        if images is None
        else np.broadcast_to(np.asarray(images, dtype=int), (d,))
    )
    y = x - np.asarray(x0, dtype=float)
    y -= L * np.round(y / L)
    total = np.zeros(len(x))
    for n in itertools.product(*(range(-c, c + 1) for c in counts)):
        total += np.exp(-_exponent(y - np.array(n) * L, D, s))
    return peak(t, K, mass, rho_c, t0) * total


def wavevector(lo, hi, m) -> np.ndarray:
    """k_a = 2 pi m_a / (hi_a - lo_a) for integers m_a: cos(k . x) is periodic on the box."""
    m = np.asarray(m)
    lo, hi = _box(lo, hi, m.size)
    if not np.all(m == np.round(m)):
        raise ValueError(f"m: expected integers (the mode must be periodic), got {m.tolist()}")
    return 2 * np.pi * m.ravel().astype(float) / (hi - lo)


def mode_rate(K, lo, hi, m, rho_c: float = 1.0) -> float:
    """The decay rate k^T D k of :func:`mode`, D = K / rho_c, k = :func:`wavevector`."""
    k = wavevector(lo, hi, m)
    D = _diffusivity(K, rho_c)
    if len(D) != len(k):
        raise ValueError(f"m: expected {len(D)} integers, got {len(k)}")
    return float(k @ D @ k)


def mode(
    points, t: float, K, lo, hi, m, phase: float = 0.0, amplitude: float = 1.0, rho_c: float = 1.0
) -> np.ndarray:
    """The Fourier mode A exp(-(k^T D k) t) cos(k . x + phase), k = 2 pi (m_1 / L_1, ...), of the
    periodic box: grad grad cos = -k k^T cos, so div(D grad u) = -(k^T D k) u for any D."""
    k = wavevector(lo, hi, m)
    x = _points(points, len(k))
    return amplitude * np.exp(-mode_rate(K, lo, hi, m, rho_c) * t) * np.cos(x @ k + phase)


def linear(points, g, c: float = 0.0) -> np.ndarray:
    """u = g . x + c: grad u = g is constant, so div(K grad u) = 0 for a constant K (steady,
    and a solution at all times); on a box with these wall values it is the steady state."""
    g = np.asarray(g, dtype=float).ravel()
    return _points(points, len(g)) @ g + c


def linear_flux(K, g) -> np.ndarray:
    """The heat flux q = -K grad u = -K g of :func:`linear` (not along g unless g is a
    principal axis); q . n is the flux out of a wall of outward normal n."""
    g = np.asarray(g, dtype=float).ravel()
    return -check_tensor(K, len(g)) @ g


def _sines(points, lo, hi, m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(w, sin(w (x - lo)), cos(w (x - lo))) per axis, w_a = m_a pi / L_a (m = 1 by default)."""
    x = np.asarray(points, dtype=float)
    d = x.shape[-1] if x.ndim else 1
    x = _points(x, d)
    lo, hi = _box(lo, hi, d)
    m = np.ones(d) if m is None else np.broadcast_to(np.asarray(m, dtype=float), (d,))
    w = m * np.pi / (hi - lo)
    phase = (x - lo) * w
    return w, np.sin(phase), np.cos(phase)


def manufactured(points, lo=0.0, hi=1.0, m=None) -> np.ndarray:
    """u = prod_a sin(w_a (x_a - lo_a)), w_a = m_a pi / L_a: zero on every wall of the box;
    steady under the :func:`manufactured_source` of the given K."""
    _, sin, _ = _sines(points, lo, hi, m)
    return np.prod(sin, axis=1)


def manufactured_gradient(points, lo=0.0, hi=1.0, m=None) -> np.ndarray:
    """grad u of :func:`manufactured`, (n, d): du/dx_a = w_a cos_a prod_{b != a} sin_b; the
    flux is -grad u @ K."""
    w, sin, cos = _sines(points, lo, hi, m)
    d = sin.shape[1]
    return np.column_stack(
        [w[a] * cos[:, a] * np.prod(np.delete(sin, a, axis=1), axis=1) for a in range(d)]
    )


def manufactured_source(points, K, lo=0.0, hi=1.0, m=None) -> np.ndarray:
    """s = -div(K grad u) of :func:`manufactured` (steady: rho_c plays no part),

        s = sum_a K_aa w_a^2 u - sum_{a != b} K_ab w_a w_b cos_a cos_b prod_{c != a, b} sin_c,

    in the unit square with m = 1: s = pi^2 (K_xx + K_yy) sin sin - 2 K_xy pi^2 cos cos."""
    w, sin, cos = _sines(points, lo, hi, m)
    d = sin.shape[1]
    K = check_tensor(K, d)
    u = np.prod(sin, axis=1)
    s = sum(K[a, a] * w[a] ** 2 for a in range(d)) * u
    for a, b in itertools.combinations(range(d), 2):
        rest = np.prod(np.delete(sin, [a, b], axis=1), axis=1)
        s -= 2 * K[a, b] * w[a] * w[b] * cos[:, a] * cos[:, b] * rest
    return s


# --- the reference of method 'analytic' for a tensor conductivity (reference.analytic) ---


def discretise(problem, times: np.ndarray, options: dict):
    """The coefficients of :func:`solve`'s series, decayed to each of ``times`` and truncated,
    computed once: returns the function of the points that sums them there (a Solution)."""
    from reference.common import Solution
    from sph.problem.errors import SpecError
    from sph.problem.lattice import cell_centres
    from sph.problem.validate import integer, number

    if not all(condition.periodic for condition in problem.boundary.values()):
        raise SpecError(
            "boundary",
            "method 'analytic' with a conductivity tensor solves a "
            "periodic box (every side periodic); use method 'fem'",
        )
    if problem.source is not None:
        raise SpecError("source", "method 'analytic' with a conductivity tensor has no source")
    cells = integer("grid", options["grid"], minimum=8)
    tol = number("tol", options["tol"], positive=True)
    dim, lo = problem.dim, np.array([a for a, _ in problem.domain])
    lengths = problem.lengths
    rho_c = problem.density.constant * problem.heat_capacity.constant
    centres, _ = cell_centres(problem.domain, (cells,) * dim)
    samples = problem.initial_values(centres).reshape((cells,) * dim)
    c = np.fft.fftn(samples) / cells**dim
    m = np.stack(np.meshgrid(*[np.fft.fftfreq(cells, 1.0 / cells)] * dim, indexing="ij"), -1)
    k = 2 * np.pi * m / lengths  # (cells,)*dim x dim
    # the samples sit at cell centres lo + (i + 1/2) L / cells: shift the phase to x
    c = c * np.exp(-1j * (k @ (lo + lengths / cells / 2)))
    rate = np.einsum("...a,ab,...b->...", k, problem.K, k) / rho_c
    outer = np.any(np.abs(m) > cells / 4, axis=-1)
    alias = float(np.abs(c[outer]).max(initial=0.0))
    c, k, rate = c.ravel(), k.reshape(-1, dim), rate.ravel()
    modes, bounds = [], []  # per time: the kept wave vectors and their decayed coefficients
    for t in times:
        decayed = c * np.exp(-rate * t)
        size = np.abs(decayed)
        keep = size >= tol * size.max()
        bounds.append(float(size[~keep].sum() + alias))
        modes.append((k[keep].T, decayed[keep]))
    meta = {
        "method": "analytic",
        "error_bound": bounds,
        "tol": tol,
        "notes": "periodic box, conductivity tensor: Fourier series of the sampled "
        "initial condition",
    }

    def at(points: np.ndarray) -> Solution:
        points = np.asarray(points, dtype=float)
        u = np.empty((len(times), len(points)))
        for i, (vectors, coefficients) in enumerate(modes):
            for start in range(0, len(points), 4096):
                block = points[start : start + 4096]
                u[i, start : start + 4096] = (np.exp(1j * (block @ vectors)) @ coefficients).real
        return Solution(u=u, times=times, points=points, meta=dict(meta))

    return at


def solve(problem, points: np.ndarray, times: np.ndarray, options: dict):
    """u of a periodic box with a constant conductivity tensor K, for any initial condition:

        u(x, t) = sum_k c_k exp(-k^T K k t / (rho C)) exp(i k . x),

    c_k the discrete Fourier coefficients of the initial condition sampled at grid^d cell
    centres (``options['grid']``). Modes whose decayed coefficient is below ``tol`` x the
    largest are dropped; ``meta['error_bound']`` per time is their sum plus the sampling
    (aliasing) estimate, the largest coefficient on the outer half of the grid's modes.
    The exact pulse and mode above check it (tests/test_reference_anisotropic.py)."""
    return discretise(problem, times, options)(points)
