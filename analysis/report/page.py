"""The self-contained report ``results/report.html`` (figures embedded, readable offline).

Sections, in order: a header naming the config files the report was built from, its
results root and its provenance (date, the project's git commit, package versions, the
machine); a note on the numbers (dimensionless problems, the norms); the problem set-up
as text; a glossary of run statuses and table columns; then the paper's sections where
the config has them: the assumptions the paper leaves open (argued in
docs/paper-notes.md; here with the values of the problems actually used), the claims
table (verdicts computed by ``analysis.studies.claims``), the paper's figures 1-5; with
``standard_cases`` in the config, the standard cases (per case every tabulated quantity
against its reference and tolerance for every run, which configurations pass, the cheapest
passing run and the findings, from ``analysis.studies.standard``'s tables); then every
study with its plot, convergence table (notes on the runs kept out of the fit below it)
and full table (folded); and, with ``benchmark``, a performance section. A report of a
user's config (``--configfile``) whose studies carry no claims, no paper figures and no
benchmark has none of the paper's sections.

Each figure and table names the command that rebuilds it. Findings that look odd (a
"done right" case further from the reference than the paper's set-up, a kernel whose
error is near 1) are explained where they appear, from the numbers of the tables and only
when the observation holds. Nothing is fetched from the network. The spec keys and run
statuses are those of docs/run-spec.md; the config, its outputs and the table columns
are in docs/workflow-config.md.

The page is rendered from the Jinja2 templates of ``templates/`` (autoescaped; every table
through the macro ``table`` of ``macros.html``, cells from ``analysis.report.tables``) with
``report.css`` inlined; the findings are computed in ``analysis.studies`` and worded by
``analysis.report.sentences``.
"""

from __future__ import annotations

import base64
import json
import math
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Mapping, Sequence

import jinja2
import pandas as pd
from markupsafe import Markup, escape

from analysis.measure.convergence import WALL
from analysis.measure.tables import SUMMARY_COLUMNS
from analysis.report.sentences import plural, run_label, sentences
from analysis.report.tables import Cell, Table, frame_table
from analysis.report.text import (
    COLUMN_GLOSSARY,
    STATUS_GLOSSARY,
    assumptions,
    boundary_text,
    cell_text,
    domain_text,
    is_steady,
    is_value_column,
    material_text,
    measured_text,
    plot_caption,
    rebuild_command,
    reference_text,
    settings_text,
    split_note,
    status_counts,
    times_text,
)
from analysis.studies import (
    domain_findings,
    explanations,
    moving_findings,
    pair_rules,
    peclet,
    standard_findings,
    stefan,
)
from analysis.studies.verdicts import Verdicts

VERDICT_COLOURS = {
    "supported": "#d8f0d8",
    "partly": "#fff2c4",
    "refuted": "#f7d4d4",
    "not evaluated": "#e8e8e8",
}
PASS_COLOUR, FAIL_COLOUR = "#d8f0d8", "#f7d4d4"
ODD = "Why this looks odd."


def breakable(name) -> Markup:
    """A long column name that may break after '_' and before '@' (l2_rel@nx=10)."""
    return Markup(str(escape(name)).replace("_", "_<wbr>").replace("@", "<wbr>@"))


ENV = jinja2.Environment(
    loader=jinja2.PackageLoader("analysis.report", "templates"),
    autoescape=True,
    trim_blocks=True,
    lstrip_blocks=True,
    undefined=jinja2.StrictUndefined,
)
ENV.filters["breakable"] = breakable
ENV.filters["plural"] = plural
ENV.globals["Cell"] = Cell
ENV.globals["Table"] = Table


def render(template: str, **context) -> Markup:
    """The HTML of one of the templates with ``context``."""
    return Markup(ENV.get_template(template).render(**context))


def css() -> Markup:
    """The page's style sheet (report.css), inlined so that the page stays self-contained."""
    text = resources.files("analysis.report").joinpath("report.css").read_text(encoding="utf-8")
    if "</" in text:
        raise ValueError("report.css must not close its <style> element")
    return Markup(text)


@dataclass(frozen=True)
class Figure:
    """An embedded PNG (base64), its caption, the command that rebuilds it and the width
    at which it is shown (CSS px: its size in inches at 96 px per inch, so that a font of
    9 pt in the figure is 9 pt on the page at 100 % zoom; None where the PNG's header does
    not say)."""

    alt: str
    data: str
    caption: str
    command: str | None = None
    width: int | None = None


def png_size(data: bytes) -> tuple[int, int] | None:
    """(width, height) in pixels from a PNG's IHDR chunk; None for anything else."""
    if len(data) < 24 or data[:8] != b"\x89PNG\r\n\x1a\n" or data[12:16] != b"IHDR":
        return None
    return int.from_bytes(data[16:20], "big"), int.from_bytes(data[20:24], "big")


def figure(path: str | Path, caption: str, command: str | None = None) -> Figure:
    from analysis.figures.style import DPI

    raw = Path(path).read_bytes()
    size = png_size(raw)
    width = round(size[0] * CSS_DPI / DPI) if size else None
    return Figure(Path(path).stem, base64.b64encode(raw).decode("ascii"), caption, command, width)


CSS_DPI = 96  # CSS px per inch


# -- header, set-up, glossary ---------------------------------------------------------------


def provenance_html(prov: Mapping, command: str) -> Markup:
    """The provenance (``analysis.report.provenance``) as a table of fields."""
    user = set(prov.get("user_configfiles") or [])
    files = [
        (
            f,
            " (yours, merged over the default)"
            if f in user
            else " (the default config)"
            if i == 0
            else "",
        )
        for i, f in enumerate(prov.get("configfiles") or [])
    ]
    packages = ", ".join(f"{k} {v}" for k, v in (prov.get("packages") or {}).items())
    return render("provenance.html", prov=prov, files=files, packages=packages, command=command)


def problems_table(problems: Mapping[str, Mapping]) -> Table | None:
    rows = [
        {
            "problem": name,
            "description": p.get("description", ""),
            "dim": p.get("dim"),
            "domain": domain_text(p.get("domain")),
            "material": material_text(p),
            "initial u0": p.get("initial"),
            "boundary": boundary_text(p.get("boundary"), p.get("dim"), p.get("domain")),
            "t_end": p.get("t_end"),
            "stored times": times_text(p.get("output_times", [])),
        }
        for name, p in problems.items()
    ]
    return frame_table(pd.DataFrame(rows), table_id="problems") if rows else None


