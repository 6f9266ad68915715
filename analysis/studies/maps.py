"""Error maps and stability maps of the registered operators over (nx, h / dx, jitter).

Error map (:func:`error_map`). Every kernel x operator x nx x h_factor x jitter solves the
smooth mode of the catalogue (``mode_2d``: u0 = sin(pi x) sin(pi y) on the unit square,
u = 0 on the walls, lambda = 1, t_end = 0.05, exact u = exp(-2 pi^2 t) u0) with RK4 at the
automatic step, and records the volume-weighted relative L2 error at t_end,

    l2_rel = sqrt(sum_i V_i (u_i - u(x_i, t_end))^2) / sqrt(sum_i V_i u(x_i, t_end)^2),

with V_i the particle volumes (``analysis.measure.norms``). A run whose status is not ``ok``
keeps NaN; a combination the solver refuses before any work (``sph.SpecError``) is a row
of status ``refused`` with the message.

Truncation model (:func:`fit_truncation_model`). Quinlan, Basa & Lastiwka (2006, Int. J.
Numer. Meth. Engng 66, 2064) split the error of an SPH derivative into a smoothing part,
O(h^2), and a discretisation part that depends on dx / h alone. Per kernel x operator x
jitter the map is fitted to

    error = a h^2 + b (dx / h)^(beta + 2),        h = h_factor dx,

by nonlinear least squares on log(error) over the parameters (log a, log b, beta)
(``scipy.optimize.least_squares``), from the ok rows with a finite positive error (at
least ``MIN_POINTS``); ``rms_log_residual`` is the root mean square of the residuals of
log(error), ``discretisation_share`` the mean over the points of the b term's share of
the model, ``beta_at_bound`` whether beta ended on a bound of ``BETA_BOUNDS`` (the data
do not pin it). A share near 0 means the map does not see the b term, and then beta is not
determined by the data (``corrected``, exact for quadratics on any particle set, has no
O(1) term in dx / h).

The theory's beta (:func:`theory_beta`). The paper's summary (all of it that we could
read: the search found its abstract only, not its body) says that at fixed h "error
decreases at a rate which depends on the kernel function's smoothness"; we could not
confirm from its text how it defines beta. The value here is therefore DERIVED, not
quoted. A kernel of contact order p at the edge R of its support, W ~ (R - q)^p near
q = R (so W is C^(p-1) there: cubic spline p = 3, quintic spline 5, Wendland C2 4,
Wendland C4 6, Mueller 3, the Gaussian truncated at q = 3 jumps: p = 0, with a jump of
only e^-9), gives a first-derivative lattice sum at a particle, sum_j dx f_j W'(x_i -
x_j), whose difference from the integral is by Poisson summation the Fourier transform
of q W'(q) at 2 pi h / dx. That function has a jump in its (p - 1)-th derivative at the
edge, so its transform decays as (h / dx)^-p: the discretisation error falls as
(dx / h)^p, i.e. beta + 2 = p and

    beta (derived) = p - 2 = (continuous derivatives of W at the edge) - 1.

Checked numerically in 1D on a lattice whose edge falls between particles: slopes 2.97
(cubic), 3.99 (Wendland C2), 4.97 (quintic), 6.01 (Wendland C4). Caveats, also derived:
when h / dx is an integer (the edge and the knots on particles) the B-splines' sums
are exact (no b term) and Wendland C2 keeps p; in d dimensions the transform of a radial function with such a jump decays
(d - 1) / 2 orders faster (beta + 1/2 in 2D); an operator whose weights use W'' (``laplace``,
``laplace_naive``) loses one order; ``gradient``'s regularisation eta = 0.1 h leaves a
bias of about 1 % at every dx / h (``analysis.studies.symbol``: lambda_eff / lambda - 1 = -0.014
for the cubic spline in 2D from h = 2 dx to 8 dx), which no power of dx / h models.
:func:`theory_beta` measures p from the kernel's own profile, so a newly registered
kernel gets its value.

Stability map (:func:`stability_map`). Every kernel x operator x h_factor x jitter x seed
assembles A of du/dt = A u + b on the periodic unit square lattice (nx^dim particles, no
wall, so the spectrum is the operator's alone) and takes its dense eigenvalues:

    max_real = max Re(eig A) dx^2 / lambda   (> 0: a growing mode),
    rho_dx2  = max |eig A| dx^2 / lambda     (the explicit step limit is an integrator's
                                              real-axis bound over it).

Without jitter the periodic lattice's A is circulant and its eigenvalues are the lattice
symbol sigma(2 pi m / nx) (``analysis.studies.symbol``), so one seed suffices and the others are
skipped. Defaults take every registered kernel and operator when called, so a newly
registered one gets its rows with no other edit.
"""

from __future__ import annotations

