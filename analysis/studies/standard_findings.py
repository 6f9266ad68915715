"""What the standard cases' tables (``analysis.studies.standard``) show, as data: per case
where each operator and kernel passes, the cheapest passing run and the runs of its size,
the quantities no run passes (with the observed order of their errors in nx and the nx it
would take to reach the tolerance), how far the operators' probe values differ, what an
operator misses that another passes, and what the reference check gives
(:func:`case_findings`); over the cases, which are passed at all and their cheapest runs
(:func:`passed_cases`, :func:`cheapest_runs`, read by the Key findings).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import pandas as pd

from analysis.studies.standard import SPH, configuration


def flags(values: pd.Series) -> pd.Series:
    """A column of verdicts as booleans: True, or the text 'true' in any case."""
    return values.map(lambda v: v if isinstance(v, bool) else str(v).strip().lower() == "true")


def sph_runs(summary: pd.DataFrame) -> pd.DataFrame:
    """The SPH runs of a case's summary, by operator (registry order), kernel, nx."""
    from sph.discretise.operators import OPERATORS

    runs = summary[summary["solver"] == SPH].copy()
    rank = {name: i for i, name in enumerate(OPERATORS)}
    runs["_op"] = runs["operator"].map(lambda o: rank.get(o, len(rank)))
    runs["nx"] = pd.to_numeric(runs["nx"], errors="coerce")
    return runs.sort_values(["_op", "kernel", "nx"], kind="stable").drop(columns="_op")


@dataclass(frozen=True)
class Run:
    """A run of a case: an SPH run (operator, kernel, nx) or a check (its run_id)."""

    solver: str
    run_id: str
    operator: str = ""
    kernel: str = ""
    nx: float = math.nan

    @classmethod
    def of(cls, row) -> "Run":
        run_id = str(row.get("run_id", ""))
        if row["solver"] != SPH:
            return cls(str(row["solver"]), run_id)
        return cls(SPH, run_id, row["operator"], row["kernel"], row["nx"])


def cheapest_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs marked cheapest (``standard.summary``: the passing run with the fewest
    particles, then pairs, then wall time)."""
    return runs[flags(runs["cheapest"])]


def passed_cases(summary: pd.DataFrame) -> tuple[list[str], list[str]]:
    """The cases passed by at least one SPH run whose pass holds at every finer nx
    (``passed_finer``) and those passed by none, each sorted."""
    passed = sph_runs(summary).groupby("case")["passed_finer"].apply(lambda p: flags(p).any())
    return sorted(passed[passed].index), sorted(passed[~passed].index)


@dataclass(frozen=True)
class Cheapest:
    """A case's cheapest passing run with its cost and worst quantity; ``same``: the other
    passing runs with as many particles and pairs, and their wall times' range."""

    case: str
    run: Run
    n_particles: float
    n_pairs: float
    wall_s: float
    worst_quantity: str
    worst_abs_error: float
    worst_tolerance: float
    unit: str
    same: tuple[Run, ...] = ()
    same_wall_s: tuple[float, float] | None = None


def _cheapest(row, rows: pd.DataFrame | None = None, same: pd.DataFrame | None = None) -> Cheapest:
    unit = ""
    if rows is not None:
        unit = rows[rows["quantity"] == row["worst_quantity"]]["unit"].iloc[0]
    walls = pd.to_numeric(same["wall_s"]) if same is not None and len(same) else None

    def number(key):
        return float(pd.to_numeric(row.get(key), errors="coerce"))

    return Cheapest(
        case=str(row["case"]),
        run=Run.of(row),
        n_particles=number("n_particles"),
        n_pairs=number("n_pairs"),
        wall_s=number("wall_s"),
        worst_quantity=str(row.get("worst_quantity", "")),
        worst_abs_error=number("worst_abs_error"),
        worst_tolerance=number("worst_tolerance"),
        unit=unit,
        same=tuple(Run.of(r) for _, r in same.iterrows()) if walls is not None else (),
        same_wall_s=(float(walls.min()), float(walls.max())) if walls is not None else None,
    )