def glossary_html() -> Markup:
    def table(items, ident):
        return Table([[Cell(k, code=True), Cell(t)] for k, t in items], id=ident, cls="glossary")

    return render(
        "glossary.html",
        statuses=table(STATUS_GLOSSARY.items(), "glossary-status"),
        columns=table(COLUMN_GLOSSARY, "glossary-column"),
    )


# -- which operator when, key findings, the operators ----------------------------------------------

VERDICT_CELL_COLOURS = {
    "recommended": "#cfeecf",
    "usable": "#fff0b8",
    "avoid": "#f6cccc",
    "not measured": "#ededed",
}


def verdict_html(table: Verdicts) -> Markup:
    """The table "Which operator when" (``analysis.studies.verdicts``): a row per
    situation, a column per operator, each cell its verdict, coloured, with the one-line
    reason and its number below (``sentences.verdict_reason``); how it is computed, the
    studies whose problem bounds the order and the rows no case measures, folded."""
    from analysis.report.sentences import verdict_detail, verdict_reason

    head = [Cell("situation", "th")] + [
        Cell(op, "th", link=f"operator-{op}") for op in table.operators
    ]
    rows = []
    for row in table.rows:
        cells = [Cell(row.label, "th", cls="situation")]
        for op in table.operators:
            v = row.cells[op]
            cells.append(
                Cell(
                    v.verdict,
                    cls="verdict-cell",
                    style=f"background:{VERDICT_CELL_COLOURS.get(v.verdict, '#fff')}",
                    note=verdict_reason(v),
                    title=verdict_detail(v),
                )
            )
        rows.append(cells)
    from analysis.studies import verdicts as rules

    return render(
        "verdict.html",
        table=Table(rows, head, id="verdicts", cls="verdicts"),
        kernel=table.kernel,
        h=f"{table.h_factor:g}",
        rules=rules,
        limited=table.limited,
        uninformative=table.uninformative,
        unmeasured=table.unmeasured,
        unpassed=table.unpassed,
        colours=VERDICT_CELL_COLOURS,
    )


def findings_html(findings: Sequence) -> Markup:
    """The Key findings as a list, the trade-offs together under their own heading."""
    from analysis.studies.findings import TradeOffs

    trades = [t for f in findings if isinstance(f, TradeOffs) for t in sentences(f)]
    plain = [t for f in findings if not isinstance(f, TradeOffs) for t in sentences(f)]
    return render("findings.html", findings=plain, trades=trades)


def operators_table() -> Table:
    """Each registered operator: where it comes from (its registry entry's ``source``),
    its description and what the registry says of it."""
    from sph.discretise.operators import OPERATORS

    def what(entry) -> str:
        """The first paragraph of the operator's docstring (its description is one line)."""
        doc = (getattr(entry.weights, "__doc__", "") or "").strip().split("\n\n")[0]
        return " ".join(doc.split()) or entry.description

    flags = {
        "conservative": "conserves heat",
        "tensor": "conductivity tensor",
        "constant_conductivity": "constant k only",
        "periodic_only": "periodic sides only",
        "self_adjoint": "no growing mode",
    }
    rows = []
    for entry in OPERATORS.entries():
        said = [text for key, text in flags.items() if getattr(entry, key, False)]
        rows.append(
            [
                Cell(entry.name, code=True, anchor=f"operator-{entry.name}"),
                Cell(getattr(entry, "source", "") or "–"),
                Cell(what(entry)),
                Cell(", ".join(said) or "–"),
            ]
        )
    head = [Cell(t, "th") for t in ("operator", "from", "what it is", "registry")]
    return Table(rows, head, id="operators")


# -- the paper's claims ---------------------------------------------------------------------


def claims_table(claims: pd.DataFrame) -> Table:
    def verdict(v):
        return Cell(v, cls="verdict", style=f"background:{VERDICT_COLOURS.get(v, '#fff')}")

    head = [
        Cell(t, "th")
        for t in (
            "#",
            "claim of the paper",
            "evidence, as printed",
            "verdict",
            "evidence, done right",
            "verdict",
        )
    ]
    rows = [
        [
            Cell(r.claim),
            Cell(r.statement),
            Cell(r.as_printed_evidence, note=f"study {r.as_printed_study}"),
            verdict(r.as_printed_verdict),
            Cell(r.done_right_evidence, note=f"study {r.done_right_study}"),
            verdict(r.done_right_verdict),
        ]
        for r in claims.itertuples(index=False)
    ]
    return Table(rows, head, id="claims")


def claims_in(claims: pd.DataFrame | None, studies: Mapping) -> pd.DataFrame:
    """The claims this report can show: those with evidence in some case (a verdict other
    than 'not evaluated': their table, a study's or a comparison such as claim 7's
    wall_accuracy, was built), and those with a case on a study of this report."""
    if claims is None or not len(claims):
        return pd.DataFrame()
    cases = ("as_printed", "done_right")
    evaluated = (claims[[f"{c}_verdict" for c in cases]] != "not evaluated").any(axis=1)
    here = claims["as_printed_study"].astype(str).isin(studies) | claims["done_right_study"].astype(
        str
    ).isin(studies)
    return claims[evaluated | here]


def claims_html(
    shown: pd.DataFrame,
    claims: pd.DataFrame,
    tables: Mapping,
    settings: Mapping | None,
    studies: Mapping,
    problems: Mapping,
    command: str,
) -> Markup:
    """The claims of this report's studies, the count of the others, and the explanations
    of odd verdicts (``analysis.studies.explanations``)."""
    notes = explanations.claim_explanations(shown, tables, settings, studies, problems)
    return render(
        "claims.html",
        table=claims_table(shown),
        left=len(claims) - len(shown),
        notes=[t for n in notes for t in sentences(n)],
        command=command,
    )


# -- the error at the wall: SPH against finite elements ----------------------------------------

ELEMENTS = {"fem_p1": "P1", "fem_p2": "P2"}


