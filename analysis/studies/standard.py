"""Standard cases: published problems with tabulated values, judged from the runs.

A case (the registry :data:`CASES`) lists its tabulated quantities, each a :class:`Quantity`: a probe
temperature (``Result.probes[name]``) or the heat flow through a named side
(``Result.heat_flow[side]``, the heat leaving through it; ``sign = -1`` for the heat
entering), with its reference value, its tolerance and where both come from. The problem
itself is a catalogue entry (``sph/problem/problems.yaml``) whose probes carry the names used
here; the workflow config's ``standard_cases:`` names the studies that run each case
(docs/workflow-config.md). A new case is a function returning its quantities, registered
with ``@CASES.register(name, source=..., notes=...)`` (the first docstring line is its
title), a problem and a study: nothing else in the code names a case. An installed
distribution adds cases through the entry-point group ``analysis.standard_cases``
(docs/extending.md).

A quantity passes in a run when the run is ``ok`` and |computed - reference| <=
tolerance; a run passes the case when every quantity passes. :func:`standard_table` makes
the long table (a row per case x quantity x run), :func:`summary` the verdict per case
and run with its cost, and :func:`cheapest` the cheapest passing run of each case: the
fewest particles, then the fewest neighbour pairs, then the shortest wall time (wall
times of small runs are mostly noise; the particle and pair counts are not).

A pass counts (``passed_finer``) only when it holds at every finer resolution of the same
configuration in the study: the runs whose ids differ only in their ``nx=`` part
(:func:`configuration`). A run whose error changes sign on the way to a biased limit
passes at one coarse nx by chance and fails at every finer one; such a pass is not the
configuration's, and it is neither the cheapest run nor a case passed.

A case may also name reference solvers (``check`` in the config, one or a list, e.g.
finite elements on a uniform and on a graded mesh) evaluated at its probe points: their
rows (``solver`` = the method) show whether the set-up itself reproduces the published
values, so that a miss of the SPH runs is theirs and not the set-up's. A check gives no
heat flows (its rows there are empty) and is never a candidate for the cheapest run. A
check's ``name`` stands in its label for the options that are mappings or lists (a
graded mesh's ``resolution``): ``fem (graded, n = 50, order = 1)``.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np
import pandas as pd

from sph.problem.registry import Entry, Registry

PROBE, HEAT_FLOW = "probe", "heat_flow"
SPH = "sph"

# The long table, in this order (docs/workflow-config.md, The standard cases tables).
COLUMNS = [
    "case",
    "quantity",
    "kind",
    "at",
    "unit",
    "solver",
    "study",
    "run_id",
    "status",
    "operator",
    "kernel",
    "h_factor",
    "nx",
    "n_particles",
    "unknowns",
    "n_pairs",
    "wall_s",
    "value",
    "reference",
    "tolerance",
    "abs_error",
    "passed",
    "reference_source",
]
SUMMARY_COLUMNS = [
    "case",
    "solver",
    "study",
    "run_id",
    "status",
    "operator",
    "kernel",
    "h_factor",
    "nx",
    "n_particles",
    "unknowns",
    "n_pairs",
    "wall_s",
    "n_quantities",
    "n_passed",
    "passed",
    "passed_finer",
    "worst_quantity",
    "worst_abs_error",
    "worst_tolerance",
    "cheapest",
]


@dataclass(frozen=True)
class Quantity:
    """One tabulated value of a case."""

    name: str  # as the report shows it, e.g. "T(A)"
    kind: str  # PROBE or HEAT_FLOW
    at: str  # the probe's name in the problem, or the side ("y-")
    reference: float
    tolerance: float
    unit: str
    source: str  # where the reference value and the tolerance come from
    sign: float = 1.0  # HEAT_FLOW: +1 the heat leaving through the side, -1 the heat entering

    def value(self, probes: Mapping[str, float], flows: Mapping[str, float]) -> float:
        """The computed value from a run's probes and heat flows (final time); NaN if the
        run has none."""
        if self.kind == PROBE:
            return float(probes.get(self.at, math.nan))
        if self.kind == HEAT_FLOW:
            return self.sign * float(flows.get(self.at, math.nan))
        raise ValueError(f"quantity {self.name!r}: unknown kind {self.kind!r}")


@dataclass(frozen=True)
class Case(Entry):
    """A standard case: its title (``description``), its source and its tabulated
    quantities, which ``tabulated()`` gives (on first use)."""

    name: str
    description: str
    tabulated: Callable[[], Iterable[Quantity]]
    source: str
    notes: tuple[str, ...] = ()  # what the report says about the references

    @functools.cached_property
    def quantities(self) -> tuple[Quantity, ...]:
        return tuple(self.tabulated())

    def constraints(self) -> dict:
        return {"quantities": len(self.quantities), "source": self.source}

    def probes(self) -> list[str]:
        return [q.at for q in self.quantities if q.kind == PROBE]

    def sides(self) -> list[str]:
        return [q.at for q in self.quantities if q.kind == HEAT_FLOW]


# -- the cases ---------------------------------------------------------------------------


def iso1_series(x: float, y: float, terms: int = 2000) -> float:
    """ISO 10211 case 1: sum over odd n of 80/(n pi) sin(n pi x / 2) sinh(n pi y / 2) /
    sinh(n pi), the sinh ratio written as exponentials so that no term overflows."""
    n = np.arange(1, 2 * terms, 2)
    a = n * np.pi / 2
    ratio = np.exp(a * (y - 2)) * (1 - np.exp(-2 * a * y)) / (1 - np.exp(-4 * a))
    return float(np.sum(80 / (n * np.pi) * np.sin(a * x) * ratio))


ISO1_X = (0.25, 0.5, 0.75, 1.0)
ISO1_Y = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75)


def iso1_probe(x: float, y: float) -> str:
    """The name of the probe at (x, y) in the catalogue's ``iso10211_case1``."""
    return f"({x!r}, {y!r})"


