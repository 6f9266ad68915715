"""SPH against the Eulerian solvers over Péclet numbers (analysis.studies.peclet): the
comparisons at equal unknowns and at the nearest wall time."""

import math

import pandas as pd

from analysis.report.sentences import sentences
from analysis.studies.peclet import COLUMNS, findings, verdicts

NAN = float("nan")
ROWS = [
    # peclet, diffusivity, solver, method, nx, unknowns, status, wall_s, l2_rel, contrast
    (1, 1.0, "sph", "operator = gradient", 32, 1024, "ok", 2.0, 1e-14, 1e-17),
    (1, 1.0, "fd", "fd", 32, 1024, "ok", 0.4, 1e-9, NAN),
    (100, 0.01, "sph", "operator = gradient", 32, 1024, "ok", 2.0, 1e-2, 0.9),
    (100, 0.01, "fd", "fd", 16, 256, "ok", 0.1, 5e-2, NAN),
    (100, 0.01, "fd", "fd", 32, 1024, "ok", 0.4, 1e-2, NAN),
    (100, 0.01, "fd", "fd", 64, 4096, "ok", 1.9, 3e-3, NAN),
    (1e4, 1e-4, "sph", "operator = gradient", 32, 1024, "ok", 2.0, 2e-2, 0.99),
    (1e4, 1e-4, "fd", "fd", 32, 1024, "ok", 0.5, 4e-1, NAN),
    (1e4, 1e-4, "fd", "fd", 64, 4096, "ok", 3.0, 1e-1, NAN),
]
TABLE = pd.DataFrame(ROWS, columns=COLUMNS)


def test_each_pe_compares_sph_with_the_grid_at_equal_unknowns_and_nearest_time():
    v = verdicts(TABLE)
    low, high = v.iloc[1], v.iloc[2]
    assert low["equal_unknowns_l2_rel"] == 1e-2 and low["equal_time_nx"] == 64
    assert low["ratio_equal_time"] == 0.3
    assert high["equal_unknowns_l2_rel"] == 4e-1 and high["equal_time_nx"] == 64
    assert math.isclose(high["ratio_equal_unknowns"], 20.0)


def test_the_findings_say_the_ratios():
    found = findings(verdicts(TABLE))
    text = sentences(found[2])[0]
    assert "Pe = 10000" in text and "20 times SPH's" in text and "nx = 64" in text
    assert "decayed" not in text


def test_a_field_decayed_to_its_mean_is_said_to_be():
    """At Pe = 1 the reference is its mean at t_end: the sentence says what the errors
    measure there."""
    text = sentences(findings(verdicts(TABLE))[0])[0]
    assert "the field has decayed to its mean (contrast 1e-17)" in text


def test_a_grid_solve_is_timed_without_the_reference_and_after_a_first_solve(monkeypatch):
    """compare on the Taylor-Green cells with a reference that takes 0.5 s (a stand-in for
    the spectral solve): the grid's wall time holds neither it nor the first solve, which
    compiles the grid's operators."""
    import time

    import reference
    from analysis.studies import peclet
    from sph.problem.catalogue import problem

    real = reference.solve
    calls = []

    def slow(posed, points, times, method, **options):
        calls.append(method)
        time.sleep(0.5)
        return real(posed, points, times, "fd", nx=16)

    monkeypatch.setattr(peclet.reference, "solve", slow)
    settings = {
        "peclet": [100],
        "nx": 8,
        "methods": [{"operator": "gradient"}],
        "eulerian": {"fd": {"nx": [8]}},
        "reference": {"method": "spectral", "options": {}},
    }
    table = peclet.compare(settings, {**problem("taylor_green"), "t_end": 0.05})
    grid = table[table["solver"] == "fd"].iloc[0]
    assert grid["status"] == "ok" and grid["wall_s"] < 0.4
    assert calls == ["spectral", "spectral"]  # once for SPH, once for the grids
    assert 0 < grid["l2_rel"] < 1  # the 8^2 grid against the 16^2 stand-in
