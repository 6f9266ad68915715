"""The findings of ``analysis.studies`` in sentences: :func:`sentences` gives the list of
sentences of one finding (a dataclass of its numbers), in plain text (the templates
escape it).
"""

from __future__ import annotations

import math
from functools import singledispatch
from typing import Mapping

import numpy as np

from analysis.report.text import REFERENCES, cell_text
from analysis.studies.domain_findings import (
    CornerOrders,
    OperatorOrders,
    Range,
    SameErrors,
)
from analysis.studies.explanations import Claim1Explanation, SupportExplanation
from analysis.studies.findings import (
    Biased,
    CheapestRuns,
    ClaimCounts,
    GrowingPairs,
    NoHeat,
    NonlinearChoice,
    OnFlow,
    Ranked,
    Stalls,
    StandardPassed,
    StudyResult,
    SymbolRuns,
    TradeOffs,
)
from analysis.studies.moving_findings import FlowFindings
from analysis.studies.pair_rules import DEFAULT_RULE, PairRuleFindings, RuleChoice
from analysis.studies.peclet import DECAYED, PecletFinding
from analysis.studies.standard_findings import CaseFindings, CaseOperators, Run
from analysis.studies.stefan import FrontLine
from analysis.studies.verdicts import Verdict


@singledispatch
def sentences(finding) -> list[str]:
    """The sentences of ``finding``."""
    raise TypeError(f"no sentences for {type(finding).__name__}")


def _g3(value, digits: int = 3) -> str:
    return (
        "n/a"
        if value is None or (isinstance(value, float) and np.isnan(value))
        else f"{value:.{digits}g}"
    )


def run_label(run: Run) -> str:
    """'gradient / cubic_spline / nx = 16' for an SPH run, the run_id for a check."""
    if run.solver != "sph":
        return run.run_id
    return f"{run.operator} / {run.kernel} / nx = {cell_text(run.nx)}"


# -- numbers in words ------------------------------------------------------------------------

UNBIASED = 1e-10  # a bias below this is round-off: "no bias"


def plural(n: int, word: str, words: str | None = None) -> str:
    """'1 run', '2 runs', '0 runs'; ``words`` for an irregular plural."""
    return f"{n} {word if n == 1 else words or word + 's'}"


def listing(items) -> str:
    """'a', 'a and b', 'a, b and c'."""
    items = [str(i) for i in items]
    if not items:
        return ""
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def bias_text(bias: float) -> str:
    """The effective diffusivity's bias: 'no bias (below 1e-10)', '-1.9 %', '' if unknown."""
    if not math.isfinite(bias):
        return ""
    if abs(bias) < UNBIASED:
        return f"no bias (below {UNBIASED:g})"
    return f"{100 * bias:+.2g} %"


def drift_text(drift: float) -> str:
    """A relative heat drift: '0.15 %' from 1e-4 up, '3.2e-14' below."""
    return f"{100 * drift:.2g} %" if drift >= 1e-4 else f"{drift:.2g}"


def order_words(order: float) -> str:
    """'second order' (from verdicts.SECOND_ORDER), 'first order' (FIRST_ORDER), 'no
    convergence' below."""
    from analysis.studies.verdicts import FIRST_ORDER, SECOND_ORDER

    if order >= SECOND_ORDER:
        return "second order"
    return "first order" if order >= FIRST_ORDER else "no convergence"


def _fraction(text: str) -> tuple[int, int] | None:
    try:
        a, b = (int(v) for v in str(text).split("/"))
        return a, b
    except ValueError:
        return None


# -- key findings ---------------------------------------------------------------------------


