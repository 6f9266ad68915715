"""The nonlinear studies (analysis.studies.pair_rules, analysis.studies.stefan's table and
findings), their key finding and their report section."""

import math

import numpy as np
import pandas as pd
import pytest

from analysis.report import page
from analysis.report.sentences import sentences
from analysis.studies import pair_rules, stefan
from analysis.studies.findings import key_findings, nonlinear_choice


def _runs() -> pd.DataFrame:
    """Runs whose errors fall as nx^-2 (harmonic, arithmetic) or sit at round-off
    (kirchhoff on the slab), for two operators."""
    rows = []
    for operator, scale in (("gradient", 1.0), ("corrected", 0.5)):
        for rule, c in (("harmonic", 4.0), ("arithmetic", 3.0), ("kirchhoff", 0.0)):
            for problem in ("slab", "manufactured"):
                for nx in (10, 20, 40):
                    error = (c or 2.0) * scale / nx**2 if (c or problem != "slab") else 3e-16
                    rows.append(
                        dict(
                            problem=problem,
                            operator=operator,
                            pair_conductivity=rule,
                            beta=2.0,
                            nx=nx,
                            status="ok",
                            max_error=error,
                            mean_error=error / 2,
                            iterations=5 if problem == "slab" else math.nan,
                            steps=math.nan,
                            wall_s=0.1,
                        )
                    )
    return pd.DataFrame(rows, columns=pair_rules.COLUMNS)


def test_the_orders_are_fitted_and_round_off_has_none():
    orders = pair_rules.orders(_runs())
    fitted = orders[orders["pair_conductivity"] != "kirchhoff"]
    assert np.allclose(fitted["order"], 2.0)
    exact = orders[(orders["pair_conductivity"] == "kirchhoff") & (orders["problem"] == "slab")]
    assert exact["order"].isna().all() and (exact["error_at_finest"] < 1e-15).all()
    assert (orders["not ok"] == "").all()
    row = orders.iloc[0]
    assert row["finest_nx"] == 40 and row["bias_at_finest"] == row["error_at_finest"] / 2
    assert row["newton_max"] == 5


def test_the_rule_to_use_is_the_one_with_the_smallest_largest_error():
    found = pair_rules.findings(pair_rules.orders(_runs()))
    assert {c.operator: c.best for c in found.choices} == {
        "gradient": "kirchhoff",
        "corrected": "kirchhoff",
    }
    corrected = next(c for c in found.choices if c.operator == "corrected")
    assert corrected.best_error == pytest.approx(1.0 / 1600)  # its manufactured error
    assert corrected.default_error == pytest.approx(2.0 / 1600)  # harmonic's
    text = " ".join(sentences(found))
    assert "kirchhoff exact to round-off" in text and "harmonic order 2.00" in text
    assert "corrected: kirchhoff (0.00063 against harmonic's 0.0013)" in text


def test_rules_within_five_percent_are_said_not_to_differ():
    close = pair_rules.RuleChoice("gradient", "harmonic", 3.1e-3, 3.1e-3, 3.2e-3)
    found = pair_rules.PairRuleFindings((), (close,), "harmonic")
    assert (
        "gradient: the rules do not differ (largest errors 0.0031 to 0.0032" in sentences(found)[-1]
    )
    apart = pair_rules.RuleChoice("gradient", "harmonic", 3.1e-3, 3.1e-3, 4e-3)
    text = sentences(pair_rules.PairRuleFindings((), (apart,), "harmonic"))[-1]
    assert "gradient: harmonic (0.0031; the others up to 0.004)" in text


def test_the_k_of_t_problems_are_exact_where_they_must_be():
    """A small study on real runs: kirchhoff is exact on the slab; the corrected operator is
    second order on the manufactured transient with each rule."""
    settings = dict(
        operators=["corrected"],
        pair_conductivity=["harmonic", "kirchhoff"],
        slab=dict(beta=[2.0], nx=[10, 20]),
        manufactured=dict(beta=[0.5], nx=[10, 20], heat_capacity=0.2, t_end=0.05, integrator="rk4"),
    )
    orders = pair_rules.orders(pair_rules.study(settings)).set_index(
        ["problem", "pair_conductivity"]
    )
    assert orders.loc[("slab", "kirchhoff"), "error_at_finest"] < 1e-13
    assert 1.9 <= orders.loc[("slab", "harmonic"), "order"] <= 2.3
    for rule in ("harmonic", "kirchhoff"):
        assert 1.8 <= orders.loc[("manufactured", rule), "order"] <= 2.3
    assert orders.loc[("slab", "harmonic"), "newton_max"] <= 8