def wall_accuracy_html(
    table: pd.DataFrame, settings: Mapping | None, out: str, user_configfiles: Sequence[str]
) -> Markup | None:
    """The report's "Error at the wall" (claim 7's evidence, ``analysis.studies.
    wall_accuracy``): a row per SPH configuration at its finest nx beside P1 and P2 at equal
    unknowns and at equal wall time (ratios below 1: SPH more accurate), the whole table
    folded. None when the table has no SPH configuration or no element."""
    from analysis.studies.wall_accuracy import comparison

    rows = comparison(table)
    if rows.empty:
        return None
    elements = [m for m in dict.fromkeys(table["method"].astype(str)) if m.startswith("fem")]
    head = [
        Cell(t, "th")
        for t in (
            "SPH configuration",
            "nx",
            "particles",
            "wall time, s",
            "error at the wall",
            "interior error",
        )
    ]
    for m in elements:
        for axis in ("as many unknowns", "the same wall time"):
            head.append(Cell(f"{ELEMENTS.get(m, m)}, {axis}", "th"))
    body = []
    for r in rows.itertuples(index=False):
        row = r._asdict()
        cells = [
            Cell(f"{row['operator']}, {row['ghosts']}, {row['particles']}"),
            Cell(cell_text(row["nx"]), cls="num"),
            Cell(cell_text(row["unknowns"]), cls="num"),
            Cell(cell_text(row["wall_s"], "{:.2g}"), cls="num"),
            Cell(cell_text(row["wall_error"], "{:.2g}"), cls="num"),
            Cell(cell_text(row["interior_error"], "{:.2g}"), cls="num"),
        ]
        for m in elements:
            for axis in ("at_unknowns", "at_time"):
                ratio = row.get(f"ratio_{m}_{axis}", math.nan)
                cells.append(
                    Cell(
                        cell_text(row.get(f"{m}_{axis}", math.nan), "{:.2g}"),
                        cls="num",
                        note=f"SPH / {ELEMENTS.get(m, m)} = {ratio:.2g}" if pd.notna(ratio) else "",
                        style=f"background:{PASS_COLOUR if ratio < 1 else FAIL_COLOUR}"
                        if pd.notna(ratio)
                        else "",
                    )
                )
        body.append(cells)
    band = pd.to_numeric(table.get("band"), errors="coerce").dropna()
    return render(
        "wall_accuracy.html",
        problem=(settings or {}).get("problem"),
        band=f"{band.iloc[0]:g}" if len(band) else "2",
        table=Table(body, head, id="wall-accuracy"),
        rows=len(table),
        full=frame_table(table),
        command=rebuild_command([f"{out}/tables/wall_accuracy.csv"], user_configfiles),
    )


# -- convergence tables ---------------------------------------------------------------------


STEADY_UNUSED = ("integrator",)  # method keys a steady run does not use


def convergence_view(
    conv: pd.DataFrame, study: str, variable: str = "nx", steady: bool = False
) -> dict:
    """The convergence table: the columns common to every row stated above it, the fitted
    orders highlighted, a row number per row, each error with its run's wall time below it
    (``wall_s@...``), and the notes (runs kept out of the fit) below it, by row, not in a
    column. ``steady``: the study's runs are steady, so the columns of time integration
    (``STEADY_UNUSED``) are left out."""
    lead = [c for c in conv.columns if not is_value_column(c)]
    common = [c for c in lead if len(conv) > 1 and conv[c].astype(str).nunique(dropna=False) == 1]
    if steady:  # a steady run has no time step: its integrator is not used
        common = [c for c in common if c not in STEADY_UNUSED]
        lead = [c for c in lead if c not in STEADY_UNUSED]
    walls = {c: f"{WALL}@{c.split('@', 1)[1]}" for c in conv.columns if "@" in c}
    walls = {c: w for c, w in walls.items() if w in conv and not c.startswith(f"{WALL}@")}
    shown = conv[
        [
            c
            for c in conv.columns
            if c != "note"
            and c not in common
            and not c.startswith(f"{WALL}@")
            and (c in lead or is_value_column(c))
        ]
    ]
    labels = [c for c in lead if c not in common]
    notes, firsts = [], []
    for i, (_, row) in enumerate(conv.iterrows(), start=1):
        items = split_note(row.get("note"), variable)
        anchor = f"note-{study}-{i}"
        if items:
            label = ", ".join(str(row[c]) for c in labels) or f"row {i}"
            notes.append({"anchor": anchor, "row": i, "label": label, "text": "; ".join(items)})
            firsts.append(Cell(f"{i}*", link=anchor))
        else:
            firsts.append(Cell(str(i)))
    table = frame_table(shown, first=firsts)
    if walls:  # each error with its run's wall time below it
        columns = list(shown.columns)
        rows = []
        for i, cells in enumerate(table.rows):
            cells = list(cells)
            for column, wall in walls.items():
                seconds = conv[wall].iloc[i]
                if pd.notna(seconds):
                    at = columns.index(column) + 1  # after the row number
                    cells[at] = replace(cells[at], note=f"{seconds:.2g} s")
            rows.append(cells)
        table = replace(table, rows=rows)
    return {
        "common": ", ".join(f"{c} = {cell_text(conv[c].iloc[0])}" for c in common),
        "table": table,
        "notes": notes,
        "walls": bool(walls),
    }


# -- standard cases -------------------------------------------------------------------------


def _value_cell(value, passed) -> Cell:
    text = cell_text(value, "{:.3f}")
    if passed is None or (isinstance(passed, float) and math.isnan(passed)):
        return Cell(text, cls="num")
    return Cell(text, cls="num", style=f"background:{PASS_COLOUR if passed else FAIL_COLOUR}")


