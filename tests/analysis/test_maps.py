"""Error maps and stability maps (analysis.studies.maps, analysis.figures.maps): the stability map
against the lattice symbol, the error map's orders, the truncation-model fit on a table
built from the model, a registered operator getting its rows, and the figures."""

import itertools

import numpy as np
import pandas as pd
import pytest
from helpers import scaled_gradient

import sph
from analysis.studies import maps, symbol
from sph.discretise.operators import OPERATORS


def symbol_at_lattice(operator, kernel, h_factor, nx, dim=2):
    """sigma(2 pi m / nx), m in Z^dim mod nx: the periodic lattice's eigenvalues in
    lambda / dx^2 (tests/test_symbol.py checks that they are)."""
    offsets, w, diag = sph.sizing.interior_row(operator, kernel, dim, h_factor)
    m = np.array(list(itertools.product(range(nx), repeat=dim)), dtype=float)
    return symbol.symbol(offsets, w, diag, 2 * np.pi * m / nx)


def test_the_stability_map_is_the_symbol_on_the_unjittered_lattice():
    """laplace with the cubic spline at h = 1.5 dx in 2D grows: its largest Re sigma on
    the zone (0.168) is at k = (pi, pi), which nx = 12 holds, so the lattice's value is
    the zone's, 0.16752062865077472 (computed once from the symbol, kept here to 1e-9);
    corrected and gradient have none (their max_real is the constant mode's 0)."""
    table = maps.stability_map(
        ["cubic_spline"], ["laplace", "corrected", "gradient"], [1.5], jitters=(0.0,), nx=12
    )
    got = table.set_index("operator")
    assert list(table["status"]) == ["ok"] * 3
    sigma = symbol_at_lattice("laplace", "cubic_spline", 1.5, 12)
    assert got.loc["laplace", "max_real"] == pytest.approx(sigma.real.max(), abs=1e-9)
    assert got.loc["laplace", "max_real"] == pytest.approx(0.16752062865077472, abs=1e-9)
    assert got.loc["laplace", "rho_dx2"] == pytest.approx(np.abs(sigma).max(), abs=1e-9)
    for operator in ("corrected", "gradient"):
        assert got.loc[operator, "max_real"] <= maps.GROWING
        assert got.loc[operator, "max_real"] > -1e-9  # the constant mode: an eigenvalue 0
        sigma = symbol_at_lattice(operator, "cubic_spline", 1.5, 12)
        assert got.loc[operator, "rho_dx2"] == pytest.approx(np.abs(sigma).max(), rel=1e-9)


def test_jitter_zero_takes_one_seed_and_refusals_are_rows():
    table = maps.stability_map(
        ["cubic_spline", "muller"], ["gradient"], [0.8], jitters=(0.0, 0.1), seeds=(0, 1, 2), nx=8
    )
    counts = table.groupby(["kernel", "jitter"]).size()
    assert counts["cubic_spline", 0.0] == 1 and counts["cubic_spline", 0.1] == 3
    muller = table[table["kernel"] == "muller"]
    # Mueller's support is one h: at h = 0.8 dx it holds no neighbour
    assert set(muller["status"]) == {"refused"} and muller["max_real"].isna().all()
    assert muller["message"].str.contains("h_factor").all()
    jittered = table[(table["kernel"] == "cubic_spline") & (table["jitter"] == 0.1)]
    assert jittered["rho_dx2"].nunique() == 3  # each seed its own particles


@pytest.fixture(scope="module")
def small_error_map():
    """cubic spline, h = 1.2 dx, unjittered, nx = 16 and 32 (about 2 s), and a run that
    the solver refuses (Mueller's support empty at h = 0.8 dx)."""
    table = maps.error_map(["cubic_spline"], ["corrected", "gradient"], [16, 32], [1.2], (0.0,))
    refused = maps.error_map(["muller"], ["gradient"], [8], [0.8], (0.0,))
    return pd.concat([table, refused], ignore_index=True)


def order(table, operator):
    rows = table[(table["operator"] == operator) & (table["kernel"] == "cubic_spline")].sort_values(
        "nx"
    )
    e, n = rows["l2_rel"].to_numpy(float), rows["nx"].to_numpy(float)
    return float(np.log(e[0] / e[1]) / np.log(n[1] / n[0]))