def cases_cheapest(summary: pd.DataFrame) -> list[Cheapest]:
    """Every case's cheapest passing SPH run, in the order of the summary's cases."""
    return [
        _cheapest(r)
        for case in dict.fromkeys(summary["case"])
        for _, r in cheapest_runs(sph_runs(summary[summary["case"] == case])).iterrows()
    ]


@dataclass(frozen=True)
class PassGroup:
    """Operator / kernel pairs that pass the whole case alike: ``where`` 'none' (at no nx
    run, ``nx`` every nx run), 'from' (from ``nx`` on, every finer run too) or 'only' (at
    the nx of ``nx`` only)."""

    where: str
    nx: tuple[float, ...]
    pairs: tuple[str, ...]


@dataclass(frozen=True)
class Unpassed:
    """A quantity no SPH run passes: the run closest to its reference; the errors by nx of
    the closest run's operator and kernel, the order p between their two finest (e ~ nx^-p)
    and the nx at which that order would reach the tolerance, nx_2 (e_2 / tol)^(1/p)."""

    quantity: str
    computed: bool
    closest: Run | None = None
    value: float = math.nan
    reference: float = math.nan
    abs_error: float = math.nan
    tolerance: float = math.nan
    unit: str = ""
    series: tuple[tuple[float, float], ...] = ()
    order: float | None = None
    needed_nx: float | None = None


@dataclass(frozen=True)
class ProbeSpread:
    """Two operators' largest difference of probe values at the same kernel and nx, over
    ``runs`` kernel x nx pairs."""

    a: str
    b: str
    largest: float
    unit: str
    runs: int


@dataclass(frozen=True)
class MissedQuantity:
    quantity: str
    reference: float
    tolerance: float
    unit: str
    values: tuple[tuple[float, str, float], ...]  # (value, kernel, nx) by kernel, nx


@dataclass(frozen=True)
class OperatorMiss:
    """The quantities ``operator`` misses in every run while ``others`` pass them, and the
    largest of its errors on them (``worst``: abs_error, unit, quantity, kernel, nx)."""

    operator: str
    others: tuple[str, ...]
    n_quantities: int
    missed: tuple[MissedQuantity, ...]
    worst: tuple[float, str, str, str, float]


@dataclass(frozen=True)
class CheckVerdict:
    """The reference check at the probe points: passed, its worst quantity, the quantities
    it misses (quantity, abs_error, unit) and those it does not compute."""

    run_id: str
    passed: bool
    worst_quantity: str
    worst_abs_error: float
    unit: str
    misses: tuple[tuple[str, float, str], ...]
    skipped: tuple[str, ...]


@dataclass(frozen=True)
class CaseFindings:
    n_runs: int
    groups: tuple[PassGroup, ...] = ()
    cheapest: Cheapest | None = None
    unpassed: tuple[Unpassed, ...] = ()
    spreads: tuple[ProbeSpread, ...] = ()
    misses: tuple[OperatorMiss, ...] = ()
    checks: tuple[CheckVerdict, ...] = ()


def _groups(runs: pd.DataFrame) -> tuple[PassGroup, ...]:
    groups: dict[tuple, list[str]] = {}
    for (op, kernel), series in runs.groupby(["operator", "kernel"], sort=False):
        passed, nx = flags(series["passed"]).tolist(), tuple(series["nx"])  # by nx
        if not any(passed):
            key = ("none", nx)
        elif all(passed[passed.index(True) :]):
            key = ("from", (nx[passed.index(True)],))
        else:
            key = ("only", tuple(n for n, f in zip(nx, passed) if f))
        groups.setdefault(key, []).append(f"{op} / {kernel}")
    return tuple(PassGroup(w, nx, tuple(p)) for (w, nx), p in groups.items())