def standard_case_table(rows: pd.DataFrame, summary: pd.DataFrame, case: str) -> Table:
    """Quantities down, runs across (operator / kernel / nx, then the checks): the computed
    values, green where within the tolerance, red where not; the verdict and cost below."""
    runs = standard_findings.sph_runs(summary)
    checks = summary[summary["solver"] != "sph"]
    columns = list(checks.itertuples(index=False)) + list(runs.itertuples(index=False))
    head = [Cell(t, "th") for t in ("quantity", "unit", "reference", "tolerance")]
    head += [Cell(run_label(standard_findings.Run.of(c._asdict())), "th") for c in columns]
    values = {(r.quantity, r.solver, r.run_id): r for r in rows.itertuples(index=False)}
    body = []
    for q in dict.fromkeys(rows["quantity"]):
        first = rows[rows["quantity"] == q].iloc[0]
        body.append(
            [
                Cell(q),
                Cell(first["unit"]),
                Cell(cell_text(first["reference"], "{:.4g}"), cls="num"),
                Cell(cell_text(first["tolerance"]), cls="num"),
            ]
            + [
                _value_cell(
                    values[(q, c.solver, c.run_id)].value, values[(q, c.solver, c.run_id)].passed
                )
                for c in columns
            ]
        )

    def footer(label, cell):
        return [Cell(label, "th", colspan=4, style="text-align:left")] + [cell(c) for c in columns]

    body.append(
        footer(
            "passes the case",
            lambda c: Cell(
                f"{'pass' if c.passed else 'fail'} ({c.n_passed}/{c.n_quantities})",
                cls="verdict",
                style=f"background:{PASS_COLOUR if c.passed else FAIL_COLOUR}",
            ),
        )
    )
    body.append(
        footer(
            "worst |error| (its quantity)",
            lambda c: Cell(
                cell_text(c.worst_abs_error, "{:.3g}"), cls="num", note=str(c.worst_quantity)
            ),
        )
    )
    body.append(footer("particles", lambda c: Cell(cell_text(c.n_particles), cls="num")))
    if "unknowns" in summary and summary.loc[summary["solver"] != "sph", "unknowns"].notna().any():
        body.append(  # a check's degrees of freedom beside the runs' particles
            footer("unknowns (particles; dofs)", lambda c: Cell(cell_text(c.unknowns), cls="num"))
        )
    body.append(footer("wall time, s", lambda c: Cell(cell_text(c.wall_s, "{:.3g}"), cls="num")))
    return Table(body, head, id=f"standard-{case}")


def standard_cases_html(
    table: pd.DataFrame,
    summary: pd.DataFrame,
    settings: Mapping,
    studies: Mapping,
    problems: Mapping,
    out: str,
    user_configfiles: Sequence[str],
    precision: pd.DataFrame | None = None,
    precision_figures: Mapping[str, str] | None = None,
) -> tuple[Markup, tuple[tuple[str, str], ...]]:
    """The report's "Standard cases": per case (folded, its verdict in the heading) its
    source, references, the operators run, the findings
    (``analysis.studies.standard_findings``), its table and, when built, its work-precision
    figure and the cheapest passing run per family (``precision``, the table of
    ``analysis.studies.precision.cheapest``; ``precision_figures``: case -> PNG); and the
    cases' anchors for the contents."""
    from analysis.studies.standard import CASES

    precision_figures = precision_figures or {}
    figure_command = rebuild_command([f"{out}/tables/standard_precision.csv"], user_configfiles)

    cases = []
    for name in dict.fromkeys(summary["case"]):
        case = CASES.get(name)
        rows, summ = table[table["case"] == name], summary[summary["case"] == name]
        case_studies = settings.get(name, {}).get("studies", [])
        problem = studies.get(case_studies[0], {}).get("problem") if case_studies else None
        operators = standard_findings.case_operators(
            problems.get(problem), standard_findings.sph_runs(summ)
        )
        cases.append(
            {
                "name": name,
                "title": case.description if case else name,
                "source": case.source if case else "",
                "problem": problem,
                "studies": case_studies,
                "sources": list(dict.fromkeys(rows["reference_source"])),
                "notes": case.notes if case else (),
                "operators": sentences(operators)[0],
                "findings": sentences(standard_findings.case_findings(rows, summ)),
                "table": standard_case_table(rows, summ, name),
                "summary": case_summary(summ),
                "precision": precision_table(precision, name) if precision is not None else None,
                "precision_figure": figure(
                    precision_figures[name], PRECISION_CAPTION, figure_command
                )
                if name in precision_figures
                else None,
                "steady": (problems.get(problem) or {}).get("t_end") == "steady",
            }
        )
    command = rebuild_command(
        [f"{out}/tables/standard_cases.csv", f"{out}/tables/standard_cases_summary.csv"],
        user_configfiles,
    )
    steady = sum(1 for c in cases if c["steady"])
    body = render(
        "standard.html",
        cases=cases,
        command=command,
        kinds=", ".join(
            p
            for p in (
                plural(steady, "steady case") if steady else "",
                plural(len(cases) - steady, "transient case") if len(cases) > steady else "",
            )
            if p
        ),
    )
    return body, tuple((f"standard-case-{c['name']}", c["name"]) for c in cases)


PRECISION_CAPTION = (
    "Work precision: the largest error over the tabulated values divided by its tolerance "
    "(at most 1, on or below the dotted pass line: the run passes the case), against the "
    "unknowns (SPH: particles; finite elements: degrees of freedom), log axes; a line per "
    "SPH configuration of the study (a colour per operator, a marker per kernel) and per "
    "reference family (crosses). Lines of operators whose errors agree lie on one another. "
    "A ratio of exactly 0 is drawn at 1e-6."
)


def precision_table(cheapest: pd.DataFrame, case: str) -> Table | None:
    """Per family, the cheapest run whose pass holds at every finer size of its line, its
    unknowns and error ratio; 'none' where no run of the family does."""
    rows = cheapest[cheapest["case"] == case]
    if rows.empty:
        return None
    head = [
        Cell(t, "th")
        for t in (
            "family",
            "cheapest passing run",
            "unknowns",
            "|error| / tolerance",
            "wall time, s",
            "SPH unknowns / these",
        )
    ]
    body = []
    for r in rows.itertuples(index=False):
        found = isinstance(r.run_id, str) and r.run_id != ""
        body.append(
            [
                Cell(r.family),
                Cell(r.run_id if found else "none passes at every finer size", breaks=True),
                Cell(cell_text(r.unknowns), cls="num"),
                Cell(cell_text(r.error_ratio, "{:.3g}"), cls="num"),
                Cell(cell_text(r.wall_s, "{:.3g}"), cls="num"),
                Cell(cell_text(r.sph_unknowns_ratio, "{:.3g}"), cls="num"),
            ]
        )
    return Table(body, head, id=f"standard-precision-{case}")


def case_summary(summary: pd.DataFrame) -> str:
    """A case's line in its folded heading: which SPH runs pass it, or that none does."""
    runs = standard_findings.sph_runs(summary)
    passed = runs[standard_findings.flags(runs["passed"])]
    if runs.empty:
        return "no SPH run"
    if passed.empty:
        return f"no SPH run passes ({plural(len(runs), 'run')})"
    pairs = dict.fromkeys(f"{r.operator} / {r.kernel}" for r in passed.itertuples())
    return f"passed by {len(passed)} of the {plural(len(runs), 'SPH run')}: " + ", ".join(pairs)