@sentences.register
def _(f: Ranked) -> list[str]:
    where, orders = [], []
    for label, order in (
        ("on a lattice", f.order_lattice),
        ("on jittered particles", f.order_jitter),
    ):
        if math.isfinite(order):
            where.append(f"{label} ({order:.2f})")
            orders.append(order)
    text = f"Best of the {f.n_pairs} operator and kernel pairs: {f.operator} with {f.kernel}"
    if where:
        text += f", {order_words(min(orders))} {listing(where)}"
    bias = bias_text(f.bias)
    if bias:
        text += ", " + (bias if bias.startswith("no") else f"effective diffusivity {bias} off")
    out = [text + "."]
    standard, geometry = _fraction(f.standard_passed), _fraction(f.geometry_passed)
    parts = []
    if standard:
        parts.append(f"passes {standard[0]} of the {plural(standard[1], 'standard case')} it ran")
    if geometry:
        parts.append(
            f"converges at order 1 or more in {geometry[0]} of {plural(geometry[1], 'study', 'studies')} on shapes"
        )
    if parts:
        out.append(f"It {listing(parts)}.")
    return [" ".join(out)]


def _trade(item) -> str:
    if isinstance(item, NoHeat):
        return (
            f"{item.operator} is {order_words(item.order)}"
            + (f" ({item.order:.2f})" if math.isfinite(item.order) else "")
            + f" but does not conserve heat: on insulated walls its heat content drifts by {drift_text(item.drift)}"
        )
    if isinstance(item, Biased):
        direction = "too low" if item.bias < 0 else "too high"
        bias = f"{abs(100 * item.bias):.2g} %"
        return (
            f"{item.operator} conserves heat (drift {drift_text(item.drift)}) but its effective "
            f"diffusivity on a lattice is {bias} {direction}, so its error stops falling "
            f"(order {item.order:.2f})"
        )
    verb = {
        "diverged": "diverges",
        "operator_unstable": "has a growing mode",
        "failed": "is refused",
    }
    nx = ", ".join(f"{n:g}" for n in item.nx)
    text = (
        f"{item.operator} with {listing(item.situations).replace(' and ', ' or ')} "
        f"{verb.get(item.status, item.status)} ({item.study}, at nx = {nx})"
    )
    if item.instead:
        text += ": it is recommended with " + listing(
            f"{label} (order {order:.2f})" for label, order in item.instead
        )
    return text


@sentences.register
def _(f: TradeOffs) -> list[str]:
    """One sentence per trade-off (the report lists them together, under one heading)."""
    return [_trade(i)[0].upper() + _trade(i)[1:] + "." for i in f.items]


@sentences.register
def _(f: Stalls) -> list[str]:
    items = []
    for op, order, bias in f.stalls:
        b = bias_text(bias)
        items.append(
            f"{op} at order {order:.2f}"
            + (f" (effective diffusivity {b})" if b and not b.startswith("no") else "")
        )
    return [
        "With the same kernel the other operators do not converge on a lattice: "
        + listing(items)
        + ": the lattice bias the Fourier symbols give in closed form."
    ]


@sentences.register
def _(f: GrowingPairs) -> list[str]:
    items = []
    for op, n, of, h in f.operators:
        where = f"with {f.kernel} from h = {h:g} dx" if math.isfinite(h) else f"not with {f.kernel}"
        items.append(f"{op} with {n} of its {plural(of, 'kernel')} ({where})")
    return [
        "Growing modes on the lattice (Fourier symbols): "
        + "; ".join(items)
        + f". The default is h = {f.default_h:g} dx."
    ]


@sentences.register
def _(f: SymbolRuns) -> list[str]:
    grew = (
        f"all {plural(f.runs_growing, 'run')}"
        if f.grew_growing == f.runs_growing
        else f"{f.grew_growing} of the {plural(f.runs_growing, 'run')}"
    )
    text = (
        f"The symbols predict the runs: {grew} on a lattice whose symbol has a growing mode "
        f"grew (operator_unstable or diverged)"
        if f.runs_growing
        else "No run on a lattice has a symbol with a growing mode"
    )
    if f.grew_stable:
        text += (
            f"; of the {plural(f.runs_stable, 'run')} whose symbol has none, {f.grew_stable} grew too"
            + (
                f" (in {listing(f.where)}: growth the interior's symbol does not describe, from "
                "the walls or the time scheme)"
                if f.where
                else ""
            )
        )
    elif f.runs_stable:
        text += f"; none of the {plural(f.runs_stable, 'run')} whose symbol has none grew"
    return [text + "."]


