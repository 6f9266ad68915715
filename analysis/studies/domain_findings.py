"""The orders of the studies on domains beyond boxes, as data: a row per method (operator x
wall treatment x particle distribution) of their convergence tables (:func:`domain_orders`),
per operator the range of its fitted orders with the combinations at either end, those that
gave no order and the steps up in a falling series (:func:`operator_orders`), the operators
whose errors coincide (:func:`same_errors`), and a re-entrant corner's orders against the
theory's (:func:`corner_orders`); :func:`findings` gives the first two in order.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Mapping, Sequence

import pandas as pd

SAME_ERRORS = 0.01  # two operators whose errors agree to 1 % at every resolution "coincide"


def distribution_text(particles, jitter) -> str:
    """'lattice', 'lattice + jitter 0.1', 'relaxed': a particle distribution by name
    (docs/run-spec.md, Domains: particles, jitter)."""
    name = (
        "lattice"
        if particles in (None, "") or (isinstance(particles, float) and math.isnan(particles))
        else str(particles)
    )
    try:
        j = float(jitter)
    except (TypeError, ValueError):
        j = 0.0
    return f"{name} + jitter {j:g}" if j and math.isfinite(j) else name


def not_ok_text(note, variable: str = "nx") -> str:
    """'diverged at nx = 16, 32, 64' from a convergence note (the runs kept out of the fit)."""
    if not isinstance(note, str):
        return ""
    found: dict[str, list[str]] = {}
    for value, status in re.findall(rf"(?:^|; ){re.escape(variable)}=([^:;]+): (\w+)", note):
        found.setdefault(status, []).append(value)
    return "; ".join(f"{status} at {variable} = {', '.join(v)}" for status, v in found.items())


def resolution(column: str) -> float:
    """The value of 'l2_rel@nx=24': 24.0."""
    try:
        return float(column.rsplit("=", 1)[1])
    except (IndexError, ValueError):
        return math.inf


def domain_orders(studies: Sequence[str], settings: Mapping, parts: Mapping) -> pd.DataFrame:
    """A row per method of the listed studies' convergence tables: study, problem, operator,
    ghosts, distribution, the error at the finest resolution, the fitted orders of the
    study's norm and of linf (all points, and the two finest) and the runs not ok."""
    rows = []
    for study in studies:
        part, setting = parts.get(study) or {}, settings.get(study) or {}
        conv, table = part.get("convergence"), part.get("table")
        if conv is None or not len(conv):
            continue
        convergence = setting.get("convergence") or {}
        variable, norm = convergence.get("variable", "nx"), convergence.get("norm", "l2_rel")
        columns = [c for c in conv.columns if c.startswith(f"{norm}@{variable}=")]
        values = [float(c.split("=", 1)[1]) for c in columns]
        for _, row in conv.iterrows():

            def value(key, default=None):
                if key in row.index:
                    return row[key]
                if table is not None and key in table and table[key].astype(str).nunique() == 1:
                    return table[key].iloc[0]
                return default

            errors = [(v, float(row[c])) for v, c in zip(values, columns) if pd.notna(row[c])]
            finest = max(errors) if errors else (float("nan"), float("nan"))
            out = {
                "study": study,
                "problem": setting.get("problem"),
                "operator": value("operator", "–"),
                "ghosts": value("ghosts", "mirror"),
                "distribution": distribution_text(
                    value("particles", "lattice"), value("jitter", 0)
                ),
                "n_fitted": row.get("n_fitted"),
                "norm": norm,
                "variable": variable,
                f"finest {variable}": finest[0],
                f"{norm} at finest": finest[1],
            }
            out.update({c: row[c] for c in columns})
            for name in dict.fromkeys([norm, "l2", "linf"]):
                for kind in ("order", "order_last"):
                    key = f"{kind}_{name}"
                    if key in row.index:
                        out[key] = row[key]
            for key in [c for c in row.index if c.startswith("order_") and "_vs_" in c]:
                out[key] = row[key]
            out["not ok"] = not_ok_text(row.get("note"), variable)
            rows.append(out)
    return pd.DataFrame(rows)