# -- domains beyond boxes -------------------------------------------------------------------

DOMAIN_COLUMNS = ("operator", "ghosts", "distribution", "n_fitted")


def domains_html(
    settings: Mapping,
    studies: Mapping,
    parts: Mapping,
    problems: Mapping,
    figures: Sequence[tuple[str, str, str]],
    out: str,
    user_configfiles: Sequence[str],
) -> Markup | None:
    """The report's "Domains beyond boxes" (None when no table and no figure of it was
    built): the figures of shapes, then per problem of the
    listed studies a table of the fitted orders per operator x wall treatment x particle
    distribution and the findings read from it (``analysis.studies.domain_findings``); for
    a re-entrant corner (``corners``) its orders against the theory's."""
    names = [s for s in settings.get("studies", []) if s in studies]
    shown = [
        figure(png, caption, rebuild_command([f"{out}/figures/{name}.png"], user_configfiles))
        for name, png, caption in figures
    ]
    rows = domain_findings.domain_orders(names, studies, parts)
    corners = settings.get("corners") or {}
    sections = []
    for problem, prows in rows.groupby("problem", sort=False) if not rows.empty else ():
        first = studies[prows["study"].iloc[0]]
        p = problems.get(problem) or {}
        method = first.get("reference", "analytic")
        ref = reference_text(method, first.get("reference_options"), p)
        description = (p.get("description") or "").strip()
        description += "." if description and not description.endswith(".") else ""
        prows = domain_findings.sort_methods(prows).dropna(axis=1, how="all")
        errors = sorted((c for c in prows.columns if "@" in c), key=domain_findings.resolution)
        show = (
            [c for c in DOMAIN_COLUMNS if c in prows]
            + errors
            + [c for c in prows.columns if c.startswith("order")]
            + ["not ok"]
        )
        found = domain_findings.findings(prows)
        found += [
            domain_findings.corner_orders(prows[prows["study"] == s], corners[s]["angle"])
            for s in dict.fromkeys(prows["study"])
            if s in corners
        ]
        sections.append(
            {
                "name": problem,
                "description": description,
                "domain": domain_text(p.get("domain")),
                "reference": ref,
                "studies": list(dict.fromkeys(prows["study"])),
                "table": frame_table(prows[show]),
                "findings": [t for f in found for t in sentences(f)],
            }
        )
    if not sections and not shown:
        return None
    command = rebuild_command(
        [f"{out}/tables/{s}_convergence.csv" for s in names], user_configfiles
    )
    return render("domains.html", studies=names, figures=shown, problems=sections, command=command)


# -- moving particles -----------------------------------------------------------------------

MOVING_COLUMNS = ("operator", "kernel", "shifting", "distribution", "n_fitted")


def moving_html(
    names: Sequence[str],
    studies: Mapping,
    parts: Mapping,
    problems: Mapping,
    out: str,
    user_configfiles: Sequence[str],
    figures: Mapping[str, str] | None = None,
    peclet_table: pd.DataFrame | None = None,
    peclet_png: str | None = None,
) -> Markup | None:
    """The report's "Moving particles" (None without a convergence table of its studies):
    per flow, a table of the errors, fitted orders, heat drift and final disorder per
    operator x kernel x shifting x initial distribution, and the findings read from it
    (``analysis.studies.moving_findings``); then SPH against the Eulerian solvers over
    Péclet numbers (``peclet_table``, ``analysis.studies.peclet.verdicts``, and its figure)."""
    names = [s for s in names if s in studies]
    rows = moving_findings.moving_orders(names, studies, parts)
    figures = figures or {}
    sections = []
    for problem, prows in rows.groupby("problem", sort=False) if not rows.empty else ():
        first = studies[prows["study"].iloc[0]]
        p = problems.get(problem) or {}
        ref = reference_text(first.get("reference", "analytic"), first.get("reference_options"), p)
        description = (p.get("description") or "").strip()
        description += "." if description and not description.endswith(".") else ""
        found = moving_findings.flow_findings(prows)  # before the empty columns go
        prows = domain_findings.sort_methods(prows).dropna(axis=1, how="all")
        errors = sorted((c for c in prows.columns if "@" in c), key=domain_findings.resolution)
        show = (
            [c for c in MOVING_COLUMNS if c in prows]
            + errors
            + [c for c in prows.columns if c.startswith("order")]
            + [c for c in ("heat drift", "disorder at finest", "not ok") if c in prows]
        )
        sections.append(
            {
                "name": problem,
                "description": description,
                "velocity": json.dumps(p.get("velocity")),
                "reference": ref,
                "studies": list(dict.fromkeys(prows["study"])),
                "table": frame_table(prows[show]),
                "findings": sentences(found),
                "figures": [
                    figure(
                        figures[s],
                        "The particles of one run at its stored times coloured by "
                        "temperature, and each method's l2_rel over time at the finest nx.",
                        rebuild_command([f"{out}/figures/moving_{s}.png"], user_configfiles),
                    )
                    for s in dict.fromkeys(prows["study"])
                    if s in figures
                ],
            }
        )
    comparison = None
    if peclet_table is not None and len(peclet_table):
        comparison = {
            "table": frame_table(peclet_table),
            "findings": [t for f in peclet.findings(peclet_table) for t in sentences(f)],
            "figures": [
                figure(
                    peclet_png,
                    "Each solver's l2_rel at t_end against the Péclet number.",
                    rebuild_command([f"{out}/figures/peclet.png"], user_configfiles),
                )
            ]
            if peclet_png
            else [],
        }
    if not sections and comparison is None:
        return None
    command = rebuild_command(
        [f"{out}/tables/{s}_convergence.csv" for s in names], user_configfiles
    )
    return render("moving.html", studies=names, flows=sections, command=command, peclet=comparison)