CLAIM_WORDS = {
    "supported": ("holds", "hold"),
    "partly": ("holds in part", "hold in part"),
    "refuted": ("is refuted", "are refuted"),
    "not evaluated": ("is not evaluated", "are not evaluated"),
}
CLAIM_ORDER = ("supported", "partly", "refuted", "not evaluated")


def _claim_counts(counts: Mapping) -> str:
    return ", ".join(
        f"{counts[v]} {CLAIM_WORDS[v][0] if counts[v] == 1 else CLAIM_WORDS[v][1]}"
        for v in sorted(counts, key=lambda v: CLAIM_ORDER.index(v) if v in CLAIM_ORDER else 9)
    )


@sentences.register
def _(f: ClaimCounts) -> list[str]:
    text = (
        f"Of the paper's {plural(f.n_claims, 'claim')} evaluated here, as printed "
        f"{_claim_counts(f.as_printed)}; done right {_claim_counts(f.done_right)}."
    )
    if f.refuted:
        text += f" Refuted even done right: {'claim' if len(f.refuted) == 1 else 'claims'} {listing(f.refuted)}."
    if f.not_evaluated:
        one = f.not_evaluated == 1
        text += (
            f" {plural(f.not_evaluated, 'more claim')} {'is' if one else 'are'} not evaluated "
            f"({'its study is' if one else 'their studies are'} not in this build)."
        )
    return [text]


@sentences.register
def _(f: StandardPassed) -> list[str]:
    if not f.passed:
        return [f"No SPH run passes any of the standard cases ({listing(f.failed)})."]
    text = f"Standard cases passed by some SPH run: {listing(f.passed)}"
    text += f"; by none: {listing(f.failed)}." if f.failed else "; every case is passed."
    return [text]


@sentences.register
def _(f: CheapestRuns) -> list[str]:
    return [
        "Cheapest passing runs: "
        + "; ".join(
            f"{c.case} by {c.run.operator} with {c.run.kernel} at nx = {int(c.run.nx)} "
            f"({plural(int(c.n_particles), 'particle')})"
            for c in f.runs
        )
        + "."
    ]


@sentences.register
def _(f: StudyResult) -> list[str]:
    if not f.best:
        text = f"{f.study}: no order fitted (every method has fewer than 2 ok runs)."
    else:
        from analysis.studies.verdicts import FIRST_ORDER

        measured = f"{f.norm} {f.error:.2g} at nx = {f.finest:g}"
        if f.order >= FIRST_ORDER:
            text = (
                f"{f.study}: {f.best} converges fastest, {order_words(f.order)} "
                f"(order {f.order:.2f}; {measured})"
            )
        else:
            text = (
                f"{f.study}: no method converges; the highest order is {f.order:.2f}, "
                f"{f.best} ({measured})"
            )
        if f.others:
            text += "; the others: " + ", ".join(f"{label} {o:.2f}" for label, o in f.others)
        if f.unfitted:
            text += f"; no order for {listing(f.unfitted)}"
        text += "."
    if f.not_ok:
        count = sum(len(nx) for _l, _s, nx in f.not_ok)
        text += (
            f" {count} of the {plural(f.n_runs, 'run')} {'is' if count == 1 else 'are'} not ok: "
            + "; ".join(
                f"{label}: {status} at nx = {', '.join(nx)}" for label, status, nx in f.not_ok
            )
            + "."
        )
    elif f.n_runs:
        text += " The run is ok." if f.n_runs == 1 else f" All {plural(f.n_runs, 'run')} are ok."
    return [text]


# -- the standard cases ---------------------------------------------------------------------


def _names(items) -> str:
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


def _where(group) -> str:
    nx = ", ".join(cell_text(n) for n in group.nx)
    if group.where == "none":
        return f"in none of its runs (nx = {nx})"
    if group.where == "from":
        return f"from nx = {nx}"
    return f"at nx = {nx} only"


def round2(value: float) -> str:
    """A projected resolution to two significant figures: 2150 -> '2200'."""
    if not (value > 0 and math.isfinite(value)):
        return "–"
    return f"{round(value, 1 - int(math.floor(math.log10(value)))):.0f}"


