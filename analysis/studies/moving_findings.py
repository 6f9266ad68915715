"""The studies of particles carried by a flow, as data: a row per method (operator x kernel x
shifting x initial distribution) of their convergence tables with the heat drift and the
disorder the method ended with (:func:`moving_orders`), and per flow what the rows say
(:func:`flow_findings`): the most accurate method at the finest resolution and its order,
the methods that failed, the heat the conservative methods kept and what shifting did
to the disorder and to the heat.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import pandas as pd

from analysis.studies.domain_findings import domain_orders

METHOD_KEYS = ("operator", "kernel", "shifting", "jitter")


def _method_value(conv_row: pd.Series, table: pd.DataFrame | None, key: str, default):
    """A method key of a convergence row, or the study's one value of it."""
    if key in conv_row.index and pd.notna(conv_row[key]):
        return conv_row[key]
    if table is not None and key in table and table[key].astype(str).nunique() == 1:
        return table[key].iloc[0]
    return default


def moving_orders(studies: Sequence[str], settings: Mapping, parts: Mapping) -> pd.DataFrame:
    """The rows of ``domain_orders`` (errors per nx, fitted orders, runs not ok) for the
    moving studies, each with its ``kernel`` and ``shifting``, the largest |heat_drift|
    over its ok runs and ``disorder_sum`` at its finest ok run."""
    rows = domain_orders(studies, settings, parts)
    if rows.empty:
        return rows
    extra = []
    for study in dict.fromkeys(rows["study"]):
        part = parts.get(study) or {}
        conv, table = part["convergence"], part.get("table")
        for _, conv_row in conv.iterrows():
            method = {
                key: _method_value(conv_row, table, key, default)
                for key, default in zip(METHOD_KEYS, ("–", "cubic_spline", "none", 0.0))
            }
            runs = table
            if table is not None:
                for key, value in method.items():
                    if key in table:
                        runs = runs[runs[key].astype(str) == str(value)]
            drift = disorder = math.nan
            ok = runs[runs["status"] == "ok"] if runs is not None and "status" in runs else runs
            if ok is not None and len(ok):
                drift = float(pd.to_numeric(ok["heat_drift"], errors="coerce").abs().max())
                finest = ok.loc[pd.to_numeric(ok["nx"], errors="coerce").idxmax()]
                disorder = float(pd.to_numeric(finest.get("disorder_sum"), errors="coerce"))
            extra.append(
                {
                    "kernel": method["kernel"],
                    "shifting": method["shifting"],
                    "heat drift": drift,
                    "disorder at finest": disorder,
                }
            )
    return pd.concat([rows.reset_index(drop=True), pd.DataFrame(extra)], axis=1)


@dataclass(frozen=True)
class MethodError:
    """A method and its error at the finest resolution, with its fitted order."""

    operator: str
    kernel: str
    shifting: str
    distribution: str
    error: float
    nx: float
    order: float


@dataclass(frozen=True)
class FlowFindings:
    """What one flow's rows say: the most accurate method, the methods that failed (and
    how), the largest heat drift of the methods without shifting and of those with it,
    and the disorder at the finest resolution without and with shifting (largest)."""

    problem: str
    norm: str
    best: MethodError | None
    failed: tuple[tuple[str, str, str], ...]  # (operator, shifting, not ok)
    drift_plain: float
    drift_shifted: float
    disorder_plain: float
    disorder_shifted: float


def _largest(values: pd.Series) -> float:
    values = pd.to_numeric(values, errors="coerce").dropna()
    return float(values.max()) if len(values) else math.nan


def flow_findings(rows: pd.DataFrame) -> FlowFindings:
    """The findings of one problem's rows (:func:`moving_orders`)."""
    norm, variable = rows["norm"].iloc[0], rows["variable"].iloc[0]
    error_column = f"{norm} at finest"
    errors = pd.to_numeric(rows[error_column], errors="coerce")
    best = None
    if errors.notna().any():
        # the most accurate at the finest resolution any method reached
        top = pd.to_numeric(rows[f"finest {variable}"], errors="coerce")
        at_top = rows[(top == top.max()) & errors.notna()]
        r = at_top.loc[pd.to_numeric(at_top[error_column]).idxmin()]
        order = pd.to_numeric(pd.Series([r.get(f"order_{norm}")]), errors="coerce").iloc[0]
        best = MethodError(
            str(r["operator"]),
            str(r["kernel"]),
            str(r["shifting"]),
            str(r["distribution"]),
            float(r[error_column]),
            float(r[f"finest {variable}"]),
            float(order),
        )
    failed = tuple(
        (str(r["operator"]), str(r["shifting"]), str(r["not ok"]))
        for _, r in rows.iterrows()
        if isinstance(r["not ok"], str) and r["not ok"]
    )
    plain = rows["shifting"].astype(str) == "none"
    return FlowFindings(
        problem=str(rows["problem"].iloc[0]),
        norm=str(norm),
        best=best,
        failed=failed,
        drift_plain=_largest(rows.loc[plain, "heat drift"].abs()),
        drift_shifted=_largest(rows.loc[~plain, "heat drift"].abs()),
        disorder_plain=_largest(rows.loc[plain, "disorder at finest"]),
        disorder_shifted=_largest(rows.loc[~plain, "disorder at finest"]),
    )
