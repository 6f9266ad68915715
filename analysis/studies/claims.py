"""The paper's claims, the measured evidence, and a verdict computed from the study tables.

Each claim is judged on two cases: the paper **as printed** (phantom particles, eq. 22,
eq. 24 as printed, ...) and **done right** (mirror ghosts, the consistent time scheme),
each a study and a row filter given in the config (``claims:``). A verdict is one of
``supported``, ``partly``, ``refuted``, ``not evaluated`` (the data needed are missing);
the thresholds are config values, stated in the evidence text.

1. 1D Laplace SPH agrees with finite differences: ``l2_rel`` of SPH against the FD
   reference (``l2_rel_vs_fd``) <= ``tolerance`` (partly if <= 5x).
2. With 100 real particles and 40 phantoms Laplace and gradient give the same result:
   the relative l2 difference of the two fields <= ``tolerance``.
3. With more particles Laplace approaches the reference: the error at the finest nx is
   ``min_gain`` times below the coarsest and still falling between the two finest
   (local order > ``plateau_order``); partly if it fell but then stalled.
4. The gradient method gives practically the same result whatever the particle count:
   |fitted order of the error in nx| < ``max_order``.
5. The symmetric form conserves heat: max |heat drift| over the insulated runs of the
   operator <= ``tolerance`` (relative).
6. The time scheme is second order: the order of the error against the exact solution of
   the semi-discrete system, fitted against dt, lies in ``band``.
7. SPH approximates functions at the edges better than finite elements: on the table of
   ``domains.wall_accuracy`` (analysis.studies.wall_accuracy), the SPH configuration among the
   matched rows with the lowest error within two spacings of the wall at its finest nx,
   against P1 and P2 at equal unknowns and at equal wall time there: supported if it beats
   both elements on both counts, refuted if an element beats it on both, else partly.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

import numpy as np
import pandas as pd

from analysis.measure.convergence import fit_order
from analysis.measure.norms import error_norms

SUPPORTED, PARTLY, REFUTED, NOT_EVALUATED = "supported", "partly", "refuted", "not evaluated"

CASES = ("as_printed", "done_right")


@dataclass
class Case:
    """The verdict on one case of a claim, with the evidence as text and numbers."""

    verdict: str
    evidence: str
    numbers: dict = field(default_factory=dict)


def not_evaluated(why: str) -> Case:
    return Case(NOT_EVALUATED, why)


# -- row selection ----------------------------------------------------------------------


def _equal(series: pd.Series, value) -> pd.Series:
    if isinstance(value, bool) or value is None:
        return series.astype(str).str.lower() == str(value).lower()
    if isinstance(value, (int, float)):
        numeric = pd.to_numeric(series, errors="coerce")
        return np.isclose(numeric.astype(float), float(value), rtol=1e-12, atol=0) & numeric.notna()
    return series.astype(str) == str(value)


def select(table: pd.DataFrame, match: Mapping | None) -> pd.DataFrame:
    """Rows of ``table`` whose columns equal every value of ``match``."""
    mask = pd.Series(True, index=table.index)
    for key, value in (match or {}).items():
        if key not in table:
            return table.iloc[0:0]
        mask &= _equal(table[key], value)
    return table[mask]


def _ok(rows: pd.DataFrame, norm: str) -> pd.DataFrame:
    values = pd.to_numeric(rows[norm], errors="coerce") if norm in rows else pd.Series(dtype=float)
    return rows[(rows["status"] == "ok") & np.isfinite(values) & (values > 0)]


def _excluded_note(rows: pd.DataFrame) -> str:
    bad = rows[rows["status"] != "ok"]
    if bad.empty:
        return ""
    return "; excluded: " + ", ".join(f"nx={int(r.nx)} {r.status}" for r in bad.itertuples())


def _series(rows: pd.DataFrame, norm: str) -> str:
    return ", ".join(f"{int(r['nx'])}: {r[norm]:.3g}" for _, r in rows.iterrows())


# -- the claims -------------------------------------------------------------------------


def claim_fd_agreement(
    table: pd.DataFrame,
    match: Mapping,
    norm: str = "l2_rel_vs_fd",
    tolerance: float = 0.02,
    exact_norm: str = "l2_rel",
) -> Case:
    """(1) SPH against the FD solution at the same particles and times."""
    rows = select(table, match)
    if rows.empty or norm not in rows:
        return not_evaluated(f"no run matching {dict(match)} with column {norm}")
    rows = _ok(rows, norm)
    if rows.empty:
        return Case(REFUTED, "no run finished with status ok")
    value = float(pd.to_numeric(rows[norm]).max())
    exact = float(pd.to_numeric(rows[exact_norm]).max()) if exact_norm in rows else float("nan")
    verdict = SUPPORTED if value <= tolerance else PARTLY if value <= 5 * tolerance else REFUTED
    text = (
        f"l2_rel(SPH - FD) = {value:.3g} (tolerance {tolerance:g}, partly up to "
        f"{5 * tolerance:g}); SPH against the exact solution: l2_rel = {exact:.3g}"
    )
    return Case(verdict, text, {"l2_rel_vs_fd": value, "l2_rel_vs_exact": exact})


def claim_same_result(
    difference: float,
    errors: Mapping[str, float],
    tolerance: float = 0.05,
    n_particles: int | None = None,
    n_ghosts: int | None = None,
) -> Case:
    """(2) The relative l2 difference of the Laplace and gradient fields."""
    if difference is None or not np.isfinite(difference):
        return not_evaluated("the two runs are missing or did not finish")
    verdict = SUPPORTED if difference <= tolerance else REFUTED
    errs = ", ".join(f"{k}: {v:.3g}" for k, v in errors.items())
    setup = (
        f"{n_particles} real particles, {n_ghosts} phantoms/ghosts; "
        if n_particles is not None
        else ""
    )
    text = (
        f"{setup}l2(u_laplace - u_gradient) / l2(u_gradient) = {difference:.3g} "
        f"(tolerance {tolerance:g}); l2_rel against the exact solution: {errs}"
    )
    return Case(
        verdict, text, {"difference": difference, **{f"l2_rel_{k}": v for k, v in errors.items()}}
    )


def _nx_series(table: pd.DataFrame, match: Mapping, norm: str):
    """The matching runs, their ok ones sorted by nx, nx, the errors, the fitted order and
    the order between the finest two; or a not-evaluated Case."""
    rows = select(table, match)
    if rows.empty:
        return not_evaluated(f"no run matching {dict(match)}")
    ok = _ok(rows, norm).sort_values("nx")
    if len(ok) < 2:
        return not_evaluated("fewer than two ok resolutions" + _excluded_note(rows))
    e = pd.to_numeric(ok[norm]).to_numpy(float)
    nx = ok["nx"].to_numpy(float)
    return rows, ok, nx, e, fit_order(1 / nx, e), fit_order(1 / nx[-2:], e[-2:])


def claim_approaches(
    table: pd.DataFrame,
    match: Mapping,
    norm: str = "l2_rel",
    min_gain: float = 2.0,
    plateau_order: float = 0.5,
) -> Case:
    """(3) The error falls with nx: by ``min_gain`` overall and still between the finest two."""
    series = _nx_series(table, match, norm)
    if isinstance(series, Case):
        return series
    rows, ok, nx, e, order, last = series
    gain = e[0] / e[-1]
    if gain >= min_gain and last > plateau_order:
        verdict = SUPPORTED
    elif gain >= min_gain or (e[-1] < e[0] and last > plateau_order):
        verdict = PARTLY
    else:
        verdict = REFUTED
    text = (
        f"{norm} by nx: {_series(ok, norm)}; coarsest/finest = {gain:.3g} (needs >= "
        f"{min_gain:g}); fitted order {order:.2f}, between the two finest {last:.2f} "
        f"(still approaching if > {plateau_order:g})" + _excluded_note(rows)
    )
    return Case(
        verdict,
        text,
        {
            "gain": gain,
            "order": order,
            "order_last": last,
            "errors": dict(zip(nx.astype(int).tolist(), e.tolist())),
        },
    )


def claim_independent(
    table: pd.DataFrame, match: Mapping, norm: str = "l2_rel", max_order: float = 0.25
) -> Case:
    """(4) The error does not change with nx: |fitted order| < ``max_order``."""
    series = _nx_series(table, match, norm)
    if isinstance(series, Case):
        return series
    rows, ok, nx, e, order, last = series
    spread = e.max() / e.min()
    verdict = SUPPORTED if abs(order) < max_order else REFUTED
    text = (
        f"{norm} by nx: {_series(ok, norm)}; max/min = {spread:.3g}; fitted order "
        f"{order:.2f} (the same result needs |order| < {max_order:g}), between the two "
        f"finest {last:.2f}" + _excluded_note(rows)
    )
    return Case(
        verdict,
        text,
        {
            "order": order,
            "order_last": last,
            "spread": spread,
            "errors": dict(zip(nx.astype(int).tolist(), e.tolist())),
        },
    )


def claim_conserves(
    table: pd.DataFrame, match: Mapping, tolerance: float = 1e-9, contrast: Mapping | None = None
) -> Case:
    """(5) max |heat_drift| of the matching runs <= ``tolerance``; ``contrast`` runs reported."""
    rows = select(table, match)
    if rows.empty or "heat_drift" not in rows:
        return not_evaluated(f"no run matching {dict(match)}")
    drift = pd.to_numeric(rows["heat_drift"], errors="coerce").abs()
    finished = rows[np.isfinite(drift)]
    if finished.empty:
        return Case(REFUTED, "no run finished")
    worst = float(drift[np.isfinite(drift)].max())
    verdict = SUPPORTED if worst <= tolerance else REFUTED
    statuses = ", ".join(sorted(set(finished["status"])))
    text = (
        f"max |Q(t_end)/Q(0) - 1| = {worst:.3g} over {len(finished)} insulated runs "
        f"(status {statuses}; tolerance {tolerance:g})"
    )
    numbers = {"max_heat_drift": worst}
    if contrast:
        others = select(table, contrast)
        for op, sub in others.groupby("operator"):
            d = pd.to_numeric(sub["heat_drift"], errors="coerce").abs()
            if np.isfinite(d).any():
                numbers[f"max_heat_drift_{op}"] = float(d[np.isfinite(d)].max())
        if len(numbers) > 1:
            text += "; for contrast: " + ", ".join(
                f"{k.removeprefix('max_heat_drift_')} {v:.3g}"
                for k, v in numbers.items()
                if k != "max_heat_drift"
            )
    return Case(verdict, text, numbers)


def claim_time_order(
    table: pd.DataFrame,
    match: Mapping,
    norm: str = "l2_rel_semi",
    band: tuple[float, float] = (1.7, 2.3),
) -> Case:
    """(6) The order of the time error against dt lies in ``band``."""
    rows = select(table, match)
    if rows.empty or norm not in rows:
        return not_evaluated(f"no run matching {dict(match)} with column {norm}")
    ok = _ok(rows, norm).sort_values("dt_used")
    bad = rows[rows["status"] != "ok"]
    note = (
        "; excluded: " + ", ".join(f"dt={r.dt_used:.3g} {r.status}" for r in bad.itertuples())
        if not bad.empty
        else ""
    )
    if len(ok) < 2:
        return Case(
            REFUTED if len(bad) else NOT_EVALUATED, "fewer than two dt with status ok" + note
        )
    dt = ok["dt_used"].to_numpy(float)
    e = pd.to_numeric(ok[norm]).to_numpy(float)
    order = fit_order(dt, e)
    last = fit_order(dt[:2], e[:2])
    lo, hi = band
    verdict = SUPPORTED if lo <= order <= hi else REFUTED
    series = ", ".join(f"{d:.3g}: {v:.3g}" for d, v in zip(dt, e))
    text = (
        f"{norm} (time error) by dt: {series}; fitted order {order:.2f}, between the two "
        f"smallest dt {last:.2f} (second order needs {lo:g}..{hi:g})" + note
    )
    return Case(
        verdict,
        text,
        {"order": order, "order_smallest": last, "errors": dict(zip(dt.tolist(), e.tolist()))},
    )


# -- evaluation from the config ---------------------------------------------------------


def field_difference(path_a: str | Path, path_b: str | Path) -> float:
    """l2(u_a - u_b) / l2(u_b), volume-weighted, of two runs on the same particles."""
    import sph

    a, b = sph.Result.load(path_a), sph.Result.load(path_b)
    if a.x.shape != b.x.shape or not np.allclose(a.x, b.x) or len(a.u) == 0:
        return float("nan")
    return error_norms(a.u, b.u, a.volume)["l2_rel"]


def evaluate(
    settings: Mapping,
    tables: Mapping[str, pd.DataFrame],
    pair_runs: Callable[[Mapping], tuple] | None = None,
) -> pd.DataFrame:
    """The claims table: a row per claim, evidence and verdict for each case.

    ``settings`` is the config's ``claims:`` section (keys ``config_key(cid)``); ``tables``
    maps study -> table; ``pair_runs(case)`` returns ((path, run_id), (path, run_id)) of the
    two runs claim 2 compares, or None.
    """
    rows = []
    for cid, definition in CLAIMS.items():
        claim = settings.get(config_key(cid)) or {}
        row = {"claim": cid, "statement": definition.statement}
        for case_name in CASES:
            case = claim.get(case_name)
            result = _evaluate_case(cid, claim, case, tables, pair_runs)
            row[f"{case_name}_study"] = (case or {}).get("study", "")
            row[f"{case_name}_evidence"] = result.evidence
            row[f"{case_name}_verdict"] = result.verdict
            row[f"{case_name}_numbers"] = json.dumps(result.numbers, sort_keys=True, default=float)
        row["verdict"] = row["as_printed_verdict"]
        rows.append(row)
    return pd.DataFrame(rows)


def config_key(cid: str) -> str:
    """The key of claim ``cid`` in the config's ``claims:`` section (``claim1`` ...)."""
    return f"claim{cid}"


