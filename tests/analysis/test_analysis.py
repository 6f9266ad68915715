"""analysis/: study expansion, config checks, norms, convergence fits, and the claim verdicts
on constructed tables (no simulation runs here, except two tiny ones for the heat balance)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml
from snakemake.utils import validate

from analysis.measure import convergence, norms
from analysis.measure.keys import format_value
from analysis.studies import claims, wall_accuracy
from analysis.workflow.config import ConfigError, make_plan
from analysis.workflow.expansion import StudyError, coerce, expand, run_id_of

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = str(ROOT / "config" / "schema.yaml")
PLATE = {
    "dim": 2,
    "domain": [[0, 2], [0, 2]],
    "diffusivity": 1.0,
    "initial": 1,
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 0.05,
}
PROBLEMS = {"plate": PLATE}


# -- studies ----------------------------------------------------------------------------


def test_sweep_is_a_cartesian_product_with_readable_stable_ids():
    study = {
        "problem": "plate",
        "fixed": {"dt": "5e-5", "ghosts": "phantom"},
        "sweep": {"nx": [10, 20, 40], "operator": ["laplace", "gradient"]},
    }
    runs = expand("s", study, PROBLEMS)
    assert [r.run_id for r in runs][:2] == ["nx=10_operator=laplace", "nx=10_operator=gradient"]
    assert len(runs) == 6
    assert runs[-1].spec["nx"] == 40 and runs[-1].spec["operator"] == "gradient"
    assert runs[0].spec["dt"] == 5e-5  # YAML 1.1 string turned into a number
    assert runs[0].spec["ghosts"] == "phantom" and runs[0].spec["diffusivity"] == 1.0
    assert [r.run_id for r in expand("s", study, PROBLEMS)] == [r.run_id for r in runs]


def test_explicit_runs_ids_and_dotted_keys():
    study = {
        "problem": "plate",
        "fixed": {"boundary.default.value": 0.5},
        "runs": [{"id": "small", "nx": 10, "ghost_layers": 1}, {"nx": 20, "jitter": 0.1}],
    }
    runs = expand("s", study, PROBLEMS)
    assert [r.run_id for r in runs] == ["small", "nx=20_jitter=0.1"]
    assert runs[0].spec["boundary"]["default"]["value"] == 0.5
    assert runs[0].spec["ghost_layers"] == 1
    assert expand("s", {"problem": "plate"}, PROBLEMS)[0].run_id == "base"


def test_format_value():
    assert format_value(1.0) == "1.0" and format_value(5e-05) == "5e-05"
    assert format_value("laplace_naive") == "laplace_naive"
    assert format_value("a/b c") == "a-b-c"
    assert format_value(True) == "true"
    assert (
        run_id_of({"h_factor": 1.2, "kernel": "wendland_c2"}) == "h_factor=1.2_kernel=wendland_c2"
    )
    assert coerce("1.0e-3") == 0.001 and coerce("sin(pi*x)") == "sin(pi*x)"


def test_unknown_key_and_problem_fail_with_the_name():
    with pytest.raises(StudyError, match="sweeep|opertor") as err:
        expand("mine", {"problem": "plate", "sweep": {"opertor": ["laplace"]}}, PROBLEMS)
    assert "mine" in str(err.value) and "did you mean 'operator'" in str(err.value)
    with pytest.raises(StudyError, match="unknown problem 'plat'") as err:
        expand("mine", {"problem": "plat"}, PROBLEMS)
    assert "did you mean 'plate'" in str(err.value)


def test_duplicate_run_ids_are_refused():
    study = {"problem": "plate", "sweep": {"nx": [10]}, "runs": [{"nx": 10}]}
    with pytest.raises(StudyError, match="same id"):
        expand("s", study, PROBLEMS)


def _config(**study):
    return {
        "problems": PROBLEMS,
        "problem_catalogue": "",
        "studies": {"s": {"problem": "plate", **study}},
    }


def test_plan_checks_every_spec_before_running():
    with pytest.raises(ConfigError, match="'operator'") as err:
        make_plan(_config(sweep={"operator": ["lapalce"]}))
    assert "study 's'" in str(err.value) and "operator=lapalce" in str(err.value)
    plan = make_plan(_config(sweep={"nx": [10, 20]}))
    assert plan.run_ids("s") == ["nx=10", "nx=20"]
    assert plan.run_paths("s")[0] == "results/runs/s/nx=10.npz"
    assert plan.full[("s", "nx=10")]["ghost_layers"] == "auto"  # defaults filled in
    assert [r.run_id for r in plan.find("s", {"nx": 20, "kernel": "cubic_spline"})] == ["nx=20"]


def test_plan_checks_the_wall_accuracy_comparison():
    entry = {
        "problem": "disk",
        "nx": [8, 16],
        "configs": [{"operator": "corrected"}],
        "fem_n": [4, 8],
    }
    disk = {
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "diffusivity": 1,
        "initial": 1,
        "t_end": 0.01,
        "boundary": {"wall": {"type": "dirichlet", "value": 0}},
    }
    config = {**_config(), "problems": {**PROBLEMS, "disk": disk}}
    plan = make_plan({**config, "domains": {"wall_accuracy": entry}})
    assert (
        plan.wall_accuracy["domain"] == disk["domain"]
        and plan.config["domains"]["wall_accuracy"]["band"] == 2
    )
    for change, message in [
        ({"problem": "disc"}, "did you mean 'disk'"),
        ({"problem": "plate"}, "is a box"),
        ({"configs": [{"operator": "corected"}]}, r"configs\[0\]"),
    ]:
        with pytest.raises(ConfigError, match=message):
            make_plan({**config, "domains": {"wall_accuracy": {**entry, **change}}})


def test_plan_finds_the_claim2_pair():
    plan = make_plan(_config(sweep={"nx": [10, 20], "operator": ["laplace", "gradient"]}))
    pair = plan.pair(
        {"study": "s", "match": {"nx": 10}, "compare": {"operator": ["laplace", "gradient"]}}
    )
    assert [rid for _p, rid in pair] == ["nx=10_operator=laplace", "nx=10_operator=gradient"]
    assert plan.pair({"study": "s", "match": {"nx": 40}}) is None


def test_schema_rejects_unknown_study_keys_and_fills_defaults():
    config = _config(sweep={"nx": [10]})
    validate(config, SCHEMA)
    study = config["studies"]["s"]
    assert study["reference"] == "analytic" and study["convergence"]["variable"] == "nx"
    assert study["plot"]["kind"] == "convergence"
    bad = _config(sweeep={"nx": [10]})
    with pytest.raises(Exception, match="sweeep"):
        validate(bad, SCHEMA)
    validate(_config(reference="exact"), SCHEMA)  # method names: reference.METHODS, in the plan
    with pytest.raises(ConfigError, match="unknown reference 'exct'"):
        make_plan(_config(reference="exct"))


def test_every_config_mistake_is_reported_at_once_in_a_line_each():
    config = {
        "problems": PROBLEMS,
        "problem_catalogue": "",
        "studies": {
            "a": {"problem": "plate", "sweeps": {"nx": [10]}},  # schema: a key
            "b": {"problem": "plate", "sweep": {"nx": [10]}, "plot": {"x": "jiter"}},
            "c": {"problem": "plat"},
            "d": {
                "problem": "plate",
                "sweep": {"operator": ["gradient", "lapalce"]},
                "convergence": {"norm": "l2_rell"},
            },
        },
        "only": ["a", "b", "c", "d", "e"],
    }
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    lines = err.value.lines
    assert len(lines) == 6 and all("\n" not in line for line in lines), lines
    text = "\n".join(lines)
    for hint in (
        "'sweeps' (did you mean 'sweep'?)",
        "'jiter'",
        "(did you mean 'jitter'?)",
        "(did you mean 'plate'?)",
        "(did you mean 'laplace'?)",
        "(did you mean 'l2_rel'?)",
        "'e' is not a study",
    ):
        assert hint in text, hint


def test_schema_mistakes_outside_the_studies_hide_no_study_mistake():
    """A misspelt top-level key, a wrong value and a bad figure are reported with the
    studies' own mistakes, in one pass, a line each naming the key; a reference to a study
    the schema refused is not reported again."""
    figure = {"kind": "sph_1d", "study": "a", "runs": ["base"]}
    config = {
        "problems": PROBLEMS,
        "problem_catalogue": "",
        "benchmarks": "quick",  # schema: an unknown top-level key
        "benchmark": "ful",  # schema: not one of its values
        "maps": {"error": {"nxs": [16]}},  # schema: too short
        "paper_figures": {"fig1": {**figure, "kindd": 1}, "fig2": figure},
        "studies": {
            "a": {"problem": "plate", "sweeps": {"nx": [10]}},  # schema: a key
            "b": {"problem": "plate", "sweep": {"kernal": ["gaussian"]}},  # plan: a key
            "c": {"problem": "plat"},  # plan: a problem
        },
        "only": ["a", "b", "c"],
        "domains": {"studies": ["a", "bb"]},
    }
    with pytest.raises(ConfigError) as err:
        make_plan(config)
    lines = err.value.lines
    assert all("\n" not in line for line in lines), lines
    expected = [
        "config: unknown top-level key 'benchmarks' (did you mean 'benchmark'?)",
        "benchmark: 'ful' is not one of none, quick, full (did you mean 'full'?)",
        "maps.error.nxs: [16] is too short",
        "paper_figures.fig1: unknown key 'kindd' (did you mean 'kind'?)",
        "studies.a: unknown key 'sweeps' (did you mean 'sweep'?)",
        "study 'b', key 'kernal': unknown run-spec key (did you mean 'kernel'?)",
        "study 'c', key 'problem': unknown problem 'plat' (did you mean 'plate'?)",
        "domains.studies: unknown study 'bb' (did you mean 'b'?)",
    ]
    assert len(lines) == len(expected), lines
    for line, start in zip(lines, expected):
        assert line.startswith(start), (line, start)


def test_plan_fills_the_schema_defaults_and_refuses_unknown_claims():
    plan = make_plan(_config(sweep={"nx": [10]}))
    assert plan.studies["s"]["reference"] == "analytic"
    assert plan.config["resources"]["max_threads"] == 8
    with pytest.raises(ValueError, match="claim8.*valid: claim1"):
        make_plan({**_config(), "claims": {"claim8": {}}})


def test_default_config_is_valid_and_expands():
    config = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    validate(config, SCHEMA)
    plan = make_plan(config, ROOT)
    assert {
        "paper_1d",
        "paper_2d_as_printed",
        "paper_2d_mirror",
        "plate_operators",
        "mode_operators",
        "jitter",
        "h_factor",
        "cube_3d",
        "two_material_bar",
        "integrators",
        "insulated_heat",
    } <= set(plan.runs)
    assert len(plan.runs["plate_operators"]) == 5 * 4 * 6
    assert "nx=40_operator=gradient" in plan.run_ids("paper_2d_as_printed")
    assert plan.pair(config["claims"]["claim2"]["as_printed"]) is not None


# -- norms ------------------------------------------------------------------------------


def test_norms_are_volume_weighted():
    ref = np.array([1.0, 2.0, 3.0, 4.0])
    vol = np.array([0.5, 0.5, 1.0, 2.0])
    out = norms.error_norms(ref + 0.1, ref, vol)
    assert out["l1"] == pytest.approx(0.1 * vol.sum())
    assert out["l2"] == pytest.approx(0.1 * np.sqrt(vol.sum()))
    assert out["linf"] == pytest.approx(0.1)
    assert out["l2_rel"] == pytest.approx(0.1 * np.sqrt(vol.sum()) / np.sqrt((vol * ref**2).sum()))
    assert norms.error_norms(ref, ref, vol)["l2"] == 0
    assert np.isnan(norms.error_norms(ref * np.nan, ref, vol)["l2"])


def test_norms_over_time_report_final_and_maximum():
    ref = np.ones((3, 4))
    snaps = ref + np.array([[0.0], [0.3], [0.1]])
    out = norms.norms_over_time(snaps, ref, np.full(4, 0.25))
    assert out["linf"] == pytest.approx(0.1) and out["linf_tmax"] == pytest.approx(0.3)
    snaps[1] = np.nan  # a time never reached
    assert np.isnan(norms.norms_over_time(snaps, ref, np.full(4, 0.25))["l2_tmax"])


# -- convergence ------------------------------------------------------------------------


def _table(errors, nx=(10, 20, 40, 80), status=None, **cols):
    rows = []
    for k, (n, e) in enumerate(zip(nx, errors)):
        rows.append(
            {
                "study": "s",
                "run_id": f"nx={n}",
                "status": (status or {}).get(n, "ok"),
                "nx": n,
                "l2_rel": e,
                "linf": 2 * e,
                "message": "",
                **cols,
            }
        )
    return pd.DataFrame(rows)


def test_fit_order_recovers_the_exponent():
    nx = np.array([10, 20, 40, 80])
    assert convergence.fit_order(1 / nx, 3 * nx**-2.0) == pytest.approx(2.0)
    assert np.isnan(convergence.fit_order([0.1], [1e-3]))


def test_convergence_table_excludes_runs_that_are_not_ok():
    nx = np.array([10, 20, 40, 80])
    a = _table(5 * nx**-2.0, operator="corrected", kernel="cubic_spline")
    b = _table(
        np.r_[0.1, 0.06, 0.05, 1e3],
        operator="laplace",
        kernel="cubic_spline",
        status={80: "dt_above_limit"},
    )
    table = convergence.convergence_table(pd.concat([a, b], ignore_index=True))
    assert list(table["operator"]) == ["corrected", "laplace"]
    row_c, row_l = table.iloc[0], table.iloc[1]
    assert row_c["order_l2_rel"] == pytest.approx(2.0) and row_c["n_fitted"] == 4
    assert row_l["n_fitted"] == 3 and np.isnan(row_l["l2_rel@nx=80"])
    assert "nx=80: dt_above_limit" in row_l["note"] and "not fitted" in row_l["note"]
    assert row_l["order_last_l2_rel"] < 0.5  # the plateau shows in the last pair
    md = convergence.to_markdown(table, "t")
    assert "| operator |" in md and "dt_above_limit" in md and "2.00" in md


def test_convergence_table_has_each_run_s_wall_time_beside_its_error():
    nx = np.array([10, 20, 40])
    a = _table(5 * nx**-2.0, operator="corrected", kernel="cubic_spline")
    b = _table(
        np.r_[0.1, 0.06, 0.05], operator="laplace", kernel="cubic_spline", status={40: "diverged"}
    )
    frame = pd.concat([a, b], ignore_index=True)
    frame["wall_s"] = [0.1, 0.4, 1.6, 0.2, 0.8, 3.2]
    table = convergence.convergence_table(frame).set_index("operator")
    assert [c for c in table.columns if c.startswith("wall_s@")] == [
        "wall_s@nx=10",
        "wall_s@nx=20",
        "wall_s@nx=40",
    ]
    assert table.loc["corrected", "wall_s@nx=40"] == 1.6
    assert table.loc["laplace", "wall_s@nx=40"] == 3.2  # a run not ok took its time too
    assert np.isnan(table.loc["laplace", "l2_rel@nx=40"])
    md = convergence.to_markdown(table.reset_index())
    assert " wall_s@nx=40 |" in md and "| 1.6 |" in md
    # a table without wall times gets no such columns
    plain = convergence.convergence_table(frame.drop(columns="wall_s"))
    assert not [c for c in plain.columns if c.startswith("wall_s")]


def test_convergence_in_dt():
    dt = np.array([1e-3, 5e-4, 2.5e-4])
    frame = pd.DataFrame(
        {
            "status": "ok",
            "run_id": [f"dt={d}" for d in dt],
            "dt": dt,
            "dt_used": dt,
            "integrator": "heun",
            "l2_rel_semi": 7 * dt**2,
            "nx": 20,
            "message": "",
        }
    )
    table = convergence.convergence_table(frame, "dt", "l2_rel_semi", ["l2_rel_semi"])
    assert len(table) == 1 and table["order_l2_rel_semi"].iloc[0] == pytest.approx(2.0)


# -- claim verdicts on constructed tables -----------------------------------------------


def test_claim_fd_agreement_thresholds():
    t = pd.DataFrame(
        {
            "status": ["ok"],
            "operator": ["laplace"],
            "l2_rel_vs_fd": [0.01],
            "l2_rel": [0.02],
            "nx": [50],
        }
    )
    assert (
        claims.claim_fd_agreement(t, {"operator": "laplace"}, tolerance=0.02).verdict == "supported"
    )
    t["l2_rel_vs_fd"] = 0.05
    assert claims.claim_fd_agreement(t, {"operator": "laplace"}, tolerance=0.02).verdict == "partly"
    t["l2_rel_vs_fd"] = 0.5
    assert (
        claims.claim_fd_agreement(t, {"operator": "laplace"}, tolerance=0.02).verdict == "refuted"
    )
    assert claims.claim_fd_agreement(t, {"operator": "gradient"}).verdict == "not evaluated"


def test_claim_same_result():
    assert claims.claim_same_result(0.01, {"laplace": 0.1}, 0.05).verdict == "supported"
    case = claims.claim_same_result(0.2, {"laplace": 0.1}, 0.05, 100, 44)
    assert case.verdict == "refuted" and "100 real particles" in case.evidence
    assert claims.claim_same_result(float("nan"), {}, 0.05).verdict == "not evaluated"


def test_claim_approaches():
    nx = np.array([10, 20, 40, 80])
    good = _table(nx**-1.0, operator="laplace")
    assert claims.claim_approaches(good, {"operator": "laplace"}).verdict == "supported"
    plateau = _table(np.r_[0.2, 0.05, 0.03, 0.03], operator="laplace")
    assert claims.claim_approaches(plateau, {"operator": "laplace"}).verdict == "partly"
    worse = _table(np.r_[0.01, 0.02, 0.03, 0.04], operator="laplace")
    assert claims.claim_approaches(worse, {"operator": "laplace"}).verdict == "refuted"
    excluded = _table(nx**-1.0, operator="laplace", status={80: "dt_above_limit"})
    case = claims.claim_approaches(excluded, {"operator": "laplace"})
    assert case.verdict == "supported" and "nx=80 dt_above_limit" in case.evidence
    assert 80 not in case.numbers["errors"]


def test_claim_independent():
    flat = _table(np.r_[0.05, 0.049, 0.051, 0.05], operator="gradient")
    assert claims.claim_independent(flat, {"operator": "gradient"}).verdict == "supported"
    falling = _table(np.r_[0.4, 0.2, 0.1, 0.05], operator="gradient")
    case = claims.claim_independent(falling, {"operator": "gradient"})
    assert case.verdict == "refuted" and case.numbers["order"] == pytest.approx(1.0)


def test_claim_conserves():
    t = pd.DataFrame(
        {
            "status": ["ok", "ok", "operator_unstable"],
            "nx": [10, 20, 10],
            "operator": ["laplace", "laplace", "laplace_naive"],
            "heat_drift": [1e-16, -3e-15, -0.2],
        }
    )
    case = claims.claim_conserves(t, {"operator": "laplace"}, 1e-9, {"operator": "laplace_naive"})
    assert case.verdict == "supported" and case.numbers["max_heat_drift_laplace_naive"] == 0.2
    assert claims.claim_conserves(t, {"operator": "laplace_naive"}, 1e-9).verdict == "refuted"


def test_claim_time_order():
    dt = np.array([1e-3, 5e-4, 2.5e-4, 1.25e-4])
    t = pd.DataFrame(
        {
            "status": ["diverged", "ok", "ok", "ok"],
            "dt_used": dt,
            "integrator": "heun",
            "l2_rel_semi": 3 * dt**2,
        }
    )
    case = claims.claim_time_order(t, {"integrator": "heun"})
    assert case.verdict == "supported" and "dt=0.001 diverged" in case.evidence
    t["l2_rel_semi"] = 0.3  # as printed: half the diffusivity, no convergence
    assert claims.claim_time_order(t, {"integrator": "heun"}).verdict == "refuted"


def _wall_table(sph_errors, fem_errors, sph_time=1.0):
    """SPH (two configurations) and P1 / P2 rows: unknowns 100, 400, 1600; wall time
    proportional to the unknowns."""
    rows, unknowns = [], np.array([100, 400, 1600])
    for operator, scale in (("corrected", 1.0), ("laplace", 10.0)):
        for n, e in zip(unknowns, sph_errors):
            rows.append(
                {
                    "method": "sph",
                    "operator": operator,
                    "ghosts": "mirror",
                    "particles": "lattice",
                    "nx": int(np.sqrt(n)),
                    "status": "ok",
                    "unknowns": n,
                    "wall_s": sph_time * n / 100,
                    "band": 2,
                    "wall_error": e * scale,
                }
            )
    for method, errors in fem_errors.items():
        for n, e in zip(unknowns, errors):
            rows.append(
                {
                    "method": method,
                    "status": "ok",
                    "unknowns": n,
                    "wall_s": n / 100,
                    "band": 2,
                    "wall_error": e,
                }
            )
    return pd.DataFrame(rows)


def test_wall_accuracy_interpolates_in_log_log_and_extends_the_end_segments():
    xs, ys = np.array([10.0, 100.0, 1000.0]), np.array([1.0, 1e-2, 1e-3])
    assert np.allclose(
        wall_accuracy.loglog(np.array([10.0, np.sqrt(10) * 10, 1e4, 1.0]), xs, ys),
        [1.0, 0.1, 1e-4, 100.0],
    )


def test_claim_wall_accuracy_judges_the_best_configuration_at_equal_unknowns_and_time():
    fem = {"fem_p1": [4e-2, 1e-2, 2.5e-3], "fem_p2": [1e-2, 1.25e-3, 1.6e-4]}
    beats_both = claims.claim_wall_accuracy(_wall_table([1e-3, 1e-4, 1e-5], fem), {})
    assert beats_both.verdict == "supported" and "corrected" in beats_both.evidence
    assert beats_both.numbers["ratio_fem_p2_at_unknowns"] == pytest.approx(1e-5 / 1.6e-4)
    between = claims.claim_wall_accuracy(_wall_table([1e-2, 2e-3, 5e-4], fem), {})
    assert between.verdict == "refuted"  # P2 is better on both counts, P1 worse
    # better than P2 at equal unknowns only: SPH ten times slower per unknown
    slow = claims.claim_wall_accuracy(_wall_table([5e-3, 5e-4, 1e-4], fem, sph_time=100.0), {})
    assert slow.verdict == "partly", slow.evidence
    laplace = claims.claim_wall_accuracy(
        _wall_table([1e-3, 1e-4, 1e-5], fem), {"operator": "laplace"}
    )
    assert laplace.numbers["wall_error"] == pytest.approx(1e-4) and "laplace" in laplace.evidence
    assert (
        claims.claim_wall_accuracy(_wall_table([1e-3] * 3, {"fem_p1": fem["fem_p1"]}), {}).verdict
        == "not evaluated"
    )


def test_the_wall_comparison_sets_each_configuration_at_its_finest_nx_beside_the_elements():
    fem = {"fem_p1": [4e-2, 1e-2, 2.5e-3], "fem_p2": [1e-2, 1.25e-3, 1.6e-4]}
    table = _wall_table([1e-3, 1e-4, 1e-5], fem)
    table.loc[table["operator"].eq("laplace") & table["nx"].eq(40), "status"] = "diverged"
    table["interior_error"] = table["wall_error"] / 2
    rows = wall_accuracy.comparison(table)
    assert list(rows["operator"]) == ["corrected", "laplace"]  # the lower wall error first
    best = rows.iloc[0]
    assert best["unknowns"] == 1600 and best["wall_error"] == pytest.approx(1e-5)
    assert best["interior_error"] == pytest.approx(5e-6)
    assert best["fem_p2_at_unknowns"] == pytest.approx(1.6e-4)
    assert best["ratio_fem_p2_at_unknowns"] == pytest.approx(1e-5 / 1.6e-4)
    assert rows.iloc[1]["unknowns"] == 400  # its finest ok nx: the run at nx = 40 diverged
    assert wall_accuracy.comparison(table[table["method"] == "sph"]).empty


def test_evaluate_marks_missing_studies_not_evaluated():
    settings = {
        "claim3": {
            "as_printed": {"study": "s", "match": {"operator": "laplace"}},
            "done_right": {"study": "missing"},
        }
    }
    nx = np.array([10, 20, 40, 80])
    frame = claims.evaluate(settings, {"s": _table(nx**-1.0, operator="laplace")})
    assert list(frame["claim"]) == list(claims.CLAIMS)
    row = frame.set_index("claim").loc["3"]
    assert row["as_printed_verdict"] == "supported" and row["verdict"] == "supported"
    assert row["done_right_verdict"] == "not evaluated"
    assert (
        frame.set_index("claim").loc[["1", "2", "4", "5", "6", "7"], "verdict"] == "not evaluated"
    ).all()
    assert "| 3 |" in claims.to_markdown(frame)
