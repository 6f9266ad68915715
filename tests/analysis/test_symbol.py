"""Fourier symbols on the infinite lattice (analysis.studies.symbol): independent lattice sums, the
periodic solver's spectrum, growing modes where the symbol has them, the error a symbol
predicts against a run, and a newly registered operator getting its rows."""

import itertools

import numpy as np
import pytest
from helpers import scaled_gradient

import sph
from analysis.studies import symbol
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.solver import build_system


def lattice(dim, radius):
    """Integer offsets v != 0 with |v| < radius, enumerated here independently."""
    reach = int(np.ceil(radius))
    grid = np.array(list(itertools.product(range(-reach, reach + 1), repeat=dim)), dtype=float)
    r = np.linalg.norm(grid, axis=1)
    return grid[(r > 0) & (r < radius)]


@pytest.mark.parametrize(
    "kernel, dim, h",
    [
        ("cubic_spline", 1, 1.2),
        ("wendland_c2", 2, 1.5),
        ("quintic_spline", 3, 1.0),
        ("gaussian", 2, 0.9),
    ],
)
def test_effective_diffusivity_is_the_independent_lattice_sum(kernel, dim, h):
    """gradient: lambda_eff / lambda = sum_j (-r W'(r)) x_j0^2 / (r^2 + (0.1 h)^2) (unit
    volumes, k_i k_j / (k_i + k_j) = 1/2); laplace: sum_j Laplacian W(r) x_j0^2 / 2."""
    x = lattice(dim, KERNELS[kernel].support * h)
    r = np.linalg.norm(x, axis=1)
    profile = KERNELS[kernel]
    by_hand = {
        "gradient": np.sum(-r * profile.dw(r, h, dim) * x[:, 0] ** 2 / (r**2 + (0.1 * h) ** 2)),
        "laplace": np.sum(profile.laplacian(r, h, dim) * x[:, 0] ** 2) / 2,
    }
    for operator, value in by_hand.items():
        row = symbol.symbol_row(kernel, operator, dim, h)
        assert row["lambda_eff_ratio"] == pytest.approx(value, rel=1e-10, abs=1e-12), operator
        assert abs(row["sigma0_dx2"]) < 1e-10  # both keep a constant
    naive = symbol.symbol_row(kernel, "laplace_naive", dim, h)
    assert naive["sigma0_dx2"] == pytest.approx(
        np.sum(profile.laplacian(r, h, dim)) + profile.laplacian(np.zeros(1), h, dim)[0], rel=1e-10
    )


def test_corrected_has_no_bias_and_the_grid_starts_where_the_operator_does():
    table = symbol.symbol_table(
        dims=(1, 2),
        grid=symbol.h_factors(0.5, 1.5, 0.1),
        kernels=["cubic_spline"],
        operators=["corrected", "gradient"],
    )
    corrected = table[table["operator"] == "corrected"]
    assert np.allclose(corrected["lambda_eff_ratio"], 1, atol=1e-10)
    assert np.allclose(corrected["lambda_eff_ratio_diagonal"], 1, atol=1e-10)
    # corrected needs more neighbours than gradient: its rows start at a larger h / dx
    starts = table.groupby(["operator", "dim"])["h_factor"].min()
    assert starts["corrected", 2] > starts["gradient", 2] - 1e-12
    assert len(symbol.unbiased_h(corrected)) == 0
    gradient_2d = table[(table["operator"] == "gradient") & (table["dim"] == 2)]
    assert np.all(np.abs(gradient_2d["lambda_eff_ratio"] - 1) > 1e-4)  # a bias at every h


def periodic_matrix(operator, kernel, dim, nx, h_factor):
    spec = {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "diffusivity": 1.0,
        "initial": 0,
        "t_end": 0.01,
        "nx": nx,
        "operator": operator,
        "kernel": kernel,
        "h_factor": h_factor,
        "boundary": {"default": {"type": "periodic"}},
    }
    _particles, _ghosts, system, _n = build_system(sph.parse_spec(spec))
    return system.A.toarray() / nx**2  # in units of lambda / dx^2