def nonlinear_html(
    nonlinear: Mapping, out: str, user_configfiles: Sequence[str], studies: Sequence[str] = ()
) -> Markup | None:
    """The report's "Nonlinear conduction" (None when neither study was built), linking
    ``studies`` (the built studies of nonlinear problems): the pair rules on a conductivity of T (``analysis.studies.pair_rules``: its orders table, the
    findings read from it, its figure) and the Stefan fronts (``analysis.studies.stefan``:
    the front errors at the default nx, the table, its figure)."""
    orders, fronts = nonlinear.get("pair_rules"), nonlinear.get("stefan")
    if orders is None and fronts is None:
        return None
    settings = nonlinear.get("settings") or {}
    parts = {}
    if orders is not None and len(orders):
        found = pair_rules.findings(orders)
        parts["pair_rules"] = {
            "table": frame_table(orders.dropna(axis=1, how="all")),
            "findings": sentences(found) if found is not None else [],
            "figures": [
                figure(
                    nonlinear["pair_rules_png"],
                    "The max error against nx per problem and beta, a line per operator "
                    "(colour) and pair rule (line style); round-off drawn at 1e-17. Operators "
                    "equal in 1D (brookshaw_tensor and gradient) draw one over the other.",
                    rebuild_command([f"{out}/figures/pair_rules.png"], user_configfiles),
                )
            ]
            if nonlinear.get("pair_rules_png")
            else [],
        }
    if fronts is not None and len(fronts):
        nx = int(settings.get("stefan", {}).get("default_nx", 0))
        shown = [c for c in fronts.columns if c not in ("t_end",)]
        parts["stefan"] = {
            "nx": nx,
            "table": frame_table(fronts[shown]),
            "findings": [t for f in stefan.front_lines(fronts, nx) for t in sentences(f)],
            "figures": [
                figure(
                    nonlinear["stefan_png"],
                    "The largest front error after the first tenth of the run against nx: "
                    "the melted volume (solid) and the count of wholly melted particles "
                    "(dashed), per operator and Stefan number.",
                    rebuild_command([f"{out}/figures/stefan.png"], user_configfiles),
                )
            ]
            if nonlinear.get("stefan_png")
            else [],
        }
    command = rebuild_command(
        [f"{out}/tables/pair_rules.csv", f"{out}/tables/stefan.csv"], user_configfiles
    )
    return render("nonlinear.html", command=command, studies=list(studies), **parts)


# -- symbols and maps -----------------------------------------------------------------------

SYMBOL_H = 1.2  # the default h / dx, at which the section states the bias


def symbols_html(
    table: pd.DataFrame,
    unbiased: pd.DataFrame,
    figures: Sequence[tuple[str, str]],
    out: str,
    user_configfiles: Sequence[str],
    runs: pd.DataFrame | None = None,
) -> Markup:
    """The report's "Fourier symbols" (analysis.studies.symbol): the findings read from the
    symbol table (the bias of each operator at h = SYMBOL_H dx, where growing modes lie),
    the figures, the h / dx where the bias vanishes, the runs on a lattice beside the
    symbol's verdict (``runs``: analysis.studies.symbol.against_runs) and the whole table."""
    from analysis.studies.symbol import GROWING

    at = table[(table["h_factor"] - SYMBOL_H).abs() < 1e-9]
    findings = []
    for (kernel, dim), part in at.groupby(["kernel", "dim"], sort=False):
        if kernel == "cubic_spline":
            findings.append(
                f"cubic spline, {dim}D, h = {SYMBOL_H:g} dx: λ_eff/λ = "
                + ", ".join(f"{r.operator} {r.lambda_eff_ratio:.4f}" for r in part.itertuples())
            )
    growing = table[table["max_real"] > GROWING]
    growth: list[str] = []
    for (kernel, operator, dim), part in growing.groupby(["kernel", "operator", "dim"], sort=False):
        of = int(
            ((table.kernel == kernel) & (table.operator == operator) & (table.dim == dim)).sum()
        )
        growth.append(
            f"{operator} with {kernel} in {dim}D at {len(part)} of the {of} "
            f"values of h / dx (largest max Re σ dx²/λ = {part['max_real'].max():.3g} "
            f"at h = {part.loc[part['max_real'].idxmax(), 'h_factor']:g} dx)"
        )
    lattice_runs = None
    if runs is not None and len(runs):
        lattice_runs = {
            "grew": int(runs["grew"].sum()),
            "total": int(runs["runs"].sum()),
            "table": frame_table(runs),
        }
    return render(
        "symbols.html",
        findings=findings,
        growth=growth,
        figures=[figure(png, caption) for png, caption in figures],
        crossings=len(unbiased),
        unbiased=frame_table(unbiased),
        runs=lattice_runs,
        rows=len(table),
        table=frame_table(table),
        command=rebuild_command([f"{out}/tables/symbol.csv"], user_configfiles),
    )


def maps_html(
    fit: pd.DataFrame,
    stability: pd.DataFrame,
    figures: Sequence[tuple[str, str]],
    out: str,
    user_configfiles: Sequence[str],
) -> Markup:
    """The report's "Error and stability maps" (analysis.studies.maps): the figures, where
    the periodic lattices have growing modes, the fitted truncation model beside the
    derived beta, and the tables."""
    from analysis.studies.maps import growing_modes

    growing = growing_modes(stability)
    cells = []
    if len(growing):
        by = growing.groupby(["operator", "kernel", "jitter"], sort=False)["h_factor"].apply(
            lambda h: ", ".join(f"{v:g}" for v in h)
        )
        cells = [
            f"growing modes: {op} with {kernel}, jitter {jitter:g}, at h/dx {hs}"
            for (op, kernel, jitter), hs in by.items()
        ]
    return render(
        "maps.html",
        growing=cells,
        figures=[figure(png, caption) for png, caption in figures],
        fit=frame_table(fit),
        rows=len(stability),
        stability=frame_table(stability),
        command=rebuild_command([f"{out}/tables/error_map.csv"], user_configfiles),
    )


# -- studies --------------------------------------------------------------------------------