@sentences.register
def _(f: CaseFindings) -> list[str]:
    if not f.n_runs:
        return ["No SPH run of this case was built."]
    out = [
        "Every quantity within its tolerance: "
        + "; ".join(f"{_names(g.pairs)} {_where(g)}" for g in f.groups)
        + "."
    ]
    b = f.cheapest
    if b is not None:
        text = (
            f"The cheapest passing run is {run_label(b.run)}: {cell_text(b.n_particles)} "
            f"particles, {cell_text(b.n_pairs)} neighbour pairs, {b.wall_s:.3g} s of wall time "
            f"(worst quantity {b.worst_quantity}, off by {b.worst_abs_error:.3g} "
            f"{b.unit}, tolerance {b.worst_tolerance:g})."
        )
        if b.same:
            lo, hi = b.same_wall_s
            one = len(b.same) == 1
            seconds = f"{lo:.3g} s" if lo == hi else f"{lo:.3g} to {hi:.3g} s"
            text += (
                f" {plural(len(b.same), 'other passing run')} "
                f"{'has' if one else 'have'} as many particles and pairs ("
                + ", ".join(run_label(r) for r in b.same)
                + f", {seconds}): {'it costs' if one else 'they cost'} the same, and the "
                "wall time that picked this one is within the noise."
            )
        out.append(text)
    else:
        out.append(
            "No configuration passes the whole case: "
            + (
                "its one SPH run does not have every quantity within its tolerance."
                if f.n_runs == 1
                else f"of {plural(f.n_runs, 'SPH run')}, none has every quantity within "
                "its tolerance."
            )
        )
    for u in f.unpassed:
        if not u.computed:
            out.append(f"{u.quantity}: no run computed it.")
            continue
        text = (
            f"{u.quantity} passes in no run: the closest is {run_label(u.closest)} with "
            f"{u.value:.4g} {u.unit} against {u.reference:.4g}, off by "
            f"{u.abs_error:.3g} (tolerance {u.tolerance:g})"
        )
        if u.series:
            text += f"; with {u.closest.operator} / {u.closest.kernel} it is off by " + ", ".join(
                f"{e:.3g} at nx = {cell_text(n)}" for n, e in u.series
            )
            if u.order is not None:
                text += (
                    f" (observed order {u.order:.2f}; if that order held, the tolerance would "
                    f"need nx ≈ {round2(u.needed_nx)})"
                )
        out.append(text + ".")
    if f.spreads:
        out.append(
            "At the same kernel and nx the probe values of the operators differ: "
            + "; ".join(
                f"{s.a} and {s.b} by at most {s.largest:.3g} {s.unit} over {s.runs} kernel and "
                f"nx pair{'s' if s.runs > 1 else ''}"
                for s in f.spreads
            )
            + "."
        )
    for m in f.misses:
        if len(m.missed) <= 3:
            what = "; ".join(
                f"{q.quantity} ({q.reference:.4g} ± {q.tolerance:g} {q.unit}): "
                + ", ".join(
                    f"{value:.4g} ({kernel}, nx = {cell_text(nx)})"
                    for value, kernel, nx in q.values
                )
                for q in m.missed
            )
        else:
            error, unit, quantity, kernel, nx = m.worst
            what = (
                f"{len(m.missed)} of {plural(m.n_quantities, 'quantity', 'quantities')}, "
                "off by up to "
                f"{error:.3g} {unit} ({quantity}, {kernel}, nx = {cell_text(nx)})"
            )
        out.append(
            f"{m.operator} misses in every run what {', '.join(m.others)} pass"
            f"{'es' if len(m.others) == 1 else ''}: {what}."
        )
    for c in f.checks:
        if c.passed:
            text = (
                f"The reference check, {c.run_id} at the probe points, has every probe "
                f"quantity within its tolerance (worst {c.worst_quantity}, off by "
                f"{c.worst_abs_error:.3g} {c.unit}): the problem as set up here gives "
                "the reference values, so where an SPH run misses them the miss is the SPH "
                "run's (its discretisation, resolution or probe evaluation), not the "
                "set-up's."
            )
        else:
            text = (
                f"The reference check, {c.run_id} at the probe points, misses "
                + ", ".join(f"{q} (off by {e:.3g} {unit})" for q, e, unit in c.misses)
                + ": at those points the set-up or the reference value differs from what "
                "this reference solver gives."
            )
        if c.skipped:
            text += f" It computes no heat flow ({', '.join(c.skipped)}: not checked)."
        out.append(text)
    return out


