"""Which operator when: a verdict per operator and situation, computed from the study tables.

A *case* is one row of a study's convergence table in nx (one method: operator, kernel,
h / dx, wall treatment, particles, ...) with the runs behind it (:func:`cases`). Each
case is placed by what it measures, read from its runs' specs (the study table has every
key of a run's spec) or from its problem:

* ``wall``: the wall treatment (``ghosts``): ``mirror`` on a box (planar walls) or on a
  shape (``mirror, curved``: the generalised mirror), ``wall`` (wall particles),
  ``phantom``; ``periodic`` when every side is periodic (no wall at all);
* ``distribution``: ``relaxed`` particles, ``jittered`` (a lattice with jitter > 0), or
  the ``lattice``;
* ``material``: ``interfaces`` (a conductivity that varies: regions of ``materials``, or
  an expression), ``anisotropic`` (a tensor with unequal principal values), else
  ``uniform``;
* ``insulated`` (every side -k du/dn = 0: the heat content must stay) and ``robin`` (some
  side convective).

The rows (:func:`verdicts`): each (wall, distribution) pair with a uniform material, then
the material interfaces, the anisotropic conductivity, insulated walls, convective walls,
h / dx other than the default, and the standard cases. Every row but the last takes the
cases at the default kernel (``METHOD_DEFAULTS``), every row but ``h / dx`` those at the
default h / dx; a row no case measures is left out (and named: ``unmeasured``). Cases run
with the as-printed time scheme (the paper's eq. 24, an integrator that is not
consistent: claim 6) are left out: they judge the time scheme, not the operator.

A cell (operator x row) is judged on its cases, in this order:

1. the registry refuses the combination (``laplace`` with a varying conductivity:
   ``constant_conductivity``; an operator without ``tensor`` with an anisotropic one; a
   ``periodic_only`` operator with walls): **avoid**, "refused";
2. no case: **not measured** (never a guess);
3. a run of a case grew or failed (status ``diverged``, ``operator_unstable`` or
   ``failed``; ``dt_above_limit`` runs integrated nothing and are not counted): **avoid**;
4. otherwise the case with the lowest verdict decides, by its fitted order p
   (``order_<norm>``, every ok run). Orders are judged where the study's problem shows
   that it allows second order (some method reaches SECOND_ORDER in the same study):
   **recommended** if p >= SECOND_ORDER - ORDER_TOL, **usable** if p >= FIRST_ORDER,
   else **avoid** ("stalls"). Where no method of the study reaches SECOND_ORDER (a
   re-entrant corner, a material interface, or only weak methods tested) the best order
   there, p*, is the most the data shows: within ORDER_TOL of it is **usable** at best,
   below FIRST_ORDER **avoid**; these cases count only when the cell has no case of the
   first kind (``limited``). A study where no method reaches FIRST_ORDER tells no
   operator apart: its orders are not counted (``uninformative``). A case with fewer
   than two ok runs has no order and is not counted; a case whose error at its finest nx
   is below EXACT is exact to round-off (a field the operator reproduces, e.g. a linear
   one): **recommended**, whatever order round-off gives;
5. in the row of insulated walls, a heat drift above HEAT_TOL (max |Q(t_end)/Q(0) - 1|
   over the case's ok runs) lowers **recommended** to **usable**.

The standard cases' row (``analysis.studies.standard``'s summary, any kernel; a pass
counts when it holds at every finer nx, ``passed_finer``): among the
cases that some SPH run passes (the others tell no operator apart: ``unpassed``), the
operator passes every one it ran: **recommended**; some: **usable**; none: **avoid**; it
ran none of them: **not measured**.

Thresholds, each from a tolerance the project states elsewhere or from double precision:

* SECOND_ORDER = 1.7: the lower end of the band in which claim 6 calls an order second
  (``analysis.studies.claims.claim_time_order``, config ``claims.claim6.band``);
* FIRST_ORDER = 1.0: the order at which the scorecard counts a geometry study as passed
  (``analysis.studies.scorecard`` ``min_order``);
* ORDER_TOL = 0.1: the precision to which the scorecard compares orders (it ranks them
  rounded to 0.1);
* HEAT_TOL = 1e-9: claim 5's tolerance for "conserves heat" (config
  ``claims.claim5.tolerance``);
* EXACT = 1e-10: a relative error at round-off, 1e6 times double precision's 1.1e-16
  (a run's error gathers round-off over up to 1e6 steps or solver iterations).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

from analysis.studies.claims import select
from analysis.studies.scorecard import DEFAULTS as SCORECARD_DEFAULTS

RECOMMENDED, USABLE, AVOID, NOT_MEASURED = "recommended", "usable", "avoid", "not measured"
RANK = {AVOID: 0, USABLE: 1, RECOMMENDED: 2}

SECOND_ORDER = 1.7
FIRST_ORDER = float(SCORECARD_DEFAULTS["min_order"])
ORDER_TOL = 0.1
HEAT_TOL = 1e-9
EXACT = 1e-10

GREW = ("diverged", "operator_unstable")
BAD = (*GREW, "failed")  # dt_above_limit: nothing integrated, not counted
INCONSISTENT_INTEGRATORS = ("as_printed",)

WALLS = ("mirror", "mirror, curved", "wall", "phantom", "periodic")
DISTRIBUTIONS = ("lattice", "jittered", "relaxed")
WALL_TEXT = {
    "mirror": "mirror ghosts, box",
    "mirror, curved": "mirror ghosts, curved wall",
    "wall": "wall particles",
    "phantom": "phantom particles",
    "periodic": "periodic, no wall",
}
WALL_PHRASE = {
    "mirror": "mirror ghosts at planar walls",
    "mirror, curved": "mirror ghosts at curved walls",
    "wall": "wall particles",
    "phantom": "phantom particles",
    "periodic": "periodic sides",
}


def situation_phrase(wall: str, distribution: str) -> str:
    """'wall particles on a clipped lattice': a wall x distribution row in a sentence."""
    on = {"jittered": "jittered particles", "relaxed": "relaxed particles"}.get(distribution)
    if on is None:
        on = "a clipped lattice" if wall in ("wall", "mirror, curved") else "a lattice"
    return f"{WALL_PHRASE.get(wall, wall)} on {on}"


CASE_COLUMNS = [
    "study",
    "operator",
    "kernel",
    "h_factor",
    "integrator",
    "wall",
    "distribution",
    "material",
    "insulated",
    "robin",
    "dim",
    "order",
    "n_fitted",
    "failures",
    "finest_nx",
    "finest_error",
    "drift",
    "wall_s",
]


# -- what a case measures -------------------------------------------------------------------


def _json(value):
    if isinstance(value, str):
        try:
            return json.loads(value)
        except ValueError:
            return value
    return value


def _missing(value) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value)) or value == ""


def conditions(boundary) -> list[Mapping]:
    """Every condition of a boundary mapping (a side's, a part's, each entry of a list)."""
    boundary = _json(boundary)
    if not isinstance(boundary, Mapping):
        return []
    out: list[Mapping] = []
    for value in boundary.values():
        for entry in value if isinstance(value, list) else [value]:
            if isinstance(entry, Mapping):
                out.append(entry)
    return out


def _is_number(value) -> bool:
    try:
        float(value)
        return True
    except (TypeError, ValueError):
        return False


def material_kind(spec: Mapping) -> str:
    """``interfaces``, ``anisotropic`` or ``uniform`` (module docstring)."""
    if spec.get("materials") not in (None, "", [], "[]") and not _missing(spec.get("materials")):
        return "interfaces"
    for key in ("conductivity", "diffusivity"):
        value = _json(spec.get(key))
        if _missing(value):
            continue
        if isinstance(value, Mapping) and "principal" in value:
            principal = [float(v) for v in value["principal"]]
            return "anisotropic" if max(principal) != min(principal) else "uniform"
        if isinstance(value, list):
            matrix = np.asarray(value, dtype=float)
            iso = np.allclose(matrix, matrix[0, 0] * np.eye(len(matrix)))
            return "uniform" if iso else "anisotropic"
        if not _is_number(value):
            return "interfaces"
    return "uniform"


def wall_kind(spec: Mapping) -> str:
    """The wall treatment of a run (module docstring)."""
    found = conditions(spec.get("boundary"))
    if found and all(c.get("type") == "periodic" for c in found):
        return "periodic"
    ghosts = spec.get("ghosts")
    ghosts = "mirror" if _missing(ghosts) else str(ghosts)
    domain = _json(spec.get("domain"))
    curved = isinstance(domain, Mapping) and "box" not in domain
    return "mirror, curved" if ghosts == "mirror" and curved else ghosts


def distribution_kind(spec: Mapping) -> str:
    particles = spec.get("particles")
    if not _missing(particles) and str(particles) != "lattice":
        return str(particles)
    jitter = pd.to_numeric(spec.get("jitter"), errors="coerce")
    return "jittered" if pd.notna(jitter) and jitter > 0 else "lattice"


def _insulated(found: Sequence[Mapping]) -> bool:
    return bool(found) and all(
        c.get("type") == "neumann" and float(_json(c.get("flux", 0)) or 0) == 0
        if _is_number(_json(c.get("flux", 0)) or 0)
        else False
        for c in found
    )


def cases(
    studies: Mapping[str, Mapping],
    parts: Mapping[str, Mapping],
    problems: Mapping[str, Mapping] | None = None,
) -> pd.DataFrame:
    """A row per case (module docstring) of the studies with a convergence table in nx.

    ``studies``: name -> the study's settings (its ``problem``, ``convergence``);
    ``parts``: name -> {"table": the study table, "convergence": its convergence table};
    ``problems``: name -> the problem (for what a table lacks)."""
    from sph.problem.spec import METHOD_DEFAULTS

    rows = []
    for name, study in studies.items():
        part = parts.get(name) or {}
        conv, table = part.get("convergence"), part.get("table")
        settings = study.get("convergence") or {}
        if conv is None or not len(conv) or settings.get("variable", "nx") != "nx":
            continue
        norm = settings.get("norm", "l2_rel")
        problem = (problems or {}).get(study.get("problem")) or {}
        errors = [c for c in conv.columns if c.startswith(f"{norm}@nx=")]
        lead = [
            c
            for c in conv.columns
            if "@" not in c and not c.startswith("order") and c not in ("n_fitted", "note")
        ]
        for _, row in conv.iterrows():
            match = {c: row[c] for c in lead if not _missing(row[c])}
            runs = select(table, match) if table is not None and len(table) else pd.DataFrame()

            def value(key, default=None):
                if key in row.index and not _missing(row[key]):
                    return row[key]
                if key in runs and len(runs) and not _missing(runs[key].iloc[0]):
                    return runs[key].iloc[0]
                if key in problem:
                    return problem[key]
                return METHOD_DEFAULTS.get(key, default)

            spec = {
                k: value(k)
                for k in (
                    "operator",
                    "kernel",
                    "h_factor",
                    "ghosts",
                    "integrator",
                    "particles",
                    "jitter",
                    "boundary",
                    "domain",
                    "materials",
                    "conductivity",
                    "diffusivity",
                    "dim",
                )
            }
            found = conditions(spec["boundary"])
            statuses = runs[["nx", "status"]] if {"nx", "status"} <= set(runs) else pd.DataFrame()
            bad = statuses[statuses["status"].isin(BAD)] if len(statuses) else statuses
            failures = tuple(
                (status, tuple(sorted(float(n) for n in group["nx"])))
                for status, group in bad.groupby("status", sort=False)
            )
            values = [
                (float(c.split("=", 1)[1]), float(row[c])) for c in errors if pd.notna(row[c])
            ]
            finest = max(values) if values else (math.nan, math.nan)
            ok = runs[runs["status"] == "ok"] if "status" in runs else runs
            drift = (
                pd.to_numeric(ok["heat_drift"], errors="coerce").abs().max()
                if "heat_drift" in ok and len(ok)
                else math.nan
            )
            wall_s = (
                pd.to_numeric(runs["wall_s"], errors="coerce").sum()
                if "wall_s" in runs and len(runs)
                else math.nan
            )
            rows.append(
                {
                    "study": name,
                    "operator": str(spec["operator"]),
                    "kernel": str(spec["kernel"]),
                    "h_factor": float(pd.to_numeric(spec["h_factor"], errors="coerce")),
                    "integrator": str(spec["integrator"]),
                    "wall": wall_kind(spec),
                    "distribution": distribution_kind(spec),
                    "material": material_kind(spec),
                    "insulated": _insulated(found),
                    "robin": any(c.get("type") == "robin" for c in found),
                    "dim": pd.to_numeric(spec["dim"], errors="coerce"),
                    "order": float(pd.to_numeric(row.get(f"order_{norm}"), errors="coerce")),
                    "n_fitted": int(pd.to_numeric(row.get("n_fitted"), errors="coerce") or 0),
                    "failures": failures,
                    "finest_nx": finest[0],
                    "finest_error": finest[1],
                    "drift": float(drift) if pd.notna(drift) else math.nan,
                    "wall_s": float(wall_s) if pd.notna(wall_s) else math.nan,
                }
            )
    return pd.DataFrame(rows, columns=CASE_COLUMNS)


# -- verdicts -------------------------------------------------------------------------------


@dataclass(frozen=True)
class Verdict:
    """One cell: the verdict and what decided it. ``why``: ``refused`` (``refused`` the
    registry's reason), ``none`` (not measured), ``not_ok`` (``failures``: (status, nx,
    study)), ``order`` or ``stalls`` (``order`` the deciding case's order, in ``study``,
    against ``reachable`` = p*; ``lo``, ``hi`` the range over the ``n`` cases counted),
    ``heat`` (``drift``), ``exact`` (round-off), ``passes`` (standard cases: ``passed`` of
    ``ran``).
    ``bias``: lambda_eff / lambda - 1 of the lattice symbol at the row's kernel and h / dx
    in the deciding case's dimension, where a symbol table was given; ``drift``: the
    largest heat drift over the cases (insulated walls)."""

    verdict: str
    why: str
    study: str = ""
    order: float = math.nan
    reachable: float = math.nan
    lo: float = math.nan
    hi: float = math.nan
    n: int = 0
    failures: tuple = ()
    refused: str = ""
    drift: float = math.nan
    bias: float = math.nan
    passed: tuple[str, ...] = ()
    ran: tuple[str, ...] = ()


@dataclass(frozen=True)
class Row:
    """A situation: its key, its label (plain text, the table's), a verdict per operator
    and the situation as a sentence says it (``phrase``)."""

    key: str
    label: str
    cells: Mapping[str, Verdict]
    phrase: str = ""


@dataclass(frozen=True)
class Verdicts:
    """The table: the operators (columns, registry order), the rows, the kernel and h / dx
    the rows take, the rows no case measures, the studies where no method reaches
    SECOND_ORDER (``limited``) or FIRST_ORDER (``uninformative``), each with its best
    order, and the standard cases no run passes."""

    operators: tuple[str, ...]
    rows: tuple[Row, ...]
    kernel: str
    h_factor: float
    unmeasured: tuple[str, ...] = ()
    limited: tuple[tuple[str, float], ...] = ()
    uninformative: tuple[tuple[str, float], ...] = ()
    unpassed: tuple[str, ...] = ()
    thresholds: Mapping[str, float] = field(
        default_factory=lambda: {
            "second_order": SECOND_ORDER,
            "first_order": FIRST_ORDER,
            "order_tol": ORDER_TOL,
            "heat_tol": HEAT_TOL,
        }
    )


def refusal(operator: str, row: str) -> str:
    """The registry's reason why ``operator`` cannot run the situation ``row``, or ''."""
    from sph.discretise.operators import OPERATORS

    if operator not in OPERATORS:
        return ""
    entry = OPERATORS[operator]
    if row == "interfaces" and entry.constant_conductivity:
        return "constant conductivity only"
    if row == "anisotropic" and not entry.tensor:
        return "scalar conductivity only"
    walled = row in ("insulated", "robin", "interfaces") or (
        row.startswith(WALLS[:4]) and not row.startswith("periodic")
    )
    if walled and entry.periodic_only:
        return "periodic sides only"
    return ""


def _case_verdict(order: float, reachable: float) -> str:
    """A case's verdict by its order, in a study whose best order is ``reachable``."""
    if reachable >= SECOND_ORDER:
        if order >= SECOND_ORDER - ORDER_TOL:
            return RECOMMENDED
        return USABLE if order >= FIRST_ORDER else AVOID
    return USABLE if order >= max(FIRST_ORDER, reachable - ORDER_TOL) else AVOID


def _bias(symbols: pd.DataFrame | None, operator: str, kernel: str, dim, h: float) -> float:
    if symbols is None or not len(symbols) or pd.isna(dim):
        return math.nan
    at = symbols[
        (symbols["operator"] == operator)
        & (symbols["kernel"] == kernel)
        & (pd.to_numeric(symbols["dim"]) == int(dim))
        & ((pd.to_numeric(symbols["h_factor"]) - h).abs() < 1e-9)
    ]
    return float(at["lambda_eff_ratio"].iloc[0] - 1) if len(at) else math.nan


def judge(
    part: pd.DataFrame,
    reachable: Mapping[str, float],
    heat: bool = False,
    symbols: pd.DataFrame | None = None,
) -> Verdict:
    """The verdict on one cell from its cases ``part`` (rows of :func:`cases`);
    ``reachable``: study -> p*; ``heat``: the row of insulated walls."""
    if part.empty:
        return Verdict(NOT_MEASURED, "none")
    failing = part[part["failures"].map(bool)]
    drift = float(part["drift"].max()) if part["drift"].notna().any() else math.nan
    if len(failing):
        failures = tuple(
            (status, nx, r.study) for r in failing.itertuples() for status, nx in r.failures
        )
        return Verdict(AVOID, "not_ok", study=failing["study"].iloc[0], failures=failures)
    bar = part["study"].map(lambda s: reachable.get(s, 0.0)).to_numpy(float)
    counted = part["n_fitted"].ge(2).to_numpy() & part["order"].notna().to_numpy()
    exact = (part["finest_error"] < EXACT).to_numpy()
    fitted = part[counted & (exact | (bar >= FIRST_ORDER))]
    full = part[counted & (exact | (bar >= SECOND_ORDER))]
    fitted = full if len(full) else fitted
    if fitted.empty:
        return Verdict(NOT_MEASURED, "none")
    exact = fitted["finest_error"] < EXACT
    judged = [
        (
            RANK[RECOMMENDED if is_exact else _case_verdict(r.order, reachable[r.study])],
            is_exact,
            r.order,
            i,
        )
        for i, (r, is_exact) in enumerate(zip(fitted.itertuples(), exact))
    ]
    rank, _exact, _order, at = min(judged)
    worst = fitted.iloc[at]
    orders = fitted.loc[~exact, "order"]
    verdict = next(v for v, k in RANK.items() if k == rank)
    why = "stalls" if verdict == AVOID else "exact" if worst["finest_error"] < EXACT else "order"
    if heat and verdict == RECOMMENDED and not drift <= HEAT_TOL:
        verdict, why = USABLE, "heat"
    return Verdict(
        verdict,
        why,
        study=str(worst["study"]),
        order=float(worst["order"]),
        reachable=float(reachable[worst["study"]]),
        lo=float(orders.min()) if len(orders) else math.nan,
        hi=float(orders.max()) if len(orders) else math.nan,
        n=len(fitted),
        drift=drift,
        bias=_bias(symbols, worst["operator"], worst["kernel"], worst["dim"], worst["h_factor"]),
    )


def standard_verdicts(
    summary: pd.DataFrame | None, operators: Sequence[str]
) -> tuple[dict[str, Verdict], tuple[str, ...]]:
    """The standard cases' row (module docstring) and the cases no SPH run passes."""
    from analysis.studies.standard_findings import flags, sph_runs

    if summary is None or not len(summary):
        return {}, ()
    runs = sph_runs(summary)
    passes = runs.assign(passed=flags(runs["passed_finer"]))  # passes that hold when refined
    by_case = passes.groupby("case", sort=False)["passed"].any()
    passable = [c for c, p in by_case.items() if p]
    unpassed = tuple(c for c, p in by_case.items() if not p)
    cells = {}
    for operator in operators:
        mine = passes[passes["operator"] == operator]
        ran = tuple(c for c in dict.fromkeys(mine["case"]) if c in passable)
        passed = tuple(c for c in ran if mine.loc[mine["case"] == c, "passed"].any())
        if not ran:
            cells[operator] = Verdict(NOT_MEASURED, "none", ran=tuple(dict.fromkeys(mine["case"])))
            continue
        verdict = RECOMMENDED if len(passed) == len(ran) else USABLE if passed else AVOID
        cells[operator] = Verdict(verdict, "passes", passed=passed, ran=ran)
    return cells, unpassed


def verdicts(
    case_rows: pd.DataFrame,
    standard_summary: pd.DataFrame | None = None,
    symbols: pd.DataFrame | None = None,
    operators: Sequence[str] | None = None,
) -> Verdicts:
    """The table of the module docstring from the cases (:func:`cases`), the standard
    cases' summary and the symbol table (for the bias beside an order that stalls)."""
    from sph.discretise.operators import OPERATORS
    from sph.problem.spec import METHOD_DEFAULTS

    operators = tuple(operators or OPERATORS)
    kernel, h = METHOD_DEFAULTS["kernel"], float(METHOD_DEFAULTS["h_factor"])
    data = case_rows[~case_rows["integrator"].isin(INCONSISTENT_INTEGRATORS)]
    measured = data[~(data["finest_error"] < EXACT)]  # round-off has no order
    best = measured.groupby("study")["order"].max() if len(data) else pd.Series(dtype=float)
    reachable = {s: float(b) for s, b in best.items() if pd.notna(b)}
    reachable.update({s: SECOND_ORDER for s in set(data["study"]) - set(reachable)})
    limited = tuple(
        (s, b) for s, b in reachable.items() if FIRST_ORDER <= b < SECOND_ORDER and s in best
    )
    uninformative = tuple((s, b) for s, b in reachable.items() if b < FIRST_ORDER)
    at_default = data[(data["kernel"] == kernel) & ((data["h_factor"] - h).abs() < 1e-9)]
    uniform = at_default[at_default["material"] == "uniform"]
    situations: list[tuple[str, str, pd.DataFrame]] = []
    phrases = {}
    for wall in WALLS:
        for distribution in DISTRIBUTIONS:
            key = f"{wall} / {distribution}"
            phrases[key] = situation_phrase(wall, distribution)
            situations.append(
                (
                    key,
                    f"{WALL_TEXT[wall]} · {distribution}",
                    uniform[(uniform["wall"] == wall) & (uniform["distribution"] == distribution)],
                )
            )
    situations += [
        (
            "interfaces",
            "material interfaces (varying k)",
            at_default[at_default["material"] == "interfaces"],
        ),
        (
            "anisotropic",
            "anisotropic conductivity",
            at_default[at_default["material"] == "anisotropic"],
        ),
        ("insulated", "insulated walls: heat kept?", uniform[uniform["insulated"]]),
        ("robin", "convective (Robin) walls", uniform[uniform["robin"]]),
    ]
    other_h = data[
        (data["kernel"] == kernel)
        & ((data["h_factor"] - h).abs() >= 1e-9)
        & (data["material"] == "uniform")
    ]
    hs = ", ".join(f"{v:g}" for v in sorted(other_h["h_factor"].dropna().unique()))
    situations.append(("h_factor", f"h / dx = {hs} (not {h:g})", other_h))
    rows, unmeasured = [], []
    for key, label, part in situations:
        cells = {
            op: (
                Verdict(AVOID, "refused", refused=refusal(op, key))
                if refusal(op, key)
                else judge(part[part["operator"] == op], reachable, key == "insulated", symbols)
            )
            for op in operators
        }
        if all(c.why in ("none", "refused") for c in cells.values()):
            if not part.empty or key.split(" / ")[0] in set(data["wall"]):
                unmeasured.append(label)
            continue
        rows.append(Row(key, label, cells, phrases.get(key, label)))
    standard, unpassed = standard_verdicts(standard_summary, operators)
    if standard and any(c.why != "none" for c in standard.values()):
        rows.append(Row("standard", "standard cases passed", standard, "the standard cases"))
    return Verdicts(
        operators=operators,
        rows=tuple(rows),
        kernel=kernel,
        h_factor=h,
        unmeasured=tuple(unmeasured),
        limited=limited,
        uninformative=uninformative,
        unpassed=unpassed,
    )
