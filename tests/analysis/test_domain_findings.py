"""The domain findings (analysis.studies.domain_findings) on constructed rows: the range of
an operator's orders with the methods at either end, the methods with no order, a step up
in a falling series, coinciding operators and a corner's orders against the theory."""

import math

import pandas as pd
import pytest

from analysis.studies import domain_findings as df

NAN = float("nan")


def row(operator, ghosts, distribution, errors, order, linf, not_ok=""):
    out = {
        "operator": operator,
        "ghosts": ghosts,
        "distribution": distribution,
        "norm": "l2_rel",
        "variable": "nx",
        **{f"l2_rel@nx={n}": e for n, e in zip((16, 32, 64), errors)},
        "order_l2_rel": order,
        "order_linf": linf,
        "not ok": not_ok,
    }
    finest = [(n, e) for n, e in zip((16, 32, 64), errors) if not math.isnan(e)]
    out["finest nx"], out["l2_rel at finest"] = finest[-1] if finest else (NAN, NAN)
    return out


ROWS = pd.DataFrame(
    [
        row("corrected", "mirror", "lattice", (3e-3, 8e-4, 2e-4), 1.953, 1.71),
        row("corrected", "wall", "lattice", (4e-3, 1e-3, 2.6e-4), 1.97, 1.5),
        row("corrected", "mirror", "relaxed", (NAN, NAN, NAN), NAN, NAN, "diverged at nx = 16"),
        row("gradient", "mirror", "lattice", (3.01e-3, 8.02e-4, 2.01e-4), 1.95, 0.5),
        row("gradient", "wall", "lattice", (5e-3, 6e-3, 1e-3), 1.2, 0.4, "failed at nx = 8"),
    ]
)


def test_an_operator_s_orders_range_over_its_methods():
    corrected, gradient = df.operator_orders(ROWS)
    assert (corrected.n_methods, corrected.n_fitted) == (3, 2)
    assert corrected.order == df.Range(1.953, ("mirror", "lattice"), 1.97, ("wall", "lattice"), 2)
    assert (corrected.linf.lo, corrected.linf.lo_method) == (1.5, ("wall", "lattice"))
    assert corrected.finest == 64 and corrected.finest_errors == (2e-4, 2.6e-4)
    assert corrected.unfitted == ((("mirror", "relaxed"), "diverged at nx = 16"),)
    assert corrected.rising == () and corrected.partly == ()
    # gradient's wall series rises from nx = 16 to 32 though its fitted order is positive
    assert gradient.rising == ((("wall", "lattice"), (16.0, 5e-3), (32.0, 6e-3)),)
    assert gradient.partly == ((("wall", "lattice"), "failed at nx = 8"),)


def test_operators_whose_errors_agree_to_one_percent_coincide():
    (same,) = df.same_errors(ROWS)
    assert (same.a, same.b, same.norm) == ("corrected", "gradient", "l2_rel")
    ((method, diff),) = same.where
    assert method == ("mirror", "lattice")
    assert diff == pytest.approx(0.005, rel=1e-9)  # 8.02e-4 against 8e-4 and 2.01e-4 against 2e-4
    apart = ROWS.assign(**{"l2_rel@nx=64": ROWS["l2_rel@nx=64"] * [1, 1, 1, 1.02, 1]})
    assert df.same_errors(apart) == []  # 2 % apart at nx = 64
    assert df.findings(ROWS) == [*df.operator_orders(ROWS), same]


def test_the_corner_s_orders_against_pi_over_omega():
    rows = pd.DataFrame(
        [
            {
                "operator": "corrected",
                "ghosts": "mirror",
                "norm": "l2_rel",
                "order_linf": 0.639,
                "order_l2": 1.306,
                "order_linf_vs_fem": 0.644,
                "order_l2_vs_fem": 1.242,
                "not ok": "",
            },
            {
                "operator": "gradient",
                "ghosts": "wall",
                "norm": "l2_rel",
                "order_linf": NAN,
                "order_l2": NAN,
                "order_linf_vs_fem": NAN,
                "order_l2_vs_fem": NAN,
                "not ok": "diverged at nx = 16",
            },
        ]
    )
    corner = df.corner_orders(rows, 270)
    assert corner.lam == pytest.approx(2 / 3, rel=1e-12) and corner.l2 == "order_l2"
    measured, failed = corner.measured
    assert (measured.linf, measured.l2) == (0.639, 1.306)
    assert failed.l2 is None and failed.not_ok == "diverged at nx = 16"
    ((method, versus),) = corner.versus
    assert method == "fem" and [(m.operator, m.linf, m.l2) for m in versus] == [
        ("corrected", 0.644, 1.242)
    ]


def test_distributions_and_notes_read_as_text():
    assert df.distribution_text("lattice", 0.1) == "lattice + jitter 0.1"
    assert (
        df.distribution_text(NAN, 0) == "lattice"
        and df.distribution_text("relaxed", "") == "relaxed"
    )
    note = "nx=16: diverged (x), not fitted; nx=32: diverged (y), not fitted; nx=64: failed (z)"
    assert df.not_ok_text(note) == "diverged at nx = 16, 32; failed at nx = 64"
    assert df.resolution("l2_rel@nx=24") == 24.0 and df.resolution("order") == math.inf
