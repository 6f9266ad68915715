"""The standard cases (analysis.studies.standard): the verdict logic on hand-made records, a new case
entry that gets its rows and its report section with no other edit, the config checks,
and the workflow's standard-case tables and report section on a small NAFEMS T4 sweep."""

import json
import math
import re
from pathlib import Path

import pandas as pd
import pytest
import yaml
from helpers import registered
from workflow_helpers import snakemake

import sph
from analysis.report import page as report
from analysis.studies import precision, standard
from analysis.studies.standard import HEAT_FLOW, PROBE, Case, Quantity
from analysis.workflow.config import ConfigError, make_plan

ROOT = Path(__file__).resolve().parents[2]

# a toy case: one probe and the heat entering through x-
TOY = Case(
    name="toy_bar",
    description="A toy bar",
    source="made up for the test",
    tabulated=lambda: (
        Quantity("T(mid)", PROBE, "mid", 2.0, 0.1, "C", "toy table"),
        Quantity("heat in at x-", HEAT_FLOW, "x-", 5.0, 0.5, "W", "toy table", sign=-1.0),
    ),
)


def record(
    run_id,
    nx,
    mid,
    flow_x,
    status="ok",
    operator="corrected",
    kernel="cubic_spline",
    particles=None,
    wall=0.1,
):
    return {
        "solver": "sph",
        "study": "toy",
        "run_id": run_id,
        "status": status,
        "operator": operator,
        "kernel": kernel,
        "h_factor": 1.2,
        "nx": nx,
        "n_particles": particles or nx,
        "n_pairs": 10 * nx,
        "wall_s": wall,
        "probes": {"mid": mid},
        "heat_flow": {"x-": flow_x, "x+": -flow_x},
    }


def test_a_value_inside_the_tolerance_passes_and_one_outside_fails():
    assert standard.passes(18.30, 18.25, 0.1) and standard.passes(18.16, 18.25, 0.1)
    assert not standard.passes(18.36, 18.25, 0.1) and not standard.passes(18.14, 18.25, 0.1)
    assert not standard.passes(float("nan"), 18.25, 0.1)
    rows = pd.DataFrame(
        standard.case_rows(
            TOY,
            [
                record("a", 10, mid=2.05, flow_x=-5.2),  # both inside
                record("b", 20, mid=2.15, flow_x=-5.2),  # the probe 0.15 off: outside
                record("c", 40, mid=2.0, flow_x=-4.4),  # the flow 0.6 off: outside
                record("d", 80, mid=2.0, flow_x=-5.0, status="diverged"),
            ],
        )
    )
    assert len(rows) == 8 and list(rows.columns) == standard.COLUMNS
    by = rows.set_index(["run_id", "at"])
    assert by.loc[("a", "x-"), "value"] == pytest.approx(5.2)  # the heat entering: -heat_flow
    assert by.loc[("b", "mid"), "abs_error"] == pytest.approx(0.15)
    assert by.loc[("a", "mid"), "passed"] and by.loc[("a", "x-"), "passed"]
    assert not by.loc[("b", "mid"), "passed"] and by.loc[("b", "x-"), "passed"]
    assert by.loc[("c", "mid"), "passed"] and not by.loc[("c", "x-"), "passed"]
    assert math.isnan(by.loc[("d", "mid"), "value"]) and not by.loc[("d", "mid"), "passed"]


def test_summary_judges_each_run_and_marks_the_cheapest_passing_one():
    records = [
        record("coarse", 10, mid=2.3, flow_x=-5.0),  # fails
        record("big", 40, mid=2.01, flow_x=-5.01, wall=0.01),  # passes, larger
        record("small", 20, mid=2.05, flow_x=-4.8, wall=0.5),  # passes, fewer particles
        record("wrong", 5, mid=2.0, flow_x=-5.0, status="failed"),
    ]  # not ok
    with registered(standard.CASES, TOY):
        table = standard.standard_table({TOY.name: records})
        none = standard.summary(standard.standard_table({TOY.name: records[:1]}))
    summary = standard.summary(table).set_index("run_id")
    assert summary["passed"].to_dict() == {
        "coarse": False,
        "big": True,
        "small": True,
        "wrong": False,
    }
    assert summary.loc["coarse", "worst_quantity"] == "T(mid)"
    assert summary.loc["coarse", "worst_abs_error"] == pytest.approx(0.3)
    assert summary.loc["small", "n_passed"] == 2 and summary.loc["coarse", "n_passed"] == 1
    # the cheapest is the fewest particles, not the shortest (noisy) wall time
    assert summary["cheapest"].to_dict() == {
        "coarse": False,
        "big": False,
        "small": True,
        "wrong": False,
    }
    assert not none["cheapest"].any()