ISO1_SOURCE = (
    "ISO 10211, test reference case 1: the series sum over odd n of 80/(n pi) "
    "sin(n pi x/2) sinh(n pi y/2) / sinh(n pi) (2000 odd terms); tolerance 0.1 K"
)
ISO2_SOURCE = "ISO 10211, test reference case 2, tabulated value; tolerance 0.1 K"
ISO2_POINTS = {
    "A": 7.1,
    "B": 0.8,
    "C": 7.9,
    "D": 6.3,
    "E": 0.8,
    "F": 16.4,
    "G": 16.3,
    "H": 16.8,
    "I": 18.3,
}

ISO3_SOURCE = "ISO 10211, test reference case 3, tabulated value; tolerance 1 %"
ISO3_SOURCE_T = "ISO 10211, test reference case 3, tabulated value; tolerance 0.1 K"

CASES: Registry[Case] = Registry(
    "standard case", Case, "tabulated", group="analysis.standard_cases"
)


@CASES.register(
    "iso10211_case1",
    source="EN ISO 10211, Annex A, test reference case 1 (square conduction field)",
    notes=(
        "The standard tabulates this series rounded; the series itself is the reference "
        "value here, so a computed value is judged against the exact temperature and "
        "not against its rounding.",
    ),
)
def _iso10211_case1():
    """ISO 10211, test reference case 1"""
    return tuple(
        Quantity(
            f"T{iso1_probe(x, y)}",
            PROBE,
            iso1_probe(x, y),
            iso1_series(x, y),
            0.1,
            "C",
            ISO1_SOURCE,
        )
        for x in ISO1_X
        for y in ISO1_Y
    )


@CASES.register(
    "iso10211_case2",
    source="EN ISO 10211, Annex A, test reference case 2 (a 2D composite section)",
    notes=(
        "The domain is in metres and k in W/(m K), so the heat flow of a 2D run is per "
        "metre of length: the heat entering through y = 0 is -Result.heat_flow['y-'] "
        "(heat_flow counts the heat leaving through a side).",
    ),
)
def _iso10211_case2():
    """ISO 10211, test reference case 2"""
    points = [
        Quantity(f"T({p})", PROBE, p, t, 0.1, "C", ISO2_SOURCE) for p, t in ISO2_POINTS.items()
    ]
    return points + [
        Quantity(
            "heat flow in through the interior face y = 0",
            HEAT_FLOW,
            "y-",
            9.5,
            0.1,
            "W/m",
            "ISO 10211, test reference case 2, tabulated value; tolerance 0.1 W/m",
            sign=-1.0,
        ),
    ]