def _given(claim: Mapping, *names: str) -> dict:
    """The thresholds the config sets; the rest keep the defaults of the claim functions."""
    out = {name: claim[name] for name in names if name in claim}
    if "band" in out:
        out["band"] = tuple(out["band"])
    return out


SPH_CONFIG = ("operator", "ghosts", "particles")


def claim_wall_accuracy(table: pd.DataFrame, match: Mapping) -> Case:
    """(7) SPH approximates best at the wall: among the SPH rows of the wall_accuracy table
    that ``match``, the configuration with the lowest wall error at its finest nx, set
    against P1 and P2 at equal unknowns and at equal wall time there."""
    from analysis.studies.wall_accuracy import compare

    sph_rows = select(table[table["method"] == "sph"], match)
    sph_rows = sph_rows[(sph_rows["status"] == "ok") & np.isfinite(sph_rows["wall_error"])]
    fem_rows = table[table["method"].astype(str).str.startswith("fem")]
    if sph_rows.empty or fem_rows["method"].nunique() < 2:
        return not_evaluated("no SPH run or not both finite elements in the table")
    finest = sph_rows.loc[sph_rows.groupby(list(SPH_CONFIG))["nx"].idxmax()]
    best = finest.loc[finest["wall_error"].idxmin()]
    rows = sph_rows[np.logical_and.reduce([sph_rows[k] == best[k] for k in SPH_CONFIG])]
    last = compare(rows, fem_rows).sort_values("nx").iloc[-1]
    elements = sorted(fem_rows["method"].unique())
    better = {
        m: (last[f"ratio_{m}_at_unknowns"] < 1, last[f"ratio_{m}_at_time"] < 1) for m in elements
    }
    if all(all(b) for b in better.values()):
        verdict = SUPPORTED
    elif any(not any(b) for b in better.values()):
        verdict = REFUTED
    else:
        verdict = PARTLY
    label = ", ".join(f"{best[k]}" for k in SPH_CONFIG)
    parts = [
        f"{m.replace('fem_', '').upper()} {last[f'{m}_at_unknowns']:.2g} at equal unknowns "
        f"(SPH/FEM {last[f'ratio_{m}_at_unknowns']:.2g}), {last[f'{m}_at_time']:.2g} at equal "
        f"time ({last[f'ratio_{m}_at_time']:.2g})"
        for m in elements
    ]
    text = (
        f"best SPH near the wall: {label} at nx = {int(last['nx'])} ({int(last['unknowns'])} "
        f"particles, {last['wall_s']:.2g} s): max error within {best['band']:g} spacings of "
        f"the wall {last['wall_error']:.2g}; " + "; ".join(parts)
    )
    return Case(
        verdict,
        text,
        {
            "config": label,
            "wall_error": float(last["wall_error"]),
            **{k: float(v) for k, v in last.items() if k.startswith("ratio")},
        },
    )


