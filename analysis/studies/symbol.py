"""Fourier symbols of the registered operators on an infinite particle lattice.

Away from walls, on the lattice of spacing dx with a uniform material of diffusivity
lambda, an operator's row is the same at every particle (``sph.sizing.interior_row``:
offsets x_j, weights w_j, diagonal d), so it maps the mode e^{i k.x} to sigma(k) e^{i k.x},

    sigma(k) = d + sum_j w_j e^{i k.x_j}.

sigma scales as lambda / dx^2, so everything here is computed at dx = lambda = 1 and read
in those units (h = h_factor). Its Taylor series at k = 0 gives, in closed form from the
lattice sums (no fit),

    sigma(0)                = d + sum_j w_j                  (0 for a consistent operator)
    lambda_eff / lambda     = sum_j w_j (x_j . e)^2 / (2 lambda)   along the unit vector e,

the effective diffusivity of the smooth modes, sigma(k) = sigma(0) - lambda_eff |k|^2 +
O(k^4) along e (axis 0, and the diagonal). Over the Brillouin zone [-pi, pi]^dim
(sigma is even in each component: the lattice rows are symmetric under reflections, so
[0, pi]^dim suffices, on ``ZONE_POINTS[dim]`` points per axis, pi included) the largest
real part ``max_real`` (positive: a growing mode) and the largest |sigma|, ``rho_dx2``
(times dx^2 / lambda: the explicit step limit is an integrator's real-axis bound over it).
An operator with sigma(0) != 0 (``laplace_naive``) does not keep a constant: its ratio is
that of the k^2 term, and ``sigma0_dx2`` says by how much a constant decays.

:func:`symbol_table` is a row per registered kernel x operator x dim x h_factor, from the
smallest h_factor the operator accepts; a newly registered operator or kernel gets its rows
with no other edit.
"""

from __future__ import annotations

import itertools
from typing import Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.problem.errors import SpecError
from sph.sizing import interior_row

ZONE_POINTS = {1: 257, 2: 65, 3: 17}  # points per axis of [0, pi]^dim
GROWING = 1e-9  # max Re sigma dx^2 / lambda above this: a growing mode (round-off is below)
COLUMNS = [
    "kernel",
    "operator",
    "dim",
    "h_factor",
    "lambda_eff_ratio",
    "lambda_eff_ratio_diagonal",
    "sigma0_dx2",
    "max_real",
    "rho_dx2",
    "neighbours",
]


DEFAULTS = {
    "dims": [1, 2, 3],
    "h_factor": {"start": 0.5, "stop": 2.5, "step": 0.05},
    "dispersion": {"kernel": "cubic_spline", "dim": 2, "h_factor": 1.2},
}


def with_defaults(settings: Mapping, defaults: Mapping = DEFAULTS) -> dict:
    """``settings`` (the config's ``symbol:``) over ``defaults``, mappings merged a level deep."""
    return {
        key: (
            {**value, **settings.get(key, {})}
            if isinstance(value, Mapping)
            else settings.get(key, value)
        )
        for key, value in defaults.items()
    }


def symbol(offsets: np.ndarray, w: np.ndarray, diag: float, k: np.ndarray) -> np.ndarray:
    """sigma(k) at wave vectors k (n, dim), in units of 1 / dx (offsets in dx)."""
    return diag + np.exp(1j * (k @ offsets.T)) @ w


def effective_ratio(
    offsets: np.ndarray, w: np.ndarray, direction: Sequence[float], lam: float = 1.0
) -> float:
    """lambda_eff / lambda along ``direction``: sum_j w_j (x_j . e)^2 / (2 lambda)."""
    e = np.asarray(direction, dtype=float)
    e = e / np.linalg.norm(e)
    return float(w @ (offsets @ e) ** 2 / (2 * lam))


def zone(dim: int, points: int | None = None) -> np.ndarray:
    """The wave vectors of [0, pi]^dim, ``points`` per axis (default ZONE_POINTS[dim])."""
    axis = np.linspace(0, np.pi, points or ZONE_POINTS[dim])
    return np.stack([g.ravel() for g in np.meshgrid(*[axis] * dim, indexing="ij")], axis=1)


def zone_symbol(
    offsets: np.ndarray, w: np.ndarray, diag: float, dim: int, points: int | None = None
) -> np.ndarray:
    """:func:`symbol` on :func:`zone` (same order) for integer offsets, axis by axis:
    sigma(k) = diag + sum_o W_o prod_a exp(i k_a o_a) with the weights W on the offsets'
    integer box, a one-axis sum at a time (the product of per-axis factors), far fewer
    operations than one exponential per wave vector and neighbour."""
    axis = np.linspace(0, np.pi, points or ZONE_POINTS[dim])
    if not len(w):
        return np.full(len(axis) ** dim, complex(diag))
    cells = np.rint(offsets).astype(np.int64)
    if np.abs(cells - offsets).max() > 1e-9:
        raise ValueError("zone_symbol needs offsets in whole spacings")
    lo = cells.min(axis=0)
    weights = np.zeros(cells.max(axis=0) - lo + 1, dtype=complex)
    np.add.at(weights, tuple((cells - lo).T), w)
    for a in range(dim):
        factors = np.exp(1j * np.outer(axis, np.arange(lo[a], lo[a] + weights.shape[a])))
        weights = np.moveaxis(np.tensordot(factors, weights, axes=([1], [a])), 0, a)
    return diag + weights.ravel()