@pytest.mark.parametrize(
    "operator, kernel, dim, nx, h",
    [
        ("gradient", "cubic_spline", 2, 16, 1.2),
        ("laplace", "cubic_spline", 3, 8, 1.2),
        ("corrected", "wendland_c2", 2, 12, 1.3),
        ("laplace_naive", "wendland_c2", 1, 32, 1.2),
        ("two_derivatives", "quintic_spline", 2, 16, 1.1),
    ],
)
def test_the_symbol_at_a_periodic_lattice_s_wave_numbers_is_its_spectrum(
    operator, kernel, dim, nx, h
):
    """A periodic lattice's A is circulant: its eigenvalues are sigma(2 pi m / nx), m in
    Z^dim mod nx, to round-off; the zone's largest |sigma| is its spectral radius to 1 %,
    as the solver estimates it (sph.integrate.stability.spectrum_bounds)."""
    import scipy.sparse as sp

    from sph.integrate.stability import spectrum_bounds

    A = periodic_matrix(operator, kernel, dim, nx, h)
    offsets, w, diag = sph.sizing.interior_row(operator, kernel, dim, h)
    m = np.array(list(itertools.product(range(nx), repeat=dim)), dtype=float)
    sigma = symbol.symbol(offsets, w, diag, 2 * np.pi * m / nx)
    eig = np.linalg.eigvals(A)
    assert np.allclose(np.sort(eig.real), np.sort(sigma.real), atol=1e-9 * np.abs(sigma).max())
    assert np.abs(sigma.imag).max() < 1e-10 * np.abs(sigma).max()  # symmetric rows: a real symbol
    row = symbol.symbol_row(kernel, operator, dim, h)
    rho, growth = spectrum_bounds(sp.csr_matrix(A))
    assert row["rho_dx2"] == pytest.approx(rho, rel=0.01)
    assert (growth > 1e-9) == (row["max_real"] > 1e-9)  # growing modes where the symbol says


def test_growing_modes_of_laplace_are_where_the_symbol_is_positive():
    """The cubic spline's Laplacian is negative for r < h, and in 3D at h = 1.2 dx the
    symbol is positive at the zone's corner (measured max Re sigma = 0.226 lambda / dx^2)."""
    row = symbol.symbol_row("cubic_spline", "laplace", 3, 1.2)
    assert row["max_real"] > 0.1
    assert symbol.symbol_row("cubic_spline", "gradient", 3, 1.2)["max_real"] < 1e-10
    assert symbol.symbol_row("wendland_c2", "laplace", 3, 1.2)["max_real"] < 1e-10


def test_the_predicted_error_of_a_smooth_mode_matches_the_run():
    """sin(2 pi x) sin(2 pi y) on the periodic unit square with gradient (cubic spline,
    h = 1.2 dx, nx = 32): its amplitude decays as exp(sigma(k) t), so the relative error
    against exp(-lambda k^2 t) is |exp(sigma t) - exp(-lambda k^2 t)| / exp(-lambda k^2 t);
    the run's, with a time step small enough that the spatial bias dominates, matches it
    within 5 %."""
    nx, t, k = 32, 0.02, 2 * np.pi * np.array([[1.0, 1.0]])
    spec = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "t_end": t,
        "nx": nx,
        "initial": "sin(2*pi*x)*sin(2*pi*y)",
        "operator": "gradient",
        "h_factor": 1.2,
        "integrator": "rk4",
        "boundary": {"default": {"type": "periodic"}},
    }
    result = sph.run(spec)
    offsets, w, diag = sph.sizing.interior_row("gradient", "cubic_spline", 2, 1.2)
    sigma = symbol.symbol(offsets, w, diag, k / nx)[0].real * nx**2
    exact = np.exp(-(k**2).sum() * t)
    predicted = abs(np.exp(sigma * t) - exact) / exact
    shape = np.sin(2 * np.pi * result.x[:, 0]) * np.sin(2 * np.pi * result.x[:, 1])
    amplitude = result.u @ shape / (shape @ shape)
    measured = abs(amplitude - exact) / exact
    assert predicted > 1e-2  # the bias is what the run measures (0.98 x lambda: 4.46e-2)
    assert measured == pytest.approx(predicted, rel=0.05), (
        measured,
        predicted,
    )  # measured: 1.5e-6 apart


def test_a_registered_operator_gets_its_rows_with_no_other_edit():
    with scaled_gradient("half_gradient", 0.5):
        table = symbol.symbol_table(dims=(2,), grid=[1.0, 1.2], kernels=["cubic_spline"])
        rows = table.set_index(["operator", "h_factor"])["lambda_eff_ratio"]
        assert rows["half_gradient", 1.2] == pytest.approx(rows["gradient", 1.2] / 2, rel=1e-12)
        assert set(table["operator"]) == set(OPERATORS)


def test_the_report_states_the_bias_and_where_the_growing_modes_are():
    from analysis.report.page import symbols_html

    table = symbol.symbol_table(
        dims=(3,), grid=[1.0, 1.2], kernels=["cubic_spline"], operators=["laplace", "corrected"]
    )
    html = symbols_html(table, symbol.unbiased_h(table), [], "results", [])
    laplace = table[(table.operator == "laplace") & (table.h_factor == 1.2)].iloc[0]
    assert f"laplace {laplace.lambda_eff_ratio:.4f}" in html and "corrected 1.0000" in html
    assert "<li>laplace with cubic_spline in 3D at" in html
    assert "<li>corrected with" not in html