def _same_size(runs: pd.DataFrame, best) -> pd.DataFrame:
    return runs[
        flags(runs["passed_finer"])
        & (runs.index != best.name)
        & (pd.to_numeric(runs["n_particles"]) == float(best["n_particles"]))
        & (pd.to_numeric(runs["n_pairs"]) == float(best["n_pairs"]))
    ]


def _unpassed(sph_rows: pd.DataFrame, quantity: str) -> Unpassed:
    rows = sph_rows[(sph_rows["quantity"] == quantity) & sph_rows["abs_error"].notna()]
    if rows.empty:
        return Unpassed(quantity, computed=False)
    tol = float(rows["tolerance"].iloc[0])
    closest = rows.loc[rows["abs_error"].idxmin()]
    series = rows[
        (rows["operator"] == closest["operator"]) & (rows["kernel"] == closest["kernel"])
    ].sort_values("nx")
    order = needed = None
    if len(series) >= 2:
        (n1, n2), (e1, e2) = series["nx"].iloc[-2:], series["abs_error"].iloc[-2:]
        if 0 < e2 < e1 and n2 > n1:
            order = math.log(e1 / e2) / math.log(n2 / n1)
            needed = n2 * (e2 / tol) ** (1 / order)
    return Unpassed(
        quantity=quantity,
        computed=True,
        closest=Run.of(closest),
        value=float(closest["value"]),
        reference=float(closest["reference"]),
        abs_error=float(closest["abs_error"]),
        tolerance=tol,
        unit=str(rows["unit"].iloc[0]),
        series=tuple(zip(series["nx"], series["abs_error"])) if len(series) >= 2 else (),
        order=order,
        needed_nx=needed,
    )


def _spreads(sph_rows: pd.DataFrame) -> tuple[ProbeSpread, ...]:
    probes = sph_rows[sph_rows["kind"] == "probe"]
    wide = probes.pivot_table(
        index=["kernel", "nx", "quantity"], columns="operator", values="value", aggfunc="first"
    )
    ops, out = list(wide.columns), []
    for i, a in enumerate(ops):
        for b in ops[i + 1 :]:
            both = (wide[a] - wide[b]).abs().dropna()
            if len(both):
                runs = both.index.droplevel("quantity").unique()
                out.append(ProbeSpread(a, b, float(both.max()), probes["unit"].iloc[0], len(runs)))
    return tuple(out)


def _misses(sph_rows: pd.DataFrame, passable: set, n_quantities: int) -> tuple[OperatorMiss, ...]:
    out = []
    for op, orows in sph_rows[sph_rows["quantity"].isin(passable)].groupby("operator", sort=False):
        missed = orows.groupby("quantity", sort=False)["passed"].apply(lambda v: not flags(v).any())
        missed = list(missed.index[missed])
        if not missed:
            continue
        mrows = orows[orows["quantity"].isin(missed)]
        others = sorted(
            set(sph_rows[sph_rows["quantity"].isin(missed) & flags(sph_rows["passed"])]["operator"])
        )
        quantities = tuple(
            MissedQuantity(
                str(q),
                float(r["reference"].iloc[0]),
                float(r["tolerance"].iloc[0]),
                str(r["unit"].iloc[0]),
                tuple(
                    (float(v["value"]), str(v["kernel"]), v["nx"])
                    for _, v in r.sort_values(["kernel", "nx"]).iterrows()
                ),
            )
            for q, r in mrows.groupby("quantity", sort=False)
        )
        w = mrows.loc[mrows["abs_error"].idxmax()]
        worst = (
            float(w["abs_error"]),
            str(w["unit"]),
            str(w["quantity"]),
            str(w["kernel"]),
            w["nx"],
        )
        out.append(OperatorMiss(str(op), tuple(others), n_quantities, quantities, worst))
    return tuple(out)


def _finest_checks(summary: pd.DataFrame) -> pd.DataFrame:
    """The checks of ``summary``, of each a check solved at several sizes its finest alone:
    whether the set-up gives the published values is the finest solve's to say (the
    coarser ones are its work-precision line)."""
    checks = summary[summary["solver"] != SPH]
    size = pd.to_numeric(checks["nx"], errors="coerce").fillna(-1.0)
    line = checks["solver"].astype(str) + "|" + checks["run_id"].map(configuration)
    finest = size.groupby(line).transform("max")
    return checks[size == finest]