def sort_methods(rows: pd.DataFrame) -> pd.DataFrame:
    """Rows by operator (registry order), wall treatment (registry order), distribution
    (lattice, jittered, relaxed)."""
    from sph.discretise.ghosts import GHOSTS
    from sph.discretise.operators import OPERATORS

    ops, ghosts = {n: i for i, n in enumerate(OPERATORS)}, {n: i for i, n in enumerate(GHOSTS)}
    key = pd.DataFrame(
        {
            "op": rows["operator"].map(lambda o: ops.get(o, len(ops))),
            "ghosts": rows["ghosts"].map(lambda g: ghosts.get(g, len(ghosts))),
            "relaxed": rows["distribution"].astype(str).str.startswith("relaxed"),
            "dist": rows["distribution"].astype(str),
        },
        index=rows.index,
    )
    return rows.loc[key.sort_values(["op", "ghosts", "relaxed", "dist"], kind="stable").index]


Method = tuple[str, str]  # (wall treatment, distribution)


@dataclass(frozen=True)
class Range:
    """The lowest and the highest value of a column over ``n`` methods, with theirs."""

    lo: float
    lo_method: Method
    hi: float
    hi_method: Method
    n: int


def value_range(rows: pd.DataFrame, column: str) -> Range | None:
    """The range of ``column`` over the rows where it is a number; None where it is none."""
    rows = rows[pd.to_numeric(rows[column], errors="coerce").notna()]
    if rows.empty:
        return None
    rows = rows.assign(_v=pd.to_numeric(rows[column])).sort_values("_v")
    lo, hi = rows.iloc[0], rows.iloc[-1]
    return Range(
        float(lo["_v"]),
        (lo["ghosts"], lo["distribution"]),
        float(hi["_v"]),
        (hi["ghosts"], hi["distribution"]),
        len(rows),
    )


@dataclass(frozen=True)
class OperatorOrders:
    """One operator's fitted orders over its methods: the range in ``norm`` (and in linf
    when the rows have it), the error at the finest resolution (lowest, highest), the
    methods with no order and why, the steps up of a falling series ((method, (nx, e)
    before, (nx, e) after)), and the methods fitted without some runs."""

    operator: str
    norm: str
    n_methods: int
    n_fitted: int
    order: Range | None
    linf: Range | None
    has_linf: bool
    finest: float | None = None
    finest_errors: tuple[float, float] | None = None
    unfitted: tuple[tuple[Method, str], ...] = ()
    rising: tuple[tuple[Method, tuple[float, float], tuple[float, float]], ...] = ()
    partly: tuple[tuple[Method, str], ...] = ()


def _orders(rows: pd.DataFrame, column: str) -> pd.Series:
    if column not in rows:
        return pd.Series(math.nan, index=rows.index)
    return pd.to_numeric(rows[column], errors="coerce")


def operator_orders(rows: pd.DataFrame) -> list[OperatorOrders]:
    """Per operator of one problem's rows (:func:`domain_orders`)."""
    if rows.empty:
        return []
    norm, variable = rows["norm"].iloc[0], rows["variable"].iloc[0]
    out = []
    for operator, op_rows in rows.groupby("operator", sort=False):
        fitted = op_rows[_orders(op_rows, f"order_{norm}").notna()]
        finest = errors = None
        if len(fitted):
            values = pd.to_numeric(fitted[f"{norm} at finest"], errors="coerce").dropna()
            if len(values):
                finest = float(fitted[f"finest {variable}"].max())
                errors = (float(values.min()), float(values.max()))
        rising = []
        for _, r in fitted[_orders(fitted, f"order_{norm}") > 0].iterrows():
            series = sorted(
                (resolution(c), float(r[c]))
                for c in r.index
                if c.startswith(f"{norm}@") and pd.notna(r[c])
            )
            method = (r["ghosts"], r["distribution"])
            rising += [(method, a, b) for a, b in zip(series, series[1:]) if b[1] > a[1]]
        unfitted = op_rows[~op_rows.index.isin(fitted.index)]
        partly = fitted[fitted["not ok"].astype(bool)]
        out.append(
            OperatorOrders(
                operator=str(operator),
                norm=norm,
                n_methods=len(op_rows),
                n_fitted=len(fitted),
                order=value_range(fitted, f"order_{norm}") if len(fitted) else None,
                linf=value_range(fitted, "order_linf") if "order_linf" in fitted else None,
                has_linf="order_linf" in fitted,
                finest=finest,
                finest_errors=errors,
                unfitted=tuple(
                    ((r["ghosts"], r["distribution"]), r["not ok"]) for _, r in unfitted.iterrows()
                ),
                rising=tuple(rising),
                partly=tuple(
                    ((r["ghosts"], r["distribution"]), r["not ok"]) for _, r in partly.iterrows()
                ),
            )
        )
    return out