import itertools
import math
import time
from typing import Iterable, Sequence

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

import reference
import sph
from analysis.measure.keys import problem_part
from analysis.measure.norms import error_norms
from analysis.studies.symbol import GROWING
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.problem import catalogue
from sph.problem.errors import SpecError

PROBLEM = "mode_2d"
ERROR_COLUMNS = [
    "kernel",
    "operator",
    "nx",
    "h_factor",
    "jitter",
    "seed",
    "status",
    "dx",
    "l2_rel",
    "wall_s",
    "message",
]
FIT_COLUMNS = [
    "kernel",
    "operator",
    "jitter",
    "a",
    "b",
    "beta",
    "beta_theory",
    "points",
    "rms_log_residual",
    "discretisation_share",
    "beta_at_bound",
]
STABILITY_COLUMNS = [
    "kernel",
    "operator",
    "h_factor",
    "jitter",
    "seed",
    "status",
    "max_real",
    "rho_dx2",
    "message",
]
MIN_POINTS = 4  # fewer ok points than parameters + 1: no fit
SYMMETRIC_TOL = 1e-13  # |A - A^T| / |A| (max norms) below this: A is taken as symmetric
BETA_STARTS = (0.0, 2.0, 4.0, 8.0)  # starting betas of the fit; the best end point is kept
BETA_BOUNDS = (-3.0, 30.0)
LOG_BOUND = 200.0  # |log a|, |log b| at most this (keeps exp() finite)

DEFAULT_NXS = (16, 32, 64)
DEFAULT_H_FACTORS = (1.0, 1.2, 1.5, 2.0)
DEFAULT_STABILITY_H = (0.8, 1.0, 1.2, 1.5, 2.0)


def _names(values: Iterable[str] | None, registry) -> list[str]:
    """``values`` as a list, or every registered name now (so a new entry is included)."""
    return list(registry) if values is None else list(values)


# -- error map ---------------------------------------------------------------------------


def mode_spec() -> dict:
    """The problem keys of the smooth mode (``mode_2d``, its description left out)."""
    return {k: v for k, v in catalogue.problem(PROBLEM).items() if k != "description"}


def error_row(
    problem: dict,
    kernel: str,
    operator: str,
    nx: int,
    h_factor: float,
    jitter: float,
    seed: int = 0,
) -> dict:
    """One row of the error map (module docstring)."""
    spec = {
        **problem,
        "kernel": kernel,
        "operator": operator,
        "nx": int(nx),
        "h_factor": float(h_factor),
        "jitter": float(jitter),
        "seed": int(seed),
        "integrator": "rk4",
        "dt": "auto",
    }
    row = {
        "kernel": kernel,
        "operator": operator,
        "nx": int(nx),
        "h_factor": float(h_factor),
        "jitter": float(jitter),
        "seed": int(seed),
        "dx": 1.0 / nx,
        "l2_rel": math.nan,
        "wall_s": math.nan,
        "message": "",
    }
    started = time.perf_counter()
    try:
        result = sph.run(spec, progress=False)
    except SpecError as err:
        return {
            **row,
            "status": "refused",
            "message": str(err),
            "wall_s": time.perf_counter() - started,
        }
    row.update(
        status=result.status,
        message=result.meta.get("message", "") or "",
        wall_s=float(result.meta.get("wall_s", time.perf_counter() - started)),
    )
    row["dx"] = float(result.meta.get("dx") or row["dx"])
    if result.status == "ok":
        only_problem = problem_part(spec)
        exact = reference.solve(only_problem, result.x, [result.times[-1]], "analytic").u[0]
        row["l2_rel"] = error_norms(result.u, exact, result.volume)["l2_rel"]
    return row


def error_map(
    kernels: Sequence[str] | None = None,
    operators: Sequence[str] | None = None,
    nxs: Sequence[int] = DEFAULT_NXS,
    h_factors: Sequence[float] = DEFAULT_H_FACTORS,
    jitters: Sequence[float] = (0.0, 0.1),
    seed: int = 0,
) -> pd.DataFrame:
    """A row per kernel x operator x jitter x h_factor x nx of the smooth mode's error at
    t_end (columns ``ERROR_COLUMNS``); None: every registered kernel / operator."""
    kernels, operators = _names(kernels, KERNELS), _names(operators, OPERATORS)
    problem = mode_spec()
    if kernels and operators:  # numba loads its compiled code here, not in a timed run
        try:
            sph.run(
                {
                    **problem,
                    "nx": 8,
                    "kernel": kernels[0],
                    "operator": "gradient",
                    "integrator": "rk4",
                },
                progress=False,
            )
        except SpecError:
            pass
    rows = [
        error_row(problem, kernel, operator, nx, h, jitter, seed)
        for kernel, operator, jitter, h, nx in itertools.product(
            kernels, operators, jitters, h_factors, nxs
        )
    ]
    return pd.DataFrame(rows, columns=ERROR_COLUMNS)