@CASES.register(
    "iso10211_case3",
    source="EN ISO 10211, Annex C, test reference case 3 (3D: a building corner whose "
    "floor slab pierces the insulation to a balcony)",
    notes=(
        "The set-up is that of the Feel++ toolbox's ISO 10211 case files "
        "(toolboxes/heat/cases/Building/ThermalBridgesENISO10211/case3), the "
        "standard's figure not at hand; the lowest surface temperature of each room "
        "is probed at the corner where its two walls meet the slab, this project's "
        "reading of where it lies. The 50 mm insulation and floor layers are two "
        "spacings thick at nx = 52 (dx = 25 mm), the finest lattice a 24 GiB machine "
        "holds comfortably (4 GiB, 44 s).",
    ),
)
def _iso10211_case3():
    """ISO 10211, test reference case 3"""
    return (
        Quantity(
            "heat flow out to the exterior",
            HEAT_FLOW,
            "exterior",
            59.98,
            0.5998,
            "W",
            ISO3_SOURCE,
        ),
        Quantity(
            "heat flow in from the lower room (20 C)",
            HEAT_FLOW,
            "lower_room",
            46.09,
            0.4609,
            "W",
            ISO3_SOURCE,
            sign=-1.0,
        ),
        Quantity(
            "heat flow in from the upper room (15 C)",
            HEAT_FLOW,
            "upper_room",
            13.89,
            0.1389,
            "W",
            ISO3_SOURCE,
            sign=-1.0,
        ),
        Quantity(
            "lowest surface temperature of the lower room",
            PROBE,
            "lower_corner",
            11.32,
            0.1,
            "C",
            ISO3_SOURCE_T,
        ),
        Quantity(
            "lowest surface temperature of the upper room",
            PROBE,
            "upper_corner",
            11.11,
            0.1,
            "C",
            ISO3_SOURCE_T,
        ),
    )


@CASES.register(
    "iso10211_case4",
    source="EN ISO 10211, Annex C, test reference case 4 (3D: an iron bar through an "
    "insulation layer)",
    notes=(
        "The set-up (dimensions, surface resistances, which faces meet which "
        "environment) is that of the Feel++ toolbox's ISO 10211 case files "
        "(toolboxes/heat/cases/Building/ThermalBridgesENISO10211/case4); the standard's "
        "figure itself was not at hand. The bar's cross-section is 2 x 4 spacings at "
        "nx = 40, 4 x 8 at nx = 80.",
    ),
)
def _iso10211_case4():
    """ISO 10211, test reference case 4"""
    return (
        Quantity(
            "warmest exterior surface temperature (the bar's end)",
            PROBE,
            "warmest",
            0.805,
            0.005,
            "C",
            "ISO 10211, test reference case 4, tabulated value; tolerance 0.005 K",
        ),
        Quantity(
            "heat flow out through the exterior face y = 0",
            HEAT_FLOW,
            "y-",
            0.540,
            0.0054,
            "W",
            "ISO 10211, test reference case 4, tabulated value; tolerance 1 % (0.0054 W)",
        ),
    )


@CASES.register(
    "nafems_t4",
    source="NAFEMS, The Standard NAFEMS Benchmarks, test T4 (2D conduction with convection)",
    notes=(
        "NAFEMS publishes the target value alone, no tolerance: 0.1 K, the tolerance "
        "ISO 10211 sets for its test reference cases, is this project's choice, and the "
        "table gives the absolute error of every run for any other.",
    ),
)
def _nafems_t4():
    """NAFEMS T4"""
    return (
        Quantity(
            "T(E) at (0.6, 0.2)",
            PROBE,
            "E",
            18.25,
            0.1,
            "C",
            "NAFEMS T4 target 18.25 C; tolerance 0.1 K chosen here (NAFEMS publishes none)",
        ),
    )


@CASES.register(
    "nafems_t3",
    source="NAFEMS, The Standard NAFEMS Benchmarks, test T3 (1D transient conduction with "
    "a wall temperature varying in time)",
    notes=(
        "A transient case: the wall x = 0.1 m follows 100 sin(pi t / 40) C, so the "
        "runs step b(t) at every stage; the value is the probe at the final time "
        "t = 32 s. The 0.1 K tolerance is this project's choice, as for T4.",
    ),
)
def _nafems_t3():
    """NAFEMS T3"""
    return (
        Quantity(
            "T(P) at x = 0.08 m, t = 32 s",
            PROBE,
            "P",
            36.60,
            0.1,
            "C",
            "NAFEMS T3 target 36.60 C; tolerance 0.1 K chosen here (NAFEMS publishes none)",
        ),
    )


