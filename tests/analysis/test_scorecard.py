"""The operator scorecard (analysis.studies.scorecard) and the report's Key findings
(analysis.studies.findings): rows per registered operator x kernel from the tables, the stated
ranking, a newly registered operator's row, sentences whose numbers are the tables'."""

import pandas as pd
import pytest
from helpers import scaled_gradient

from analysis.report.sentences import sentences
from analysis.studies import findings, scorecard, symbol
from analysis.workflow.config import ConfigError, make_plan
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS

SETTINGS = {
    "lattice": {"study": "mode", "match": {"h_factor": 1.2}},
    "jitter": {"study": "mode", "match": {"h_factor": 1.5}},
    "conservation": {"study": "heat"},
    "symbol": {"dim": 2, "h_factor": 1.2},
    "geometry": ["disk"],
    "min_order": 1.0,
}


def tables(orders):
    """Convergence tables of the 'mode' and 'disk' studies with the given orders per
    operator (cubic spline), a run table of 'heat', standard cases, the 2D symbols."""
    mode = pd.DataFrame(
        [
            {"operator": op, "kernel": "cubic_spline", "h_factor": h, "order_l2_rel": o + d}
            for op, o in orders.items()
            for h, d in ((1.2, 0.0), (1.5, -0.1))
        ]
    )
    disk = pd.DataFrame(
        [
            {"operator": op, "kernel": "cubic_spline", "ghosts": g, "order_l2_rel": o - d}
            for op, o in orders.items()
            for g, d in (("mirror", 0.5), ("wall", 0.0))
        ]
    )
    heat = pd.DataFrame(
        [
            {
                "operator": op,
                "kernel": "cubic_spline",
                "status": "ok",
                "heat_drift": 0.5 if op == "laplace_naive" else 1e-15,
            }
            for op in orders
        ]
    )
    summary = pd.DataFrame(
        [
            {
                "case": c,
                "solver": "sph",
                "operator": op,
                "kernel": "cubic_spline",
                "passed": op == "corrected" or c == "a",
                "passed_finer": op == "corrected" or c == "a",
                "cheapest": False,
                "nx": 8,
                "n_particles": 64,
            }
            for op in orders
            for c in ("a", "b")
        ]
    )
    symbols = symbol.symbol_table(
        dims=(2,), grid=[1.0, 1.2, 1.5], kernels=["cubic_spline", "wendland_c2"]
    )
    return {"mode": mode, "disk": disk}, {"heat": heat}, symbols, summary