def symbol_row(kernel: str, operator: str, dim: int, h_factor: float) -> dict:
    """The table row of one combination (module docstring); a SpecError if the operator
    refuses the support."""
    offsets, w, diag = interior_row(operator, kernel, dim, h_factor)
    sigma = zone_symbol(offsets, w, diag, dim)
    return {
        "kernel": kernel,
        "operator": operator,
        "dim": dim,
        "h_factor": h_factor,
        "lambda_eff_ratio": effective_ratio(offsets, w, np.eye(dim)[0]),
        "lambda_eff_ratio_diagonal": effective_ratio(offsets, w, np.ones(dim)),
        "sigma0_dx2": float(diag + w.sum()),
        "max_real": float(sigma.real.max()),
        "rho_dx2": float(np.abs(sigma).max()),
        "neighbours": len(w),
    }


def h_factors(start: float = 0.5, stop: float = 2.5, step: float = 0.05) -> np.ndarray:
    """The grid of h / dx, start to stop inclusive."""
    return np.round(np.arange(start, stop + step / 2, step), 10)


def symbol_table(
    dims: Iterable[int] = (1, 2, 3),
    grid: Sequence[float] | None = None,
    kernels: Iterable[str] | None = None,
    operators: Iterable[str] | None = None,
) -> pd.DataFrame:
    """A row per kernel x operator x dim x h_factor of ``grid`` (default :func:`h_factors`)
    that the operator accepts (every registered kernel and operator by default)."""
    grid = h_factors() if grid is None else grid
    rows = []
    for kernel, operator, dim in itertools.product(
        kernels or list(KERNELS), operators or list(OPERATORS), dims
    ):
        for h in grid:
            try:
                rows.append(symbol_row(kernel, operator, dim, float(h)))
            except SpecError:
                continue  # too few neighbours for this operator at this support
    return pd.DataFrame(rows, columns=COLUMNS)


def unbiased_h(table: pd.DataFrame) -> pd.DataFrame:
    """The h_factors where lambda_eff / lambda crosses 1 (linear between grid points), a
    row per kernel x operator x dim x crossing; an operator whose ratio is 1 everywhere
    (to 1e-9) has none: it has no bias to lose."""
    rows = []
    for (kernel, operator, dim), group in table.groupby(["kernel", "operator", "dim"], sort=False):
        h, r = group["h_factor"].to_numpy(), group["lambda_eff_ratio"].to_numpy() - 1
        if np.all(np.abs(r) < 1e-9):
            continue
        for a in np.flatnonzero(np.sign(r[:-1]) * np.sign(r[1:]) < 0):
            rows.append(
                {
                    "kernel": kernel,
                    "operator": operator,
                    "dim": dim,
                    "h_factor": h[a] - r[a] * (h[a + 1] - h[a]) / (r[a + 1] - r[a]),
                }
            )
    return pd.DataFrame(rows, columns=["kernel", "operator", "dim", "h_factor"])


def dispersion(kernel: str, operator: str, dim: int, h_factor: float, points: int = 129):
    """sigma(k) / (-lambda |k|^2) along axis 0 and along the diagonal, for |k| in (0, pi]
    along each: (k, ratio_axis, ratio_diagonal)."""
    offsets, w, diag = interior_row(operator, kernel, dim, h_factor)
    k = np.linspace(0, np.pi, points)[1:]
    axis = np.zeros((len(k), dim))
    axis[:, 0] = k
    diagonal = np.outer(k, np.ones(dim)) / np.sqrt(dim)
    ratio = lambda q: (symbol(offsets, w, diag, q) / -(q**2).sum(axis=1)).real
    return k, ratio(axis), ratio(diagonal)


RUN_KEYS = ["operator", "kernel", "dim", "h_factor"]
GREW = ("operator_unstable", "diverged")  # the statuses of a run whose operator grew


def against_runs(symbols: pd.DataFrame, runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of the study tables ``runs`` on a lattice (no jitter, lattice particles,
    h / dx on the symbol grid) beside the symbol's verdict: a row per study x operator x
    kernel x dim x h_factor with ``runs``, ``grew`` (the runs that ended ``operator_unstable``,
    a growing mode of the assembled operator with its walls, or ``diverged``) and
    ``max_real`` and ``growing`` of the symbol (the infinite lattice)."""
    lattice = runs[
        (pd.to_numeric(runs.get("jitter", 0), errors="coerce").fillna(0) == 0)
        & (runs.get("particles", "lattice").fillna("lattice") == "lattice")
    ]
    lattice = lattice[[c for c in ["study", "status", *RUN_KEYS] if c in lattice]].dropna(
        subset=RUN_KEYS
    )
    lattice = lattice.assign(
        dim=lattice["dim"].astype(int),
        h_factor=lattice["h_factor"].astype(float).round(10),
        grew=lattice["status"].isin(GREW),
    )
    grouped = (
        lattice.groupby(["study", *RUN_KEYS], sort=False)
        .agg(runs=("status", "size"), grew=("grew", "sum"))
        .reset_index()
    )
    table = symbols.assign(h_factor=symbols["h_factor"].round(10))[RUN_KEYS + ["max_real"]]
    out = grouped.merge(table, on=RUN_KEYS, how="inner")
    return out.assign(growing=out["max_real"] > GROWING)
