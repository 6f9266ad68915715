"""The standard cases' work precision (analysis.studies.precision, analysis.figures.precision):
the error ratio, the families and lines, the cheapest run per family whose pass holds at
every finer size, and the figure's legibility; a small hand-made summary, no workflow."""

import math

import numpy as np
import pandas as pd
import pytest
from helpers import assert_legible, legibility

from analysis.figures import precision as figures
from analysis.studies import precision, standard


def _row(run_id, nx, unknowns, error, tolerance=0.1, passed_finer=None, **extra):
    solver = extra.pop("solver", "sph")
    passed = error <= tolerance
    return {
        "case": extra.pop("case", "c"),
        "solver": solver,
        "study": "s" if solver == "sph" else "",
        "run_id": run_id,
        "status": extra.pop("status", "ok"),
        "operator": extra.pop("operator", "corrected" if solver == "sph" else ""),
        "kernel": extra.pop("kernel", "cubic_spline" if solver == "sph" else ""),
        "h_factor": 1.2,
        "nx": nx,
        "n_particles": unknowns if solver == "sph" else math.nan,
        "unknowns": unknowns,
        "n_pairs": 10 * unknowns if solver == "sph" else math.nan,
        "wall_s": extra.pop("wall_s", 0.01 * unknowns if solver == "sph" else math.nan),
        "n_quantities": 2,
        "n_passed": 2 if passed else 1,
        "passed": passed,
        "passed_finer": passed if passed_finer is None else passed_finer,
        "worst_quantity": "T(A)",
        "worst_abs_error": error,
        "worst_tolerance": tolerance,
        "cheapest": extra.pop("cheapest", False),
        **extra,
    }


def summary() -> pd.DataFrame:
    """Case c: corrected passes at nx = 10 by chance (fails at 20, passes at 40); gradient
    passes from nx = 20 on; finite elements pass from n = 16 on, on a graded mesh from
    n = 4 on; a diverged run and a check without its unknowns are not drawn. Case d:
    nothing passes."""
    rows = [
        _row("nx=10_operator=corrected", 10, 100, 0.08, passed_finer=False),
        _row("nx=20_operator=corrected", 20, 400, 0.15),
        _row("nx=40_operator=corrected", 40, 1600, 0.05),
        _row("nx=10_operator=gradient", 10, 100, 0.12, operator="gradient"),
        _row("nx=20_operator=gradient", 20, 400, 0.09, operator="gradient", cheapest=True),
        _row("nx=40_operator=gradient", 40, 1600, math.nan, operator="gradient", status="diverged"),
        _row("fem (n = 8)", 8, 81, 0.2, solver="fem"),
        _row("fem (n = 16)", 16, 289, 0.04, solver="fem"),
        _row("fem (n = 32)", 32, 1089, 0.01, solver="fem"),
        _row("fem (n = 16, order = 2)", 16, math.nan, 0.001, solver="fem"),
        _row("fem (graded, n = 4)", 4, 60, 0.06, solver="fem"),
        _row("fem (graded, n = 8)", 8, 150, 0.02, solver="fem"),
        _row("nx=10", 10, 100, 0.3, case="d"),
        _row("nx=20", 20, 400, 0.2, case="d"),
    ]
    return pd.DataFrame(rows)


def test_the_ratio_is_the_worst_error_over_its_tolerance_per_family_and_line():
    pts = precision.points(summary())
    c = pts[pts["case"] == "c"].set_index("run_id")
    assert c.loc["nx=20_operator=corrected", precision.RATIO] == np.float64(0.15) / 0.1
    assert c.loc["fem (n = 16)", precision.RATIO] == np.float64(0.04) / 0.1
    # a line per SPH configuration, a family per check method and its non-size options
    assert set(c["line"]) == {"operator=corrected", "operator=gradient", "fem", "fem (graded)"}
    assert set(c["family"]) == {"SPH", "fem", "fem (graded)"}
    assert c.loc["fem (n = 32)", "unknowns"] == 1089
    # the diverged run and the check without a count of unknowns are left out, and named
    assert "nx=40_operator=gradient" not in c.index
    assert "fem (n = 16, order = 2)" not in c.index
    assert precision.not_drawn(summary(), "c") == [
        "nx=40_operator=gradient: diverged",
        "fem (n = 16, order = 2): unknowns not recorded",
    ]