def _judge_fd(table, match, claim, case, pair_runs) -> Case:
    return claim_fd_agreement(table, match, **_given(claim, "norm", "tolerance"))


def _judge_same(table, match, claim, case, pair_runs) -> Case:
    if pair_runs is None:
        return not_evaluated("no run files given")
    pair = pair_runs(case)
    if pair is None:
        return not_evaluated(f"study {case['study']!r} lacks the two runs {dict(match)}")
    (path_a, id_a), (path_b, id_b) = pair
    sub = table.set_index("run_id")
    errors = {}
    for label, rid in (("laplace", id_a), ("gradient", id_b)):
        errors[label] = float(sub.loc[rid, "l2_rel"]) if rid in sub.index else float("nan")
    statuses = {sub.loc[r, "status"] for r in (id_a, id_b) if r in sub.index}
    diff = field_difference(path_a, path_b) if statuses == {"ok"} else float("nan")
    n_p = int(sub.loc[id_a, "n_particles"]) if id_a in sub.index else None
    n_g = int(sub.loc[id_a, "n_ghosts"]) if id_a in sub.index else None
    result = claim_same_result(
        diff, errors, n_particles=n_p, n_ghosts=n_g, **_given(claim, "tolerance")
    )
    if statuses - {"ok"}:
        result.evidence += f" (status {', '.join(sorted(statuses))})"
    return result


