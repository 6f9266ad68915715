"""The report's Key findings: the main results as data read from the tables (the
scorecard, the verdicts, the symbols against the runs, the claims, the standard cases, or
a user's own studies), never typed in.

:func:`key_findings` returns them in order, each a dataclass of its numbers; each is left
out when the table it reads was not built, so a user's config without the default extras
(scorecard, symbols, standard cases) gets the findings of its own studies
(:func:`study_results`: per study the method that converges fastest, the others' orders,
the runs that are not ok). The standard cases' part is that of
``analysis.studies.standard_findings``; the trade-offs read the verdicts
(``analysis.studies.verdicts``) and the scorecard.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from typing import Mapping

import pandas as pd

from analysis.studies import pair_rules, stefan
from analysis.studies.claims import select
from analysis.studies.standard_findings import Cheapest, cases_cheapest, passed_cases
from analysis.studies.verdicts import HEAT_TOL, RECOMMENDED, Verdicts

LOSSY = HEAT_TOL  # a relative heat drift above this: heat is not conserved
STALLS = 1.0  # a lattice order below this: the error does not fall (scorecard min_order)


def _number(value) -> float:
    v = pd.to_numeric(value, errors="coerce")
    return float(v) if pd.notna(v) else math.nan


@dataclass(frozen=True)
class Ranked:
    """The scorecard's first row of ``n_pairs``: its orders on the lattice and on jittered
    particles, its lattice bias and the standard cases and geometry studies it passed
    ("p / n", or '' where not measured)."""

    n_pairs: int
    operator: str
    kernel: str
    order_lattice: float
    order_jitter: float
    bias: float
    standard_passed: str
    geometry_passed: str


@dataclass(frozen=True)
class NoHeat:
    """An operator of high order whose heat content drifts on insulated walls."""

    operator: str
    order: float
    drift: float


@dataclass(frozen=True)
class Biased:
    """A conservative operator (heat kept to ``drift``) whose lattice bias stalls it."""

    operator: str
    drift: float
    bias: float
    order: float


@dataclass(frozen=True)
class Diverges:
    """A situation in which an otherwise recommended operator grows or fails (``status``
    at ``nx`` in ``study``), and where the same operator is recommended instead
    (situation label, order)."""

    operator: str
    situations: tuple[str, ...]
    study: str
    status: str
    nx: tuple[float, ...]
    instead: tuple[tuple[str, float], ...]


@dataclass(frozen=True)
class TradeOffs:
    """The trade-offs together: what the best operators give up."""

    items: tuple[NoHeat | Biased | Diverges, ...]


@dataclass(frozen=True)
class Stalls:
    """The other operators with the first-ranked kernel whose lattice order is below
    STALLS: (operator, order, lattice bias)."""

    stalls: tuple[tuple[str, float, float], ...]


@dataclass(frozen=True)
class GrowingPairs:
    """The operator x kernel pairs with growing modes on the lattice at some h / dx: per
    operator the kernels with them, and with ``kernel`` (the first-ranked one) the
    smallest h / dx at which it grows (NaN: not with that kernel)."""

    n_pairs: int
    kernel: str
    default_h: float
    operators: tuple[tuple[str, int, int, float], ...]  # operator, kernels growing, of, first h


@dataclass(frozen=True)
class SymbolRuns:
    """The runs on a lattice that grew (operator_unstable or diverged) where the symbol has
    a growing mode and where it has none, and the studies of the latter."""

    grew_growing: int
    runs_growing: int
    grew_stable: int
    runs_stable: int
    where: tuple[str, ...]


@dataclass(frozen=True)
class ClaimCounts:
    """The claims' verdicts counted per case over the claims evaluated (a verdict other
    than 'not evaluated' in some case), the claims refuted even done right, and how many
    were not evaluated at all."""

    n_claims: int
    as_printed: dict
    done_right: dict
    refuted: tuple[str, ...]
    not_evaluated: int = 0


@dataclass(frozen=True)
class StandardPassed:
    """The standard cases passed by at least one SPH run, and those passed by none."""

    passed: tuple[str, ...]
    failed: tuple[str, ...]


@dataclass(frozen=True)
class CheapestRuns:
    """Every standard case's cheapest passing run."""

    runs: tuple[Cheapest, ...]


