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
"""

from __future__ import annotations

import base64
import datetime
import html
import math
import os
import platform
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from analysis.measure.tables import SUMMARY_COLUMNS
from analysis.report.sentences import run_label, sentences
from analysis.report.text import (
    COLUMN_GLOSSARY,
    STATUS_GLOSSARY,
    assumptions,
    boundary_text,
    cell_text,
    domain_text,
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
from analysis.studies import domain_findings, explanations, standard_findings

PACKAGES = ("sph-diffusion", "numpy", "numba", "scipy", "py-pde", "scikit-fem", "snakemake")

VERDICT_COLOURS = {
    "supported": "#d8f0d8",
    "partly": "#fff2c4",
    "refuted": "#f7d4d4",
    "not evaluated": "#e8e8e8",
}


CSS = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
h1, h2, h3 { line-height: 1.2; }
h3 { margin-top: 2em; border-top: 1px solid #ddd; padding-top: 0.8em; }
.scroll { overflow-x: auto; max-width: 100%; margin: 0.8em 0; }
table { border-collapse: collapse; font-size: 0.82em; }
th, td { border: 1px solid #bbb; padding: 3px 6px; vertical-align: top; }
th { background: #f0f0f0; }
td.num { white-space: nowrap; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
th.order, td.order { background: #e4eefb; font-weight: bold; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.3em; }
details { margin: 0.5em 0 1.5em; }
.verdict { font-weight: bold; }
.small { font-size: 0.85em; color: #555; }
.command { font-size: 0.8em; color: #555; margin: 0.2em 0 0.8em; }
.notes { font-size: 0.85em; color: #333; margin-top: 0.2em; }
.notes li { margin-bottom: 0.3em; }
.finding { background: #fff8e6; border-left: 4px solid #e0b040; padding: 0.4em 0.8em; margin: 0.8em 0;
           font-size: 0.92em; }
table.provenance td:first-child, table.glossary td:first-child { white-space: nowrap; font-weight: 600; }
code { background: #f4f4f4; padding: 0 2px; }
"""


def esc(text) -> str:
    return html.escape(str(text))


def fmt(value, float_format: str = "{:.4g}") -> str:
    return esc(cell_text(value, float_format))


