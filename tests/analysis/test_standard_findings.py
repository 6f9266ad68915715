"""The standard cases' findings (analysis.studies.standard_findings) on a toy case of three
operators at three nx: where each passes, the cheapest run and those of its size, what an
operator misses, the check, and, with a quantity no run passes, its observed order, the nx
that order would need and how far the operators' probes differ."""

import math

import pandas as pd
import pytest

from analysis.report.sentences import sentences
from analysis.studies import standard
from analysis.studies import standard_findings as sf
from analysis.studies.standard import HEAT_FLOW, PROBE, Case, Quantity

MID = Quantity("T(mid)", PROBE, "mid", 2.0, 0.1, "C", "toy table")
HEAT = Quantity("heat in at x-", HEAT_FLOW, "x-", 5.0, 0.5, "W", "toy table", sign=-1.0)
EDGE = Quantity("T(edge)", PROBE, "edge", 1.0, 0.01, "C", "toy table")
WALL = {"laplace": 0.2, "gradient": 0.3, "corrected": 0.1}
# per operator, by nx = 10, 20, 40: (T(mid), heat in, T(edge))
VALUES = {
    "laplace": [(2.02, 6.0, 1.2)] * 3,  # the heat flow 1 W off everywhere
    "gradient": [(2.3, 5.0, 1.1), (2.05, 5.2, 1.1), (2.02, 5.8, 1.1)],  # passes at nx = 20 only
    "corrected": [(2.3, 5.0, 1.32), (2.05, 5.1, 1.08), (2.01, 5.0, 1.02)],  # from nx = 20
}


def tables(*quantities):
    case = Case(name="toy", description="A toy", tabulated=lambda: quantities, source="made up")
    records = [
        {
            "solver": "sph",
            "study": "toy",
            "run_id": f"{op}_{nx}",
            "status": "ok",
            "operator": op,
            "kernel": "cubic_spline",
            "h_factor": 1.2,
            "nx": nx,
            "n_particles": nx,
            "n_pairs": 10 * nx,
            "wall_s": WALL[op],
            "probes": {"mid": mid, "edge": edge},
            "heat_flow": {"x-": -flow, "x+": flow},
        }
        for op, values in VALUES.items()
        for nx, (mid, flow, edge) in zip((10, 20, 40), values)
    ]
    records.append(standard.check_record("fem", {}, {"mid": 2.02, "edge": 1.005}))
    rows = pd.DataFrame(standard.case_rows(case, records), columns=standard.COLUMNS)
    return rows, standard.summary(rows)


def test_where_each_operator_passes_and_the_cheapest_run():
    rows, summary = tables(MID, HEAT)
    found = sf.case_findings(rows, summary)
    assert found.n_runs == 9
    groups = {g.pairs: (g.where, g.nx) for g in found.groups}
    assert groups == {
        ("laplace / cubic_spline",): ("none", (10, 20, 40)),
        ("gradient / cubic_spline",): ("only", (20,)),
        ("corrected / cubic_spline",): ("from", (20,)),
    }
    best = found.cheapest
    assert (best.run.operator, best.run.nx, best.n_particles, best.n_pairs) == (
        "corrected",
        20,
        20,
        200,
    )
    assert best.worst_quantity == "T(mid)" and best.worst_abs_error == pytest.approx(0.05)
    assert best.unit == "C" and best.worst_tolerance == 0.1
    assert [(r.operator, r.nx) for r in best.same] == [("gradient", 20)]  # as many particles
    assert best.same_wall_s == (0.3, 0.3)
    assert found.unpassed == () and found.spreads == ()  # some run passes every quantity
    (miss,) = found.misses
    assert (miss.operator, miss.others, miss.n_quantities) == (
        "laplace",
        ("corrected", "gradient"),
        2,
    )
    (heat,) = miss.missed
    assert heat.quantity == "heat in at x-" and [v for v, _, _ in heat.values] == [6.0] * 3
    assert miss.worst[:3] == (pytest.approx(1.0), "W", "heat in at x-")
    (check,) = found.checks
    assert check.passed and check.worst_quantity == "T(mid)"
    assert check.worst_abs_error == pytest.approx(0.02) and check.skipped == ("heat in at x-",)
    text = sentences(found)
    assert text[0] == (
        "Every quantity within its tolerance: laplace / cubic_spline in none of its runs "
        "(nx = 10, 20, 40); "
        "gradient / cubic_spline at nx = 20 only; corrected / cubic_spline from nx = 20."
    )
    assert text[1].startswith("The cheapest passing run is corrected / cubic_spline / nx = 20:")
    assert "1 other passing run has as many particles and pairs (" in text[1]
    assert "0.3 s): it costs the same" in text[1]  # one run, one time: no '0.3 to 0.3 s'
    assert "runs have" not in text[1]


