"""Explanations of results that look odd, computed from the tables and given only when the
observation holds: claim 1's 'done right' case further from FD than 'as printed'
(:func:`claim1_explanation`), and an operator whose error with the muller kernel is near 1
(:func:`support_explanations`). Each is a dataclass of the numbers it rests on.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Mapping

import pandas as pd

from analysis.studies.claims import select
from analysis.studies.decay import rate_bias, single_mode

AMPLITUDE = 0.15  # |heat_error| within 15 % of l2_rel: the error is one of the amplitude
SAME_ERROR = 0.1  # errors against FD and the exact solution within 10 %: FD is not the cause


def _numbers(cell) -> dict:
    try:
        value = json.loads(cell) if isinstance(cell, str) else {}
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def _finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def _number(value) -> float:
    return float(pd.to_numeric(value, errors="coerce"))


@dataclass(frozen=True)
class AmplitudeBias:
    """A single-mode run whose error is that of its amplitude: heat_error ~ l2_rel, and the
    decay rate's bias lambda_eff / lambda - 1 that heat_error gives (``decay.rate_bias``)."""

    ghosts: str
    operator: str
    h_factor: float
    heat_error: float
    l2_rel: float
    initial: str
    k2_pi2: float  # |k|^2 / pi^2 of the mode
    t_end: float
    bias: float
    opposite: tuple[str, float] | None  # the as-printed run (ghosts, heat_error) of the other sign


@dataclass(frozen=True)
class Claim1Explanation:
    """Claim 1 with 'done right' further from FD than 'as printed' (``norm`` of each case);
    ``exact``: (done right, as printed) against the exact solution where these agree with
    the errors against FD to 10 %; ``amplitude``: the done-right run's error as a bias of
    the decay rate."""

    done_right: float
    as_printed: float
    exact: tuple[float, float] | None
    amplitude: AmplitudeBias | None


def _case_row(tables: Mapping, case: Mapping | None) -> pd.Series | None:
    if not case or case.get("study") not in tables:
        return None
    rows = select(tables[case["study"]], case.get("match"))
    rows = rows[rows["status"] == "ok"]
    return rows.iloc[0] if len(rows) == 1 else None


def claim1_explanation(
    row, tables: Mapping, settings: Mapping, studies: Mapping, problems: Mapping
) -> Claim1Explanation | None:
    """Claim 1 (a row of the claims table): why 'done right' can be further from FD than
    'as printed'. None unless it is."""
    claim = settings.get("claim1") or {}
    norm = claim.get("norm", "l2_rel_vs_fd")
    ap, dr = _numbers(row.as_printed_numbers), _numbers(row.done_right_numbers)
    a, d = ap.get(norm, ap.get("l2_rel_vs_fd")), dr.get(norm, dr.get("l2_rel_vs_fd"))
    if not _finite(a, d) or not d > a:
        return None
    ae, de = ap.get("l2_rel_vs_exact"), dr.get("l2_rel_vs_exact")
    exact = (
        (de, ae)
        if _finite(ae, de)
        and ae > 0
        and de > 0
        and abs(ae / a - 1) < SAME_ERROR
        and abs(de / d - 1) < SAME_ERROR
        else None
    )
    return Claim1Explanation(d, a, exact, _amplitude(claim, tables, studies, problems))


def _amplitude(claim: Mapping, tables, studies, problems) -> AmplitudeBias | None:
    case_dr, case_ap = claim.get("done_right"), claim.get("as_printed")
    run_dr, run_ap = _case_row(tables, case_dr), _case_row(tables, case_ap)
    if run_dr is None or case_dr.get("study") not in studies:
        return None
    problem = problems.get(studies[case_dr["study"]].get("problem"))
    mode = single_mode(problem)
    he, e = _number(run_dr.get("heat_error")), _number(run_dr.get("l2_rel"))
    t_end = _number(run_dr.get("t_end", (problem or {}).get("t_end")))
    bias = rate_bias(he, mode, t_end) if _finite(he, t_end) else None
    if bias is None or not _finite(e) or e <= 0 or abs(abs(he) / e - 1) > AMPLITUDE:
        return None
    opposite = None
    if run_ap is not None:
        ha = _number(run_ap.get("heat_error"))
        if _finite(ha) and ha * he < 0:
            opposite = (str(run_ap.get("ghosts", "paper")), ha)
    return AmplitudeBias(
        ghosts=str(run_dr.get("ghosts", "these")),
        operator=str(run_dr.get("operator", "SPH")),
        h_factor=run_dr.get("h_factor"),
        heat_error=he,
        l2_rel=e,
        initial=str(problem.get("initial")),
        k2_pi2=mode.k2 / math.pi**2,
        t_end=t_end,
        bias=bias,
        opposite=opposite,
    )