@dataclass(frozen=True)
class SameErrors:
    """Two operators whose errors in ``norm`` coincide within ``SAME_ERRORS`` at every
    resolution, per method where they do, with the largest relative difference there."""

    a: str
    b: str
    norm: str
    where: tuple[tuple[Method, float], ...]


def same_errors(rows: pd.DataFrame) -> list[SameErrors]:
    """The operators whose errors coincide in the same wall treatment and distribution."""
    if rows.empty:
        return []
    norm = rows["norm"].iloc[0]
    columns = [c for c in rows.columns if c.startswith(f"{norm}@")]
    if not columns:
        return []
    found: dict[tuple[str, str], list] = {}
    for (ghosts, distribution), group in rows.groupby(["ghosts", "distribution"], sort=False):
        ops = [r for _, r in group.iterrows()]
        for i, a in enumerate(ops):
            for b in ops[i + 1 :]:
                ea = pd.to_numeric(a[columns], errors="coerce").astype(float)
                eb = pd.to_numeric(b[columns], errors="coerce").astype(float)
                both = ea.notna() & eb.notna() & (ea > 0)
                if both.sum() < 2:
                    continue
                diff = float(((ea[both] - eb[both]).abs() / ea[both]).max())
                if diff <= SAME_ERRORS:
                    found.setdefault((a["operator"], b["operator"]), []).append(
                        ((ghosts, distribution), diff)
                    )
    return [SameErrors(a, b, norm, tuple(where)) for (a, b), where in found.items()]


def findings(rows: pd.DataFrame) -> list:
    """One problem's findings: per operator its orders, then the operators that coincide."""
    return [*operator_orders(rows), *same_errors(rows)]


@dataclass(frozen=True)
class CornerMethod:
    """A method's fitted orders in linf and L2 (None where it has no order)."""

    operator: str
    ghosts: str
    linf: float | None
    l2: float | None
    not_ok: str = ""


@dataclass(frozen=True)
class CornerOrders:
    """A re-entrant corner of interior angle omega (degrees): the solution behaves as
    r^lambda near it, lambda = pi / omega, so on uniform resolution the error falls at best
    as h^lambda pointwise and h^(2 lambda) in L2 (Strang & Fix 1973, ch. 8); the measured
    orders against the study's reference (``l2``: the column of the L2 order) and against
    each further reference (``versus``: method -> methods with both orders)."""

    angle: float
    lam: float
    l2: str
    measured: tuple[CornerMethod, ...]
    versus: tuple[tuple[str, tuple[CornerMethod, ...]], ...]


def _finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def corner_orders(rows: pd.DataFrame, angle: float) -> CornerOrders:
    """The corner's measured orders beside the theory's (:class:`CornerOrders`)."""
    l2 = "order_l2" if "order_l2" in rows else f"order_{rows['norm'].iloc[0]}"

    def method(r, linf, l2_value):
        both = _finite(linf) and _finite(l2_value)
        return CornerMethod(
            r["operator"],
            r["ghosts"],
            float(linf) if both else None,
            float(l2_value) if both else None,
            r.get("not ok") if isinstance(r.get("not ok"), str) else "",
        )

    measured = tuple(method(r, r.get("order_linf"), r.get(l2)) for _, r in rows.iterrows())
    names = sorted(
        {c.rsplit("_vs_", 1)[1] for c in rows.columns if c.startswith("order_") and "_vs_" in c}
    )
    versus = []
    for name in names:
        pairs = tuple(
            m
            for _, r in rows.iterrows()
            if (m := method(r, r.get(f"order_linf_vs_{name}"), r.get(f"order_l2_vs_{name}"))).l2
            is not None
        )
        if pairs:
            versus.append((name, pairs))
    return CornerOrders(float(angle), 180.0 / float(angle), l2, measured, tuple(versus))
