"""Work-precision of the standard cases: per case, how far each run is from passing against
what it costs.

A run's error ratio is its largest error over the tabulated values divided by that
value's tolerance (``worst_abs_error / worst_tolerance`` of ``standard.summary``: the worst
quantity is the one with the largest ratio), so that 1 is the pass line whatever the
units; its cost is its unknowns: an SPH run's particles, a reference check's degrees of
freedom (the summary's ``unknowns`` column where it has one, else ``n_particles``).

:func:`points` gives a row per run with a finite ratio and a known count, each in a
*family* and a *line*: the SPH runs are one family, a line per configuration of their
study (``standard.configuration``: the run id without its ``nx=`` part); the reference
checks are a family per method, name and options other than the resolution (``fem``,
``fem (graded)``), one line each. :func:`cheapest` gives per case and family the cheapest
run whose pass holds at every finer size of its line (``passed_finer``): the fewest
unknowns; for SPH the run ``standard.summary`` marks cheapest (then fewer pairs, then the
shorter wall time). :func:`not_drawn` names the runs :func:`points` leaves out.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd

from analysis.studies.standard import SPH, configuration

SPH_FAMILY = "SPH"
RATIO = "error_ratio"  # worst |error| / its tolerance: <= 1 passes

POINT_COLUMNS = [
    "case",
    "family",
    "line",
    "solver",
    "run_id",
    "operator",
    "kernel",
    "nx",
    "unknowns",
    "wall_s",
    RATIO,
    "passed",
    "passed_finer",
]
CHEAPEST_COLUMNS = [
    "case",
    "family",
    "run_id",
    "unknowns",
    RATIO,
    "wall_s",
    "sph_unknowns_ratio",
]


def _flag(value) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    return str(value).strip().lower() == "true"


def _unknowns(summary: pd.DataFrame) -> pd.Series:
    counts = pd.to_numeric(summary["n_particles"], errors="coerce")
    if "unknowns" in summary:
        counts = pd.to_numeric(summary["unknowns"], errors="coerce").fillna(counts)
    return counts


def family(solver: str, run_id: str) -> str:
    """'SPH' for an SPH run; a check's method, name and options other than the resolution
    (``fem (n = 40, order = 1)`` -> ``fem (order = 1)``, ``fem (graded, n = 5)`` -> ``fem
    (graded)``)."""
    return SPH_FAMILY if solver == SPH else configuration(run_id)


def lines(summary: pd.DataFrame) -> pd.DataFrame:
    """Every row of ``summary`` with its family, line, unknowns and error ratio (NaN where
    the run is not ok or judged no quantity)."""
    frame = summary.copy()
    frame["family"] = [family(s, r) for s, r in zip(frame["solver"], frame["run_id"])]
    frame["line"] = [
        configuration(r) if s == SPH else f
        for s, r, f in zip(frame["solver"], frame["run_id"], frame["family"])
    ]
    frame["unknowns"] = _unknowns(frame)
    error = pd.to_numeric(frame["worst_abs_error"], errors="coerce")
    tolerance = pd.to_numeric(frame["worst_tolerance"], errors="coerce")
    ok = frame["status"].astype(str) == "ok"
    frame[RATIO] = (error / tolerance).where(ok & (tolerance > 0))
    frame["passed"] = frame["passed"].map(_flag)
    frame["passed_finer"] = frame["passed_finer"].map(_flag)
    return frame


def points(summary: pd.DataFrame) -> pd.DataFrame:
    """A row per run with a finite error ratio and a positive count of unknowns."""
    frame = lines(summary)
    keep = np.isfinite(frame[RATIO]) & (frame["unknowns"] > 0)
    return frame.loc[keep, POINT_COLUMNS].reset_index(drop=True)


def not_drawn(summary: pd.DataFrame, case: str) -> list[str]:
    """The runs of ``case`` that :func:`points` leaves out, each with why."""
    frame = lines(summary[summary["case"] == case])
    out = []
    for row in frame.itertuples(index=False):
        if str(row.status) != "ok":
            out.append(f"{row.run_id}: {row.status}")
        elif not np.isfinite(getattr(row, RATIO)):
            out.append(f"{row.run_id}: no quantity judged")
        elif not row.unknowns > 0:
            out.append(f"{row.run_id}: unknowns not recorded")
    return out


def _families(frame: pd.DataFrame) -> list[str]:
    names = list(dict.fromkeys(frame["family"]))
    return sorted(names, key=lambda f: (f != SPH_FAMILY, f))


def cheapest(summary: pd.DataFrame) -> pd.DataFrame:
    """Per case and family, the cheapest run whose pass holds at every finer size of its
    line; a row with an empty run_id where none does. ``sph_unknowns_ratio``: the cheapest
    SPH run's unknowns over this family's (NaN where either has none)."""
    frame = lines(summary)
    rows = []
    for case in dict.fromkeys(frame["case"]):
        of_case = frame[frame["case"] == case]
        best = {}
        for fam in _families(of_case):
            runs = of_case[(of_case["family"] == fam) & of_case["passed_finer"]]
            if fam == SPH_FAMILY and "cheapest" in runs:
                marked = runs[runs["cheapest"].map(_flag)]
                runs = marked if len(marked) else runs
            runs = runs[runs["unknowns"] > 0]
            if runs.empty:
                best[fam] = None
                continue
            order = runs.assign(_w=pd.to_numeric(runs["wall_s"], errors="coerce"))
            best[fam] = order.sort_values(["unknowns", "_w"], kind="stable").iloc[0]
        sph = best.get(SPH_FAMILY)
        for fam, row in best.items():
            unknowns = float(row["unknowns"]) if row is not None else math.nan
            rows.append(
                {
                    "case": case,
                    "family": fam,
                    "run_id": row["run_id"] if row is not None else "",
                    "unknowns": unknowns,
                    RATIO: float(row[RATIO]) if row is not None else math.nan,
                    "wall_s": pd.to_numeric(row["wall_s"], errors="coerce")
                    if row is not None
                    else math.nan,
                    "sph_unknowns_ratio": float(sph["unknowns"]) / unknowns
                    if sph is not None and row is not None
                    else math.nan,
                }
            )
    return pd.DataFrame(rows, columns=CHEAPEST_COLUMNS)