# -- rows and verdicts -------------------------------------------------------------------------


def passes(value: float, reference: float, tolerance: float) -> bool:
    """|value - reference| <= tolerance; a missing (NaN) value never passes."""
    error = abs(float(value) - float(reference))
    return bool(np.isfinite(error) and error <= tolerance)


def run_record(result, study: str, run_id: str) -> dict:
    """What the tables need of one run (an ``sph.Result``): its settings, cost, status and
    its probes and heat flows at the final stored time."""
    meta, spec = result.meta, result.meta.get("spec", {})
    last = {
        k: float(np.asarray(v)[-1]) if np.size(v) else math.nan for k, v in result.probes.items()
    }
    flows = {
        k: float(np.asarray(v)[-1]) if np.size(v) else math.nan for k, v in result.heat_flow.items()
    }
    return {
        "solver": SPH,
        "study": study,
        "run_id": run_id,
        "status": result.status,
        "operator": spec.get("operator"),
        "kernel": spec.get("kernel"),
        "h_factor": spec.get("h_factor"),
        "nx": spec.get("nx"),
        "n_particles": meta.get("n_particles", len(result.u)),
        "unknowns": meta.get("n_particles", len(result.u)),
        "n_pairs": meta.get("n_pairs"),
        "wall_s": meta.get("wall_s"),
        "probes": last,
        "heat_flow": flows,
    }


# the options that set a check's resolution: its size (``nx`` of its record), left out
# of its configuration (``configuration``), so that a check's sizes make one line
RESOLUTION_OPTIONS = ("n", "nx")


def case_checks(entry: Mapping) -> list[dict]:
    """The checks of a case's config entry: its ``check``, one mapping or a list of them
    (none: [])."""
    check = entry.get("check")
    if not check:
        return []
    return [dict(c) for c in (check if isinstance(check, (list, tuple)) else [check])]


def check_label(method: str, options: Mapping, name: str | None = None) -> str:
    """``fem (n = 40, order = 1)``: the method and its options, as a check's run_id; a
    ``name`` first among them and in place of the options whose values are mappings or
    lists (``fem (graded, n = 40, order = 1)``), which the label does not show."""
    shown = [name] if name else []
    shown += [f"{k} = {v}" for k, v in options.items() if not isinstance(v, (Mapping, list, tuple))]
    return method + (" (" + ", ".join(shown) + ")" if shown else "")


def check_options(check: Mapping) -> list[dict]:
    """The options of each solve of a ``check`` (``{method, options, sizes}`` of the
    config): one per value of its ``sizes`` (``{n: [20, 40]}``: the resolution option and
    its values, smallest first), the size first among the options; ``options`` alone
    without sizes."""
    options = dict(check.get("options") or {})
    sizes = dict(check.get("sizes") or {})
    if not sizes:
        return [options]
    ((key, values),) = sizes.items()
    rest = {k: v for k, v in options.items() if k != key}
    return [{key: v, **rest} for v in sorted(values)]


def check_record(
    method: str,
    options: Mapping,
    values: Mapping[str, float],
    unknowns: float = math.nan,
    name: str | None = None,
) -> dict:
    """A reference solver's values at the probe points, as a record like a run's: its
    resolution option (``n``, ``nx``) as its ``nx``, its degrees of freedom as its
    ``unknowns`` (NaN when not counted), its label (``check_label``, with the check's
    ``name``) as its run_id."""
    size = next((options[k] for k in RESOLUTION_OPTIONS if k in options), math.nan)
    return {
        "solver": method,
        "study": "",
        "run_id": check_label(method, options, name),
        "status": "ok",
        "operator": "",
        "kernel": "",
        "h_factor": math.nan,
        "nx": size,
        "n_particles": math.nan,
        "unknowns": unknowns,
        "n_pairs": math.nan,
        "wall_s": math.nan,
        "probes": dict(values),
        "heat_flow": {},
    }


def check_values(
    case: Case, problem: Mapping, method: str, options: Mapping | None = None, cache_dir=None
) -> dict[str, float]:
    """A reference solver (``reference.solve``, cached by ``analysis.measure.references``) at the
    case's probe points of ``problem``, at its final time: probe name -> value."""
    from analysis.measure.references import at_particles

    names = case.probes()
    if not names:
        return {}
    points = np.array([problem["probes"][n] for n in names], dtype=float)
    t_end = problem.get("t_end")
    times = np.array([np.inf if t_end == "steady" else float(t_end)])
    problem = {k: v for k, v in problem.items() if k != "description"}
    u = at_particles(problem, points, times, method, dict(options or {}), cache_dir)
    return dict(zip(names, map(float, u[-1])))