def test_a_pass_counts_only_when_it_holds_at_every_finer_nx_of_its_configuration():
    # gradient's error changes sign on the way to a biased limit: it passes at nx = 20 by
    # chance and fails at 40 and 80; corrected fails at 10 and passes from 20 on
    records = [
        record("nx=10_operator=gradient", 10, mid=1.7, flow_x=-5.0, operator="gradient"),
        record("nx=20_operator=gradient", 20, mid=2.05, flow_x=-5.0, operator="gradient"),
        record("nx=40_operator=gradient", 40, mid=2.3, flow_x=-5.0, operator="gradient"),
        record("nx=80_operator=gradient", 80, mid=2.3, flow_x=-5.0, operator="gradient"),
        record("nx=10_operator=corrected", 10, mid=2.4, flow_x=-5.0),
        record("nx=20_operator=corrected", 20, mid=2.06, flow_x=-5.0, particles=21),
        record("nx=40_operator=corrected", 40, mid=2.02, flow_x=-5.0),
        record("nx=80_operator=corrected", 80, mid=2.01, flow_x=-5.0),
    ]
    with registered(standard.CASES, TOY):
        summary = standard.summary(standard.standard_table({TOY.name: records}))
        text = standard.to_markdown(standard.standard_table({TOY.name: records}), summary)
    by = summary.set_index("run_id")
    assert by["passed"].sum() == 4 and by.loc["nx=20_operator=gradient", "passed"]
    assert by["passed_finer"].to_dict() == {
        "nx=10_operator=gradient": False,
        "nx=20_operator=gradient": False,
        "nx=40_operator=gradient": False,
        "nx=80_operator=gradient": False,
        "nx=10_operator=corrected": False,
        "nx=20_operator=corrected": True,
        "nx=40_operator=corrected": True,
        "nx=80_operator=corrected": True,
    }
    # the cheapest is corrected at nx = 20 (21 particles), not gradient's chance pass (20)
    assert by.index[by["cheapest"]].tolist() == ["nx=20_operator=corrected"]
    assert "| nx=20_operator=gradient | 2/2 (all; not at a finer nx) |" in text
    assert standard.configuration("nx=40_operator=laplace_naive_kernel=cubic_spline") == (
        "operator=laplace_naive_kernel=cubic_spline"
    )
    assert standard.configuration("kernel=wendland_c2_nx=16") == "kernel=wendland_c2"
    assert standard.configuration("nx=52") == "base" and standard.configuration("fine") == "fine"


def test_a_check_gives_no_heat_flow_and_is_never_the_cheapest():
    check = standard.check_record("fem", {"n": 30}, {"mid": 2.02})
    rows = pd.DataFrame(standard.case_rows(TOY, [check]))
    by = rows.set_index("at")
    assert by.loc["mid", "passed"] is True and by.loc["mid", "abs_error"] == pytest.approx(0.02)
    assert by.loc["x-", "passed"] is None and math.isnan(by.loc["x-", "value"])
    summary = standard.summary(
        pd.DataFrame(standard.case_rows(TOY, [check]), columns=standard.COLUMNS)
    )
    assert summary.loc[0, "passed"] and summary.loc[0, "n_quantities"] == 1
    assert not summary["cheapest"].any()


def test_a_check_at_several_sizes_is_one_configuration_judged_at_every_finer_size():
    check = {"method": "fem", "options": {"order": 1}, "sizes": {"n": [40, 10, 20]}}
    assert standard.check_options(check) == [
        {"n": 10, "order": 1},
        {"n": 20, "order": 1},
        {"n": 40, "order": 1},
    ]
    assert standard.check_options({"method": "fem", "options": {"n": 30}}) == [{"n": 30}]
    # T(mid) 2.05 at n = 10 passes by chance, 2.2 at n = 20 fails, 2.01 at n = 40 passes
    records = [
        standard.check_record("fem", o, {"mid": mid}, unknowns=(o["n"] + 1) ** 2)
        for o, mid in zip(standard.check_options(check), (2.05, 2.2, 2.01))
    ]
    assert [r["run_id"] for r in records] == [
        "fem (n = 10, order = 1)",
        "fem (n = 20, order = 1)",
        "fem (n = 40, order = 1)",
    ]
    assert [r["nx"] for r in records] == [10, 20, 40]
    summary = standard.summary(
        pd.DataFrame(standard.case_rows(TOY, records), columns=standard.COLUMNS)
    )
    assert list(summary["unknowns"]) == [121, 441, 1681]
    assert list(summary["passed"]) == [True, False, True]
    assert list(summary["passed_finer"]) == [False, False, True]