def test_the_scorecard_reads_each_column_from_its_table_and_ranks_by_its_rule():
    orders = {"laplace_naive": -0.1, "laplace": 0.3, "gradient": 0.25, "corrected": 2.0}
    convergence, runs, symbols, summary = tables(orders)
    card = scorecard.scorecard(SETTINGS, convergence, runs, symbols, summary)
    assert len(card) == len(OPERATORS) * len(KERNELS)
    rows = card[card["kernel"] == "cubic_spline"].set_index("operator")
    assert (
        rows.loc["corrected", "order_lattice"] == 2.0
        and rows.loc["corrected", "order_jitter"] == 1.9
    )
    assert (
        rows.loc["corrected", "standard_passed"] == "2 / 2"
        and rows.loc["gradient", "standard_passed"] == "1 / 2"
    )
    assert (
        rows.loc["corrected", "geometry_passed"] == "1 / 1"
        and rows.loc["gradient", "geometry_passed"] == "0 / 1"
    )
    assert rows.loc["laplace_naive", "heat_drift"] == 0.5
    at = symbols[
        (symbols.operator == "gradient")
        & (symbols.kernel == "cubic_spline")
        & (symbols.h_factor == 1.2)
    ]
    assert rows.loc["gradient", "bias"] == pytest.approx(
        at["lambda_eff_ratio"].iloc[0] - 1, abs=1e-15
    )
    assert rows.loc["gradient", "pairs_per_particle"] == 20
    assert rows.loc["laplace", "growing_h"] == "1.5"  # on this grid: 1.0, 1.2 stable
    assert (card["growing_h_jittered"] == "").all()  # no stability map given
    stability = pd.DataFrame(
        [
            {
                "operator": "laplace",
                "kernel": "cubic_spline",
                "h_factor": h,
                "jitter": j,
                "seed": seed,
                "status": "ok",
                "max_real": m,
            }
            for h, j, seed, m in [
                (1.2, 0.1, 0, -1e-12),
                (1.2, 0.1, 1, 0.3),
                (1.0, 0.1, 0, -1e-12),
                (2.0, 0.0, 0, 0.5),
            ]
        ]
    )
    jittered = scorecard.scorecard(SETTINGS, convergence, runs, symbols, summary, stability)
    one = jittered.set_index(["operator", "kernel"])["growing_h_jittered"]
    assert one["laplace", "cubic_spline"] == "1.2" and one["gradient", "cubic_spline"] == ""
    # the rule: stable at the default h first, then the order on the lattice
    assert list(card["operator"][:2]) == ["corrected", "laplace"] and card["rank"].tolist()[:2] == [
        1,
        2,
    ]
    assert card.loc[card["rank"] == 1, "kernel"].item() == "cubic_spline"
    unmeasured = card[card["kernel"] == "wendland_c2"]
    assert unmeasured["order_lattice"].isna().all() and (unmeasured["standard_passed"] == "").all()
    assert "Ranked by:" in scorecard.to_markdown(card)


def test_a_registered_operator_gets_its_scorecard_row_with_no_other_edit():
    with scaled_gradient("toy_third", 1 / 3):
        orders = {"laplace_naive": -0.1, "laplace": 0.3, "gradient": 0.25, "corrected": 2.0}
        convergence, runs, symbols, summary = tables(orders)
        card = scorecard.scorecard(SETTINGS, convergence, runs, symbols, summary).set_index(
            ["operator", "kernel"]
        )
        assert card.loc[("toy_third", "cubic_spline"), "bias"] == pytest.approx(
            (1 + card.loc[("gradient", "cubic_spline"), "bias"]) / 3 - 1, rel=1e-12
        )
        assert card.loc[("toy_third", "cubic_spline"), "growing_h"] == "none"


