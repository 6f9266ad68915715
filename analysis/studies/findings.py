"""The report's Key findings: the main results as data read from the tables (the
scorecard, the symbols against the runs, the claims, the standard cases), never typed in.

:func:`key_findings` returns them in order, each a dataclass of its numbers; each is left
out when the table it reads was not built. The standard cases' part is that of
``analysis.studies.standard_findings``.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from analysis.studies.standard_findings import Cheapest, cases_cheapest, passed_cases

LOSSY = 1e-6  # a relative heat drift above this: heat is not conserved


@dataclass(frozen=True)
class Ranked:
    """The scorecard's first row of ``n_pairs``: its orders on the lattice and on
    particles jittered by 0.1 dx, its lattice bias and the studies it passed."""

    n_pairs: int
    operator: str
    kernel: str
    order_lattice: float
    order_jitter: float
    bias: float
    standard_passed: object
    geometry_passed: object


@dataclass(frozen=True)
class Stalls:
    """The other operators with the first-ranked kernel whose lattice order is below 1:
    (operator, order, lattice bias)."""

    stalls: tuple[tuple[str, float, float], ...]


@dataclass(frozen=True)
class GrowingPairs:
    """The pairs of ``n_pairs`` with growing modes on the lattice at some h / dx:
    (operator, kernel, the h / dx)."""

    n_pairs: int
    pairs: tuple[tuple[str, str, str], ...]


@dataclass(frozen=True)
class HeatLoss:
    """The pairs whose largest relative heat drift exceeds ``LOSSY``: (operator, kernel,
    drift)."""

    pairs: tuple[tuple[str, str, float], ...]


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
    """The claims' verdicts counted per case, and the claims refuted even done right."""

    n_claims: int
    as_printed: dict
    done_right: dict
    refuted: tuple[str, ...]


@dataclass(frozen=True)
class StandardPassed:
    """The standard cases passed by at least one SPH run, and those passed by none."""

    passed: tuple[str, ...]
    failed: tuple[str, ...]


@dataclass(frozen=True)
class CheapestRuns:
    """Every standard case's cheapest passing run."""

    runs: tuple[Cheapest, ...]


def scorecard_findings(card: pd.DataFrame) -> list:
    """The first-ranked pair, the operators that stall with its kernel, the pairs with
    growing modes and those that do not conserve heat."""
    best = card.iloc[0]
    out: list = [
        Ranked(
            len(card),
            best.operator,
            best.kernel,
            best.order_lattice,
            best.order_jitter,
            best.bias,
            best.standard_passed,
            best.geometry_passed,
        )
    ]
    same = card[card["kernel"] == best.kernel].set_index("operator")
    stalls = tuple(
        (op, same.loc[op, "order_lattice"], same.loc[op, "bias"])
        for op in same.index
        if op != best.operator
        and pd.notna(same.loc[op, "order_lattice"])
        and same.loc[op, "order_lattice"] < 1
    )
    if stalls:
        out.append(Stalls(stalls))
    growing_h = card["growing_h"].astype(str)
    growing = card[growing_h.ne("none") & growing_h.ne("")]
    if len(growing):
        out.append(
            GrowingPairs(
                len(card), tuple((r.operator, r.kernel, r.growing_h) for r in growing.itertuples())
            )
        )
    lossy = card[pd.to_numeric(card["heat_drift"], errors="coerce") > LOSSY]
    if len(lossy):
        out.append(
            HeatLoss(tuple((r.operator, r.kernel, r.heat_drift) for r in lossy.itertuples()))
        )
    return out


def claim_counts(claims: pd.DataFrame) -> ClaimCounts:
    counts = {
        case: claims[f"{case}_verdict"].value_counts().to_dict()
        for case in ("as_printed", "done_right")
    }
    refuted = claims.loc[claims["done_right_verdict"] == "refuted", "claim"].astype(str)
    return ClaimCounts(len(claims), counts["as_printed"], counts["done_right"], tuple(refuted))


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


def key_findings(
    scorecard: pd.DataFrame | None = None,
    claims: pd.DataFrame | None = None,
    standard_summary: pd.DataFrame | None = None,
    symbol_runs: pd.DataFrame | None = None,
) -> list:
    """The Key findings from whichever of the tables were built, in the report's order."""
    out: list = []
    if scorecard is not None and len(scorecard):
        out += scorecard_findings(scorecard)
    if symbol_runs is not None and len(symbol_runs):
        out.append(symbol_run_counts(symbol_runs))
    if claims is not None and len(claims):
        out.append(claim_counts(claims))
    if standard_summary is not None and len(standard_summary):
        out += standard_passed(standard_summary)
    return out
