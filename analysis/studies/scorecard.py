"""The operator scorecard: a row per registered operator x kernel, computed from the tables
of the studies, the lattice symbols and the standard cases (the config's ``scorecard:``).

Columns (NaN, or an empty cell, where the workflow has not measured the combination):

* ``order_lattice``, ``order_jitter``: the fitted order (``order_<norm>``) of the
  convergence table row of the ``lattice`` and ``jitter`` studies (each a study and a
  row filter) for the operator and kernel;
* ``bias``: lambda_eff / lambda - 1 from the symbol table at the ``symbol`` dimension
  and h / dx (analysis.studies.symbol);
* ``growing_h``: the h / dx of the symbol grid, in that dimension, where the lattice
  has a growing mode (max Re sigma dx^2 / lambda > GROWING), as ranges, or ``none``;
  ``stable_default``: none at the default h / dx;
* ``growing_h_jittered``: the h / dx of the stability map (analysis.studies.maps) where some
  jittered periodic lattice has a growing mode, or ``none`` (empty without the map);
* ``heat_drift``: the largest |Q(t_end) / Q(0) - 1| over the ``conservation`` study's
  ok runs (insulated walls: 0 for a conservative operator);
* ``order_flow``, ``heat_drift_flow``: on particles a flow has disordered (the ``flow``
  study and row filter, e.g. the Taylor-Green cells at a fixed time), the fitted order
  and the largest |Q(t_end) / Q(0) - 1| over its ok runs;
* ``pairs_per_particle``: the neighbours of an interior particle at the default h / dx,
  the cost of a step per particle (each pair is one multiply-add per stage);
* ``standard_passed``: "p / n", the standard cases of which at least one run passes at
  its nx and at every finer one of its configuration, of the n the operator and kernel ran;
* ``geometry_passed``: "p / n", the ``geometry`` studies (domains beyond boxes) in which
  the operator's best configuration converges at order >= ``min_order``.

Rows are ranked by a stated rule (:data:`RULE`): no growing mode at the default h / dx
first, then the higher lattice order (to 0.1), then more standard cases passed, then the
smaller |bias|. A newly registered operator or kernel gets its row with no other edit.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np
import pandas as pd

from analysis.studies.claims import select
from analysis.studies.symbol import GROWING, with_defaults
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS

RULE = (
    "no growing mode at the default h / dx first; then the higher order on the lattice "
    "(rounded to 0.1; unmeasured last); then more standard cases passed; then the smaller "
    "|bias| of the effective diffusivity"
)
DEFAULTS = {
    "lattice": None,
    "jitter": None,
    "conservation": None,
    "flow": None,
    "symbol": {"dim": 2, "h_factor": 1.2},
    "geometry": [],
    "min_order": 1.0,
    "norm": "l2_rel",
}
COLUMNS = [
    "rank",
    "operator",
    "kernel",
    "order_lattice",
    "order_jitter",
    "bias",
    "stable_default",
    "growing_h",
    "growing_h_jittered",
    "heat_drift",
    "order_flow",
    "heat_drift_flow",
    "pairs_per_particle",
    "standard_passed",
    "geometry_passed",
]


def _order(tables: Mapping, entry: Mapping | None, operator: str, kernel: str, norm: str) -> float:
    if not entry or entry["study"] not in tables:
        return np.nan
    rows = select(
        tables[entry["study"]], {**entry.get("match", {}), "operator": operator, "kernel": kernel}
    )
    column = f"order_{norm}"
    values = pd.to_numeric(rows[column], errors="coerce").dropna() if column in rows else []
    return float(values.iloc[0]) if len(values) else np.nan


def _ranges(values: np.ndarray, step: float) -> str:
    """Grid values as ranges: 0.5-0.9, 1.4."""
    if len(values) == 0:
        return "none"
    out, start, last = [], values[0], values[0]
    for v in values[1:]:
        if v - last > step * 1.5:
            out.append(f"{start:g}" if start == last else f"{start:g}-{last:g}")
            start = v
        last = v
    out.append(f"{start:g}" if start == last else f"{start:g}-{last:g}")
    return ", ".join(out)


def _fraction(passed: int, total: int) -> str:
    return f"{passed} / {total}" if total else ""


def scorecard(
    settings: Mapping,
    convergence: Mapping[str, pd.DataFrame],
    runs: Mapping[str, pd.DataFrame],
    symbols: pd.DataFrame,
    standard_summary: pd.DataFrame | None = None,
    stability: pd.DataFrame | None = None,
) -> pd.DataFrame:
    """The scorecard (module docstring). ``convergence``: study -> its convergence table;
    ``runs``: study -> its run table (for ``conservation``); ``symbols``: the symbol table;
    ``standard_summary``: the standard cases' per-run summary and ``stability`` the
    stability map, if built."""
    settings = with_defaults(settings, DEFAULTS)
    norm, min_order = settings["norm"], settings["min_order"]
    dim, h = settings["symbol"]["dim"], settings["symbol"]["h_factor"]
    rows = []
    for operator in OPERATORS:
        for kernel in KERNELS:
            row = {
                "operator": operator,
                "kernel": kernel,
                "order_lattice": _order(
                    convergence, settings.get("lattice"), operator, kernel, norm
                ),
                "order_jitter": _order(convergence, settings.get("jitter"), operator, kernel, norm),
            }
            sym = symbols[
                (symbols["operator"] == operator)
                & (symbols["kernel"] == kernel)
                & (symbols["dim"] == dim)
            ].sort_values("h_factor")
            at = sym[(sym["h_factor"] - h).abs() < 1e-9]
            row["bias"] = float(at["lambda_eff_ratio"].iloc[0] - 1) if len(at) else np.nan
            row["stable_default"] = bool(at["max_real"].iloc[0] <= GROWING) if len(at) else None
            row["pairs_per_particle"] = int(at["neighbours"].iloc[0]) if len(at) else np.nan
            grid = sym["h_factor"].to_numpy()
            step = float(np.min(np.diff(grid))) if len(grid) > 1 else 0.0
            row["growing_h"] = (
                _ranges(grid[sym["max_real"].to_numpy() > GROWING], step) if len(sym) else ""
            )
            row["growing_h_jittered"] = _jittered(stability, operator, kernel)
            row["heat_drift"] = _drift(runs, settings.get("conservation"), operator, kernel)
            row["order_flow"] = _order(convergence, settings.get("flow"), operator, kernel, norm)
            row["heat_drift_flow"] = _drift(runs, settings.get("flow"), operator, kernel)
            row["standard_passed"] = _standard(standard_summary, operator, kernel)
            row["geometry_passed"] = _geometry(
                convergence, settings["geometry"], operator, kernel, norm, min_order
            )
            rows.append(row)
    frame = pd.DataFrame(rows)
    return _ranked(frame)[COLUMNS]


def _jittered(stability: pd.DataFrame | None, operator: str, kernel: str) -> str:
    if stability is None:
        return ""
    rows = stability[
        (stability["operator"] == operator)
        & (stability["kernel"] == kernel)
        & (pd.to_numeric(stability["jitter"]) > 0)
        & (stability["status"] == "ok")
    ]
    if rows.empty:
        return ""
    worst = rows.groupby("h_factor")["max_real"].max()
    grows = worst[worst > GROWING].index.to_numpy(float)
    return ", ".join(f"{h:g}" for h in grows) or "none"


def _drift(runs: Mapping, entry: Mapping | None, operator: str, kernel: str) -> float:
    if not entry or entry["study"] not in runs:
        return np.nan
    rows = select(
        runs[entry["study"]], {**entry.get("match", {}), "operator": operator, "kernel": kernel}
    )
    drift = pd.to_numeric(rows.loc[rows["status"] == "ok", "heat_drift"], errors="coerce").abs()
    return float(drift.max()) if drift.notna().any() else np.nan


def _standard(summary: pd.DataFrame | None, operator: str, kernel: str) -> str:
    if summary is None or summary.empty:
        return ""
    rows = summary[
        (summary["solver"] == "sph")
        & (summary["operator"] == operator)
        & (summary["kernel"] == kernel)
    ]
    passed = rows.groupby("case")["passed_finer"].apply(
        lambda p: p.astype(str).str.lower().eq("true").any()
    )
    return _fraction(int(passed.sum()), len(passed))


def _geometry(
    convergence: Mapping, studies, operator: str, kernel: str, norm: str, min_order: float
) -> str:
    passed = total = 0
    for study in studies:
        if study not in convergence:
            continue
        rows = select(convergence[study], {"operator": operator, "kernel": kernel})
        orders = pd.to_numeric(
            rows.get(f"order_{norm}", pd.Series(dtype=float)), errors="coerce"
        ).dropna()
        if len(orders):
            total += 1
            passed += int(orders.max() >= min_order)
    return _fraction(passed, total)


def _ranked(frame: pd.DataFrame) -> pd.DataFrame:
    passed = frame["standard_passed"].map(lambda s: int(s.split(" / ")[0]) if s else -1)
    order = frame["order_lattice"].round(1).fillna(-np.inf)
    stable = frame["stable_default"].map(lambda s: 1 if s is True else 0)
    key = pd.DataFrame(
        {
            "stable": -stable,
            "order": -order,
            "passed": -passed,
            "bias": frame["bias"].abs().fillna(np.inf),
        }
    )
    ranked = frame.loc[key.sort_values(["stable", "order", "passed", "bias"], kind="stable").index]
    return ranked.assign(rank=np.arange(1, len(ranked) + 1)).reset_index(drop=True)


def to_markdown(frame: pd.DataFrame) -> str:
    """The scorecard as a Markdown table, its ranking rule above it."""
    lines = [
        f"Ranked by: {RULE}.",
        "",
        "| " + " | ".join(frame.columns) + " |",
        "|" + "---|" * len(frame.columns),
    ]
    for _, r in frame.iterrows():
        cells = [
            (
                ""
                if isinstance(v, float) and np.isnan(v)
                else f"{v:.3g}"
                if isinstance(v, float)
                else str(v)
            )
            for v in r
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"