@sentences.register
def _(f: CaseOperators) -> list[str]:
    text = f"Operators run: {', '.join(f.ran) or 'none'}."
    if f.barred:
        text += (
            f" The conductivity varies here, so {', '.join(f.barred)} cannot run this case: "
            "the operator registry marks them constant-conductivity only (they discretise "
            "k Laplacian(u)); the operators it allows for a varying k are "
            + ", ".join(f.allowed)
            + "."
        )
    if f.others:
        text += f" Not in this case's studies: {', '.join(f.others)}."
    return [text]


# -- domains beyond boxes -------------------------------------------------------------------


def _method(method) -> str:
    return f"{method[0]}, {method[1]}"


def range_text(r: Range | None) -> str:
    """'1.97 (mirror, lattice + jitter 0.1) to 2.04 (mirror, relaxed)', or one value when
    the two ends agree to two decimals."""
    if r is None:
        return "–"
    if r.n == 1 or abs(r.hi - r.lo) < 0.005:
        return f"{r.lo:.2f}" + (
            f" ({_method(r.lo_method)})" if r.n == 1 else " (both)" if r.n == 2 else f" (all {r.n})"
        )
    return f"{r.lo:.2f} ({_method(r.lo_method)}) to {r.hi:.2f} ({_method(r.hi_method)})"


@sentences.register
def _(f: OperatorOrders) -> list[str]:
    norm = f.norm
    text = f"{f.operator}: "
    if f.n_fitted:
        text += f"order {range_text(f.order)} in {norm}" + (
            f", {range_text(f.linf)} in linf" if f.has_linf else ""
        )
        if f.n_methods > 1:
            text += (
                f" over {f.n_fitted} of {f.n_methods} wall treatment x distribution combinations"
            )
        if f.finest_errors is not None:
            lo, hi = f.finest_errors
            text += (
                f"; {norm} at nx = {cell_text(f.finest)} {lo:.2g}"
                if lo == hi
                else f"; {norm} at nx = {cell_text(f.finest)} from {lo:.2g} to {hi:.2g}"
            )
    else:
        text += "no order in any combination"
    if f.unfitted:
        text += "; no order with " + "; ".join(
            f"{_method(m)} ({why or 'fewer than 2 ok runs'})" for m, why in f.unfitted
        )
    if f.rising:
        text += f"; not monotone: {norm} rises with " + "; ".join(
            f"{_method(m)} from {a[1]:.2g} at nx = {cell_text(a[0])} "
            f"to {b[1]:.2g} at nx = {cell_text(b[0])}"
            for m, a, b in f.rising
        )
    if f.partly:
        text += "; fitted without some runs: " + "; ".join(
            f"{_method(m)} ({why})" for m, why in f.partly
        )
    return [text + "."]


@sentences.register
def _(f: SameErrors) -> list[str]:
    return [
        f"{f.a} and {f.b} give the same {f.norm} at every nx with "
        + "; ".join(f"{_method(m)} (within {diff:.1%})" for m, diff in f.where)
        + "."
    ]


@sentences.register
def _(f: CornerOrders) -> list[str]:
    lam, l2 = f.lam, f.l2.removeprefix("order_")
    out = [
        f"Theory: the re-entrant corner's interior angle is {f.angle:g} degrees, so the solution "
        f"behaves as r^λ near it with λ = π / ω = {lam:.3f} and its gradient is singular; on "
        f"uniform resolution no method converges faster than h^λ pointwise (order {lam:.2f}, "
        f"linf) and h^(2λ) in L2 (order {2 * lam:.2f}), e.g. Strang & Fix 1973, ch. 8."
    ]
    measured = [
        f"{m.operator} / {m.ghosts}: no order ({m.not_ok or 'not ok'})"
        if m.l2 is None
        else f"{m.operator} / {m.ghosts}: {m.linf:.2f} in linf ({m.linf - lam:+.2f}) "
        f"and {m.l2:.2f} in {l2} ({m.l2 - 2 * lam:+.2f})"
        for m in f.measured
    ]
    out.append(
        "Measured against the exact solution (fitted order, and its difference from the "
        "theory's): " + "; ".join(measured) + "."
    )
    for method, methods in f.versus:
        out.append(
            f"Against {REFERENCES.get(method, method)} as the reference instead: "
            + "; ".join(
                f"{m.operator} / {m.ghosts}: {m.linf:.2f} (linf), {m.l2:.2f} (l2)" for m in methods
            )
            + "."
        )
    return out


