"""The "which operator when" verdicts (analysis.studies.verdicts) on constructed tables: where
a case sits, and each rule and threshold of the module docstring, at both sides of it."""

import json
import math

import numpy as np
import pandas as pd
import pytest

from analysis.studies import verdicts as V

OPERATORS = ("laplace", "gradient", "corrected", "two_derivatives")


def case(study="s", operator="corrected", order=2.0, **kw):
    """A row of verdicts.cases: a uniform box, mirror ghosts, lattice, default kernel and h."""
    row = {
        "study": study,
        "operator": operator,
        "kernel": "cubic_spline",
        "h_factor": 1.2,
        "integrator": "heun",
        "wall": "mirror",
        "distribution": "lattice",
        "material": "uniform",
        "insulated": False,
        "robin": False,
        "dim": 2,
        "order": order,
        "n_fitted": 3,
        "failures": (),
        "finest_nx": 64.0,
        "finest_error": 1e-3,
        "drift": math.nan,
        "wall_s": 1.0,
    }
    row.update(kw)
    return row


def table(*rows, **kw):
    frame = pd.DataFrame(list(rows), columns=V.CASE_COLUMNS)
    return V.verdicts(frame, operators=OPERATORS, **kw)


def cell(result, key, operator):
    (row,) = [r for r in result.rows if r.key == key]
    return row.cells[operator]


def test_orders_against_the_stated_thresholds():
    # a study in which a method reaches second order: absolute thresholds
    rows = [case(order=2.0), case(operator="gradient", order=V.SECOND_ORDER - V.ORDER_TOL)]
    result = table(*rows)
    assert cell(result, "mirror / lattice", "corrected").verdict == V.RECOMMENDED
    assert cell(result, "mirror / lattice", "gradient").verdict == V.RECOMMENDED  # at the bar
    for order, verdict in (
        (V.SECOND_ORDER - V.ORDER_TOL - 0.01, V.USABLE),
        (V.FIRST_ORDER, V.USABLE),
        (V.FIRST_ORDER - 0.01, V.AVOID),
    ):
        result = table(case(order=2.0), case(operator="gradient", order=order))
        got = cell(result, "mirror / lattice", "gradient")
        assert got.verdict == verdict, order
        assert got.order == order and got.study == "s"
    assert got.why == "stalls"
    assert (V.SECOND_ORDER, V.FIRST_ORDER, V.ORDER_TOL, V.HEAT_TOL) == (1.7, 1.0, 0.1, 1e-9)


def test_the_worst_case_decides_and_the_range_is_kept():
    rows = [
        case("a", order=2.02),
        case("b", order=1.2),
        case("b", operator="gradient", order=2.0),
        case("c", order=1.98),
    ]
    got = cell(table(*rows), "mirror / lattice", "corrected")
    assert (got.verdict, got.study, got.order) == (V.USABLE, "b", 1.2)
    assert (got.lo, got.hi, got.n) == (1.2, 2.02, 3)


def test_a_run_that_grew_or_failed_means_avoid():
    failures = (("diverged", (16.0, 32.0)),)
    rows = [case(order=2.0), case("t", order=2.0, wall="wall", failures=failures)]
    result = table(*rows)
    assert cell(result, "mirror / lattice", "corrected").verdict == V.RECOMMENDED
    got = cell(result, "wall / lattice", "corrected")
    assert (got.verdict, got.why) == (V.AVOID, "not_ok")
    assert got.failures == (("diverged", (16.0, 32.0), "t"),)


def test_a_study_no_method_brings_to_second_order_bounds_the_verdict():
    # the corner: the best order there, 1.3, is usable at best
    rows = [case("corner", order=1.3), case("corner", operator="gradient", order=1.15)]
    result = table(*rows)
    assert cell(result, "mirror / lattice", "corrected").verdict == V.USABLE
    assert cell(result, "mirror / lattice", "gradient").verdict == V.AVOID  # below 1.3 - 0.1
    assert result.limited == (("corner", 1.3),)
    # beside a study that allows second order, the limited one is not counted
    more = table(*rows, case("smooth", order=2.0), case("smooth", operator="gradient", order=1.9))
    assert cell(more, "mirror / lattice", "corrected").verdict == V.RECOMMENDED
    assert cell(more, "mirror / lattice", "gradient").verdict == V.RECOMMENDED
    # a study where nothing reaches first order tells no operator apart
    flat = table(case("flat", order=0.3), case("flat", operator="gradient", order=0.2))
    assert flat.rows == () and flat.uninformative == (("flat", 0.3),)