def study_html(
    name: str,
    study: Mapping,
    part: Mapping,
    problem: Mapping | None,
    out: str,
    user_configfiles: Sequence[str],
) -> Markup:
    """One study: its settings, the runs by status, explanations of odd results, the plot,
    the convergence table with its notes, the runs not ok and the whole table."""
    table, conv = part.get("table"), part.get("convergence")
    reference = reference_text(
        study.get("reference", "analytic"), study.get("reference_options"), problem
    )
    facts = [f"reference: {reference}"]
    if study.get("also_against"):
        facts.append("also against: " + ", ".join(study["also_against"]))
    facts.append(f"fixed: {settings_text(study.get('fixed'))}")
    facts.append(f"sweep: {settings_text(study.get('sweep'))}")
    if study.get("runs"):
        facts.append(f"{len(study['runs'])} explicit runs")
    built = table is not None and len(table)
    context = {
        "name": name,
        "description": (study.get("description") or "").strip(),
        "problem": study.get("problem"),
        "facts": facts,
        "status_counts": status_counts(table) if built else "",
        "summary": study_summary(table, conv, study) if built else "not built",
        "notes": [
            t for n in explanations.support_explanations(table, problem) for t in sentences(n)
        ]
        if built
        else [],
        "plot": figure(
            part["plot"],
            plot_caption(name, study, table, problem),
            rebuild_command([f"{out}/figures/{name}.png"], user_configfiles),
        )
        if part.get("plot")
        else None,
        "convergence": None,
        "not_ok": None,
        "runs": None,
        "command": rebuild_command(
            [f"{out}/tables/{name}.csv", f"{out}/tables/{name}_convergence.csv"], user_configfiles
        ),
    }
    if conv is not None and len(conv):
        var = (study.get("convergence") or {}).get("variable", "nx")
        norm = (study.get("convergence") or {}).get("norm", "l2_rel")
        context["convergence"] = {
            "variable": var,
            "measured": measured_text(norm, study, table, problem),
            **convergence_view(conv, name, var, is_steady(table, problem)),
        }
    if built:
        bad = table[table["status"] != "ok"]
        if len(bad):
            cols = [c for c in ("run_id", "status", "message") if c in bad]
            context["not_ok"] = frame_table(bad[cols].fillna(""))
        context["runs"] = frame_table(table[[c for c in SUMMARY_COLUMNS if c in table]])
    return render("study.html", **context)


def peer_table(bench: pd.DataFrame) -> Table | None:
    """The PySPH comparison of the bench (cases plate160, plate320: ours and PySPH's
    whole processes, serial, on the paper's plate): a row per case with both wall times,
    their ratio and both errors against the exact series; None when the bench did not run
    it (``benchmark: full`` does)."""
    if "case" not in bench:
        return None
    plates = bench[bench["case"].astype(str).str.fullmatch(r"plate\d+")]
    rows = []
    for case, part in plates.groupby("case", sort=False):
        note = part.get("note", pd.Series("", index=part.index)).fillna("").astype(str)
        ours, peer = part[note.str.startswith("sph")], part[note.str.startswith("pysph")]
        if ours.empty:
            continue
        o = ours.iloc[0]
        p = peer.iloc[0] if len(peer) else None
        ratio = float(p["wall_s"]) / float(o["wall_s"]) if p is not None else math.nan
        rows.append(
            [
                Cell(case),
                Cell(cell_text(o.get("N")), cls="num"),
                Cell(cell_text(o["wall_s"], "{:.3g}"), cls="num"),
                Cell(cell_text(p["wall_s"] if p is not None else None, "{:.3g}"), cls="num"),
                Cell(f"{ratio:.1f}x" if math.isfinite(ratio) else "PySPH not installed", cls="num"),
                Cell(cell_text(o.get("error"), "{:.4g}"), cls="num"),
                Cell(cell_text(p.get("error") if p is not None else None, "{:.4g}"), cls="num"),
            ]
        )
    if not rows:
        return None
    head = [
        Cell(t, "th")
        for t in (
            "case",
            "particles",
            "this solver, s",
            "PySPH, s",
            "PySPH / this solver",
            "L2 error, this solver",
            "L2 error, PySPH",
        )
    ]
    return Table(rows, head, id="pysph")


def study_summary(table: pd.DataFrame, conv: pd.DataFrame | None, study: Mapping) -> str:
    """A study's line in its folded heading: its runs by status and its best fitted order."""
    text = plural(len(table), "run") + ": " + status_counts(table)
    norm = (study.get("convergence") or {}).get("norm", "l2_rel")
    if conv is not None and f"order_{norm}" in conv:
        orders = pd.to_numeric(conv[f"order_{norm}"], errors="coerce")
        if orders.notna().any():
            best = conv.loc[orders.idxmax()]
            who = f" ({best['operator']})" if "operator" in conv else ""
            text += f"; highest order {orders.max():.2f}{who}"
    return text


ROOFLINE_CAPTION = (
    "Roofline of the stage kernels (analysis.bench.cases, case layouts): pair updates per second "
    "against the bytes each moves per pair update (the layout's arrays and 32 bytes per row "
    "of vectors), 2D filled and 3D open markers, under the bandwidth ceilings of a STREAM "
    "triad measured in the same run (1 and 2 threads; the shaded band spans the first and "
    "last triad of the run); green: the jittered lattice (plain layout)."
)


@dataclass(frozen=True)
class Section:
    """A section of the page: its anchor, title, body and the entries it adds under its
    own in the contents (anchor, label)."""

    anchor: str
    title: str
    body: Markup
    children: tuple[tuple[str, str], ...] = ()