@dataclass(frozen=True)
class StudyResult:
    """One study of a user's config: the method that converges fastest (its label, order
    and error at the finest nx), the other methods' (label, order), the methods with no
    order, and the runs that are not ok ((label, status, nx))."""

    study: str
    norm: str
    best: str
    order: float
    error: float
    finest: float
    others: tuple[tuple[str, float], ...]
    unfitted: tuple[str, ...]
    n_runs: int
    not_ok: tuple[tuple[str, str, tuple[str, ...]], ...]


def _first_h(ranges) -> float:
    """The smallest h / dx of the scorecard's growing_h ('1.4-1.5, 1.75-1.8'): 1.4."""
    found = re.findall(r"\d+(?:\.\d+)?", str(ranges))
    return float(found[0]) if found else math.nan


def scorecard_findings(card: pd.DataFrame, default_h: float = 1.2) -> list:
    """The first-ranked pair, the operators that stall with its kernel, the pairs with
    growing modes."""
    best = card.iloc[0]
    out: list = [
        Ranked(
            len(card),
            str(best.operator),
            str(best.kernel),
            _number(best.order_lattice),
            _number(best.order_jitter),
            _number(best.bias),
            "" if pd.isna(best.standard_passed) else str(best.standard_passed),
            "" if pd.isna(best.geometry_passed) else str(best.geometry_passed),
        )
    ]
    same = card[card["kernel"] == best.kernel].set_index("operator")
    stalls = tuple(
        (str(op), _number(same.loc[op, "order_lattice"]), _number(same.loc[op, "bias"]))
        for op in same.index
        if op != best.operator and _number(same.loc[op, "order_lattice"]) < STALLS
    )
    if stalls:
        out.append(Stalls(stalls))
    growing_h = card["growing_h"].fillna("").astype(str)
    growing = card[growing_h.ne("none") & growing_h.ne("")]
    if len(growing):
        operators = []
        for op in dict.fromkeys(growing["operator"]):
            mine = growing[growing["operator"] == op]
            with_kernel = mine[mine["kernel"] == best.kernel]
            operators.append(
                (
                    str(op),
                    len(mine),
                    int((card["operator"] == op).sum()),
                    _first_h(with_kernel["growing_h"].iloc[0]) if len(with_kernel) else math.nan,
                )
            )
        out.append(GrowingPairs(len(card), str(best.kernel), default_h, tuple(operators)))
    return out


def trade_offs(card: pd.DataFrame | None, table: Verdicts | None) -> TradeOffs | None:
    """What the best operators give up: the first-ranked operator's heat drift, the
    conservative operators that stall on their lattice bias, and the situations in which
    an operator recommended elsewhere grows (read from the verdicts)."""
    items: list = []
    if card is not None and len(card):
        best = card.iloc[0]
        kernel = best.kernel
        drift = _number(best.heat_drift)
        if drift > LOSSY:
            items.append(NoHeat(str(best.operator), _number(best.order_lattice), drift))
        from sph.discretise.operators import OPERATORS

        same = card[card["kernel"] == kernel]
        for r in same.itertuples():
            entry = OPERATORS[r.operator] if r.operator in OPERATORS else None
            if (
                entry is not None
                and entry.conservative
                and _number(r.heat_drift) <= LOSSY
                and _number(r.order_lattice) < STALLS
            ):
                items.append(
                    Biased(
                        str(r.operator),
                        _number(r.heat_drift),
                        _number(r.bias),
                        _number(r.order_lattice),
                    )
                )
    if table is not None:
        placed = [row for row in table.rows if " / " in row.key]  # wall x distribution
        for operator in table.operators:
            if not any(row.cells[operator].verdict == RECOMMENDED for row in placed):
                continue
            grows = [
                (row, row.cells[operator])
                for row in placed
                if row.cells[operator].why == "not_ok" and row.cells[operator].failures
            ]
            for (status, nx, study), group in _by_failure(grows).items():
                walls = {row.key.split(" / ")[0] for row, _c in group}
                instead = tuple(
                    (other.phrase, other.cells[operator].order)
                    for other in placed
                    if other.key.split(" / ")[0] in walls
                    and other.cells[operator].verdict == RECOMMENDED
                )
                items.append(
                    Diverges(
                        operator,
                        tuple(row.phrase for row, _c in group),
                        study,
                        status,
                        nx,
                        instead,
                    )
                )
    return TradeOffs(tuple(items)) if items else None