# -- truncation model --------------------------------------------------------------------


def truncation_model(
    h: np.ndarray, ratio: np.ndarray, a: float, b: float, beta: float
) -> np.ndarray:
    """a h^2 + b ratio^(beta + 2), ratio = dx / h."""
    return a * np.asarray(h) ** 2 + b * np.asarray(ratio) ** (beta + 2)


def _fit(h: np.ndarray, ratio: np.ndarray, error: np.ndarray) -> tuple[np.ndarray, float]:
    """(log a, log b, beta) minimising the log residuals, from several starting betas; and
    the rms log residual."""
    target = np.log(error)

    def residual(p):
        log_a, log_b, beta = p
        return np.logaddexp(log_a + 2 * np.log(h), log_b + (beta + 2) * np.log(ratio)) - target

    best = None
    lo = [-LOG_BOUND, -LOG_BOUND, BETA_BOUNDS[0]]
    hi = [LOG_BOUND, LOG_BOUND, BETA_BOUNDS[1]]
    for beta0 in BETA_STARTS:
        # a, b of the start from the linear least squares of the relative errors at beta0
        basis = np.column_stack([h**2, ratio ** (beta0 + 2)]) / error[:, None]
        coef, *_ = np.linalg.lstsq(basis, np.ones_like(error), rcond=None)
        coef = np.where(coef > 0, coef, 1e-3 * np.abs(coef).max() or 1.0)
        start = np.clip(
            [np.log(coef[0]), np.log(coef[1]), beta0], np.array(lo) + 1, np.array(hi) - 1
        )
        fit = least_squares(
            residual,
            start,
            bounds=(lo, hi),
            method="trf",
            x_scale="jac",
            xtol=1e-15,
            ftol=1e-15,
            gtol=1e-15,
            max_nfev=20000,
        )
        if best is None or fit.cost < best.cost:
            best = fit
    return best.x, float(np.sqrt(np.mean(best.fun**2)))


def fit_truncation_model(table: pd.DataFrame) -> pd.DataFrame:
    """A row per kernel x operator x jitter of ``table`` (an :func:`error_map`): a, b and
    beta of error = a h^2 + b (dx / h)^(beta + 2) fitted in log space (module docstring),
    beside the derived ``beta_theory``, the points used and the rms log residual; NaN with
    fewer than ``MIN_POINTS`` points."""
    rows = []
    for (kernel, operator, jitter), group in table.groupby(
        ["kernel", "operator", "jitter"], sort=False
    ):
        error = pd.to_numeric(group["l2_rel"], errors="coerce").to_numpy(float)
        use = (group["status"].to_numpy() == "ok") & np.isfinite(error) & (error > 0)
        dx = pd.to_numeric(group["dx"], errors="coerce").to_numpy(float)[use]
        h = group["h_factor"].to_numpy(float)[use] * dx
        row = {
            "kernel": kernel,
            "operator": operator,
            "jitter": jitter,
            "a": math.nan,
            "b": math.nan,
            "beta": math.nan,
            "beta_theory": theory_beta(kernel) if kernel in KERNELS else math.nan,
            "points": int(use.sum()),
            "rms_log_residual": math.nan,
            "discretisation_share": math.nan,
            "beta_at_bound": False,
        }
        if use.sum() >= MIN_POINTS:
            (log_a, log_b, beta), rms = _fit(h, dx / h, error[use])
            a, b = math.exp(log_a), math.exp(log_b)
            share = b * (dx / h) ** (beta + 2) / truncation_model(h, dx / h, a, b, beta)
            row.update(
                a=a,
                b=b,
                beta=float(beta),
                rms_log_residual=rms,
                discretisation_share=float(np.mean(share)),
                beta_at_bound=bool(min(abs(beta - bound) for bound in BETA_BOUNDS) < 1e-6),
            )
        rows.append(row)
    return pd.DataFrame(rows, columns=FIT_COLUMNS)


def edge_contact_order(kernel: str, dim: int = 2) -> int:
    """p of W ~ (R - q)^p at the edge R of the kernel's support (0: W jumps there),
    measured from the registered profile: the slope of log f(R - t) against log t between
    t = 1e-5 R and 1e-4 R, rounded."""
    entry = KERNELS[kernel]
    t = entry.support * np.array([1e-5, 1e-4])
    with np.errstate(all="ignore"):
        f = np.abs(entry.profile(entry.support - t, dim)[0])
    if not np.all(np.isfinite(f)) or np.any(f == 0):
        raise ValueError(f"kernel {kernel!r}: its profile at the edge of its support is {f}")
    return int(round(float(np.log(f[1] / f[0]) / np.log(t[1] / t[0]))))