def check_unknowns(problem: Mapping, method: str, options: Mapping | None = None) -> float:
    """The degrees of freedom of a reference solve of ``problem`` (NaN for a method that
    does not count them: ``analysis.measure.references.unknowns``)."""
    from analysis.measure.references import unknowns

    problem = {k: v for k, v in problem.items() if k != "description"}
    return unknowns(problem, method, dict(options or {}))


def case_rows(case: Case, records: Iterable[Mapping]) -> list[dict]:
    """A row per quantity of ``case`` and per record (a run, or a check)."""
    rows = []
    for record in records:
        ok = record["status"] == "ok"
        for q in case.quantities:
            check_without = record["solver"] != SPH and q.kind != PROBE
            value = q.value(record["probes"], record["heat_flow"]) if ok else math.nan
            error = abs(value - q.reference)
            rows.append(
                {
                    "case": case.name,
                    "quantity": q.name,
                    "kind": q.kind,
                    "at": q.at,
                    "unit": q.unit,
                    **{
                        k: record.get(k)
                        for k in (
                            "solver",
                            "study",
                            "run_id",
                            "status",
                            "operator",
                            "kernel",
                            "h_factor",
                            "nx",
                            "n_particles",
                            "unknowns",
                            "n_pairs",
                            "wall_s",
                        )
                    },
                    "value": value,
                    "reference": q.reference,
                    "tolerance": q.tolerance,
                    "abs_error": error,
                    # a check computes no heat flow: neither passed nor failed
                    "passed": None if check_without else passes(value, q.reference, q.tolerance),
                    "reference_source": q.source,
                }
            )
    return rows


def standard_table(
    records: Mapping[str, Sequence[Mapping]], cases: Mapping[str, Case] | None = None
) -> pd.DataFrame:
    """The long table: ``records[case]`` are the runs (and checks) of that case."""
    cases = CASES if cases is None else cases
    rows = [row for name, recs in records.items() for row in case_rows(cases[name], recs)]
    return pd.DataFrame(rows, columns=COLUMNS)


def _judged(rows: pd.DataFrame) -> pd.DataFrame:
    return rows[rows["passed"].notna()]


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """A row per case and run: quantities passed, the verdict, the worst quantity (largest
    error over tolerance) and the cost; ``cheapest`` marks each case's cheapest passing run."""
    out = []
    keys = ["case", "solver", "study", "run_id"]
    for _key, rows in table.groupby(keys, sort=False, dropna=False):
        first = rows.iloc[0]
        judged = _judged(rows)
        passed = judged["passed"].astype(bool)
        ratio = (judged["abs_error"] / judged["tolerance"]).fillna(np.inf)
        worst = judged.loc[ratio.idxmax()] if len(judged) else None
        out.append(
            {
                **{c: first[c] for c in SUMMARY_COLUMNS[:13]},
                "n_quantities": len(judged),
                "n_passed": int(passed.sum()),
                "passed": bool(len(judged) and passed.all()),
                "worst_quantity": worst["quantity"] if worst is not None else "",
                "worst_abs_error": worst["abs_error"] if worst is not None else math.nan,
                "worst_tolerance": worst["tolerance"] if worst is not None else math.nan,
                "passed_finer": False,
                "cheapest": False,
            }
        )
    frame = pd.DataFrame(out, columns=SUMMARY_COLUMNS)
    frame["passed_finer"] = passed_finer(frame)
    for case in frame["case"].unique():
        best = cheapest(frame, case)
        if best is not None:
            frame.loc[best, "cheapest"] = True
    return frame


def configuration(run_id: str) -> str:
    """A run's configuration: its id without the ``nx=`` part (``nx=40_operator=gradient``
    -> ``operator=gradient``); a check's label without its resolution ``n`` (``fem (n = 40,
    order = 1)`` -> ``fem (order = 1)``; likewise ``nx``); an id without either (a named run)
    is its own."""
    text = str(run_id)
    check = _CHECK_LABEL.fullmatch(text)
    if check:
        options = [
            o
            for o in check["options"].split(", ")
            if not o.startswith(tuple(f"{k} = " for k in RESOLUTION_OPTIONS))
        ]
        return check["method"] + (f" ({', '.join(options)})" if options else "")
    return _NX_PART.sub("", text).strip("_") or "base"


