"""The report's Key findings: the main results in sentences whose numbers are read from the
tables (the scorecard, the symbols against the runs, the claims, the standard cases),
never typed in.

:func:`key_findings` returns the sentences; each is left out when the table it reads was
not built.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def _fmt(value: float, digits: int = 3) -> str:
    return (
        "n/a"
        if value is None or (isinstance(value, float) and np.isnan(value))
        else f"{value:.{digits}g}"
    )


def _scorecard_findings(card: pd.DataFrame) -> list[str]:
    out = []
    best = card.iloc[0]
    out.append(
        f"Ranked first of {len(card)} operator x kernel pairs: {best.operator} with "
        f"{best.kernel}, order {_fmt(best.order_lattice)} on the lattice and "
        f"{_fmt(best.order_jitter)} on particles jittered by 0.1 dx, lattice bias "
        f"{100 * best.bias:+.2f} %, standard cases passed {best.standard_passed or 'n/a'}, "
        f"geometry studies passed {best.geometry_passed or 'n/a'}."
    )
    spline = card[card["kernel"] == best.kernel].set_index("operator")
    stalls = [
        op
        for op in spline.index
        if op != best.operator
        and pd.notna(spline.loc[op, "order_lattice"])
        and spline.loc[op, "order_lattice"] < 1
    ]
    if stalls:
        out.append(
            "With the same kernel, "
            + "; ".join(
                f"{op} stalls at order {_fmt(spline.loc[op, 'order_lattice'], 2)} (its effective "
                f"diffusivity off by {100 * spline.loc[op, 'bias']:+.2f} %)"
                for op in stalls
            )
            + ": the lattice bias, which the symbols give in closed form."
        )
    growing = card[card["growing_h"].astype(str).ne("none") & card["growing_h"].astype(str).ne("")]
    if len(growing):
        out.append(
            f"{len(growing)} of {len(card)} pairs have growing modes on the lattice at some "
            "h / dx: "
            + "; ".join(
                f"{r.operator} with {r.kernel} (h / dx {r.growing_h})" for r in growing.itertuples()
            )
            + "."
        )
    lossy = card[pd.to_numeric(card["heat_drift"], errors="coerce") > 1e-6]
    if len(lossy):
        out.append(
            "Heat is not conserved by "
            + "; ".join(
                f"{r.operator} with {r.kernel} (largest relative drift {_fmt(r.heat_drift, 2)} over the "
                "runs of the conservation study)"
                for r in lossy.itertuples()
            )
            + "."
        )
    return out


def _claim_findings(claims: pd.DataFrame) -> list[str]:
    counts = {
        case: claims[f"{case}_verdict"].value_counts().to_dict()
        for case in ("as_printed", "done_right")
    }
    text = lambda c: ", ".join(f"{n} {v}" for v, n in sorted(c.items()))
    refuted = claims.loc[claims["done_right_verdict"] == "refuted", "claim"].astype(str).tolist()
    sentence = (
        f"The paper's {len(claims)} claims: as printed {text(counts['as_printed'])}; done "
        f"right {text(counts['done_right'])}"
    )
    return [
        sentence + (f" (refuted even done right: claim {', '.join(refuted)})." if refuted else ".")
    ]


def _standard_findings(summary: pd.DataFrame) -> list[str]:
    sph = summary[summary["solver"] == "sph"]
    passed = sph.groupby("case")["passed"].apply(
        lambda p: p.astype(str).str.lower().eq("true").any()
    )
    yes, no = sorted(passed[passed].index), sorted(passed[~passed].index)
    out = [
        f"Standard cases passed by at least one SPH run: {', '.join(yes) or 'none'}; by none: "
        f"{', '.join(no) or 'none'}."
    ]
    cheapest = sph[sph["cheapest"].astype(str).str.lower() == "true"]
    if len(cheapest):
        out.append(
            "Cheapest passing runs: "
            + "; ".join(
                f"{r.case} {r.operator} with {r.kernel} at nx = {int(r.nx)} ({int(r.n_particles)} particles)"
                for r in cheapest.itertuples()
            )
            + "."
        )
    return out


def _symbol_run_findings(runs: pd.DataFrame) -> list[str]:
    growing, stable = runs[runs["growing"].astype(bool)], runs[~runs["growing"].astype(bool)]
    text = (
        f"The symbols predict the runs: {int(growing['grew'].sum())} of the "
        f"{int(growing['runs'].sum())} runs on a lattice whose symbol has a growing mode grew "
        f"(operator_unstable or diverged), and {int(stable['grew'].sum())} of the "
        f"{int(stable['runs'].sum())} whose symbol has none"
    )
    where = sorted(set(stable.loc[stable["grew"] > 0, "study"]))
    return [
        text
        + (
            f" (in {', '.join(where)}: growth the interior's symbol does not describe, "
            "from the walls or the time scheme; their messages are in the study tables)."
            if where
            else "."
        )
    ]


def key_findings(
    scorecard: pd.DataFrame | None = None,
    claims: pd.DataFrame | None = None,
    standard_summary: pd.DataFrame | None = None,
    symbol_runs: pd.DataFrame | None = None,
) -> list[str]:
    """The Key findings' sentences from whichever of the tables were built."""
    out = []
    if scorecard is not None and len(scorecard):
        out += _scorecard_findings(scorecard)
    if symbol_runs is not None and len(symbol_runs):
        out += _symbol_run_findings(symbol_runs)
    if claims is not None and len(claims):
        out += _claim_findings(claims)
    if standard_summary is not None and len(standard_summary):
        out += _standard_findings(standard_summary)
    return out