def theory_beta(kernel: str, dim: int = 2) -> int:
    """The DERIVED beta of the discretisation term for ``kernel``: p - 2 with p its
    contact order at the edge of its support (module docstring: not confirmed from
    Quinlan et al.'s text). Cubic spline 1, quintic spline 3, Wendland C2 2, Wendland C4
    4, Mueller 1, truncated Gaussian -2 (with a jump of e^-9 only)."""
    return edge_contact_order(kernel, dim) - 2


# -- stability map -----------------------------------------------------------------------


def periodic_spec(
    kernel: str,
    operator: str,
    h_factor: float,
    jitter: float,
    seed: int,
    nx: int = 12,
    dim: int = 2,
) -> dict:
    """The run spec of the periodic unit lattice (lambda = 1) of one map cell."""
    return {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "diffusivity": 1.0,
        "initial": 0,
        "t_end": 0.01,
        "boundary": {"default": {"type": "periodic"}},
        "nx": int(nx),
        "kernel": kernel,
        "operator": operator,
        "h_factor": float(h_factor),
        "jitter": float(jitter),
        "seed": int(seed),
    }


def eigenvalues(A: np.ndarray) -> np.ndarray:
    """Every eigenvalue of the dense A: by the symmetric solver when A is symmetric to
    round-off (``gradient``, ``laplace`` and ``laplace_naive`` on equal volumes: real
    eigenvalues, a few times cheaper), else by the general one (``corrected``)."""
    scale = np.abs(A).max(initial=0.0)
    if np.abs(A - A.T).max(initial=0.0) <= SYMMETRIC_TOL * scale:
        return np.linalg.eigvalsh(0.5 * (A + A.T)).astype(complex)
    return np.linalg.eigvals(A)


def stability_row(
    kernel: str,
    operator: str,
    h_factor: float,
    jitter: float,
    seed: int,
    nx: int = 12,
    dim: int = 2,
) -> dict:
    """One row of the stability map (module docstring)."""
    from sph.solver import build_system

    row = {
        "kernel": kernel,
        "operator": operator,
        "h_factor": float(h_factor),
        "jitter": float(jitter),
        "seed": int(seed),
        "status": "ok",
        "max_real": math.nan,
        "rho_dx2": math.nan,
        "message": "",
    }
    spec = periodic_spec(kernel, operator, h_factor, jitter, seed, nx, dim)
    try:
        run_spec = sph.parse_spec(spec)
        particles, _ghosts, system, n_pairs = build_system(run_spec)
        if n_pairs == 0:
            raise SpecError(
                "h_factor",
                f"the kernel support ({h_factor:g} x its radius in h) "
                f"holds no neighbour at dx = {particles.dx:g}",
            )
    except SpecError as err:
        return {**row, "status": "refused", "message": str(err)}
    scale = particles.dx**2 / run_spec.problem.lam
    eig = eigenvalues(system.A.toarray())
    row["max_real"] = float(eig.real.max() * scale)
    row["rho_dx2"] = float(np.abs(eig).max() * scale)
    return row


def stability_map(
    kernels: Sequence[str] | None = None,
    operators: Sequence[str] | None = None,
    h_factors: Sequence[float] = DEFAULT_STABILITY_H,
    jitters: Sequence[float] = (0.0, 0.1),
    seeds: Sequence[int] = (0, 1, 2),
    nx: int = 12,
    dim: int = 2,
) -> pd.DataFrame:
    """A row per kernel x operator x h_factor x jitter x seed (jitter 0: the first seed
    only) of the periodic lattice's spectrum (columns ``STABILITY_COLUMNS``); None: every
    registered kernel / operator. The time is the dense eigen-solves': measured on a
    shared 2-core machine, the default map took 6 s at load 1.2 and 42 s at load 2-3,
    10 s there with OPENBLAS_NUM_THREADS=1 (OpenBLAS's threads contend with numba's)."""
    kernels, operators = _names(kernels, KERNELS), _names(operators, OPERATORS)
    seeds = list(seeds)
    rows = []
    for kernel, operator, h, jitter in itertools.product(kernels, operators, h_factors, jitters):
        for seed in seeds[:1] if float(jitter) == 0 else seeds:
            rows.append(stability_row(kernel, operator, h, jitter, seed, nx, dim))
    return pd.DataFrame(rows, columns=STABILITY_COLUMNS)


def growing_modes(table: pd.DataFrame, threshold: float = GROWING) -> pd.DataFrame:
    """The kernel x operator x jitter x h_factor cells of a :func:`stability_map` whose
    largest max_real over the seeds is above ``threshold`` (a growing mode)."""
    ok = table[table["status"] == "ok"]
    worst = ok.groupby(["kernel", "operator", "jitter", "h_factor"], sort=False)["max_real"].max()
    return worst[worst > threshold].reset_index()