def test_a_quantity_no_run_passes_gets_its_order_and_the_nx_it_would_need():
    rows, summary = tables(MID, HEAT, EDGE)
    found = sf.case_findings(rows, summary)
    assert found.cheapest is None and {g.where for g in found.groups} == {"none"}
    (edge,) = found.unpassed
    assert (edge.closest.operator, edge.closest.nx) == ("corrected", 40)
    assert edge.value == pytest.approx(1.02) and edge.abs_error == pytest.approx(0.02)
    assert [n for n, _ in edge.series] == [10, 20, 40]
    assert [e for _, e in edge.series] == pytest.approx([0.32, 0.08, 0.02])
    assert edge.order == pytest.approx(2.0, rel=1e-9)  # quartered per doubling of nx
    assert edge.needed_nx == pytest.approx(40 * math.sqrt(2), rel=1e-9)  # 40 (0.02 / 0.01)^(1/2)
    spreads = {(s.a, s.b): (s.largest, s.runs) for s in found.spreads}
    assert spreads[("corrected", "gradient")] == (pytest.approx(0.22), 3)  # T(edge) at nx = 10
    assert spreads[("gradient", "laplace")] == (pytest.approx(0.28), 3)  # T(mid) at nx = 10
    (check,) = found.checks
    assert check.passed  # the check's T(edge) is 0.005 off
    text = " ".join(sentences(found))
    assert "T(edge) passes in no run: the closest is corrected / cubic_spline / nx = 40" in text
    assert "(observed order 2.00; if that order held, the tolerance would need nx ≈ 57)" in text


def test_a_check_at_several_sizes_is_judged_by_its_finest_solve():
    rows, summary = tables(MID, EDGE)
    case = Case(name="toy", description="A toy", tabulated=lambda: (MID, EDGE), source="made up")
    coarse = [  # T(edge) 0.05 and 0.02 off at n = 10 and 20: not converged, not the set-up's
        standard.check_record("fem", {"n": n}, {"mid": 2.02, "edge": edge}, unknowns=n + 1)
        for n, edge in ((10, 1.05), (20, 1.02))
    ]
    more = pd.DataFrame(standard.case_rows(case, coarse), columns=standard.COLUMNS)
    rows = pd.concat([rows[rows["solver"] == "sph"], more], ignore_index=True)
    found = sf.case_findings(rows, standard.summary(rows))
    (check,) = found.checks  # n = 20 alone: n = 10 is its line's coarser point
    assert (check.run_id, check.passed) == ("fem (n = 20)", False)
    assert check.worst_abs_error == pytest.approx(0.02)


def test_passed_cases_and_their_cheapest_runs_over_the_cases():
    a_rows, a = tables(MID, HEAT)
    b = tables(MID, HEAT, EDGE)[1].assign(case="b")
    summary = pd.concat([a, b], ignore_index=True)
    assert sf.passed_cases(summary) == (["toy"], ["b"])
    (cheapest,) = sf.cases_cheapest(summary)
    assert (cheapest.case, cheapest.run.operator, cheapest.run.nx) == ("toy", "corrected", 20)
    assert sf.flags(pd.Series([True, "true", "False", None, math.nan])).tolist() == [
        True,
        True,
        False,
        False,
        False,
    ]


def test_the_operators_a_varying_conductivity_bars():
    runs = pd.DataFrame({"operator": ["gradient", "corrected"]})
    problem = {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": "1 + x",
        "density": 1,
        "heat_capacity": 1,
        "initial": 0,
        "t_end": "steady",
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }
    ops = sf.case_operators(problem, runs)
    assert ops.ran == ("gradient", "corrected")
    assert "laplace" in ops.barred and "laplace_naive" in ops.barred
    assert "gradient" in ops.allowed and not set(ops.barred) & set(ops.others)
    constant = sf.case_operators({**problem, "conductivity": 2.0}, runs)
    assert constant.barred == () and "laplace" in constant.others