def test_corrected_converges_at_order_two_and_gradient_stalls(small_error_map):
    """Measured (cubic spline, h = 1.2 dx, rk4): corrected 8.38e-3 -> 2.10e-3, order 2.00;
    gradient 2.76e-2 -> 2.14e-2, order 0.37 (its lattice bias, lambda_eff = 0.98 lambda,
    and the eta = 0.1 h regularisation do not fall with nx at fixed h / dx)."""
    table = small_error_map
    ok = table[table["kernel"] == "cubic_spline"]
    assert set(ok["status"]) == {"ok"}
    assert np.all(ok["dx"].to_numpy() == pytest.approx(1 / ok["nx"].to_numpy()))
    assert 1.6 < order(table, "corrected") < 2.4
    assert order(table, "gradient") < 0.6
    assert 1e-3 < ok["l2_rel"].min() and ok["l2_rel"].max() < 5e-2


def test_a_refused_run_is_a_row_with_its_message(small_error_map):
    refused = small_error_map[small_error_map["kernel"] == "muller"].iloc[0]
    assert refused["status"] == "refused" and np.isnan(refused["l2_rel"])
    assert "h_factor" in refused["message"]


def test_the_fit_recovers_the_model_it_was_built_from():
    a, b, beta = 3.0, 0.02, 1.5
    rows = []
    for nx, hf in itertools.product([16, 32, 64, 128], [1.0, 1.2, 1.5, 2.0, 3.0]):
        dx = 1 / nx
        h = hf * dx
        rows.append(
            {
                "kernel": "k",
                "operator": "op",
                "jitter": 0.0,
                "status": "ok",
                "nx": nx,
                "h_factor": hf,
                "dx": dx,
                "l2_rel": float(maps.truncation_model(h, dx / h, a, b, beta)),
            }
        )
    rows.append({**rows[0], "status": "diverged", "l2_rel": 1e3})  # not ok: left out
    rows.append({**rows[1], "l2_rel": np.nan})  # no error: left out
    for nx in (16, 32, 64):  # three points: no fit
        rows.append({**rows[0], "jitter": 0.1, "nx": nx, "dx": 1 / nx, "l2_rel": 1e-3})
    fit = maps.fit_truncation_model(pd.DataFrame(rows)).set_index("jitter")
    row = fit.loc[0.0]
    assert row["points"] == 20
    assert row["a"] == pytest.approx(a, rel=1e-6)
    assert row["b"] == pytest.approx(b, rel=1e-6)
    assert row["beta"] == pytest.approx(beta, rel=1e-6)
    assert row["rms_log_residual"] < 1e-8
    assert 0 < row["discretisation_share"] < 1
    assert fit.loc[0.1, "points"] == 3 and np.isnan(fit.loc[0.1, "beta"])


def test_the_derived_beta_follows_the_kernel_s_edge():
    """p - 2, p the contact order at the support's edge, read from the profiles."""
    assert {
        k: maps.theory_beta(k)
        for k in (
            "cubic_spline",
            "quintic_spline",
            "wendland_c2",
            "wendland_c4",
            "gaussian",
            "muller",
        )
    } == {
        "cubic_spline": 1,
        "quintic_spline": 3,
        "wendland_c2": 2,
        "wendland_c4": 4,
        "gaussian": -2,
        "muller": 1,
    }


def test_a_registered_operator_gets_its_rows_with_no_other_edit():
    with scaled_gradient("toy_half", 0.5):
        table = maps.stability_map(
            ["cubic_spline"], h_factors=[1.2], jitters=(0.0, 0.1), seeds=(0,), nx=8
        )
        assert set(table["operator"]) == set(OPERATORS)
        rows = table.set_index(["operator", "jitter"])
        for jitter in (0.0, 0.1):
            assert rows.loc[("toy_half", jitter), "rho_dx2"] == pytest.approx(
                rows.loc[("gradient", jitter), "rho_dx2"] / 2, rel=1e-12
            )
            assert rows.loc[("toy_half", jitter), "max_real"] <= maps.GROWING
