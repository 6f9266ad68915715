"""SPH smoothing kernels W(r, h) = sigma_d / h**d * f(r / h).

Each kernel is a radial profile ``f(q, dim) -> (f, f', lap)`` on ``0 <= q < support``,
where ``f'`` = df/dq and ``lap`` = f'' + (dim - 1) / q * f' is the Laplacian of f(|x|)
in ``dim`` dimensions (in units of q). Profiles return the Laplacian rather than f''
because for Mueller's kernel f'' and f'/q are singular at q = 0 while their sum is not.
``Kernel`` masks everything outside the support and scales by h.

The normalisation is derived, never typed in:
sigma_d = 1 / (S_d * int_0^support f(q) q**(d-1) dq), S_1 = 2, S_2 = 2 pi, S_3 = 4 pi,
by Gauss-Legendre quadrature (``_sigma``).
Register a new kernel by decorating its profile with ``@KERNELS.register(name, support=...)``;
the first line of the profile's docstring is its description. An installed distribution
adds kernels through the entry-point group ``sph.kernels`` (docs/extending.md).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.registry import Entry, Registry

Profile = Callable[[np.ndarray, int], tuple[np.ndarray, np.ndarray, np.ndarray]]

_SPHERE_AREA = {1: 2.0, 2: 2.0 * np.pi, 3: 4.0 * np.pi}


@dataclass(frozen=True)
class Kernel(Entry):
    """A radial kernel: ``profile`` on [0, support) (q = r/h); ``knots`` where it is piecewise."""

    name: str
    description: str
    support: float
    profile: Profile
    knots: tuple[float, ...] = ()

    def sigma(self, dim: int) -> float:
        """Normalisation constant: W(r, h) = sigma(dim) / h**dim * f(r / h, dim)."""
        return _sigma(self, dim)

    def _terms(self, r, h: float, dim: int, which: int) -> np.ndarray:
        r = np.asarray(r, dtype=float)
        value = self.profile(r / h, dim)[which]
        return self.sigma(dim) / h ** (dim + which) * np.where(r < self.support * h, value, 0.0)

    def w(self, r, h: float, dim: int) -> np.ndarray:
        """W(r, h)."""
        return self._terms(r, h, dim, 0)

    def dw(self, r, h: float, dim: int) -> np.ndarray:
        """dW/dr."""
        return self._terms(r, h, dim, 1)

    def laplacian(self, r, h: float, dim: int) -> np.ndarray:
        """Laplacian of W(|x|) in ``dim`` dimensions, W'' + (dim - 1) / r W'; its limit at r = 0."""
        return self._terms(r, h, dim, 2)


GAUSS_POINTS = 128


@functools.cache
def _sigma(kernel: Kernel, dim: int) -> float:
    """Gauss-Legendre on each polynomial piece between knots; on the first piece the
    substitution q = b t^2 smooths the integrable singularities of Mueller's kernel at 0."""
    if dim not in _SPHERE_AREA:
        raise SpecError("dim", f"must be 1, 2 or 3, got {dim!r}")
    t, w = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    t, w = (t + 1) / 2, w / 2  # on [0, 1]
    edges = (0.0, *kernel.knots, kernel.support)
    moment = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if a == 0.0:
            q, jac = b * t**2, 2 * b * t
        else:
            q, jac = a + (b - a) * t, np.full_like(t, b - a)
        moment += np.sum(w * jac * kernel.profile(q, dim)[0] * q ** (dim - 1))
    return 1.0 / (_SPHERE_AREA[dim] * moment)


KERNELS: Registry[Kernel] = Registry("kernel", Kernel, "profile", group="sph.kernels")


def _radial_laplacian(q, df, d2f, dim: int):
    """f'' + (dim - 1) f'/q, with the limit dim * f''(0) at q = 0 (f'(0) = 0 for smooth kernels)."""
    q_safe = np.where(q > 0, q, 1.0)
    return np.where(q > 0, d2f + (dim - 1) * df / q_safe, dim * d2f)


def _truncated_powers(q, power: int, terms, dim: int):
    """f = sum_k c_k (a_k - q)_+**power, the B-spline form, with f' and the Laplacian."""
    f = df = d2f = 0.0
    for c, a in terms:
        s = np.clip(a - q, 0.0, None)
        f = f + c * s**power
        df = df - c * power * s ** (power - 1)
        d2f = d2f + c * power * (power - 1) * s ** (power - 2)
    return f, df, _radial_laplacian(q, df, d2f, dim)