def test_a_case_lists_checks_each_a_configuration_of_its_own():
    """A graded check (its resolution a mapping) is labelled by its name, so that its sizes
    are one configuration apart from the uniform check's."""
    uniform = {"method": "fem", "options": {"order": 1}, "sizes": {"n": [10, 20]}}
    graded = {
        "method": "fem",
        "name": "graded",
        "options": {"order": 1, "resolution": {"points": [[0.5]], "finest": 0.25}},
        "sizes": {"n": [5, 10]},
    }
    assert standard.case_checks({"check": uniform}) == [uniform]
    assert standard.case_checks({"check": [uniform, graded]}) == [uniform, graded]
    assert standard.case_checks({}) == []
    records = [
        standard.check_record(c["method"], o, {"mid": mid}, unknowns=u, name=c.get("name"))
        for c, o, mid, u in zip(
            [uniform, uniform, graded, graded],
            standard.check_options(uniform) + standard.check_options(graded),
            (2.2, 2.01, 2.05, 2.02),
            (11, 21, 9, 14),
        )
    ]
    assert [r["run_id"] for r in records] == [
        "fem (n = 10, order = 1)",
        "fem (n = 20, order = 1)",
        "fem (graded, n = 5, order = 1)",
        "fem (graded, n = 10, order = 1)",
    ]
    assert {standard.configuration(r["run_id"]) for r in records} == {
        "fem (order = 1)",
        "fem (graded, order = 1)",
    }
    summary = standard.summary(
        pd.DataFrame(standard.case_rows(TOY, records), columns=standard.COLUMNS)
    )
    # the uniform line fails at n = 10 but passes at its finest; the graded passes at both
    assert list(summary["passed_finer"]) == [False, True, True, True]
    best = precision.cheapest(summary).set_index("family")
    assert best.loc["fem (order = 1)", "unknowns"] == 21
    assert best.loc["fem (graded, order = 1)", "run_id"] == "fem (graded, n = 5, order = 1)"


def test_a_fem_check_counts_its_degrees_of_freedom_without_a_solve():
    from analysis.measure.references import unknowns

    square = {
        **BAR,
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "probes": {},
    }
    assert unknowns(square, "fem", {"n": 4, "order": 1}) == 25  # 5 x 5 vertices
    assert unknowns(square, "fem", {"n": 4}) == 81  # Q2: 9 x 9 nodes
    assert unknowns(BAR, "fem", {"n": 10, "order": 2}) == 21
    assert math.isnan(unknowns(BAR, "fd", {"nx": 10}))


def test_tables_survive_a_csv_round_trip(tmp_path):
    records = [
        record("a", 10, mid=2.05, flow_x=-5.2),
        standard.check_record("fem", {}, {"mid": 2.5}),
    ]
    table = pd.DataFrame(standard.case_rows(TOY, records), columns=standard.COLUMNS)
    table.to_csv(tmp_path / "t.csv", index=False)
    back = standard.read(tmp_path / "t.csv")
    assert back["passed"].tolist() == [True, True, False, None]


BAR = {
    "description": "a steady bar: u = 3 at x = 0, heat leaving through a convective x = 1",
    "dim": 1,
    "domain": [[0, 1]],
    "conductivity": 2.0,
    "initial": 0,
    "t_end": "steady",
    "boundary": {
        "x-": {"type": "dirichlet", "value": 3},
        "x+": {"type": "robin", "h": 1.0, "T_inf": 0},
    },
    "probes": {"mid": [0.5]},
}
# the exact steady state: u = 3 - a x with k a = h (3 - a), a = 1: u(0.5) = 2.5, heat in = 2
NEW_CASE = Case(
    name="steady_bar",
    description="Steady bar (a new case)",
    source="closed form",
    tabulated=lambda: (
        Quantity("T(mid)", PROBE, "mid", 2.5, 0.01, "C", "closed form"),
        Quantity("heat in at x = 0", HEAT_FLOW, "x-", 2.0, 0.01, "W", "closed form", sign=-1.0),
    ),
)