def _by_failure(grows) -> dict:
    """The cells that grew, grouped by their first failure (status, nx, study)."""
    out: dict = {}
    for row, cell in grows:
        out.setdefault(cell.failures[0], []).append((row, cell))
    return out


def claim_counts(claims: pd.DataFrame) -> ClaimCounts | None:
    """The verdicts of the claims evaluated in some case; None when none was."""
    cases = ("as_printed", "done_right")
    evaluated = claims[(claims[[f"{c}_verdict" for c in cases]] != "not evaluated").any(axis=1)]
    if evaluated.empty:
        return None
    counts = {c: evaluated[f"{c}_verdict"].value_counts().to_dict() for c in cases}
    refuted = evaluated[evaluated["done_right_verdict"] == "refuted"]
    return ClaimCounts(
        len(evaluated),
        counts["as_printed"],
        counts["done_right"],
        tuple(refuted["claim"].astype(str)),
        len(claims) - len(evaluated),
    )


def standard_passed(summary: pd.DataFrame) -> list:
    """Which standard cases some SPH run passes, and the cheapest passing runs."""
    yes, no = passed_cases(summary)
    out: list = [StandardPassed(tuple(yes), tuple(no))]
    cheapest = cases_cheapest(summary)
    if cheapest:
        out.append(CheapestRuns(tuple(cheapest)))
    return out


def symbol_run_counts(runs: pd.DataFrame) -> SymbolRuns:
    growing = runs["growing"].astype(bool)
    grown, stable = runs[growing], runs[~growing]
    return SymbolRuns(
        int(grown["grew"].sum()),
        int(grown["runs"].sum()),
        int(stable["grew"].sum()),
        int(stable["runs"].sum()),
        tuple(sorted(set(stable.loc[stable["grew"] > 0, "study"]))),
    )


def _plain(value) -> str:
    """16.0 -> '16', 0.1 -> '0.1', text as it is."""
    v = pd.to_numeric(value, errors="coerce")
    if isinstance(value, str) or pd.isna(v):
        return str(value)
    return f"{float(v):g}"


def _label(row: pd.Series, columns) -> str:
    """'corrected (jitter 0.1)': the operator, then the other varying settings."""
    head = str(row["operator"]) if "operator" in columns else ""
    rest = ", ".join(f"{c} {_plain(row[c])}" for c in columns if c != "operator")
    if head and rest:
        return f"{head} ({rest})"
    return head or rest or "the study's method"


def study_results(studies: Mapping[str, Mapping], parts: Mapping[str, Mapping]) -> list:
    """Per study with a convergence table in nx (module docstring)."""
    out = []
    for name, study in studies.items():
        part = parts.get(name) or {}
        conv, table = part.get("convergence"), part.get("table")
        settings = study.get("convergence") or {}
        variable, norm = settings.get("variable", "nx"), settings.get("norm", "l2_rel")
        if conv is None or not len(conv) or variable != "nx":
            continue
        lead = [
            c
            for c in conv.columns
            if "@" not in c and not c.startswith("order") and c not in ("n_fitted", "note")
        ]
        varying = [c for c in lead if conv[c].astype(str).nunique(dropna=False) > 1]
        labels = [_label(r, varying) for _, r in conv.iterrows()]
        orders = pd.to_numeric(conv.get(f"order_{norm}"), errors="coerce")
        errors = [c for c in conv.columns if c.startswith(f"{norm}@{variable}=")]
        fitted = [i for i in range(len(conv)) if pd.notna(orders.iloc[i])]
        not_ok: list = []
        n_runs = 0
        if table is not None and "status" in table:
            n_runs = len(table)
            bad = table[table["status"] != "ok"]
            for i, (_, row) in enumerate(conv.iterrows()):
                match = {c: row[c] for c in lead if pd.notna(row[c]) and c in bad}

                mine = select(bad, match) if len(bad) else bad
                for status, group in mine.groupby("status", sort=False):
                    nx = tuple(_plain(v) for v in sorted(pd.to_numeric(group[variable])))
                    not_ok.append((labels[i], str(status), nx))
        if not fitted:
            out.append(
                StudyResult(
                    name,
                    norm,
                    "",
                    math.nan,
                    math.nan,
                    math.nan,
                    (),
                    tuple(labels),
                    n_runs,
                    tuple(not_ok),
                )
            )
            continue
        best = max(
            fitted, key=lambda i: (round(orders.iloc[i], 1), -_finest(conv.iloc[i], errors)[1])
        )
        finest, error = _finest(conv.iloc[best], errors)
        out.append(
            StudyResult(
                name,
                norm,
                labels[best],
                float(orders.iloc[best]),
                error,
                finest,
                tuple((labels[i], float(orders.iloc[i])) for i in fitted if i != best),
                tuple(labels[i] for i in range(len(conv)) if i not in fitted),
                n_runs,
                tuple(not_ok),
            )
        )
    return out