def claim_explanations(
    claims: pd.DataFrame,
    tables: Mapping,
    settings: Mapping | None,
    studies: Mapping,
    problems: Mapping,
) -> list[Claim1Explanation]:
    """The explanations of the claims table's rows (claim 1 is the one with one)."""
    out = []
    for row in claims.itertuples(index=False):
        if str(row.claim) == "1":
            note = claim1_explanation(row, tables, settings or {}, studies, problems)
            if note:
                out.append(note)
    return out


@dataclass(frozen=True)
class SupportExplanation:
    """An operator whose error with the muller kernel (support h) is near 1 and far above
    the other kernels' at the finest nx, with the neighbours per particle (n_pairs /
    n_particles) of each; ``rate``: lambda_eff / lambda of a single-mode problem where
    the error is that of the amplitude (|heat_error| ~ l2_rel), else None."""

    operator: str
    nx: float
    l2_rel: float
    others_l2_rel: tuple[float, float]  # (lowest, highest)
    h_factor: float
    neighbours: float
    others_neighbours: tuple[float, float]
    heat_error: float
    rate: float | None


NEAR_ONE, ABOVE = 0.2, 5.0  # muller's l2_rel >= 0.2 and > 5 x the other kernels' highest


def support_explanations(table: pd.DataFrame, problem: Mapping | None) -> list[SupportExplanation]:
    """Per operator of a study table with the muller kernel among others, when its error
    there is near 1 and far above the other kernels' (``NEAR_ONE``, ``ABOVE``)."""
    need = {"kernel", "operator", "nx", "status", "l2_rel", "n_pairs", "n_particles"}
    if not need <= set(table.columns) or "muller" not in set(table["kernel"].astype(str)):
        return []
    ok = table[table["status"] == "ok"].copy()
    for c in ("l2_rel", "nx", "n_pairs", "n_particles", "heat_error", "h_factor", "t_end"):
        if c in ok:
            ok[c] = pd.to_numeric(ok[c], errors="coerce")
    ok["neighbours"] = ok["n_pairs"] / ok["n_particles"]
    mode = single_mode(problem)
    out = []
    for operator, rows in ok.groupby("operator", sort=False):
        muller, others = rows[rows["kernel"] == "muller"], rows[rows["kernel"] != "muller"]
        if muller.empty or others.empty:
            continue
        nx = muller["nx"].max()
        m, o = muller[muller["nx"] == nx].iloc[0], others[others["nx"] == nx]
        if o.empty or not (m["l2_rel"] >= NEAR_ONE and m["l2_rel"] > ABOVE * o["l2_rel"].max()):
            continue
        he = _number(m.get("heat_error"))
        t_end = _number(m.get("t_end", (problem or {}).get("t_end")))
        bias = rate_bias(he, mode, t_end) if _finite(he, t_end) else None
        rate = 1 + bias if bias is not None and abs(abs(he) / m["l2_rel"] - 1) < AMPLITUDE else None
        out.append(
            SupportExplanation(
                operator=str(operator),
                nx=float(nx),
                l2_rel=float(m["l2_rel"]),
                others_l2_rel=(float(o["l2_rel"].min()), float(o["l2_rel"].max())),
                h_factor=m.get("h_factor"),
                neighbours=float(m["neighbours"]),
                others_neighbours=(float(o["neighbours"].min()), float(o["neighbours"].max())),
                heat_error=he,
                rate=rate,
            )
        )
    return out