def test_an_exact_field_is_recommended_whatever_its_order():
    rows = [case(order=-1.5, finest_error=1e-14), case(operator="gradient", order=0.2)]
    got = cell(table(*rows), "mirror / lattice", "corrected")
    assert (got.verdict, got.why) == (V.RECOMMENDED, "exact")
    rows = [case(order=-1.5, finest_error=1e-8), case(operator="gradient", order=2.0)]
    worse = cell(table(*rows), "mirror / lattice", "corrected")
    assert worse.verdict == V.AVOID  # not round-off: the order counts


def test_the_registry_refuses_and_the_rest_is_not_measured():
    rows = [case(material="interfaces", order=1.04), case(operator="gradient", order=2.0)]
    result = table(*rows)
    refused = cell(result, "interfaces", "laplace")
    assert (refused.verdict, refused.why) == (V.AVOID, "refused")
    assert refused.refused == "constant conductivity only"
    assert cell(result, "interfaces", "corrected").verdict == V.USABLE  # best there: 1.04
    assert cell(result, "interfaces", "gradient").verdict == V.NOT_MEASURED
    assert cell(result, "mirror / lattice", "two_derivatives").refused == "periodic sides only"
    assert cell(result, "mirror / lattice", "laplace").verdict == V.NOT_MEASURED
    # rows no case measures are left out; those of a wall the data has are named
    keys = [r.key for r in result.rows]
    assert "anisotropic" not in keys and "wall / lattice" not in keys
    assert "mirror ghosts, box · relaxed" in result.unmeasured
    assert not any(u.startswith("wall particles") for u in result.unmeasured)


def test_insulated_walls_ask_for_the_heat_to_stay():
    rows = [
        case("heat", order=2.0, insulated=True, drift=1.5e-3),
        case("heat", operator="gradient", order=2.0, insulated=True, drift=3e-14),
    ]
    result = table(*rows)
    lossy = cell(result, "insulated", "corrected")
    assert (lossy.verdict, lossy.why, lossy.drift) == (V.USABLE, "heat", 1.5e-3)
    assert cell(result, "insulated", "gradient").verdict == V.RECOMMENDED
    # elsewhere the drift does not count
    assert cell(result, "mirror / lattice", "corrected").verdict == V.RECOMMENDED
    edge = table(case("heat", order=2.0, insulated=True, drift=V.HEAT_TOL))
    assert cell(edge, "insulated", "corrected").verdict == V.RECOMMENDED


def test_other_kernels_h_and_the_as_printed_scheme_stay_out_of_the_rows():
    rows = [
        case(order=2.0),
        case(operator="gradient", order=0.2, kernel="quintic_spline"),
        case(
            operator="gradient",
            order=2.0,
            integrator="as_printed",
            failures=(("diverged", (40.0,)),),
        ),
        case("h", operator="laplace", order=0.1, h_factor=1.5),
        case("h", order=2.0, h_factor=1.5),
    ]
    result = table(*rows)
    assert cell(result, "mirror / lattice", "gradient").verdict == V.NOT_MEASURED
    h = cell(result, "h_factor", "laplace")
    assert h.verdict == V.AVOID
    (row,) = [r for r in result.rows if r.key == "h_factor"]
    assert row.label == "h / dx = 1.5 (not 1.2)"


def test_the_symbol_gives_the_bias_beside_an_order():
    symbols = pd.DataFrame(
        {
            "kernel": ["cubic_spline"] * 2,
            "operator": ["gradient", "gradient"],
            "dim": [2, 2],
            "h_factor": [1.2, 1.5],
            "lambda_eff_ratio": [0.98, 0.99],
        }
    )
    rows = [case(order=2.0), case(operator="gradient", order=0.25)]
    got = cell(table(*rows, symbols=symbols), "mirror / lattice", "gradient")
    assert got.bias == pytest.approx(-0.02)