def test_key_findings_are_short_sentences_with_the_tables_numbers():
    orders = {"laplace_naive": -0.1, "laplace": 0.3, "gradient": 0.25, "corrected": 2.0}
    convergence, runs, symbols, summary = tables(orders)
    runs["heat"].loc[runs["heat"]["operator"] == "corrected", "heat_drift"] = 1.5e-3
    card = scorecard.scorecard(SETTINGS, convergence, runs, symbols, summary)
    claims = pd.DataFrame(
        {
            "claim": ["1", "2", "3"],
            "as_printed_verdict": ["refuted", "supported", "not evaluated"],
            "done_right_verdict": ["supported", "refuted", "not evaluated"],
        }
    )
    found = findings.key_findings(card, claims, summary)
    kinds = {type(f): f for f in found}
    pairs = len(OPERATORS) * len(KERNELS)  # every registered pair has its row
    ranked = kinds[findings.Ranked]
    assert (ranked.n_pairs, ranked.operator, ranked.kernel) == (pairs, "corrected", "cubic_spline")
    assert ranked.order_lattice == 2.0 and ranked.order_jitter == pytest.approx(1.9)
    bias = card.set_index(["operator", "kernel"]).loc[("gradient", "cubic_spline"), "bias"]
    stalls = {op: (order, b) for op, order, b in kinds[findings.Stalls].stalls}
    assert set(stalls) == {"laplace_naive", "laplace", "gradient"}  # below order 1
    assert stalls["gradient"] == (0.25, bias)
    # the trade-offs together: the best operator loses heat, a conservative one is biased
    trade = kinds[findings.TradeOffs].items
    assert findings.NoHeat("corrected", 2.0, 1.5e-3) in trade
    biased = {t.operator: t for t in trade if isinstance(t, findings.Biased)}
    assert set(biased) == {"laplace", "gradient"}  # conservative, heat kept, stalled
    assert biased["gradient"].bias == bias
    counts = kinds[findings.ClaimCounts]
    assert counts.n_claims == 2 and counts.not_evaluated == 1
    assert counts.as_printed == {"refuted": 1, "supported": 1} and counts.refuted == ("2",)
    assert kinds[findings.StandardPassed] == findings.StandardPassed(("a", "b"), ())
    assert findings.CheapestRuns not in kinds  # no run of the summary is marked cheapest
    text = [t for f in found for t in sentences(f)]
    assert text[0].startswith(
        f"Best of the {pairs} operator and kernel pairs: corrected with cubic_spline, second "
        "order on a lattice (2.00) and on jittered particles (1.90)"
    )
    assert "no bias (below 1e-10)" in text[0] and "-0.00 %" not in text[0]
    assert any(
        t.startswith("Corrected is second order (2.00) but does not conserve heat")
        and "0.15 %" in t
        for t in text
    )
    assert any(
        f"gradient at order 0.25 (effective diffusivity {100 * bias:+.2g} %)" in t for t in text
    )
    assert any(f"{abs(100 * bias):.2g} % too low" in t for t in text)
    assert any(
        "as printed 1 holds, 1 is refuted; done right 1 holds, 1 is refuted" in t
        and "Refuted even done right: claim 2." in t
        and "1 more claim is not evaluated" in t
        for t in text
    )
    assert any("passed by some SPH run: a and b; every case is passed." in t for t in text)
    assert findings.key_findings() == []
    # claims none of which is evaluated give no count (never "0 of 0")
    none = claims.assign(as_printed_verdict="not evaluated", done_right_verdict="not evaluated")
    assert findings.claim_counts(none) is None


def test_a_user_config_s_findings_speak_of_its_own_studies():
    nx = [10, 20, 40]
    rows = []
    for op, p, status in (("corrected", 2.0, "ok"), ("gradient", 0.3, "ok"), ("laplace", 0.0, "x")):
        for n in nx:
            rows.append(
                {
                    "study": "mine",
                    "run_id": f"{op}_{n}",
                    "operator": op,
                    "nx": n,
                    "status": "diverged" if status == "x" and n > 10 else "ok",
                    "l2_rel": 0.1 * (10 / n) ** p,
                    "message": "",
                }
            )
    from analysis.measure.convergence import convergence_table

    table = pd.DataFrame(rows)
    parts = {"mine": {"table": table, "convergence": convergence_table(table)}}
    (result,) = findings.study_results({"mine": {}}, parts)
    assert (result.best, result.order) == ("corrected", pytest.approx(2.0))
    assert result.others == (("gradient", pytest.approx(0.3)),)
    assert result.unfitted == ("laplace",)
    assert result.not_ok == (("laplace", "diverged", ("20", "40")),)
    found = findings.key_findings(studies=[result])
    (text,) = sentences(found[0])
    assert text.startswith("mine: corrected converges fastest, second order (order 2.00;")
    assert "the others: gradient 0.30" in text and "no order for laplace" in text
    assert "2 of the 9 runs are not ok: laplace: diverged at nx = 20, 40." in text
    assert "nan" not in text.lower()
    # a study where nothing converges says so
    flat = table.assign(l2_rel=0.1)
    parts = {"mine": {"table": flat, "convergence": convergence_table(flat)}}
    (text,) = sentences(findings.study_results({"mine": {}}, parts)[0])
    assert "no method converges" in text and "converges fastest" not in text