def _finest(row: pd.Series, errors) -> tuple[float, float]:
    values = [(float(c.split("=", 1)[1]), float(row[c])) for c in errors if pd.notna(row[c])]
    return max(values) if values else (math.nan, math.inf)


@dataclass(frozen=True)
class OnFlow:
    """The scorecard's orders on particles a flow disordered (``order_flow``), best first,
    each with its heat drift there: (operator, kernel, order, drift)."""

    rows: tuple[tuple[str, str, float, float], ...]


def on_flow(scorecard: pd.DataFrame) -> OnFlow | None:
    """The measured ``order_flow`` rows of the scorecard, best first; None without any."""
    if "order_flow" not in scorecard:
        return None
    rows = scorecard[pd.to_numeric(scorecard["order_flow"], errors="coerce").notna()]
    if rows.empty:
        return None
    rows = rows.sort_values("order_flow", ascending=False)
    return OnFlow(
        tuple(
            (
                str(r["operator"]),
                str(r["kernel"]),
                float(r["order_flow"]),
                float(r["heat_drift_flow"]),
            )
            for _, r in rows.iterrows()
        )
    )


@dataclass(frozen=True)
class NonlinearChoice:
    """The nonlinear studies in one finding: per operator the pair rule to use on a
    conductivity of T (``pair_rules.RuleChoice``), and per operator the smallest and
    largest melted-volume front error of the Stefan problems with a sharp front (no mushy
    range) at the default ``nx``."""

    choices: tuple[pair_rules.RuleChoice, ...]
    nx: int
    fronts: tuple[tuple[str, float, float], ...]  # (operator, smallest, largest)


def nonlinear_choice(nonlinear: Mapping | None) -> NonlinearChoice | None:
    """From the report's nonlinear part ({"pair_rules": orders table, "stefan": table,
    "settings": the config's nonlinear:}); None when neither was built."""
    if not nonlinear:
        return None
    orders, fronts = nonlinear.get("pair_rules"), nonlinear.get("stefan")
    found = pair_rules.findings(orders) if orders is not None else None
    nx = int((nonlinear.get("settings") or {}).get("stefan", {}).get("default_nx", 0))
    ranges: list[tuple[str, float, float]] = []
    if fronts is not None and len(fronts) and nx:
        at = [f for f in stefan.front_findings(fronts, nx) if f.mushy_range == 0]
        for operator in dict.fromkeys(f.operator for f in at):
            errors = [f.volume for f in at if f.operator == operator]
            ranges.append((operator, min(errors), max(errors)))
    if found is None and not ranges:
        return None
    return NonlinearChoice(found.choices if found else (), nx, tuple(ranges))


def key_findings(
    scorecard: pd.DataFrame | None = None,
    claims: pd.DataFrame | None = None,
    standard_summary: pd.DataFrame | None = None,
    symbol_runs: pd.DataFrame | None = None,
    verdicts: Verdicts | None = None,
    studies: list | None = None,
    nonlinear: Mapping | None = None,
) -> list:
    """The Key findings from whichever of the tables were built, in the report's order;
    ``studies``: the :func:`study_results`, shown when there is no scorecard (a user's
    config)."""
    out: list = []
    if scorecard is not None and len(scorecard):
        out += scorecard_findings(scorecard)[:1]
    elif studies:
        out += studies
    found = trade_offs(scorecard, verdicts)
    if found is not None:
        out.append(found)
    if scorecard is not None and len(scorecard):
        out += scorecard_findings(scorecard)[1:]
        flow = on_flow(scorecard)
        if flow is not None:
            out.append(flow)
    if symbol_runs is not None and len(symbol_runs):
        out.append(symbol_run_counts(symbol_runs))
    if claims is not None and len(claims):
        counts = claim_counts(claims)
        if counts is not None:
            out.append(counts)
    if standard_summary is not None and len(standard_summary):
        out += standard_passed(standard_summary)
    choice = nonlinear_choice(nonlinear)
    if choice is not None:
        out.append(choice)
    return out