@KERNELS.register("cubic_spline", support=2.0, knots=(1.0,))
def _cubic_spline(q, dim):
    """Cubic B-spline (Monaghan & Lattanzio 1985; Monaghan 1992, 2005), paper eq. (8).

    f = 2/3 - q^2 + q^3/2 on [0, 1], (2 - q)^3 / 6 on [1, 2], i.e.
    f = [(2 - q)_+^3 - 4 (1 - q)_+^3] / 6; sigma = 1, 15/(7 pi), 3/(2 pi) in 1, 2, 3D.
    """
    return _truncated_powers(q, 3, ((1 / 6, 2.0), (-4 / 6, 1.0)), dim)


@KERNELS.register("quintic_spline", support=3.0, knots=(1.0, 2.0))
def _quintic_spline(q, dim):
    """Quintic B-spline (Morris 1996; Morris, Fox & Zhu 1997).

    f = (3 - q)_+^5 - 6 (2 - q)_+^5 + 15 (1 - q)_+^5; sigma = 1/120, 7/(478 pi), 1/(120 pi)
    in 1, 2, 3D (the 3/(359 pi) often quoted for 3D does not normalise this profile).
    """
    return _truncated_powers(q, 5, ((1.0, 3.0), (-6.0, 2.0), (15.0, 1.0)), dim)


@KERNELS.register("wendland_c2", support=2.0)
def _wendland_c2(q, dim):
    """Wendland C2 (Wendland 1995; Dehnen & Aly 2012), positive definite for d <= 3.

    f = (1 - q/2)^4 (2q + 1) on [0, 2], used in every dimension;
    f' = -5 q (1 - q/2)^3, f'' = -5 (1 - q/2)^2 (1 - 2q).
    """
    s = 1.0 - q / 2
    f = s**4 * (2 * q + 1)
    df = -5 * q * s**3
    d2f = -5 * s**2 * (1 - 2 * q)
    return f, df, _radial_laplacian(q, df, d2f, dim)


@KERNELS.register("wendland_c4", support=2.0)
def _wendland_c4(q, dim):
    """Wendland C4 (Wendland 1995; Dehnen & Aly 2012), positive definite for d <= 3.

    f = (1 - q/2)^6 (35 q^2/12 + 3q + 1) on [0, 2], used in every dimension;
    f' = -14/3 q (1 - q/2)^5 (1 + 5q/2), f'' = -14/3 (1 - q/2)^4 (1 + 2q - 35 q^2/4).
    """
    s = 1.0 - q / 2
    f = s**6 * (35 * q**2 / 12 + 3 * q + 1)
    df = -14 / 3 * q * s**5 * (1 + 5 * q / 2)
    d2f = -14 / 3 * s**4 * (1 + 2 * q - 35 * q**2 / 4)
    return f, df, _radial_laplacian(q, df, d2f, dim)


@KERNELS.register("gaussian", support=3.0)
def _gaussian(q, dim):
    """Gaussian (Gingold & Monaghan 1977; Monaghan 1992), truncated at q = 3.

    f = exp(-q^2) on [0, 3); sigma normalises the truncated profile (the untruncated
    pi^(-d/2) is too small by 2.2e-5, 1.2e-4, 4.4e-4 in 1, 2, 3D). W jumps by
    sigma e^-9 / h^d at q = 3.
    """
    f = np.exp(-(q**2))
    df = -2 * q * f
    return f, df, _radial_laplacian(q, df, (4 * q**2 - 2) * f, dim)


@KERNELS.register("muller", support=1.0)
def _muller(q, dim):
    """Viscosity kernel of Mueller, Charypar & Gross 2003 (paper eq. 9, garbled in print).

    Defined by: Laplacian proportional to (1 - q) on [0, 1], f(1) = f'(1) = 0. Per dimension
      1D: f = (1 - q)^3,                                  Laplacian 6 (1 - q), sigma = 2
      2D: f = q^2/4 - q^3/9 - ln(q)/6 - 5/36,             Laplacian (1 - q),   sigma = 40/pi
      3D: f = -q^3/2 + q^2 + 1/(2q) - 1 (Mueller's form), Laplacian 6 (1 - q), sigma = 15/(2 pi)
    W is singular (integrably) at q = 0 in 2D and 3D, and has a cusp there in 1D; the
    Laplacian is finite and positive on [0, 1).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        if dim == 1:
            return (1 - q) ** 3, -3 * (1 - q) ** 2, 6 * (1 - q)
        if dim == 2:
            return (
                q**2 / 4 - q**3 / 9 - np.log(q) / 6 - 5 / 36,
                q / 2 - q**2 / 3 - 1 / (6 * q),
                1 - q,
            )
        return (
            -(q**3) / 2 + q**2 + 1 / (2 * q) - 1,
            -1.5 * q**2 + 2 * q - 1 / (2 * q**2),
            6 * (1 - q),
        )
