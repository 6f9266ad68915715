"""The moving-particle findings (analysis.studies.moving_findings) and their report section."""

import math

import pandas as pd

from analysis.report import page
from analysis.report.sentences import sentences
from analysis.studies.moving_findings import flow_findings, moving_orders

CONVERGENCE = pd.DataFrame(
    {
        "operator": ["gradient", "corrected", "corrected"],
        "kernel": ["cubic_spline"] * 3,
        "shifting": ["none", "none", "lind"],
        "l2_rel@nx=16": [4e-2, float("nan"), 3e-2],
        "l2_rel@nx=32": [1e-2, float("nan"), 8e-3],
        "n_fitted": [2, 0, 2],
        "order_l2_rel": [2.0, float("nan"), math.log2(30 / 8)],
        "note": ["", "nx=16: diverged; nx=32: diverged", ""],
    }
)
TABLE = pd.DataFrame(
    {
        "operator": ["gradient"] * 2 + ["corrected"] * 4,
        "kernel": ["cubic_spline"] * 6,
        "shifting": ["none", "none", "none", "none", "lind", "lind"],
        "nx": [16, 32] * 3,
        "status": ["ok", "ok", "diverged", "diverged", "ok", "ok"],
        "heat_drift": [1e-16, -3e-16, float("nan"), float("nan"), 2e-4, -5e-4],
        "disorder_sum": [1.5, 2.2, float("nan"), float("nan"), 0.2, 0.09],
    }
)
STUDIES = {"tg": {"problem": "taylor_green", "reference": "spectral"}}
PARTS = {"tg": {"convergence": CONVERGENCE, "table": TABLE}}


def test_each_method_carries_its_heat_drift_and_final_disorder():
    rows = moving_orders(["tg"], STUDIES, PARTS)
    assert list(rows["shifting"]) == ["none", "none", "lind"]
    assert rows["heat drift"].tolist()[0] == 3e-16 and rows["heat drift"].tolist()[2] == 5e-4
    assert rows["disorder at finest"].tolist()[0] == 2.2
    assert rows["disorder at finest"].tolist()[2] == 0.09


def test_the_findings_name_the_best_the_failed_and_what_shifting_did():
    found = flow_findings(moving_orders(["tg"], STUDIES, PARTS))
    assert found.best.operator == "corrected" and found.best.shifting == "lind"
    assert found.best.error == 8e-3 and abs(found.best.order - math.log2(30 / 8)) < 1e-12
    assert found.failed == (("corrected", "none", "diverged at nx = 16, 32"),)
    assert found.drift_plain == 3e-16 and found.drift_shifted == 5e-4
    assert found.disorder_plain == 2.2 and found.disorder_shifted == 0.09
    text = " ".join(sentences(found))
    assert "corrected (cubic_spline, lind shifting)" in text and "0.008" in text
    assert "within 0.09 of 1" in text and "(2.2 without)" in text


def test_the_section_has_a_heading_and_a_table_per_flow():
    problems = {"taylor_green": {"description": "cells", "velocity": {"flow": "taylor_green"}}}
    html = str(page.moving_html(["tg"], STUDIES, PARTS, problems, "results", []))
    assert "id='moving-taylor_green'" in html and "disorder at finest" in html
    assert page.moving_html(["absent"], STUDIES, PARTS, problems, "results", []) is None


def test_the_key_findings_rank_the_operators_on_flow_disordered_particles():
    from analysis.studies.findings import on_flow

    card = pd.DataFrame(
        {
            "operator": ["gradient", "corrected", "laplace"],
            "kernel": ["cubic_spline"] * 3,
            "order_flow": [1.6, float("nan"), 1.9],
            "heat_drift_flow": [1e-16, float("nan"), 2e-16],
        }
    )
    found = on_flow(card)
    assert [r[0] for r in found.rows] == ["laplace", "gradient"]
    assert "laplace (cubic_spline) order 1.90" in sentences(found)[0]
    assert on_flow(card.drop(columns=["order_flow"])) is None


def test_the_reference_along_paths_is_the_reference_at_each_time_s_positions():
    import numpy as np

    import reference
    from analysis.measure.references import along_paths
    from sph.problem import catalogue

    problem = catalogue.load()["translated_mode"]
    positions = np.random.default_rng(0).random((3, 12, 2))
    positions[2] = np.nan  # a run that diverged before its last stored time
    times = np.array([0.0, 0.5, 1.0])
    u = along_paths(problem, positions, times, "analytic")
    for k in (0, 1):
        exact = reference.solve(problem, positions[k], [times[k]]).u[0]
        assert np.abs(u[k] - exact).max() < 1e-14
    assert np.isnan(u[2]).all()


def test_a_field_of_no_net_heat_states_no_relative_drift_and_a_blob_does():
    import sph
    from analysis.measure.tables import heat_balance
    from sph.problem import catalogue

    problems = catalogue.load()
    mode = {**problems["translated_mode"], "nx": 8, "t_end": 0.05, "integrator": "heun"}
    blob = {**problems["taylor_green"], "nx": 8, "t_end": 0.05, "integrator": "heun"}
    drift = lambda spec: heat_balance(sph.run(spec), sph.parse_spec(spec).problem, None)
    assert math.isnan(drift(mode)["heat_drift"])  # sin cos: its net heat is round-off
    assert abs(drift({**blob, "operator": "gradient"})["heat_drift"]) < 1e-13


def test_the_disorder_of_a_run_is_its_last_stored_one_and_nan_without_any():
    from types import SimpleNamespace

    from analysis.measure.tables import disorder

    moving = SimpleNamespace(
        times=[0.1, 0.2], meta={"disorder": {"sum_max": [0.1, 0.3], "moment_max": [0.0, 0.02]}}
    )
    assert disorder(moving) == {"disorder_sum": 0.3, "disorder_moment": 0.02}
    for unmeasured in (
        SimpleNamespace(times=[], meta={"disorder": {}}),  # failed before its first time
        SimpleNamespace(times=[], meta={}),  # at rest, nothing stored
        SimpleNamespace(times=[0.1, 0.2], meta={"disorder": {"sum_max": [0.1]}}),  # stopped
    ):
        assert all(math.isnan(v) for v in disorder(unmeasured).values())


def test_a_flow_whose_field_has_no_net_heat_still_gets_its_section():
    """A mode's runs have no heat drift (NaN in every row): the column is not shown, the
    findings still read."""
    no_drift = {"tg": {**PARTS["tg"], "table": TABLE.assign(heat_drift=float("nan"))}}
    problems = {"taylor_green": {"description": "cells", "velocity": {"flow": "taylor_green"}}}
    html = str(page.moving_html(["tg"], STUDIES, no_drift, problems, "results", []))
    assert "Most accurate at nx = 32" in html and "heat drift</th>" not in html
