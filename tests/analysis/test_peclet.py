"""SPH against the Eulerian solvers over Péclet numbers (analysis.studies.peclet): the
comparisons at equal unknowns and at the nearest wall time."""

import math

import pandas as pd

from analysis.report.sentences import sentences
from analysis.studies.peclet import COLUMNS, findings, verdicts

ROWS = [
    # peclet, diffusivity, solver, method, nx, unknowns, status, wall_s, l2_rel
    (100, 0.01, "sph", "operator = gradient", 32, 1024, "ok", 2.0, 1e-2),
    (100, 0.01, "fd", "fd", 16, 256, "ok", 0.1, 5e-2),
    (100, 0.01, "fd", "fd", 32, 1024, "ok", 0.4, 1e-2),
    (100, 0.01, "fd", "fd", 64, 4096, "ok", 1.9, 3e-3),
    (1e4, 1e-4, "sph", "operator = gradient", 32, 1024, "ok", 2.0, 2e-2),
    (1e4, 1e-4, "fd", "fd", 32, 1024, "ok", 0.5, 4e-1),
    (1e4, 1e-4, "fd", "fd", 64, 4096, "ok", 3.0, 1e-1),
]
TABLE = pd.DataFrame(ROWS, columns=COLUMNS)


def test_each_pe_compares_sph_with_the_grid_at_equal_unknowns_and_nearest_time():
    v = verdicts(TABLE)
    low, high = v.iloc[0], v.iloc[1]
    assert low["equal_unknowns_l2_rel"] == 1e-2 and low["equal_time_nx"] == 64
    assert low["ratio_equal_time"] == 0.3
    assert high["equal_unknowns_l2_rel"] == 4e-1 and high["equal_time_nx"] == 64
    assert math.isclose(high["ratio_equal_unknowns"], 20.0)


def test_the_findings_say_the_ratios():
    text = sentences(findings(verdicts(TABLE))[1])[0]
    assert "Pe = 10000" in text and "20 times SPH's" in text and "nx = 64" in text