@pytest.fixture
def new_case():
    with registered(standard.CASES, NEW_CASE):
        yield NEW_CASE


def test_a_new_case_entry_gets_its_rows_and_its_report_section(new_case):
    config = {
        "problem_catalogue": "",
        "problems": {"bar": BAR},
        "studies": {
            "bar": {"problem": "bar", "fixed": {"operator": "corrected"}, "sweep": {"nx": [10, 20]}}
        },
        "standard_cases": {"steady_bar": {"studies": ["bar"]}},
    }
    plan = make_plan(config)
    records = {
        "steady_bar": [
            standard.run_record(sph.run(r.spec), "bar", r.run_id) for r in plan.runs["bar"]
        ]
    }
    table = standard.standard_table(records)
    assert len(table) == 2 * 2 and set(table["case"]) == {"steady_bar"}
    flows = table[table["kind"] == HEAT_FLOW]
    assert flows["value"].tolist() == pytest.approx(
        [2.0, 2.0], abs=1e-9
    )  # corrected: the exact flux
    mid = table[table["at"] == "mid"]
    assert mid["value"].tolist() == pytest.approx([2.5, 2.5], abs=1e-9)  # a linear field is exact
    summary = standard.summary(table)
    assert summary["passed"].all() and summary["cheapest"].sum() == 1
    html, contents = report.standard_cases_html(
        table, summary, plan.config["standard_cases"], plan.studies, plan.problems, "results", []
    )
    assert contents == (("standard-case-steady_bar", "steady_bar"),)
    assert "(1 steady case)" in html and "passed by 2 of the 2 SPH runs" in html
    assert "Steady bar (a new case)" in html and 'id="standard-steady_bar"' in html
    assert "The cheapest passing run is corrected / cubic_spline / nx = 10: 10 particles" in html


def test_the_config_names_known_cases_existing_studies_and_the_probes_they_read(new_case):
    base = {
        "problem_catalogue": "",
        "problems": {"bar": BAR},
        "studies": {"bar": {"problem": "bar", "sweep": {"nx": [10]}}},
    }
    with pytest.raises(ConfigError) as err:
        make_plan({**base, "standard_cases": {"steady_bars": {"studies": ["bar"]}}})
    assert (
        "standard_cases.steady_bars: unknown standard case 'steady_bars' (did you mean "
        "'steady_bar'?)" in str(err.value)
    )
    with pytest.raises(ConfigError) as err:
        make_plan({**base, "standard_cases": {"steady_bar": {"studies": ["baz"]}}})
    assert "unknown study 'baz' (did you mean 'bar'?)" in str(err.value)
    no_probe = {
        **base,
        "problems": {"bar": {**BAR, "probes": {"middle": [0.5]}}},
        "standard_cases": {"steady_bar": {"studies": ["bar"]}},
    }
    with pytest.raises(ConfigError) as err:
        make_plan(no_probe)
    assert "the case reads 'mid'" in str(err.value) and "probes: middle" in str(err.value)
    with pytest.raises(ConfigError) as err:
        make_plan(
            {
                **base,
                "standard_cases": {"steady_bar": {"studies": ["bar"], "check": {"method": "femm"}}},
            }
        )
    assert "check.method: unknown reference 'femm' (did you mean 'fem'?)" in str(err.value)
    for sizes, expected in (
        ({"n": [10, 10]}, "non-unique"),
        ({"n": [0]}, "less than the minimum"),
        ({"order": [1, 2]}, "'order' is not one of"),
        ({"n": [10], "nx": [10]}, "too many properties"),
    ):
        with pytest.raises(ConfigError) as err:
            check = {"method": "fem", "sizes": sizes}
            make_plan(
                {**base, "standard_cases": {"steady_bar": {"studies": ["bar"], "check": check}}}
            )
        assert "check" in str(err.value) and expected in str(err.value), str(err.value)
    with pytest.raises(ConfigError) as err:
        check = {"method": "fem", "options": {"n": 10}, "sizes": {"n": [10, 20]}}
        make_plan({**base, "standard_cases": {"steady_bar": {"studies": ["bar"], "check": check}}})
    assert "check.sizes: 'n' is given in options too" in str(err.value)
    with pytest.raises(ConfigError) as err:  # the schema: studies required
        make_plan({**base, "standard_cases": {"steady_bar": {}}})
    assert "studies" in str(err.value)