# -- explanations of odd results ------------------------------------------------------------


@sentences.register
def _(f: Claim1Explanation) -> list[str]:
    text = [
        f"Claim 1: 'done right' is further from FD ({f.done_right:.3g}) than 'as printed' "
        f"({f.as_printed:.3g})."
    ]
    if f.exact is not None:
        de, ae = f.exact
        text.append(
            f"FD is not the cause: against the exact solution the two are {de:.3g} and "
            f"{ae:.3g}, so FD and the exact solution are close compared with these errors, and "
            "the difference is the SPH error itself."
        )
    a = f.amplitude
    if a is not None:
        k2 = "" if a.k2_pi2 == 1 else f"{a.k2_pi2:g} "
        faster = "fast" if a.bias > 0 else "slow"
        text.append(
            f"With {a.ghosts} ghosts the error of the {a.operator} run is a uniform "
            f"error of the amplitude: it ends with heat_error = {a.heat_error:+.3g}, the size of "
            f"its l2_rel ({a.l2_rel:.3g}). The mode {a.initial} decays as exp(-lambda "
            f"{k2}pi^2 t), so at t = {a.t_end:g} that is a decay too {faster} by "
            f"lambda_eff/lambda - 1 = {a.bias:+.1%}: the lattice bias of the {a.operator} form "
            f"at h = {cell_text(a.h_factor)} dx (docs/results.md, 'Operators on the lattice'), which "
            "the boundary treatment does not remove."
        )
        if a.opposite is not None:
            ghosts, ha = a.opposite
            text.append(
                f"The as-printed run ({ghosts} particles) ends with heat_error = {ha:+.3g}, of "
                "the opposite sign: its walls add an error that offsets the bias, so its smaller "
                "distance from FD is a compensation of two errors, not a more accurate method."
            )
    return [" ".join(text)]


@sentences.register
def _(f: SupportExplanation) -> list[str]:
    (lo, hi), (nlo, nhi) = f.others_l2_rel, f.others_neighbours
    text = (
        f"{f.operator} with the muller kernel: l2_rel = {f.l2_rel:.3g} at nx = {cell_text(f.nx)}, "
        f"against {lo:.2g} to {hi:.2g} with the other kernels. "
        f"The muller kernel's support is h, not 2h: at h = {cell_text(f.h_factor)} dx a "
        f"particle has {f.neighbours:.3g} neighbours (n_pairs / n_particles), against "
        f"{nlo:.3g} to {nhi:.3g} with the other kernels: "
        "only its nearest lattice neighbours. Over so few neighbours the lattice sum of the "
        f"kernel's moment is far from the integral the {f.operator} form is built on, so the "
        "effective diffusivity is far off."
    )
    if f.rate is not None:
        text += (
            f" Here the error is that of the decay rate: heat_error = {f.heat_error:+.3g}, so "
            f"the mode decays with lambda_eff/lambda = {f.rate:.2g}."
        )
    return [text]


# -- which operator when --------------------------------------------------------------------

GREW_WORDS = {
    "diverged": "diverges",
    "operator_unstable": "grows",
    "failed": "refused by the solver",
}