def test_the_cheapest_run_per_family_passes_at_every_finer_size():
    best = precision.cheapest(summary()).set_index(["case", "family"])
    # corrected at nx = 10 passes but fails at 20: gradient at nx = 20 is SPH's cheapest
    assert best.loc[("c", "SPH"), "run_id"] == "nx=20_operator=gradient"
    assert best.loc[("c", "SPH"), "unknowns"] == 400
    assert best.loc[("c", "fem"), "run_id"] == "fem (n = 16)"
    assert best.loc[("c", "fem"), "unknowns"] == 289
    assert best.loc[("c", "fem"), "sph_unknowns_ratio"] == 400 / 289
    assert best.loc[("c", "SPH"), "sph_unknowns_ratio"] == 1.0
    # the graded mesh, a family of its own by its name, passes with the fewest unknowns
    assert best.loc[("c", "fem (graded)"), "run_id"] == "fem (graded, n = 4)"
    assert best.loc[("c", "fem (graded)"), "sph_unknowns_ratio"] == 400 / 60
    # the options other than the size make a family of their own: no count, no cheapest
    assert best.loc[("c", "fem (order = 2)"), "run_id"] == ""
    assert math.isnan(best.loc[("c", "fem (order = 2)"), "unknowns"])
    # nothing passes case d
    assert best.loc[("d", "SPH"), "run_id"] == ""
    assert list(best.index.get_level_values("family")[:1]) == ["SPH"]  # SPH first


def test_a_check_s_family_and_line_leave_out_its_size_only():
    assert standard.configuration("fem (n = 40, order = 1)") == "fem (order = 1)"
    assert standard.configuration("fem (order = 1, n = 40)") == "fem (order = 1)"
    assert standard.configuration("fem (n = 40)") == "fem"
    assert standard.configuration("nx=40_operator=gradient") == "operator=gradient"
    assert precision.family("fem", "fem (graded, n = 40, order = 1)") == "fem (graded, order = 1)"


def test_the_figure_draws_a_line_per_configuration_and_family_and_stays_legible():
    pts = precision.points(summary())
    fig = figures.case_figure(pts, "c", "Case c", precision.not_drawn(summary(), "c"))
    ax = fig.axes[0]
    drawn = [line for line in ax.get_lines() if len(line.get_xdata()) > 1 or line.get_marker()]
    data = {tuple(np.asarray(line.get_xdata(), float)): list(line.get_ydata()) for line in drawn}
    assert data[(100.0, 400.0, 1600.0)] == pytest.approx([0.8, 1.5, 0.5])  # corrected
    assert data[(100.0, 400.0)] == pytest.approx([1.2, 0.9])  # gradient
    assert data[(81.0, 289.0, 1089.0)] == pytest.approx([2.0, 0.4, 0.1])  # finite elements
    assert data[(60.0, 150.0)] == pytest.approx([0.6, 0.2])  # graded finite elements
    styles = {tuple(line.get_xdata()): line.get_linestyle() for line in drawn}
    assert styles[(81.0, 289.0, 1089.0)] != styles[(60.0, 150.0)]
    assert data[(0.0, 1.0)] == [1.0, 1.0]  # the pass line
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    found = legibility(fig)
    assert_legible(found)
    for text in (
        "SPH corrected",
        "SPH gradient",
        "fem, dofs",
        "fem (graded), dofs",
        "pass line: error = tolerance",
    ):
        assert text in found["texts"]
    note = " ".join(t for t in found["texts"] if t.startswith("not drawn"))
    assert "nx=40_operator=gradient: diverged" in " ".join(note.split())


def test_many_configurations_split_the_legend_and_every_line_is_named():
    ops = ["laplace_naive", "laplace", "gradient", "corrected"]
    kernels = ["cubic_spline", "wendland_c2", "quintic_spline"]
    rows = [
        _row(
            f"nx={nx}_operator={o}_kernel={k}",
            nx,
            nx * nx,
            0.2 / nx * (1 + i),
            operator=o,
            kernel=k,
        )
        for i, (o, k) in enumerate((o, k) for o in ops for k in kernels)
        for nx in (10, 20)
    ]
    pts = precision.points(pd.DataFrame(rows))
    fig = figures.case_figure(pts, "c", "Twelve configurations")
    counts = [len(legend.get_texts()) for legend in fig.legends]
    assert counts == [7, 6]  # 12 lines and the pass line, in two even legends
    found = legibility(fig)
    assert_legible(found)
    assert "SPH laplace_naive, quintic_spline" in found["texts"]