def _checks(rows: pd.DataFrame, summary: pd.DataFrame) -> tuple[CheckVerdict, ...]:
    out = []
    for c in _finest_checks(summary).itertuples(index=False):
        crow = rows[(rows["solver"] == c.solver) & (rows["run_id"] == c.run_id)]
        judged = crow[crow["passed"].notna()]
        if judged.empty:
            continue
        worst = judged.loc[pd.to_numeric(judged["abs_error"]).idxmax()]
        misses = judged[~judged["passed"].astype(bool)]
        out.append(
            CheckVerdict(
                run_id=str(c.run_id),
                passed=bool(c.passed),
                worst_quantity=str(worst["quantity"]),
                worst_abs_error=float(worst["abs_error"]),
                unit=str(worst["unit"]),
                misses=tuple(
                    (str(r["quantity"]), float(r["abs_error"]), str(r["unit"]))
                    for _, r in misses.iterrows()
                ),
                skipped=tuple(crow[crow["passed"].isna()]["quantity"].tolist()),
            )
        )
    return tuple(out)


def case_findings(rows: pd.DataFrame, summary: pd.DataFrame) -> CaseFindings:
    """The findings of one case from its long table ``rows`` and its ``summary``
    (``standard.standard_table``, ``standard.summary``); the probe spreads only when no
    run passes the whole case (are the misses the same whatever the operator?)."""
    runs = sph_runs(summary)
    if runs.empty:
        return CaseFindings(n_runs=0)
    best = cheapest_runs(runs)
    cheapest = None
    if len(best):
        b = best.iloc[0]
        same = _same_size(runs, b)
        cheapest = _cheapest(b, rows, same if len(same) else None)
    sph_rows = rows[rows["solver"] == SPH].copy()
    sph_rows["nx"] = pd.to_numeric(sph_rows["nx"], errors="coerce")
    sph_rows["abs_error"] = pd.to_numeric(sph_rows["abs_error"], errors="coerce")
    passed_by = sph_rows.groupby("quantity", sort=False)["passed"].apply(lambda v: flags(v).any())
    return CaseFindings(
        n_runs=len(runs),
        groups=_groups(runs),
        cheapest=cheapest,
        unpassed=tuple(_unpassed(sph_rows, q) for q in passed_by.index[~passed_by]),
        spreads=_spreads(sph_rows) if cheapest is None else (),
        misses=_misses(sph_rows, set(passed_by.index[passed_by]), len(passed_by)),
        checks=_checks(rows, summary),
    )


@dataclass(frozen=True)
class CaseOperators:
    """The operators that ran on a case; those the registry bars from it (constant
    conductivity only, on a varying conductivity) with the ones it allows there; the rest."""

    ran: tuple[str, ...]
    barred: tuple[str, ...] = ()
    allowed: tuple[str, ...] = ()
    others: tuple[str, ...] = ()


def case_operators(problem: Mapping | None, runs: pd.DataFrame) -> CaseOperators:
    """Which operators ran on the case, and why the others did not, from the registry."""
    from sph.discretise.operators import OPERATORS
    from sph.problem.errors import SpecError

    ran = tuple(dict.fromkeys(runs["operator"]))
    rest = [o for o in OPERATORS if o not in ran]
    varying = False
    if problem and rest:
        try:
            from sph import parse_problem

            varying = parse_problem(problem).conductivity.constant is None
        except SpecError:
            pass
    barred = tuple(o for o in rest if varying and OPERATORS[o].constant_conductivity)
    allowed = tuple(o.name for o in OPERATORS.entries() if not o.constant_conductivity)
    return CaseOperators(
        ran, barred, allowed if barred else (), tuple(o for o in rest if o not in barred)
    )