def build(
    *,
    title: str,
    problems: Mapping,
    studies: Mapping[str, Mapping],
    claims: pd.DataFrame | None,
    paper_figures: Sequence[tuple[str, str, str]],
    study_parts: Mapping[str, Mapping],
    notes: Sequence[str] = (),
    performance: pd.DataFrame | None = None,
    performance_figures: Sequence[tuple[str, str]] = (),
    provenance: Mapping | None = None,
    out: str = "results",
    user_configfiles: Sequence[str] = (),
    claim_settings: Mapping | None = None,
    standard: Mapping | None = None,
    standard_settings: Mapping | None = None,
    domains: Mapping | None = None,
    domain_figures: Sequence[tuple[str, str, str]] = (),
    moving: Mapping | None = None,
    nonlinear: Mapping | None = None,
    symbols: Mapping | None = None,
    scorecard: pd.DataFrame | None = None,
    findings: Sequence = (),
    maps: Mapping | None = None,
    wall_accuracy: pd.DataFrame | None = None,
    verdicts: Verdicts | None = None,
) -> str:
    """The report HTML. ``paper_figures``: (name, png, caption); ``study_parts[study]``:
    {"plot": png or None, "convergence": DataFrame, "table": DataFrame}; ``performance``:
    the table of ``analysis.bench.cases`` with its (png, caption) figures, when built;
    ``provenance``: from ``analysis.report.provenance``; ``out``: the results root;
    ``user_configfiles``: the --configfile files (the rebuild commands name them);
    ``claim_settings``: the config's ``claims:`` (the notes on the claims read their
    cases); ``standard``: the standard-cases tables {"table": long, "summary": per run}
    (``analysis.studies.standard``) and ``standard_settings`` the config's
    ``standard_cases:``, when built; ``domains``: the config's ``domains:`` (its selected
    studies) and ``domain_figures`` its figures as (name, png, caption), for "Domains
    beyond boxes"; ``moving``: the config's ``moving:`` (its built studies), for "Moving
    particles"; ``nonlinear``: the pair-rule orders and the Stefan table with their
    figures and the config's ``nonlinear:`` (``settings``), for "Nonlinear conduction";
    ``symbols``: the symbol tables {"table", "unbiased"} and their
    "figures" (png, caption), for "Fourier symbols"; ``scorecard``: the operator scorecard
    (``analysis.studies.scorecard``); ``findings``: the Key findings
    (``analysis.studies.findings``); ``maps``: the maps' tables {"fit", "stability"} and
    "figures" (png, caption), for "Error and stability maps"; ``wall_accuracy``: claim 7's
    comparison table, for "Error at the wall"; ``verdicts``: the table "Which operator
    when" (``analysis.studies.verdicts``), shown first.

    A section whose data are absent is left out, never printed empty: a user's config
    without the default extras (maps, symbols, scorecard, standard cases) gets the
    sections of its own studies."""
    user = list(user_configfiles)
    shown_claims = claims_in(claims, studies)
    paper = bool(len(shown_claims)) or bool(paper_figures)
    sections: list[Section] = []
    if verdicts is not None and verdicts.rows:
        sections.append(Section("verdict", "Which operator when", verdict_html(verdicts)))
    if findings:
        sections.append(Section("findings", "Key findings", findings_html(findings)))
    sections.append(Section("numbers", "About the numbers", render("numbers.html")))
    if len(shown_claims):
        tables = {n: p["table"] for n, p in study_parts.items() if p.get("table") is not None}
        body = claims_html(
            shown_claims,
            claims if claims is not None else shown_claims,
            tables,
            claim_settings,
            studies,
            problems,
            rebuild_command([f"{out}/tables/claims.csv"], user),
        )
        sections.append(Section("claims-sec", "Claims of the paper", body))
    if wall_accuracy is not None and len(wall_accuracy):
        wall = wall_accuracy_html(wall_accuracy, (domains or {}).get("wall_accuracy"), out, user)
        if wall is not None:
            sections.append(
                Section("wall-accuracy", "Error at the wall: SPH against finite elements", wall)
            )
    if standard is not None and len(standard.get("summary", ())):
        body, children = standard_cases_html(
            standard["table"],
            standard["summary"],
            standard_settings or {},
            studies,
            problems,
            out,
            user,
            standard.get("precision"),
            standard.get("precision_figures"),
        )
        sections.append(Section("standard", "Standard cases", body, children))
    if domains and (domains.get("studies") or domain_figures):
        body = domains_html(domains, studies, study_parts, problems, domain_figures, out, user)
        if body is not None:
            sections.append(Section("domains", "Domains beyond boxes", body))
    if moving and (moving.get("studies") or moving.get("peclet") is not None):
        body = moving_html(
            moving["studies"],
            studies,
            study_parts,
            problems,
            out,
            user,
            moving.get("figures"),
            moving.get("peclet"),
            moving.get("peclet_png"),
        )
        if body is not None:
            sections.append(Section("moving", "Moving particles", body))
    if nonlinear:
        linked = [s for s in (nonlinear.get("settings") or {}).get("studies", ()) if s in studies]
        body = nonlinear_html(nonlinear, out, user, linked)
        if body is not None:
            sections.append(Section("nonlinear", "Nonlinear conduction", body))
    if scorecard is not None and len(scorecard):
        from analysis.studies.scorecard import RULE

        body = render(
            "scorecard.html",
            rule=RULE,
            table=frame_table(scorecard),
            operators=operators_table(),
            command=rebuild_command([f"{out}/tables/scorecard.csv"], user),
        )
        sections.append(Section("scorecard", "Operator scorecard", body))
    else:
        sections.append(
            Section(
                "operators", "The operators", render("scorecard.html", operators=operators_table())
            )
        )
    if symbols is not None:
        body = symbols_html(
            symbols["table"],
            symbols["unbiased"],
            symbols["figures"],
            out,
            user,
            symbols.get("runs"),
        )
        sections.append(Section("symbols", "Fourier symbols", body))
    if maps is not None:
        body = maps_html(maps["fit"], maps["stability"], maps["figures"], out, user)
        sections.append(Section("maps", "Error and stability maps", body))
    if paper_figures:
        figures = [
            figure(png, caption, rebuild_command([f"{out}/figures/{name}.png"], user))
            for name, png, caption in paper_figures
        ]
        sections.append(
            Section("figures", "The paper's figures", render("paper_figures.html", figures=figures))
        )
    sections.append(
        Section(
            "studies",
            "Studies",
            Markup("\n").join(
                study_html(
                    name, s, study_parts.get(name, {}), problems.get(s.get("problem")), out, user
                )
                for name, s in studies.items()
            ),
            tuple((f"study-{name}", name) for name in studies),
        )
    )
    if performance is not None:
        bench = {
            "figures": [figure(png, caption) for png, caption in performance_figures],
            "table": frame_table(performance),
            "peers": peer_table(performance),
            "command": rebuild_command([f"{out}/tables/bench.csv"], user),
        }
        sections.append(
            Section("performance", "Performance", render("performance.html", performance=bench))
        )
    problem_rows = problems_table(problems)
    if problem_rows is not None:
        sections.append(
            Section("setup", "Problem set-up", render("setup.html", problems=problem_rows))
        )
    sections.append(Section("glossary", "Glossary", glossary_html()))
    if paper:
        sections.append(
            Section(
                "assumptions",
                "Assumptions the paper leaves open",
                render("assumptions.html", assumptions=assumptions(problems)),
            )
        )
    report_command = rebuild_command([f"{out}/report.html"], user)
    return ENV.get_template("report.html").render(
        title=title,
        css=css(),
        configs=(provenance or {}).get("configfiles") or [],
        out=out,
        provenance=provenance_html(provenance, report_command) if provenance else None,
        sections=sections,
        notes=list(notes),
    )