def test_the_standard_key_findings_name_the_cases_and_their_cheapest_runs():
    orders = {"laplace": 0.3, "corrected": 2.0}
    summary = tables(orders)[3]
    summary["passed"] = summary["case"].eq("a") & summary["operator"].eq("corrected")
    summary["passed_finer"] = summary["cheapest"] = summary["passed"]
    summary.loc[summary["passed"], "n_particles"] = 144
    passed, cheapest = findings.standard_passed(summary)
    assert (passed.passed, passed.failed) == (("a",), ("b",))
    (run,) = cheapest.runs
    assert (run.case, run.run.operator, run.n_particles) == ("a", "corrected", 144)
    assert sentences(cheapest) == [
        "Cheapest passing runs: a by corrected with cubic_spline at nx = 8 (144 particles)."
    ]
    # verdicts read back from text count as well
    as_text = summary.assign(
        passed_finer=summary["passed_finer"].map({True: "True", False: "False"})
    )
    assert findings.standard_passed(as_text)[0] == passed


def test_the_config_names_the_scorecard_s_studies_and_needs_the_symbols():
    config = {
        "problems": {
            "plate": {
                "dim": 2,
                "domain": [[0, 1], [0, 1]],
                "diffusivity": 1,
                "initial": 0,
                "t_end": 0.01,
                "boundary": {"default": {"type": "dirichlet", "value": 0}},
            }
        },
        "problem_catalogue": "",
        "studies": {"s": {"problem": "plate"}},
        "symbol": {"dims": [2]},
    }
    make_plan({**config, "scorecard": {"lattice": {"study": "s"}}})
    with pytest.raises(ConfigError, match="scorecard.lattice.study: unknown study 'z'"):
        make_plan({**config, "scorecard": {"lattice": {"study": "z"}}})
    with pytest.raises(ConfigError, match="scorecard: needs symbol"):
        make_plan(
            {**{k: v for k, v in config.items() if k != "symbol"}, "scorecard": {"geometry": ["s"]}}
        )


def test_the_symbols_verdict_is_set_beside_the_runs_that_grew():
    symbols = symbol.symbol_table(
        dims=(2,), grid=[1.2, 1.5], kernels=["cubic_spline"], operators=["laplace", "gradient"]
    )
    runs = pd.DataFrame(
        [
            {
                "study": "s",
                "operator": "laplace",
                "kernel": "cubic_spline",
                "dim": 2,
                "h_factor": 1.5,
                "jitter": 0.0,
                "particles": "lattice",
                "status": "operator_unstable",
            },
            {
                "study": "s",
                "operator": "laplace",
                "kernel": "cubic_spline",
                "dim": 2,
                "h_factor": 1.5,
                "jitter": 0.0,
                "particles": "lattice",
                "status": "diverged",
            },
            {
                "study": "s",
                "operator": "gradient",
                "kernel": "cubic_spline",
                "dim": 2,
                "h_factor": 1.2,
                "jitter": 0.0,
                "particles": "lattice",
                "status": "ok",
            },
            {
                "study": "t",
                "operator": "gradient",
                "kernel": "cubic_spline",
                "dim": 2,
                "h_factor": 1.2,
                "jitter": 0.0,
                "particles": "lattice",
                "status": "diverged",
            },
            {
                "study": "s",
                "operator": "gradient",
                "kernel": "cubic_spline",
                "dim": 2,
                "h_factor": 1.2,
                "jitter": 0.1,
                "particles": "lattice",
                "status": "diverged",
            },
        ]
    )  # jittered: not compared
    table = symbol.against_runs(symbols, runs).set_index(["study", "operator"])
    assert table.loc[("s", "laplace"), "grew"] == 2 and table.loc[("s", "laplace"), "growing"]
    assert table.loc[("s", "gradient"), "runs"] == 1 and not table.loc[("s", "gradient"), "growing"]
    (counts,) = findings.key_findings(symbol_runs=table.reset_index())
    assert (counts.grew_growing, counts.runs_growing) == (2, 2)
    assert (counts.grew_stable, counts.runs_stable, counts.where) == (1, 2, ("t",))
    (text,) = sentences(counts)
    assert text.startswith("The symbols predict the runs: all 2 runs on a lattice")
    assert "of the 2 runs whose symbol has none, 1 grew too (in t:" in text
