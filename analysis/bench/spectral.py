"""A Fourier reference for a field carried by a flow on the periodic unit square, for the
moving-run benchmark (``analysis.bench.moving``).

The Eulerian form of what ``sph.motion.lagrangian`` solves in the material frame,

    u_t + v . grad u = kappa Laplacian(u)   on [0, 1)^2, periodic,

with a steady velocity v(x, y) given on the grid, by a pseudo-spectral method: u as its
Fourier coefficients on an m x m grid, v . grad u formed on the grid from the spectral
derivatives and transformed back with the upper third of the wavenumbers cut (Orszag's
2/3 rule), the diffusion integrated exactly (an integrating factor) and the rest by the
classical Runge-Kutta method (Canuto, Hussaini, Quarteroni & Zang 2006, sec. 3.2 and 4.4).
A particle's value at time t is the Fourier series summed at its position
(``evaluate``): at the same t, u(x_i(t), t) is what the particle carries.

For a smooth field the error falls spectrally in m and as dt^4: for the benchmark's field
(sin 2 pi x cos 2 pi y + 1 in the Taylor-Green cells, U = 1, kappa = 0.01, t = 0.2),
m = 128 and 400 steps are within 8e-12 of m = 256 and 800 steps at the particles (m = 64
and 200 steps: 3e-10); tests/analysis/test_bench_moving.py checks a translated decaying
mode against its closed form.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np


def _wavenumbers(m: int) -> np.ndarray:
    return np.fft.fftfreq(m, 1.0 / m)  # integers: e^{2 pi i k x}


def solve(
    initial: Callable[[np.ndarray, np.ndarray], np.ndarray],
    velocity: Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]],
    kappa: float,
    t_end: float,
    m: int = 128,
    steps: int = 400,
) -> np.ndarray:
    """The Fourier coefficients (m x m, numpy's FFT order) of u at t_end."""
    grid = (np.arange(m) + 0.0) / m
    X, Y = np.meshgrid(grid, grid, indexing="ij")
    vx, vy = velocity(X, Y)
    k = 2 * math.pi * _wavenumbers(m)
    KX, KY = np.meshgrid(k, k, indexing="ij")
    keep = np.abs(_wavenumbers(m)) < m / 3
    cut = keep[:, None] & keep[None, :]  # Orszag's 2/3 rule
    decay = -kappa * (KX**2 + KY**2)
    dt = t_end / steps

    def advection(c: np.ndarray) -> np.ndarray:
        ux = np.fft.ifft2(1j * KX * c).real
        uy = np.fft.ifft2(1j * KY * c).real
        return -np.fft.fft2(vx * ux + vy * uy) * cut

    c = np.fft.fft2(initial(X, Y))
    half, full = np.exp(decay * dt / 2), np.exp(decay * dt)
    for _ in range(steps):  # RK4 on w = e^{-L t} c (the integrating factor)
        k1 = advection(c)
        k2 = advection(half * (c + dt / 2 * k1))
        k3 = advection(half * c + dt / 2 * k2)
        k4 = advection(full * c + dt * half * k3)
        c = full * c + dt / 6 * (full * k1 + 2 * half * (k2 + k3) + k4)
    return c


def evaluate(coefficients: np.ndarray, points: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """The Fourier series of ``coefficients`` (from ``solve``) at ``points`` (n, 2)."""
    m = coefficients.shape[0]
    k = _wavenumbers(m)
    scaled = coefficients / m**2
    out = np.empty(len(points))
    for start in range(0, len(points), chunk):
        p = points[start : start + chunk]
        ex = np.exp(2j * math.pi * np.outer(p[:, 0], k))
        ey = np.exp(2j * math.pi * np.outer(p[:, 1], k))
        out[start : start + chunk] = np.einsum("na,nb,ab->n", ex, ey, scaled, optimize=True).real
    return out


def taylor_green(amplitude: float = 1.0, wavenumber: float = 2 * math.pi):
    """v of ``velocity: {flow: taylor_green}`` (``sph.problem.flows``) on the grid."""

    def v(x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (
            amplitude * np.sin(wavenumber * x) * np.cos(wavenumber * y),
            -amplitude * np.cos(wavenumber * x) * np.sin(wavenumber * y),
        )

    return v