def verdict_reason(v: Verdict) -> str:
    """A verdict cell's one-line reason with the number behind it."""
    from analysis.studies.verdicts import SECOND_ORDER

    if v.why == "refused":
        return f"refused: {v.refused}"
    if v.why == "none":
        return ""
    if v.why == "not_ok":
        status, _nx, study = v.failures[0]
        more = len({s for _st, _n, s in v.failures} - {study})
        return f"{GREW_WORDS.get(status, status)} ({study}" + (
            f" and {plural(more, 'more study', 'more studies')})" if more else ")"
        )
    if v.why == "passes":
        return f"passes {len(v.passed)} of {len(v.ran)}"
    if v.why == "exact":
        return "exact (round-off)"
    if v.why == "heat":
        return f"heat drifts {drift_text(v.drift)}; order {v.order:.2f}"
    order = (
        f"order {v.lo:.2f}–{v.hi:.2f}"
        if v.n > 1 and math.isfinite(v.lo) and v.hi - v.lo >= 0.005
        else f"order {v.order:.2f}"
    )
    if v.why == "stalls":
        text = f"stalls: order {v.order:.2f}"
        bias = bias_text(v.bias)
        if bias and not bias.startswith("no"):
            text += f", bias {bias}"
    elif v.reachable < SECOND_ORDER:
        text = f"{order}, the best here"
    else:
        text = order
    if math.isfinite(v.drift) and v.drift <= 1e-9 and v.why == "stalls":
        text += "; heat kept"
    return text


def verdict_detail(v: Verdict) -> str:
    """The cell's tooltip: the studies and runs behind the reason."""
    if v.why == "not_ok":
        return "; ".join(
            f"{study}: {status} at nx = {', '.join(f'{n:g}' for n in nx)}"
            for status, nx, study in v.failures
        )
    if v.why == "passes":
        return "passes " + (", ".join(v.passed) or "none") + " of " + ", ".join(v.ran)
    if v.why in ("order", "stalls", "heat", "exact") and v.study:
        text = f"lowest case: {v.study}, order {v.order:.2f}"
        if v.n > 1:
            text += f"; {plural(v.n, 'case')} counted"
        if math.isfinite(v.drift):
            text += f"; largest heat drift {v.drift:.2g}"
        return text
    return ""


# -- moving particles ------------------------------------------------------------------------


def _moving_method(operator: str, kernel: str, shifting: str) -> str:
    return (
        f"{operator} ({kernel}, "
        + ("no shifting" if shifting == "none" else f"{shifting} shifting")
        + ")"
    )


@sentences.register
def _(f: FlowFindings) -> list[str]:
    out = []
    if f.best is not None:
        b = f.best
        order = f", order {b.order:.2f}" if math.isfinite(b.order) else ""
        out.append(
            f"Most accurate at nx = {cell_text(b.nx)}: {_moving_method(b.operator, b.kernel, b.shifting)} "
            f"on the {b.distribution}, {f.norm} {b.error:.2g}{order}."
        )
    for operator, shifting, why in f.failed:
        out.append(f"{operator} with shifting {shifting}: {why}.")
    if math.isfinite(f.drift_plain):
        out.append(f"Without shifting the heat drifts by at most {f.drift_plain:.1g}.")
    if math.isfinite(f.disorder_shifted) and math.isfinite(f.disorder_plain):
        out.append(
            f"Shifting holds the kernel sum within {f.disorder_shifted:.2g} of 1 at the finest "
            f"resolution ({f.disorder_plain:.2g} without), at a heat drift of up to "
            f"{f.drift_shifted:.1g}."
        )
    elif math.isfinite(f.disorder_plain):
        out.append(
            f"The kernel sum strays by up to {f.disorder_plain:.2g} from 1 at the finest resolution."
        )
    return out


def _ratio(other: float, own: float) -> str:
    if not (math.isfinite(other) and math.isfinite(own)) or own == 0:
        return ""
    return f", {other / own:.2g} times SPH's"


@sentences.register
def _(f: PecletFinding) -> list[str]:
    return [
        f"At Pe = {f.peclet:g}, SPH {f.method}: l2_rel {_g3(f.sph)}; {f.eulerian} at equal "
        f"unknowns {_g3(f.equal_unknowns)}{_ratio(f.equal_unknowns, f.sph)}, at the nearest "
        f"wall time (nx = {f.equal_time_nx}) {_g3(f.equal_time)}{_ratio(f.equal_time, f.sph)}"
        + (
            f"; the field has decayed to its mean (contrast {f.contrast:.1g}): the errors "
            "measure only what keeps the mean."
            if f.contrast < DECAYED
            else "."
        )
    ]