def _fronts() -> pd.DataFrame:
    rows = []
    for operator, c in (("gradient", 0.1), ("corrected", 0.05)):
        for T_0 in (0.0, -0.5):
            for st in (0.1, 10.0):
                for nx in (20, 40, 80):
                    rows.append(
                        dict(
                            operator=operator,
                            T_0=T_0,
                            st=st,
                            nx=nx,
                            volume=c * st / nx**1.5,
                            jumps=1.0 / nx,
                        )
                    )
    return pd.DataFrame(rows)


def test_the_front_findings_are_at_the_default_nx_with_their_orders():
    found = stefan.front_findings(_fronts(), 40)
    assert len(found) == 8 and {f.nx for f in found} == {40}
    first = found[0]
    assert first.volume == pytest.approx(0.1 * 0.1 / 40**1.5)
    assert first.volume_order == pytest.approx(1.5) and first.jumps_order == pytest.approx(1.0)
    assert stefan.front_findings(_fronts(), 30) == []  # not a resolution of the study
    lines = stefan.front_lines(_fronts(), 40)
    assert [(line.operator, line.T_0, len(line.errors)) for line in lines] == [
        ("gradient", 0.0, 2),
        ("gradient", -0.5, 2),
        ("corrected", 0.0, 2),
        ("corrected", -0.5, 2),
    ]
    text = sentences(lines[0])[0]
    assert text.startswith("gradient, one-phase, sharp front: at nx = 40 and St = 0.1, 10")
    assert "orders 1.50, 1.50" in text


def test_the_key_finding_names_the_rule_and_the_front_range():
    nonlinear = {
        "pair_rules": pair_rules.orders(_runs()),
        "stefan": _fronts(),
        "settings": {"stefan": {"default_nx": 40}},
    }
    choice = nonlinear_choice(nonlinear)
    assert choice.nx == 40
    assert dict((op, (lo, hi)) for op, lo, hi in choice.fronts)["corrected"] == pytest.approx(
        (0.05 * 0.1 / 40**1.5, 0.05 * 10 / 40**1.5)
    )
    assert choice in key_findings(nonlinear=nonlinear)
    text = " ".join(sentences(choice))
    assert "pair rule with the smallest error" in text and "corrected 2e-05 to 0.002" in text
    assert nonlinear_choice({}) is None and nonlinear_choice(None) is None


def test_the_section_shows_both_studies_and_is_left_out_without_them():
    nonlinear = {
        "pair_rules": pair_rules.orders(_runs()),
        "stefan": _fronts(),
        "settings": {"stefan": {"default_nx": 40}},
    }
    html = str(page.nonlinear_html(nonlinear, "results", []))
    assert "The pair conductivity on a conductivity of T" in html and "Stefan problem" in html
    assert "harmonic order 2.00" in html and "the melted volume&#39;s front errs" in html
    assert page.nonlinear_html({"pair_rules": None, "stefan": None}, "results", []) is None


def test_a_mushy_range_starts_at_the_melting_temperature():
    sharp = stefan.stefan_spec(1.0, 20)
    assert stefan.with_range(sharp, 0.0) is sharp
    mushy = stefan.with_range(sharp, 0.2)
    assert "melting_temperature" not in mushy
    assert (mushy["solidus"], mushy["liquidus"]) == (0.0, 0.2)
    import sph

    start = sph.run({**mushy, "t_end": 1e-6, "output_times": []})
    assert start.ok and float(start.liquid_fraction.max()) < 0.5  # the solid at T_m stays solid


def test_lines_read_back_from_their_csv_have_no_failed_runs(tmp_path):
    """The orders table read back from its CSV (empty cells: NaN) counts no failed line."""
    path = tmp_path / "orders.csv"
    pair_rules.orders(_runs()).to_csv(path, index=False)
    found = pair_rules.findings(pd.read_csv(path))
    assert all(r.failed == 0 for r in found.rules)
    failing = _runs()
    failing.loc[0, ["status", "max_error"]] = ["failed", math.nan]
    assert sum(r.failed for r in pair_rules.findings(pair_rules.orders(failing)).rules) == 1


def test_the_figures_have_a_panel_per_problem(tmp_path, monkeypatch):
    from analysis.figures import nonlinear

    shown = []
    monkeypatch.setattr(nonlinear, "save", lambda fig, stem: shown.append(fig) or [])
    nonlinear.pair_rules_figure(_runs(), tmp_path / "rules")
    nonlinear.stefan_figure(_fronts(), tmp_path / "fronts")
    rules, fronts = ([ax for ax in fig.axes if ax.get_visible()] for fig in shown)
    assert len(rules) == 2 and len(fronts) == 2  # slab, manufactured; one- and two-phase
    assert len(rules[0].get_lines()) == 6  # two operators x three rules
    assert len(fronts[0].get_lines()) == 8  # two operators x two St, solid and dashed