_NX_PART = re.compile(r"(?:^|_)nx=[^_]*(?=_|$)")
_CHECK_LABEL = re.compile(r"(?P<method>[^ (]+) \((?P<options>.*)\)")


def passed_finer(summary_frame: pd.DataFrame) -> pd.Series:
    """Per row: passed here and at every larger nx of the same case, solver, study and
    :func:`configuration` (a row without nx: its own verdict)."""
    passed = summary_frame["passed"].astype(bool)
    nx = pd.to_numeric(summary_frame["nx"], errors="coerce")
    keys = [
        summary_frame["case"],
        summary_frame["solver"],
        summary_frame["study"].fillna(""),
        summary_frame["run_id"].map(configuration),
    ]
    out = passed.copy()
    for _key, index in summary_frame.groupby(keys, sort=False).groups.items():
        order = nx[index].sort_values(ascending=False, kind="stable").index
        holds = True
        for i in order:  # from the finest down: a pass counts while every finer one passed
            holds = holds and bool(passed[i])
            out[i] = holds if not math.isnan(nx[i]) else bool(passed[i])
    return out


def cheapest(summary_frame: pd.DataFrame, case: str):
    """The index (in ``summary_frame``) of the cheapest SPH run whose pass of ``case``
    holds at every finer nx (``passed_finer``): the fewest particles, then the fewest pairs,
    then the shortest wall time; None if there is none."""
    rows = summary_frame[
        (summary_frame["case"] == case)
        & (summary_frame["solver"] == SPH)
        & summary_frame["passed_finer"].astype(bool)
    ]
    if rows.empty:
        return None
    order = rows.assign(
        **{c: pd.to_numeric(rows[c], errors="coerce") for c in ("n_particles", "n_pairs", "wall_s")}
    )
    return order.sort_values(["n_particles", "n_pairs", "wall_s"], kind="stable").index[0]


def _verdict(passed, holds) -> str:
    if not passed:
        return ""
    return " (all)" if holds else " (all; not at a finer nx)"


def read(path) -> pd.DataFrame:
    """A standard-cases table (long or summary) as written, ``passed`` and ``cheapest`` back
    to booleans (an empty ``passed``: a quantity a check does not compute)."""
    frame = pd.read_csv(path)
    for column in ("passed", "passed_finer", "cheapest"):
        if column in frame:
            frame[column] = frame[column].map(
                lambda v: (
                    v
                    if isinstance(v, bool)
                    else {"true": True, "false": False}.get(str(v).strip().lower(), None)
                )
            )
    return frame


def to_markdown(
    table: pd.DataFrame, summary_frame: pd.DataFrame, cases: Mapping[str, Case] | None = None
) -> str:
    """The summary per case as Markdown: a line per run, the cheapest passing run."""
    cases = CASES if cases is None else cases
    lines = ["# Standard cases", ""]
    for name, rows in summary_frame.groupby("case", sort=False):
        case = cases.get(name)
        lines += [
            f"## {case.description if case else name}",
            "",
            "| solver | run | passed | worst quantity | abs error | tolerance | particles | wall s |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in rows.itertuples(index=False):
            lines.append(
                f"| {r.solver} | {r.run_id} | {r.n_passed}/{r.n_quantities}"
                f"{_verdict(r.passed, r.passed_finer)} | {r.worst_quantity} | "
                f"{r.worst_abs_error:.3g} | {r.worst_tolerance:g} | {_int(r.n_particles)} | "
                f"{_num(r.wall_s)} |"
            )
        best = rows[rows["cheapest"].astype(bool)]
        lines.append("")
        if len(best):
            b = best.iloc[0]
            lines.append(
                f"Cheapest passing run: {b['run_id']} ({_int(b['n_particles'])} particles, "
                f"{_num(b['wall_s'])} s)."
            )
        else:
            lines.append("No SPH run passes every quantity at its nx and every finer one.")
        lines.append("")
    return "\n".join(lines)


def _int(value) -> str:
    v = pd.to_numeric(value, errors="coerce")
    return "–" if pd.isna(v) else str(int(v))


def _num(value) -> str:
    v = pd.to_numeric(value, errors="coerce")
    return "–" if pd.isna(v) else f"{float(v):.3g}"