@sentences.register
def _(f: OnFlow) -> list[str]:
    parts = [
        f"{operator} ({kernel}) order {order:.2f}, heat drift {drift:.1g}"
        for operator, kernel, order, drift in f.rows
    ]
    return [
        "On particles the Taylor-Green cells carry and pile up (the scorecard's flow study): "
        + "; ".join(parts)
        + " (an operator and kernel missing here has no order there: it failed or was not run)."
    ]


# -- nonlinear conduction --------------------------------------------------------------------

PROBLEM_WORDS = {
    "slab": "the steady slab",
    "manufactured": "the manufactured transient",
}
SAME = 0.05  # rules whose largest errors differ by less than this share do not differ


def _orders(orders: tuple[float, float]) -> str:
    lo, hi = orders
    if not math.isfinite(lo):
        return "exact to round-off"
    return f"order {lo:.2f}" if abs(hi - lo) < 0.005 else f"orders {lo:.2f} to {hi:.2f}"


def _choice(c: RuleChoice, default: str) -> str:
    if c.worst_error - c.best_error < SAME * c.worst_error:
        return (
            f"{c.operator}: the rules do not differ (largest errors {c.best_error:.2g} to "
            f"{c.worst_error:.2g}: the operator's own error dominates)"
        )
    if c.best == default or not math.isfinite(c.default_error):
        return f"{c.operator}: {c.best} ({c.best_error:.2g}; the others up to {c.worst_error:.2g})"
    return f"{c.operator}: {c.best} ({c.best_error:.2g} against {default}'s {c.default_error:.2g})"


@sentences.register
def _(f: PairRuleFindings) -> list[str]:
    out = []
    for problem in dict.fromkeys(r.problem for r in f.rules):
        parts = []
        for r in (r for r in f.rules if r.problem == problem):
            text = f"{r.rule} {_orders(r.orders)}, largest error {r.largest_error:.2g} at nx = {r.finest_nx}"
            if math.isfinite(r.orders[0]):
                text += f", bias up to {r.largest_bias:.2g}"
            if math.isfinite(r.newton_max):
                text += f", at most {r.newton_max:g} Newton iterations"
            if r.failed:
                text += f", {plural(r.failed, 'line')} with runs not ok"
            parts.append(text)
        out.append(f"On {PROBLEM_WORDS.get(problem, problem)}: " + "; ".join(parts) + ".")
    out.append(
        "The rule with the smallest largest error over both problems, per operator: "
        + "; ".join(_choice(c, f.default) for c in f.choices)
        + "."
    )
    return out


def _phases(T_0: float) -> str:
    return "one-phase" if T_0 == 0 else f"two-phase (T_0 = {T_0:g})"


def _listed(values, digits: str = ".2g") -> str:
    return ", ".join(f"{v:{digits}}" for v in values)


@sentences.register
def _(f: FrontLine) -> list[str]:
    e = f.errors
    return [
        f"{f.operator}, {_phases(f.T_0)}"
        + (f", mushy range {f.mushy_range:g}" if f.mushy_range else ", sharp front")
        + f": at nx = {e[0].nx} and St = {_listed([x.st for x in e], 'g')} the melted volume's "
        f"front errs by up to {_listed([x.volume for x in e])} (orders "
        f"{_listed([x.volume_order for x in e], '.2f')} over the study's nx), the count of whole "
        f"particles by {_listed([x.jumps for x in e])} (orders "
        f"{_listed([x.jumps_order for x in e], '.2f')})."
    ]


@sentences.register
def _(f: NonlinearChoice) -> list[str]:
    out = []
    if f.choices:
        out.append(
            "With a conductivity of T, the pair rule with the smallest error per operator: "
            + "; ".join(_choice(c, DEFAULT_RULE) for c in f.choices)
            + "."
        )
    if f.fronts:
        out.append(
            f"The enthalpy method's melting front at nx = {f.nx} (the melted volume, Stefan "
            "numbers and problems of the study): "
            + "; ".join(f"{op} {lo:.2g} to {hi:.2g}" for op, lo, hi in f.fronts)
            + "."
        )
    return out