def embed_png(path: str | Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img alt="{esc(Path(path).stem)}" src="data:image/png;base64,{data}">'


def command_html(command: str | None) -> str:
    return f"<p class='command'>Rebuild: <code>{esc(command)}</code></p>" if command else ""


def figure(path: str | Path, caption: str, command: str | None = None) -> str:
    rebuild = (
        f"<br><span class='command'>Rebuild: <code>{esc(command)}</code></span>" if command else ""
    )
    return f"<figure>{embed_png(path)}<figcaption>{esc(caption)}{rebuild}</figcaption></figure>"


def header(column) -> str:
    """A long column name that may break after '_' and before '@' (l2_rel@nx=10)."""
    text = esc(column)
    return text.replace("_", "_<wbr>").replace("@", "<wbr>@") if len(str(column)) > 10 else text


def table_html(
    frame: pd.DataFrame,
    float_format: str = "{:.4g}",
    table_id: str | None = None,
    highlight: Sequence[str] = ("order",),
    first: Sequence[str] | None = None,
) -> str:
    """A table in its own horizontally scrolling container; columns whose names start
    with one of ``highlight`` (the fitted orders) stand out. ``first``: HTML of an extra
    first cell per row (row numbers)."""
    numeric = {
        c
        for c in frame.columns
        if pd.api.types.is_numeric_dtype(frame[c]) and not pd.api.types.is_bool_dtype(frame[c])
    }

    def cls(column, cell=False):
        names = ["order"] if str(column).startswith(tuple(highlight)) else []
        if cell and column in numeric:
            names.append("num")
        return f' class="{" ".join(names)}"' if names else ""

    head = ("<th>#</th>" if first is not None else "") + "".join(
        f"<th{cls(c)}>{header(c)}</th>" for c in frame.columns
    )
    rows = []
    for i, row in enumerate(frame.itertuples(index=False)):
        lead = f"<td>{first[i]}</td>" if first is not None else ""
        rows.append(
            "<tr>"
            + lead
            + "".join(
                f"<td{cls(c, True)}>{fmt(v, float_format)}</td>" for c, v in zip(frame.columns, row)
            )
            + "</tr>"
        )
    ident = f' id="{esc(table_id)}"' if table_id else ""
    return (
        f"<div class='scroll'><table{ident}><thead><tr>{head}</tr></thead>"
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )


# -- provenance -----------------------------------------------------------------------------


def git_commit(project_dir: str | Path) -> str | None:
    """The project's short commit (``git rev-parse --short HEAD``), None without git or a
    repository."""
    try:
        proc = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=str(project_dir),
            capture_output=True,
            text=True,
            timeout=20,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = proc.stdout.strip()
    return commit if proc.returncode == 0 and commit else None


def package_versions(names: Sequence[str] = PACKAGES) -> dict[str, str]:
    out = {}
    for name in names:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = "not installed"
    return out


def provenance(
    project_dir: str | Path,
    configfiles: Sequence[str],
    out: str,
    user_configfiles: Sequence[str] = (),
    now: datetime.datetime | None = None,
) -> dict:
    """Where and from what the report was built."""
    now = now or datetime.datetime.now().astimezone()
    commit = git_commit(project_dir)
    return {
        "date": now.isoformat(timespec="seconds"),
        "commit": commit or "not available (no git repository or no git)",
        "configfiles": list(configfiles),
        "user_configfiles": list(user_configfiles),
        "results": out,
        "packages": package_versions(),
        "machine": (
            f"{platform.platform()} ({platform.machine() or 'unknown machine'}), "
            f"{os.cpu_count() or 'unknown'} CPUs, Python {platform.python_version()}"
        ),
    }


def provenance_html(prov: Mapping, command: str) -> str:
    files = prov.get("configfiles") or []
    user = set(prov.get("user_configfiles") or [])
    listed = (
        ", ".join(
            f"<code>{esc(f)}</code>"
            + (
                " (yours, merged over the default)"
                if f in user
                else " (the default config)"
                if i == 0
                else ""
            )
            for i, f in enumerate(files)
        )
        or "–"
    )
    packages = ", ".join(f"{esc(k)} {esc(v)}" for k, v in (prov.get("packages") or {}).items())
    rows = [
        ("config files", listed),
        ("results root", f"<code>{esc(prov.get('results', ''))}/</code>"),
        ("built", esc(prov.get("date", ""))),
        ("project commit", f"<code>{esc(prov.get('commit', ''))}</code>"),
        ("packages", packages),
        ("machine", esc(prov.get("machine", ""))),
        ("rebuild", f"<code>{esc(command)}</code>"),
    ]
    body = "".join(f"<tr><td>{k}</td><td>{v}</td></tr>" for k, v in rows)
    return f"<div class='scroll'><table class='provenance' id='provenance'><tbody>{body}</tbody></table></div>"


def problems_html(problems: Mapping[str, Mapping]) -> str:
    rows = []
    for name, p in problems.items():
        rows.append(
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
        )
    return table_html(pd.DataFrame(rows), table_id="problems") if rows else "<p>No problems.</p>"


def claims_html(claims: pd.DataFrame) -> str:
    rows = []
    for r in claims.itertuples(index=False):

        def verdict(v):
            return (
                f'<td class="verdict" style="background:{VERDICT_COLOURS.get(v, "#fff")}">'
                f"{esc(v)}</td>"
            )

        rows.append(
            f"<tr><td>{esc(r.claim)}</td><td>{esc(r.statement)}</td>"
            f"<td>{esc(r.as_printed_evidence)}<br><span class='small'>study "
            f"{esc(r.as_printed_study)}</span></td>{verdict(r.as_printed_verdict)}"
            f"<td>{esc(r.done_right_evidence)}<br><span class='small'>study "
            f"{esc(r.done_right_study)}</span></td>{verdict(r.done_right_verdict)}</tr>"
        )
    head = (
        "<tr><th>#</th><th>claim of the paper</th><th>evidence, as printed</th>"
        "<th>verdict</th><th>evidence, done right</th><th>verdict</th></tr>"
    )
    return (
        f'<div class="scroll"><table id="claims"><thead>{head}</thead>'
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )


def claims_in(claims: pd.DataFrame | None, studies: Mapping) -> pd.DataFrame:
    """The claims with a case on a study of this report (the others cannot be evaluated)."""
    if claims is None or not len(claims):
        return pd.DataFrame()
    keep = claims["as_printed_study"].astype(str).isin(studies) | claims["done_right_study"].astype(
        str
    ).isin(studies)
    return claims[keep]


# -- glossary -----------------------------------------------------------------------------------


def glossary_html() -> str:
    statuses = "".join(
        f"<tr><td><code>{esc(s)}</code></td><td>{esc(t)}</td></tr>"
        for s, t in STATUS_GLOSSARY.items()
    )
    columns = "".join(
        f"<tr><td><code>{esc(c)}</code></td><td>{esc(t)}</td></tr>" for c, t in COLUMN_GLOSSARY
    )
    return (
        "<h3 id='glossary-statuses'>Run statuses</h3><p class='small'>Every run ends with one "
        "(<code>docs/run-spec.md</code>, Statuses). Only <code>ok</code> runs enter a fitted "
        "order, a plot line or a claim; the others are recorded with their message.</p>"
        f"<div class='scroll'><table class='glossary' id='glossary-status'><tbody>{statuses}"
        "</tbody></table></div>"
        "<h3 id='glossary-columns'>Table columns</h3><p class='small'>Every column is listed in "
        "<code>docs/workflow-config.md</code>, Outputs; a study table also has every key of "
        "the run's spec.</p>"
        f"<div class='scroll'><table class='glossary' id='glossary-column'><tbody>{columns}"
        "</tbody></table></div>"
    )


def convergence_html(conv: pd.DataFrame, study: str, variable: str = "nx") -> str:
    """The convergence table: the columns common to every row stated above it, the fitted
    orders highlighted, a row number per row, and the notes (runs kept out of the fit)
    below it, by row, not in a column."""
    lead = [c for c in conv.columns if not is_value_column(c)]
    common = [c for c in lead if len(conv) > 1 and conv[c].astype(str).nunique(dropna=False) == 1]
    shown = conv[[c for c in conv.columns if c != "note" and c not in common]]
    labels = [c for c in lead if c not in common]
    notes, firsts = [], []
    for i, (_, row) in enumerate(conv.iterrows(), start=1):
        items = split_note(row.get("note"), variable)
        anchor = f"note-{study}-{i}"
        if items:
            label = ", ".join(str(row[c]) for c in labels) or f"row {i}"
            notes.append(
                f"<li id='{esc(anchor)}'><b>#{i}</b> {esc(label)}: "
                + esc("; ".join(items))
                + "</li>"
            )
            firsts.append(f"<a href='#{esc(anchor)}'>{i}*</a>")
        else:
            firsts.append(str(i))
    out = []
    if common:
        out.append(
            "<p class='small'>Every row: "
            + esc(", ".join(f"{c} = {fmt(conv[c].iloc[0])}" for c in common))
            + "</p>"
        )
    out.append(table_html(shown, first=firsts))
    if notes:
        out.append(
            "<p class='small'>Notes (* in the table): runs kept out of the fitted orders, "
            "and why.</p><ul class='notes'>" + "".join(notes) + "</ul>"
        )
    return "".join(out)


# -- standard cases -----------------------------------------------------------------------------

PASS_COLOUR, FAIL_COLOUR = "#d8f0d8", "#f7d4d4"


def _value_cell(value, passed, unit: str) -> str:
    text = fmt(value, "{:.3f}")
    if passed is None or (isinstance(passed, float) and math.isnan(passed)):
        return f"<td class='num'>{text}</td>"
    colour = PASS_COLOUR if passed else FAIL_COLOUR
    return f"<td class='num' style='background:{colour}'>{text}</td>"


def standard_case_table(rows: pd.DataFrame, summary: pd.DataFrame, case: str) -> str:
    """Quantities down, runs across (operator / kernel / nx, then the checks): the computed
    values, green where within the tolerance, red where not; the verdict and cost below."""
    runs = standard_findings.sph_runs(summary)
    checks = summary[summary["solver"] != "sph"]
    columns = list(checks.itertuples(index=False)) + list(runs.itertuples(index=False))
    head = (
        "<tr><th>quantity</th><th>unit</th><th>reference</th><th>tolerance</th>"
        + "".join(
            f"<th>{esc(run_label(standard_findings.Run.of(c._asdict())))}</th>" for c in columns
        )
        + "</tr>"
    )
    values = {(r.quantity, r.solver, r.run_id): r for r in rows.itertuples(index=False)}
    body = []
    for q in dict.fromkeys(rows["quantity"]):
        first = rows[rows["quantity"] == q].iloc[0]
        cells = "".join(
            _value_cell(
                values[(q, c.solver, c.run_id)].value,
                values[(q, c.solver, c.run_id)].passed,
                first["unit"],
            )
            for c in columns
        )
        body.append(
            f"<tr><td>{esc(q)}</td><td>{esc(first['unit'])}</td>"
            f"<td class='num'>{fmt(first['reference'], '{:.4g}')}</td>"
            f"<td class='num'>{fmt(first['tolerance'])}</td>{cells}</tr>"
        )

    def footer(label, cell):
        return (
            f"<tr><th colspan='4' style='text-align:left'>{esc(label)}</th>"
            + "".join(cell(c) for c in columns)
            + "</tr>"
        )

    body.append(
        footer(
            "passes the case",
            lambda c: (
                f"<td class='verdict' style='background:{PASS_COLOUR if c.passed else FAIL_COLOUR}'>"
                f"{'pass' if c.passed else 'fail'} ({c.n_passed}/{c.n_quantities})</td>"
            ),
        )
    )
    body.append(
        footer(
            "worst |error| (its quantity)",
            lambda c: (
                f"<td class='num'>{fmt(c.worst_abs_error, '{:.3g}')}<br><span class='small'>"
                f"{esc(c.worst_quantity)}</span></td>"
            ),
        )
    )
    body.append(footer("particles", lambda c: f"<td class='num'>{fmt(c.n_particles)}</td>"))
    body.append(footer("wall time, s", lambda c: f"<td class='num'>{fmt(c.wall_s, '{:.3g}')}</td>"))
    return (
        f"<div class='scroll'><table id='standard-{esc(case)}'><thead>{head}</thead>"
        f"<tbody>{''.join(body)}</tbody></table></div>"
    )


def standard_cases_html(
    table: pd.DataFrame,
    summary: pd.DataFrame,
    settings: Mapping,
    studies: Mapping,
    problems: Mapping,
    out: str,
    user_configfiles: Sequence[str],
) -> str:
    from analysis.studies.standard import CASES

    html_out = [
        "<p>Published steady problems with tabulated values, each run by the studies "
        "named below. A quantity passes in a run when |computed − reference| ≤ tolerance; "
        "a run passes the case when every quantity does. The verdicts are computed from the "
        "runs by <code>analysis.studies.standard</code>, whose entries state every reference value, "
        "tolerance and source; the cheapest passing run is the one with the fewest "
        "particles (then pairs, then wall time). Green cells are within the tolerance, "
        "red cells are not. Wall times are those of the solver inside its job, two jobs "
        "sharing the machine's cores.</p>"
    ]
    for name in dict.fromkeys(summary["case"]):
        case = CASES.get(name)
        rows, summ = table[table["case"] == name], summary[summary["case"] == name]
        entry = settings.get(name, {})
        case_studies = entry.get("studies", [])
        problem_name = studies.get(case_studies[0], {}).get("problem") if case_studies else None
        html_out.append(
            f"<h3 id='standard-case-{esc(name)}'>{esc(case.title if case else name)}</h3>"
        )
        facts = [
            esc(case.source) if case else "",
            f"problem <code>{esc(problem_name)}</code> (set-up above)" if problem_name else "",
            "studies: "
            + ", ".join(f"<a href='#study-{esc(s)}'>{esc(s)}</a>" for s in case_studies),
        ]
        html_out.append("<p class='small'>" + "; ".join(f for f in facts if f) + ".</p>")
        sources = list(dict.fromkeys(rows["reference_source"]))
        html_out.append("<p class='small'>Reference values: " + esc("; ".join(sources)) + ".</p>")
        for note in case.notes if case else ():
            html_out.append(f"<p class='small'>{esc(note)}</p>")
        html_out.append(
            f"<p class='small'>{esc(sentences(standard_findings.case_operators(problems.get(problem_name), standard_findings.sph_runs(summ)))[0])}</p>"
        )
        for finding in sentences(standard_findings.case_findings(rows, summ)):
            html_out.append(f"<div class='finding'>{esc(finding)}</div>")
        html_out.append(standard_case_table(rows, summ, name))
    html_out.append(
        command_html(
            rebuild_command(
                [f"{out}/tables/standard_cases.csv", f"{out}/tables/standard_cases_summary.csv"],
                user_configfiles,
            )
        )
    )
    return "\n".join(html_out)


# -- domains beyond boxes ------------------------------------------------------------------------


DOMAIN_COLUMNS = ("operator", "ghosts", "distribution", "n_fitted")


def domains_html(
    settings: Mapping,
    studies: Mapping,
    parts: Mapping,
    problems: Mapping,
    figures: Sequence[tuple[str, str, str]],
    out: str,
    user_configfiles: Sequence[str],
) -> str:
    """The report's "Domains beyond boxes": the figures of shapes, then per problem of the
    listed studies a table of the fitted orders per operator x wall treatment x particle
    distribution and the findings read from it; for a re-entrant corner (``corners``) its
    orders against the theory's."""
    names = [s for s in settings.get("studies", []) if s in studies]
    html_out = [
        "<p>Studies on domains beyond boxes (docs/run-spec.md, Domains): each operator with "
        "the generalised mirror (ghosts beyond the wall, their values from images through "
        "the nearest wall point) and with wall particles, on the lattice clipped to the "
        "shape, the same jittered, and relaxed particles. The orders are those of the "
        "studies' convergence tables (least squares on log-log over the ok runs, s = 1/nx; "
        "order_last between the two finest): positive orders fall with dx. "
        + (
            "Studies: " + ", ".join(f"<a href='#study-{esc(n)}'>{esc(n)}</a>" for n in names) + "."
            if names
            else ""
        )
        + "</p>"
    ]
    for name, png, caption in figures:
        html_out.append(
            figure(png, caption, rebuild_command([f"{out}/figures/{name}.png"], user_configfiles))
        )
    rows = domain_findings.domain_orders(names, studies, parts)
    corners = settings.get("corners") or {}
    if rows.empty:
        html_out.append("<p>No convergence table of these studies was built.</p>")
        return "\n".join(html_out)
    for problem, prows in rows.groupby("problem", sort=False):
        first = studies[prows["study"].iloc[0]]
        p = problems.get(problem) or {}
        method = first.get("reference", "analytic")
        ref = (
            "the exact series solution of reference.radial [analytic]"
            if method == "analytic" and isinstance(p.get("domain"), Mapping)
            else reference_text(method, first.get("reference_options"))
        )
        description = (p.get("description") or "").strip()
        description += "." if description and not description.endswith(".") else ""
        prows = domain_findings.sort_methods(prows)
        html_out.append(f"<h3 id='domains-{esc(problem)}'>{esc(problem)}</h3>")
        html_out.append(
            f"<p class='small'>{esc(description)} Domain: "
            f"{esc(domain_text(p.get('domain')))}. Errors against {esc(ref)}; studies "
            + ", ".join(
                f"<a href='#study-{esc(s)}'>{esc(s)}</a>" for s in dict.fromkeys(prows["study"])
            )
            + ".</p>"
        )
        prows = prows.dropna(axis=1, how="all")
        errors = sorted((c for c in prows.columns if "@" in c), key=domain_findings.resolution)
        show = (
            [c for c in DOMAIN_COLUMNS if c in prows]
            + errors
            + [c for c in prows.columns if c.startswith("order")]
            + ["not ok"]
        )
        html_out.append(table_html(prows[show]))
        for finding in [t for f in domain_findings.findings(prows) for t in sentences(f)]:
            html_out.append(f"<div class='finding'>{esc(finding)}</div>")
        for study in dict.fromkeys(prows["study"]):
            if study in corners:
                for finding in sentences(
                    domain_findings.corner_orders(
                        prows[prows["study"] == study], corners[study]["angle"]
                    )
                ):
                    html_out.append(f"<div class='finding'>{esc(finding)}</div>")
    targets = [f"{out}/tables/{s}_convergence.csv" for s in names]
    html_out.append(command_html(rebuild_command(targets, user_configfiles)))
    return "\n".join(html_out)


# -- the report ---------------------------------------------------------------------------------

SYMBOL_H = 1.2  # the default h / dx, at which the section states the bias


def symbols_html(
    table: pd.DataFrame,
    unbiased: pd.DataFrame,
    figures: Sequence[tuple[str, str]],
    out: str,
    user_configfiles: Sequence[str],
    runs: pd.DataFrame | None = None,
) -> str:
    """The report's "Fourier symbols" (analysis.studies.symbol): the findings read from the symbol
    table (the bias of each operator at h = SYMBOL_H dx, where growing modes lie), the
    figures, the h / dx where the bias vanishes, the runs on a lattice beside the symbol's
    verdict (``runs``: analysis.studies.symbol.against_runs) and the whole table."""
    html_out = [
        "<p>On the infinite lattice an operator maps e<sup>ik·x</sup> to σ(k) "
        "e<sup>ik·x</sup>, σ(k) = d + Σ<sub>j</sub> w<sub>j</sub> e<sup>ik·x<sub>j"
        "</sub></sup> (its interior row); λ<sub>eff</sub>/λ = Σ w<sub>j</sub> "
        "x<sub>j0</sub>² / 2λ is the diffusivity the smooth modes see, in closed form "
        "from the lattice sums (<code>analysis.studies.symbol</code>).</p>"
    ]
    at = table[(table["h_factor"] - SYMBOL_H).abs() < 1e-9]
    findings = []
    for (kernel, dim), part in at.groupby(["kernel", "dim"], sort=False):
        if kernel == "cubic_spline":
            findings.append(
                f"cubic spline, {dim}D, h = {SYMBOL_H:g} dx: λ_eff/λ = "
                + ", ".join(f"{r.operator} {r.lambda_eff_ratio:.4f}" for r in part.itertuples())
            )
    from analysis.studies.symbol import GROWING

    growing = table[table["max_real"] > GROWING]
    for (kernel, operator, dim), part in growing.groupby(["kernel", "operator", "dim"], sort=False):
        findings.append(
            f"growing modes: {operator} with {kernel} in {dim}D at "
            f"{len(part)} of the {int(((table.kernel == kernel) & (table.operator == operator) & (table.dim == dim)).sum())} "
            f"values of h / dx (largest max Re σ dx²/λ = {part['max_real'].max():.3g} "
            f"at h = {part.loc[part['max_real'].idxmax(), 'h_factor']:g} dx)"
        )
    if findings:
        html_out.append("<ul>" + "".join(f"<li>{esc(f)}</li>" for f in findings) + "</ul>")
    for png, caption in figures:
        html_out.append(figure(png, caption))
    html_out.append(
        "<details><summary>h / dx where λ_eff/λ crosses 1 "
        f"({len(unbiased)} crossings)</summary>" + table_html(unbiased) + "</details>"
    )
    if runs is not None and len(runs):
        html_out.append(
            "<details><summary>the runs on a lattice beside their symbol: "
            f"{int(runs['grew'].sum())} of {int(runs['runs'].sum())} grew</summary>"
            + table_html(runs)
            + "</details>"
        )
    html_out.append(
        f"<details><summary>the symbol table ({len(table)} rows)</summary>"
        + table_html(table)
        + "</details>"
    )
    html_out.append(command_html(rebuild_command([f"{out}/tables/symbol.csv"], user_configfiles)))
    return "\n".join(html_out)


def maps_html(
    fit: pd.DataFrame,
    stability: pd.DataFrame,
    figures: Sequence[tuple[str, str]],
    out: str,
    user_configfiles: Sequence[str],
) -> str:
    """The report's "Error and stability maps" (analysis.studies.maps): the figures, where the
    periodic lattices have growing modes, the fitted truncation model beside the derived
    beta, and the tables."""
    from analysis.studies.maps import growing_modes

    html_out = [
        "<p>The smooth mode's error over nx x h/dx on the lattice and jittered, with "
        "the truncation model of Quinlan, Basa &amp; Lastiwka (2006), error = a h² + b "
        "(dx/h)<sup>β+2</sup>, fitted per kernel, operator and jitter; and the periodic "
        "lattice's largest real eigenvalue over kernel x operator x h/dx x jitter x seed "
        "(<code>analysis.studies.maps</code>; the theory's β there is derived, its docstring "
        "says how).</p>"
    ]
    growing = growing_modes(stability)
    if len(growing):
        cells = growing.groupby(["operator", "kernel", "jitter"], sort=False)["h_factor"].apply(
            lambda h: ", ".join(f"{v:g}" for v in h)
        )
        html_out.append(
            "<ul>"
            + "".join(
                f"<li>{esc(f'growing modes: {op} with {kernel}, jitter {jitter:g}, at h/dx {hs}')}</li>"
                for (op, kernel, jitter), hs in cells.items()
            )
            + "</ul>"
        )
    for png, caption in figures:
        html_out.append(figure(png, caption))
    html_out.append(
        "<p>The fitted model (β at a bound of the fit: the data do not determine "
        "it; a small discretisation share: the map does not see the b term).</p>" + table_html(fit)
    )
    html_out.append(
        f"<details><summary>the stability map ({len(stability)} rows)</summary>"
        + table_html(stability)
        + "</details>"
    )
    html_out.append(
        command_html(rebuild_command([f"{out}/tables/error_map.csv"], user_configfiles))
    )
    return "\n".join(html_out)


def _section(anchor: str, title: str) -> str:
    return f"<h2 id='{anchor}'>{esc(title)}</h2>"


def study_html(
    name: str,
    study: Mapping,
    part: Mapping,
    problem: Mapping | None,
    out: str,
    user_configfiles: Sequence[str],
) -> str:
    table, conv = part.get("table"), part.get("convergence")
    out_html = [f"<h3 id='study-{esc(name)}'>{esc(name)}</h3>"]
    desc = (study.get("description") or "").strip()
    if desc:
        out_html.append(f"<p>{esc(desc)}</p>")
    reference = reference_text(study.get("reference", "analytic"), study.get("reference_options"))
    facts = [f"problem <code>{esc(study.get('problem'))}</code>", f"reference: {esc(reference)}"]
    if study.get("also_against"):
        facts.append("also against: " + esc(", ".join(study["also_against"])))
    facts.append(f"fixed: {esc(settings_text(study.get('fixed')))}")
    facts.append(f"sweep: {esc(settings_text(study.get('sweep')))}")
    if study.get("runs"):
        facts.append(f"{len(study['runs'])} explicit runs")
    out_html.append("<p class='small'>" + "; ".join(facts) + "</p>")
    if table is not None and len(table):
        out_html.append(f"<p class='small status-counts'>Runs: {esc(status_counts(table))}.</p>")
        for note in [
            t for f in explanations.support_explanations(table, problem) for t in sentences(f)
        ]:
            out_html.append(f"<div class='finding'><b>Why this looks odd.</b> {esc(note)}</div>")
    if part.get("plot"):
        out_html.append(
            figure(
                part["plot"],
                plot_caption(name, study, table, problem),
                rebuild_command([f"{out}/figures/{name}.png"], user_configfiles),
            )
        )
    if conv is not None and len(conv):
        var = (study.get("convergence") or {}).get("variable", "nx")
        norm = (study.get("convergence") or {}).get("norm", "l2_rel")
        out_html.append(
            f"<p><b>Convergence in {esc(var)}</b>: {esc(measured_text(norm, study, table, problem))}"
            f" per {esc(var)}; the orders (highlighted) are fitted on the ok runs.</p>"
        )
        out_html.append(convergence_html(conv, name, var))
    if table is not None and len(table):
        bad = table[table["status"] != "ok"]
        if len(bad):
            cols = [c for c in ("run_id", "status", "message") if c in bad]
            out_html.append(
                f"<details><summary>runs not ok ({len(bad)})</summary>"
                + table_html(bad[cols].fillna(""))
                + "</details>"
            )
        cols = [c for c in SUMMARY_COLUMNS if c in table]
        out_html.append(
            f"<details><summary>table ({len(table)} runs)</summary>"
            + table_html(table[cols])
            + "</details>"
        )
    out_html.append(
        command_html(
            rebuild_command(
                [f"{out}/tables/{name}.csv", f"{out}/tables/{name}_convergence.csv"],
                user_configfiles,
            )
        )
    )
    return "\n".join(out_html)


ROOFLINE_CAPTION = (
    "Roofline of the stage kernels (analysis.bench.cases, case layouts): pair updates per second "
    "against the bytes each moves per pair update (the layout's arrays and 32 bytes per row "
    "of vectors), 2D filled and 3D open markers, under the bandwidth ceilings of a STREAM "
    "triad measured in the same run (1 and 2 threads; the shaded band spans the first and "
    "last triad of the run); green: the jittered lattice (plain layout)."
)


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
    symbols: Mapping | None = None,
    scorecard: pd.DataFrame | None = None,
    findings: Sequence[str] = (),
    maps: Mapping | None = None,
) -> str:
    """The report HTML. ``paper_figures``: (name, png, caption); ``study_parts[study]``:
    {"plot": png or None, "convergence": DataFrame, "table": DataFrame}; ``performance``:
    the table of ``analysis.bench.cases`` with its (png, caption) figures, when built;
    ``provenance``: from :func:`provenance`; ``out``: the results root; ``user_configfiles``:
    the --configfile files (the rebuild commands name them); ``claim_settings``: the
    config's ``claims:`` (the notes on the claims read their cases); ``standard``: the
    standard-cases tables {"table": long, "summary": per run} (``analysis.studies.standard``) and
    ``standard_settings`` the config's ``standard_cases:``, when built; ``domains``: the
    config's ``domains:`` (its selected studies) and ``domain_figures`` its figures as
    (name, png, caption), for the section "Domains beyond boxes"; ``symbols``: the symbol
    tables {"table", "unbiased"} and their "figures" (png, caption), for "Fourier symbols";
    ``scorecard``: the operator scorecard (``analysis.studies.scorecard``); ``findings``: the Key
    findings' sentences (``analysis.studies.findings``), shown first; ``maps``: the maps' tables
    {"fit", "stability"} and "figures" (png, caption), for "Error and stability maps"."""
    user = list(user_configfiles)
    shown_claims = claims_in(claims, studies)
    paper = bool(len(shown_claims)) or bool(paper_figures)
    report_command = rebuild_command([f"{out}/report.html"], user)
    out_html = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}"
        f"</title><style>{CSS}</style></head><body>",
        f"<h1>{esc(title)}</h1>",
    ]
    configs = (provenance or {}).get("configfiles") or []
    out_html.append(
        "<p>Built by the Snakemake workflow of this project from "
        + (" + ".join(f"<code>{esc(c)}</code>" for c in configs) or "its config")
        + f", results under <code>{esc(out)}/</code>.</p>"
    )
    if provenance:
        out_html.append(provenance_html(provenance, report_command))
    contents = [("findings", "Key findings")] if findings else []
    contents += [
        ("numbers", "About the numbers"),
        ("setup", "Problem set-up"),
        ("glossary", "Glossary"),
    ]
    if paper:
        contents.append(("assumptions", "Assumptions"))
    if len(shown_claims):
        contents.append(("claims-sec", "Claims"))
    if paper_figures:
        contents.append(("figures", "The paper's figures"))
    if standard is not None:
        contents.append(("standard", "Standard cases"))
    show_domains = bool(domains and (domains.get("studies") or domain_figures))
    if show_domains:
        contents.append(("domains", "Domains beyond boxes"))
    if symbols is not None:
        contents.append(("symbols", "Fourier symbols"))
    if maps is not None:
        contents.append(("maps", "Error and stability maps"))
    if scorecard is not None:
        contents.append(("scorecard", "Operator scorecard"))
    contents.append(("studies", "Studies"))
    if performance is not None:
        contents.append(("performance", "Performance"))
    out_html.append(
        "<h2>Contents</h2><ul>"
        + "".join(f"<li><a href='#{a}'>{esc(t)}</a></li>" for a, t in contents)
        + "</ul>"
    )
    if findings:
        out_html.append(
            _section("findings", "Key findings") + "<p class='small'>Each number is "
            "read from the tables below (<code>analysis.studies.findings</code>).</p><ul>"
            + "".join(f"<li>{esc(t)}</li>" for f in findings for t in sentences(f))
            + "</ul>"
        )
    out_html.append(
        _section("numbers", "About the numbers")
        + "<p>The problems are dimensionless: lengths, times, temperatures u and the "
        "material values (λ, or k, ρ, C) are pure numbers; only wall times are in "
        "seconds. Errors are volume-weighted norms of the SPH field minus the study's "
        "reference at the particle positions (l1 = sum V|e|, l2 = sqrt(sum V e^2), "
        "linf = max|e|, l2_rel = l2(e)/l2(u_ref)); orders are least-squares slopes on "
        "log-log. Runs whose status is not ok are recorded and kept out of every fit "
        "and plot line (see the <a href='#glossary'>glossary</a>).</p>"
    )
    out_html.append(_section("setup", "Problem set-up") + problems_html(problems))
    out_html.append(_section("glossary", "Glossary") + glossary_html())
    if paper:
        out_html.append(
            _section("assumptions", "Assumptions the paper leaves open")
            + "<p class='small'>Each is argued, with the paper's equations and errata, in "
            "<code>docs/paper-notes.md</code> of this repository.</p><ul>"
            + "".join(f"<li>{esc(a)}</li>" for a in assumptions(problems))
            + "</ul>"
        )
    if len(shown_claims):
        out_html.append(_section("claims-sec", "Claims of the paper"))
        out_html.append(
            "<p>Each verdict is computed from the study tables by "
            "<code>analysis.studies.claims</code> with the thresholds stated in the evidence; "
            "'as printed' is the paper's set-up (phantom particles, eq. 22, eq. 24 as "
            "printed), 'done right' the consistent one (mirror ghosts, heun).</p>"
        )
        out_html.append(claims_html(shown_claims))
        left = len(claims) - len(shown_claims) if claims is not None else 0
        if left:
            out_html.append(
                f"<p class='small'>{left} more claims are not evaluated: their studies "
                "are not in this workflow.</p>"
            )
        tables = {n: p["table"] for n, p in study_parts.items() if p.get("table") is not None}
        for note in [
            t
            for f in explanations.claim_explanations(
                shown_claims, tables, claim_settings, studies, problems
            )
            for t in sentences(f)
        ]:
            out_html.append(f"<div class='finding'><b>Why this looks odd.</b> {esc(note)}</div>")
        out_html.append(command_html(rebuild_command([f"{out}/tables/claims.csv"], user)))
    if paper_figures:
        out_html.append(_section("figures", "The paper's figures"))
        for name, png, caption in paper_figures:
            out_html.append(
                figure(png, caption, rebuild_command([f"{out}/figures/{name}.png"], user))
            )
    if standard is not None:
        out_html.append(_section("standard", "Standard cases"))
        out_html.append(
            standard_cases_html(
                standard["table"],
                standard["summary"],
                standard_settings or {},
                studies,
                problems,
                out,
                user,
            )
        )
    if show_domains:
        out_html.append(_section("domains", "Domains beyond boxes"))
        out_html.append(
            domains_html(domains, studies, study_parts, problems, domain_figures, out, user)
        )
    if symbols is not None:
        out_html.append(_section("symbols", "Fourier symbols"))
        out_html.append(
            symbols_html(
                symbols["table"],
                symbols["unbiased"],
                symbols["figures"],
                out,
                user,
                symbols.get("runs"),
            )
        )
    if maps is not None:
        out_html.append(_section("maps", "Error and stability maps"))
        out_html.append(maps_html(maps["fit"], maps["stability"], maps["figures"], out, user))
    if scorecard is not None:
        from analysis.studies.scorecard import RULE

        out_html.append(
            _section("scorecard", "Operator scorecard")
            + f"<p>A row per registered operator and kernel, ranked by: {esc(RULE)} "
            "(<code>analysis.studies.scorecard</code>; docs/workflow-config.md, Scorecard, "
            "says where each column comes from). An empty cell: not measured by "
            "this workflow.</p>"
            + table_html(scorecard)
            + command_html(rebuild_command([f"{out}/tables/scorecard.csv"], user))
        )
    out_html.append(_section("studies", "Studies"))
    for name, study in studies.items():
        out_html.append(
            study_html(
                name,
                study,
                study_parts.get(name, {}),
                problems.get(study.get("problem")),
                out,
                user,
            )
        )
    if performance is not None:
        out_html.append(
            _section("performance", "Performance")
            + "<p>Measured by <code>python -m analysis.bench.cases</code> on the machine that "
            "built this report: wall-clock figures, each beside its baseline of the "
            "same run.</p>"
        )
        for png, caption in performance_figures:
            out_html.append(figure(png, caption))
        out_html.append(
            f"<details><summary>table ({len(performance)} measurements)</summary>"
            + table_html(performance)
            + "</details>"
        )
        out_html.append(command_html(rebuild_command([f"{out}/tables/bench.csv"], user)))
    for note in notes:
        out_html.append(f"<p class='small'>{esc(note)}</p>")
    out_html.append("</body></html>")
    return "\n".join(out_html)