def test_a_case_s_list_of_checks_is_validated_entry_by_entry(new_case):
    base = {
        "problem_catalogue": "",
        "problems": {"bar": BAR},
        "studies": {"bar": {"problem": "bar", "sweep": {"nx": [10]}}},
    }
    uniform = {"method": "fem", "sizes": {"n": [10, 20]}}
    graded = {"method": "fem", "name": "graded", "options": {"resolution": {"points": [[0.5]]}}}
    plan = make_plan(
        {**base, "standard_cases": {"steady_bar": {"studies": ["bar"], "check": [uniform, graded]}}}
    )
    assert [c["method"] for c in plan.extras.standard_cases["steady_bar"]["check"]] == ["fem"] * 2
    for checks, expected in (
        ([uniform, {**graded, "method": "femm"}], "check.1.method: unknown reference 'femm'"),
        ([uniform, {**graded, "sizes": {"n": [0]}}], "check.1.sizes.n.0: 0 is less than"),
        ([uniform, {**graded, "name": "a, b"}], "check.1.name: 'a, b' does not match"),
        ([uniform, {**graded, "colour": "red"}], "check.1: unknown key 'colour'"),
        ([], "check: [] should be non-empty"),
        (  # without a name the resolution is not in the label: fem (n = 10) twice
            [uniform, {"method": "fem", "options": graded["options"], "sizes": {"n": [10]}}],
            "check.1: its solve 'fem (n = 10)' has the label of one of "
            "standard_cases.steady_bar.check.0",
        ),
    ):
        with pytest.raises(ConfigError) as err:
            make_plan(
                {**base, "standard_cases": {"steady_bar": {"studies": ["bar"], "check": checks}}}
            )
        assert f"standard_cases.steady_bar.{expected}" in str(err.value), str(err.value)


def test_the_default_config_judges_the_three_cases_with_the_registry_s_operators():
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    plan = make_plan(config, ROOT)
    assert set(plan.config["standard_cases"]) == set(standard.CASES)
    for name, entry in plan.config["standard_cases"].items():
        for study in entry["studies"]:
            assert plan.studies[study]["problem"] == name  # the catalogue problem of the case
    iso1 = standard.CASES["iso10211_case1"]
    assert len(iso1.quantities) == 28
    assert iso1.quantities[0].reference == pytest.approx(standard.iso1_series(0.25, 0.25))
    assert max(abs(q.reference - round(q.reference, 1)) for q in iso1.quantities) <= 0.05
    from sph.discretise.operators import OPERATORS

    ops = {r.spec["operator"] for r in plan.runs["iso10211_case2"]}
    assert ops == {o.name for o in OPERATORS.entries() if not o.constant_conductivity}


# -- the workflow ------------------------------------------------------------------------

T4_CONFIG = {
    "title": "standard cases test",
    "studies": {
        "t4": {
            "problem": "nafems_t4",
            "reference": "fd",
            "reference_options": {"nx": 30},
            "sweep": {"nx": [6, 24], "operator": ["gradient", "corrected"]},
            "plot": {"kind": "none"},
        }
    },
    "standard_cases": {
        "nafems_t4": {
            "studies": ["t4"],
            "check": [
                {"method": "fem", "options": {"n": 30}},
                {  # Q1 graded towards E, a family of its own
                    "method": "fem",
                    "name": "graded",
                    "options": {"order": 1, "resolution": {"points": [[0.6, 0.2]], "finest": 0.25}},
                    "sizes": {"n": [5, 10]},
                },
            ],
        }
    },
}
GRADED_T4 = "fem (graded, order = 1)"


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    work = tmp_path_factory.mktemp("standard")
    (work / "config").mkdir()
    (work / "config" / "config.yaml").write_text(yaml.safe_dump(T4_CONFIG))
    snakemake(work, "-c2", "-q")
    return work


