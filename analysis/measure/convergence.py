"""Convergence tables: error against resolution per method, with the observed order.

For each method (the study's rows grouped by every spec key except the convergence
variable: operator, kernel, h_factor, ghosts, jitter, integrator, ...) the error ``e`` is
listed against the variable (``nx`` by default, or ``dt``) and the observed order ``p``
of e ~ s**p is fitted by least squares on log-log, with s = 1/nx (the particle spacing up
to a constant) or s = the dt actually used. ``order_<norm>`` fits every ok point;
``order_last_<norm>`` is the order between the two finest points, which shows a plateau
that a global fit averages away.

Rows whose status is not ``ok``, or whose error is not finite and positive, are kept out
of the fit and named in the ``note``.

Beside the errors, ``wall_s@<variable>=<v>`` is the wall time in seconds of the run at each
value (whatever its status: a run that is not ok took its time too; empty where the study
table has no ``wall_s``), so that accuracy can be weighed against cost.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import pandas as pd

from analysis.measure.keys import METHOD_KEYS, format_value
from analysis.measure.tables import is_result

VARIABLE_COLUMNS = {"nx": ("nx",), "dt": ("dt", "dt_used", "steps", "dt_safety")}
WALL = "wall_s"  # the wall-time columns: wall_s@nx=<v>


def fit_order(scale: Sequence[float], error: Sequence[float]) -> float:
    """Least-squares slope of log(error) against log(scale); NaN with fewer than 2 points."""
    s, e = np.asarray(scale, dtype=float), np.asarray(error, dtype=float)
    keep = np.isfinite(s) & np.isfinite(e) & (s > 0) & (e > 0)
    s, e = s[keep], e[keep]
    if len(np.unique(s)) < 2:
        return float("nan")
    slope, _ = np.polyfit(np.log(s), np.log(e), 1)
    return float(slope)


def method_columns(frame: pd.DataFrame, variable: str) -> list[str]:
    """The input columns that tell methods apart (everything but results and the variable)."""
    skip = set(VARIABLE_COLUMNS.get(variable, (variable,)))
    cols = [c for c in frame.columns if c not in skip and not is_result(c)]
    ordered = [c for c in METHOD_KEYS if c in cols] + [c for c in cols if c not in METHOD_KEYS]
    return ordered


def varying(frame: pd.DataFrame, columns: Sequence[str]) -> list[str]:
    """The columns among ``columns`` with more than one value in ``frame``."""
    return [c for c in columns if frame[c].astype(str).nunique(dropna=False) > 1]


def _scale(frame: pd.DataFrame, variable: str) -> pd.Series:
    if variable == "nx":
        return 1.0 / frame["nx"].astype(float)
    if variable == "dt":
        return frame["dt_used"].astype(float)
    return frame[variable].astype(float)


def convergence_table(
    frame: pd.DataFrame,
    variable: str = "nx",
    norm: str = "l2_rel",
    fit_norms: Sequence[str] = ("l2_rel", "linf"),
    shown: Sequence[str] = ("operator", "kernel", "h_factor", "ghosts", "jitter", "integrator"),
) -> pd.DataFrame:
    """One row per method: errors per value of ``variable``, fitted orders, notes."""
    if variable not in frame:
        raise KeyError(f"the study table has no column {variable!r}")
    fit_norms = [n for n in dict.fromkeys([norm, *fit_norms]) if n in frame]
    groups = method_columns(frame, variable)
    vary = varying(frame, groups)
    keep = [c for c in dict.fromkeys([*[c for c in shown if c in frame], *vary])]
    # only the columns read below: a study table has ~80, which every filter would copy
    used = [
        *keep,
        variable,
        *VARIABLE_COLUMNS.get(variable, ()),
        "status",
        "message",
        "wall_s",
        *fit_norms,
    ]
    frame = frame[[c for c in dict.fromkeys(used) if c in frame]]
    values = sorted(frame[variable].dropna().unique(), key=float)
    rows = []
    grouped = frame.groupby(vary, dropna=False, sort=False) if vary else [((), frame)]
    for _key, sub in grouped:
        sub = sub.copy()
        sub["_scale"] = _scale(sub, variable)
        sub = sub.sort_values("_scale", ascending=False)
        first = sub.iloc[0]
        row = {c: first[c] for c in keep}
        ok = sub[
            (sub["status"] == "ok")
            & np.isfinite(sub[norm].astype(float))
            & (sub[norm].astype(float) > 0)
        ]
        notes = []
        for _, r in sub.iterrows():
            label = f"{variable}={format_value(_as_written(r[variable]))}"
            if r["status"] != "ok":
                msg = f"{label}: {r['status']}"
                if isinstance(r.get("message"), str) and r["message"]:
                    msg += f" ({r['message']})"
                notes.append(msg + ", not fitted")
            elif r.name not in ok.index:
                notes.append(f"{label}: error not finite, not fitted")
        for v in values:
            match = sub[sub[variable] == v]
            row[f"{norm}@{variable}={format_value(_as_written(v))}"] = (
                float(match[norm].iloc[0]) if len(match) else float("nan")
            )
            if len(match) and match["status"].iloc[0] != "ok":
                row[f"{norm}@{variable}={format_value(_as_written(v))}"] = float("nan")
        if "wall_s" in sub:
            for v in values:
                match = pd.to_numeric(sub.loc[sub[variable] == v, "wall_s"], errors="coerce")
                row[f"{WALL}@{variable}={format_value(_as_written(v))}"] = (
                    float(match.iloc[0]) if len(match) else float("nan")
                )
        row["n_fitted"] = len(ok)
        for n in fit_norms:
            okn = ok[np.isfinite(ok[n].astype(float)) & (ok[n].astype(float) > 0)]
            row[f"order_{n}"] = fit_order(okn["_scale"], okn[n])
            tail = okn.tail(2)
            row[f"order_last_{n}"] = (
                fit_order(tail["_scale"], tail[n]) if len(tail) == 2 else float("nan")
            )
        if len(ok) < 2:
            notes.append("fewer than 2 ok points: no order")
        row["note"] = "; ".join(notes)
        rows.append(row)
    return pd.DataFrame(rows)


def _as_written(value):
    """A table cell as it was written in the spec (pandas reads 40 as 40.0 beside NaN)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return int(value)
    return value