def _judge_approaches(table, match, claim, case, pair_runs) -> Case:
    return claim_approaches(table, match, **_given(claim, "norm", "min_gain", "plateau_order"))


def _judge_independent(table, match, claim, case, pair_runs) -> Case:
    return claim_independent(table, match, **_given(claim, "norm", "max_order"))


def _judge_conserves(table, match, claim, case, pair_runs) -> Case:
    return claim_conserves(
        table, match, contrast=case.get("contrast"), **_given(claim, "tolerance")
    )


def _judge_time_order(table, match, claim, case, pair_runs) -> Case:
    return claim_time_order(table, match, **_given(claim, "norm", "band"))


def _judge_wall(table, match, claim, case, pair_runs) -> Case:
    return claim_wall_accuracy(table, match)


@dataclass(frozen=True)
class Claim:
    """A claim of the paper: its statement and the function that judges one case of it."""

    statement: str
    judge: Callable[..., Case]
    compares_runs: bool = False  # needs the two run files of each case (claim 2)


CLAIMS = {
    "1": Claim("1D: the Laplace SPH method agrees with finite differences (figs. 1-2).", _judge_fd),
    "2": Claim(
        "With 100 real particles and 40 phantoms, the Laplace and gradient methods give "
        "the same result.",
        _judge_same,
        compares_runs=True,
    ),
    "3": Claim(
        "With more particles, the Laplace method approaches the reference solution.",
        _judge_approaches,
    ),
    "4": Claim(
        "The gradient method gives practically the same result whatever the particle count.",
        _judge_independent,
    ),
    "5": Claim("The symmetric form (eq. 22/28) conserves heat.", _judge_conserves),
    "6": Claim("The time scheme (eq. 24, 'velocity Verlet') is second order.", _judge_time_order),
    "7": Claim(
        "The main advantage of SPH is the approximation of functions at the edges, "
        "which is difficult with finite elements (conclusion).",
        _judge_wall,
    ),
}


def _evaluate_case(cid: str, claim: Mapping, case: Mapping | None, tables, pair_runs) -> Case:
    if not case:
        return not_evaluated("no case configured")
    study = case.get("study")
    if study not in tables:
        return not_evaluated(f"study {study!r} not in this workflow")
    return CLAIMS[cid].judge(tables[study], case.get("match") or {}, claim, case, pair_runs)


def to_markdown(frame: pd.DataFrame) -> str:
    lines = [
        "| # | claim | as printed | verdict | done right | verdict |",
        "|---|---|---|---|---|---|",
    ]
    for _, r in frame.iterrows():
        cells = [
            r["claim"],
            r["statement"],
            r["as_printed_evidence"],
            r["as_printed_verdict"],
            r["done_right_evidence"],
            r["done_right_verdict"],
        ]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def case_key(case: Mapping) -> str:
    """A stable text key of a claim case (to hand the claim-2 run pairs to the claims job)."""
    return json.dumps(
        {k: case.get(k) for k in ("study", "match", "compare")}, sort_keys=True, default=str
    )