def test_the_standard_cases_row_counts_the_cases_some_run_passes():
    def run(case_name, operator, passed):
        return {
            "case": case_name,
            "solver": "sph",
            "run_id": f"{operator}_{case_name}",
            "operator": operator,
            "kernel": "cubic_spline",
            "nx": 10,
            "passed": passed,
            "passed_finer": passed,
        }

    summary = pd.DataFrame(
        [
            run("a", "corrected", True),
            run("b", "corrected", True),
            run("a", "gradient", False),
            run("b", "gradient", True),
            run("c", "corrected", False),  # no run passes c
            run("c", "laplace", False),
            run("a", "laplace", "False"),
        ]
    )
    result = table(case(order=2.0), standard_summary=summary)
    assert result.unpassed == ("c",)
    assert cell(result, "standard", "corrected").verdict == V.RECOMMENDED
    got = cell(result, "standard", "gradient")
    assert (got.verdict, got.passed, got.ran) == (V.USABLE, ("b",), ("a", "b"))
    assert cell(result, "standard", "laplace").verdict == V.AVOID
    assert cell(result, "standard", "two_derivatives").verdict == V.NOT_MEASURED


def _study(
    ghosts="mirror", particles="lattice", jitter=0.0, statuses=("ok", "ok", "ok"), **problem
):
    """A study table and its convergence table: one method at nx 16, 32, 64."""
    base = {
        "boundary": json.dumps({"default": {"type": "dirichlet", "value": 0}}),
        "domain": json.dumps([[0, 1], [0, 1]]),
        "dim": 2,
        **{k: json.dumps(v) if isinstance(v, (dict, list)) else v for k, v in problem.items()},
    }
    runs = pd.DataFrame(
        [
            {
                "study": "s",
                "run_id": f"nx={nx}",
                "status": status,
                "nx": nx,
                "operator": "corrected",
                "kernel": "cubic_spline",
                "h_factor": 1.2,
                "ghosts": ghosts,
                "particles": particles,
                "jitter": jitter,
                "integrator": "heun",
                "l2_rel": 0.1 / nx**2,
                "heat_drift": 1e-3,
                "wall_s": 0.5,
                **base,
            }
            for nx, status in zip((16, 32, 64), statuses)
        ]
    )
    from analysis.measure.convergence import convergence_table

    return {"table": runs, "convergence": convergence_table(runs)}


def test_cases_read_where_each_run_sits_from_its_spec():
    parts = {
        "box": _study(),
        "disk": _study(
            ghosts="wall",
            particles="relaxed",
            statuses=("ok", "diverged", "ok"),
            domain={"disk": {"center": [0, 0], "radius": 1}},
        ),
        "curved": _study(jitter=0.1, domain={"disk": {"center": [0, 0], "radius": 1}}),
        "bar": _study(conductivity="where(x < 0.5, 1, 4)"),
        "aniso": _study(
            conductivity={"principal": [1.0, 0.1], "angle": 30},
            boundary={"default": {"type": "periodic"}},
        ),
        "iso": _study(conductivity={"principal": [1.0, 1.0], "angle": 0}),
        "heat": _study(boundary={"default": {"type": "neumann", "flux": 0}}),
        "fin": _study(
            boundary={
                "x-": {"type": "dirichlet", "value": 1},
                "default": {"type": "robin", "h": 2, "T_inf": 0},
            }
        ),
        "walls": _study(materials=[{"name": "a", "conductivity": 1}]),
    }
    studies = {name: {"problem": name} for name in parts}
    rows = V.cases(studies, parts).set_index("study")
    assert rows.loc["box", ["wall", "distribution", "material"]].tolist() == [
        "mirror",
        "lattice",
        "uniform",
    ]
    assert rows.loc["box", "order"] == pytest.approx(2.0) and rows.loc["box", "n_fitted"] == 3
    assert rows.loc["box", "wall_s"] == 1.5 and rows.loc["box", "drift"] == 1e-3
    assert rows.loc["disk", ["wall", "distribution"]].tolist() == ["wall", "relaxed"]
    assert rows.loc["disk", "failures"] == (("diverged", (32.0,)),)
    assert rows.loc["curved", ["wall", "distribution"]].tolist() == ["mirror, curved", "jittered"]
    assert rows.loc["bar", "material"] == "interfaces"
    assert rows.loc["walls", "material"] == "interfaces"
    assert rows.loc["aniso", ["wall", "material"]].tolist() == ["periodic", "anisotropic"]
    assert rows.loc["iso", "material"] == "uniform"
    assert rows.loc["heat", "insulated"] and not rows.loc["box", "insulated"]
    assert rows.loc["fin", "robin"] and not rows.loc["fin", "insulated"]
    # a study in dt is no case
    dt = {"t": {"problem": "box", "convergence": {"variable": "dt"}}}
    assert V.cases(dt, {"t": parts["box"]}).empty
    assert np.isfinite(rows["finest_error"]).all()