def _fmt(value, column: str) -> str:
    if isinstance(value, (float, np.floating)):
        if not np.isfinite(value):
            return "–"
        if column.startswith("order"):
            return f"{value:.2f}"
        if column.startswith(f"{WALL}@"):
            return f"{value:.3g}"
        if "@" in column:
            return f"{value:.3e}"
        return f"{value:g}"
    return str(value).replace("|", "\\|")


def to_markdown(table: pd.DataFrame, title: str = "") -> str:
    """A GitHub-flavoured Markdown table; the notes listed below it."""
    cols = [c for c in table.columns if c != "note"]
    lines = [f"### {title}", ""] if title else []
    lines.append("| " + " | ".join(cols) + " |")
    lines.append("|" + "|".join("---" for _ in cols) + "|")
    for _, row in table.iterrows():
        lines.append("| " + " | ".join(_fmt(row[c], c) for c in cols) + " |")
    notes = [(i, n) for i, n in enumerate(table.get("note", [])) if isinstance(n, str) and n]
    if notes:
        lines += ["", "Notes (runs kept out of the fitted orders):", ""]
        lines += [f"- row {i + 1}: {n}" for i, n in notes]
    return "\n".join(lines) + "\n"


def write(table: pd.DataFrame, csv_path: str | Path, md_path: str | Path, title: str = "") -> None:
    for p in (csv_path, md_path):
        Path(p).parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(csv_path, index=False, float_format="%.6g")
    Path(md_path).write_text(to_markdown(table, title))