@pytest.mark.workflow
def test_the_workflow_writes_the_standard_case_tables(built):
    table = standard.read(built / "results/tables/standard_cases.csv")
    assert list(table.columns) == standard.COLUMNS
    assert len(table) == 4 + 3  # 4 runs and 3 check solves, one quantity each
    sph_rows = table[table["solver"] == "sph"].set_index(["operator", "nx"])
    # measured 18.331 (gradient) and 18.331 (corrected) at nx = 24, 19.44 at nx = 6
    for op in ("gradient", "corrected"):
        assert (
            sph_rows.loc[(op, 24), "passed"] and abs(sph_rows.loc[(op, 24), "value"] - 18.25) < 0.1
        )
        assert not sph_rows.loc[(op, 6), "passed"] and sph_rows.loc[(op, 6), "abs_error"] > 0.5
    checks = table[table["solver"] == "fem"].set_index("run_id")
    assert list(checks.index) == [
        "fem (n = 30)",
        "fem (graded, n = 5, order = 1)",
        "fem (graded, n = 10, order = 1)",
    ]
    check = checks.loc["fem (n = 30)"]
    assert check["passed"] and abs(check["value"] - 18.25) < 0.02  # measured 18.2538 at n = 60
    # measured 18.2275 and 18.2307: graded towards E, Q1 passes from n = 5 (uniform from 10)
    assert checks["passed"].all() and (abs(checks["value"] - 18.25) < 0.03).all()
    # the checks are one job (rule standard_check, no run needed): their values, as tabled
    checked = json.loads((built / "results/standard_checks/nafems_t4.json").read_text())
    solve, *graded = checked["solves"]
    assert solve["method"] == "fem" and solve["name"] is None and solve["options"] == {"n": 30}
    assert solve["unknowns"] == 61 * 101  # Q2 on 30 x 50 cells of the 0.6 m by 1 m plate
    assert list(solve["values"].values()) == [pytest.approx(check["value"], rel=1e-9)]  # CSV digits
    assert [(g["name"], g["options"]["n"]) for g in graded] == [("graded", 5), ("graded", 10)]
    # Q1: the nodes' product, 260 and 558, above the uniform 6 x 9 and 11 x 18
    assert [g["unknowns"] for g in graded] == [260, 558]
    summary = standard.read(built / "results/tables/standard_cases_summary.csv")
    cheapest = summary[summary["cheapest"]]
    assert len(cheapest) == 1 and cheapest.iloc[0]["nx"] == 24
    assert cheapest.iloc[0]["n_particles"] == 960
    # the work precision: per family the cheapest run whose pass holds at every finer size
    best = pd.read_csv(built / "results/tables/standard_precision.csv").set_index("family")
    assert list(best.index) == ["SPH", "fem", GRADED_T4]
    assert best.loc["SPH", "unknowns"] == 960 and best.loc["fem", "unknowns"] == 6161
    assert best.loc["fem", "run_id"] == "fem (n = 30)"
    assert best.loc["fem", "sph_unknowns_ratio"] == pytest.approx(960 / 6161)
    assert best.loc[GRADED_T4, "run_id"] == "fem (graded, n = 5, order = 1)"
    assert best.loc[GRADED_T4, "unknowns"] == 260
    ratio = abs(check["value"] - 18.25) / 0.1  # the value to the CSV's 10 digits
    assert best.loc["fem", "error_ratio"] == pytest.approx(ratio, rel=1e-5)
    assert (built / "results/figures/standard_precision_nafems_t4.png").stat().st_size > 0
    md = (built / "results/tables/standard_cases.md").read_text()
    assert "## NAFEMS T4" in md and "Cheapest passing run: nx=24_operator=" in md


@pytest.mark.workflow
def test_the_report_has_the_standard_cases_section(built):
    html = (built / "results/report.html").read_text()
    assert "<h2 id='standard'>Standard cases</h2>" in html
    section = re.search(r"<table id=.standard-nafems_t4.>(.*?)</table>", html, re.S).group(1)
    assert section.count(f"background:{report.PASS_COLOUR}") >= 3  # 2 runs at nx = 24, the check
    assert section.count(f"background:{report.FAIL_COLOUR}") >= 2  # 2 runs at nx = 6
    unknowns = re.search(r"unknowns \(particles; dofs\)</th>(.*?)</tr>", section, re.S).group(1)
    # the checks' dofs (Q2, then Q1 graded), then 6 x 10 and 24 x 40 particles per operator
    assert re.findall(r">(\d+)<", unknowns) == ["6161", "260", "558", "60", "960", "60", "960"]
    assert (
        "Every quantity within its tolerance: gradient / cubic_spline and corrected / "
        "cubic_spline from nx = 24." in html
    )
    assert "NAFEMS publishes the target value alone" in html
    assert (
        'id="standard-precision-nafems_t4"' in html and 'alt="standard_precision_nafems_t4"' in html
    )
