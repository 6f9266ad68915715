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
import json
import math
import os
import platform
import re
import subprocess
from importlib import metadata
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from analysis.measure.tables import SUMMARY_COLUMNS
from sph.problem.conditions import parse_condition
from sph.problem.errors import SpecError

VERDICT_COLOURS = {
    "supported": "#d8f0d8",
    "partly": "#fff2c4",
    "refuted": "#f7d4d4",
    "not evaluated": "#e8e8e8",
}

# docs/run-spec.md, Statuses
STATUS_ORDER = ("ok", "dt_above_limit", "diverged", "operator_unstable", "failed")
STATUS_GLOSSARY = {
    "ok": "the run reached the final time.",
    "dt_above_limit": "the step exceeds the integrator's stability limit: nothing was "
    "integrated (its norms are empty); the message gives the step and the limit.",
    "diverged": "during the run the solution became non-finite or exceeded 10 times the bound "
    "of the maximum principle; stepping stopped at the step the message names.",
    "operator_unstable": "the assembled operator has an eigenvalue with a positive real part "
    "(a mode that grows); the run was carried out anyway.",
    "failed": "the solver refused the run for its particles (e.g. the corrected operator with "
    "too few neighbours in the kernel support) or, in the workflow, for its size "
    "(memory, max_steps); the reason, starting with the key, is in the message.",
}

# docs/workflow-config.md, Outputs
COLUMN_GLOSSARY = (
    (
        "n_particles, n_ghosts, n_pairs",
        "the real particles, the ghost (or phantom) particles "
        "beyond the walls, and the neighbour pairs of the operator; n_pairs / n_particles is the "
        "number of neighbours per particle",
    ),
    (
        "l1, l2, linf",
        "volume-weighted norms of the error e = u_SPH - u_ref at the particles at "
        "t_end: l1 = sum V|e|, l2 = sqrt(sum V e^2), linf = max|e|",
    ),
    (
        "l2_rel",
        "l2(e) / l2(u_ref), the relative error at t_end (1 means an error as large as the "
        "solution)",
    ),
    ("*_tmax", "the same norm, its largest value over the stored times (l2_rel_tmax, ...)"),
    (
        "*_vs_fd, *_vs_fem, *_vs_analytic",
        "the norms against a further reference (also_against): "
        "finite differences, finite elements, the exact solution",
    ),
    (
        "*_semi",
        "the norms against the exact solution of the run's own ODE system du/dt = A u + b "
        "(by expm_multiply): the time-integration error alone",
    ),
    (
        "heat_drift",
        "(Q(t_end) - Q(0)) / |Q(0)|, Q = sum V rho C u: the relative change of the heat "
        "content over the run (0 for a conservative scheme with insulated walls)",
    ),
    (
        "heat_error",
        "Q(t_end) / Q_ref(t_end) - 1: the heat content against the reference's; "
        "negative when the run lost too much heat",
    ),
    (
        "dt_used, dt_limit, n_steps",
        "the step taken, the integrator's stability limit, the number of steps",
    ),
    ("t_final, wall_s", "the time reached, the run's wall time in seconds"),
    (
        "<norm>@nx=<v>, <norm>@dt=<v>",
        "in a convergence table: the error of the run at that "
        "resolution or step (– when the run is not ok)",
    ),
    ("n_fitted", "the ok runs the orders are fitted on"),
    (
        "order_<norm>",
        "the observed order p of e ~ s^p, least squares on log-log over every ok run, "
        "s = 1/nx (or the step); p = 2 is second order, p near 0 an error that does not fall",
    ),
    (
        "order_last_<norm>",
        "the order between the two finest points only: shows a plateau the overall "
        "fit averages away",
    ),
)

PACKAGES = ("sph-diffusion", "numpy", "numba", "scipy", "py-pde", "scikit-fem", "snakemake")

REFERENCES = {
    "analytic": "the exact (Fourier-series) solution",
    "fd": "finite differences (py-pde)",
    "fem": "finite elements (scikit-fem)",
    "exact": "the exact solution in closed form",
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


def rebuild_command(targets: Sequence[str], user_configfiles: Sequence[str] = ()) -> str:
    """The command that remakes ``targets`` (``--configfile`` after the targets: it takes
    several files)."""
    parts = ["snakemake -c2", *map(str, targets)]
    if user_configfiles:
        parts += ["--configfile", *map(str, user_configfiles)]
    return " ".join(parts)


# -- cells and tables ---------------------------------------------------------------------


def fmt(value, float_format: str = "{:.4g}") -> str:
    """A table cell: NaN as –, whole floats as integers, others by ``float_format``."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float) or hasattr(value, "dtype"):
        try:
            v = float(value)
        except (TypeError, ValueError):
            return esc(value)
        if math.isnan(v):
            return "–"
        if v.is_integer() and abs(v) < 1e7:
            return str(int(v))
        return float_format.format(v)
    if isinstance(value, int):
        return str(value)
    if value is None:
        return "–"
    return esc(value)


def _numeric(value) -> bool:
    return (
        isinstance(value, (int, float)) and not isinstance(value, bool) or hasattr(value, "dtype")
    )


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


def status_counts(table: pd.DataFrame) -> str:
    """'12 ok, 3 operator_unstable': the runs by status, in the order of docs/run-spec.md."""
    counts = table["status"].astype(str).value_counts()
    order = [s for s in STATUS_ORDER if s in counts] + sorted(
        s for s in counts.index if s not in STATUS_ORDER
    )
    return ", ".join(f"{int(counts[s])} {s}" for s in order)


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


# -- problems as text -----------------------------------------------------------------------

SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")


def condition_text(condition: Mapping | None) -> str:
    """A boundary condition as an equation: 'u = 0', '-k du/dn = 0 (insulated)' (each
    condition class describes itself, ``sph.problem.conditions``)."""
    try:
        return parse_condition("boundary", condition, 3).describe()
    except SpecError:
        return str(condition)


def boundary_text(boundary: Mapping | None, dim: int | None, domain=None) -> str:
    """'x-, x+: u = 0; y-, y+: -k du/dn = 0 (insulated)'; 'every side: u = 0'. On a shape
    (``domain`` a mapping), the parts its boundary names, then 'every other part'."""
    if not isinstance(boundary, Mapping):
        return str(boundary)
    if isinstance(domain, Mapping) and "box" not in domain:
        named = [(part, condition_text(c)) for part, c in boundary.items() if part != "default"]
        if "default" in boundary:
            named.append(
                ("every other part" if named else "every part", condition_text(boundary["default"]))
            )
        return "; ".join(f"{part}: {text}" for part, text in named) or "–"
    sides = SIDES[: 2 * int(dim)] if dim else tuple(s for s in SIDES if s in boundary)
    default = boundary.get("default")
    groups: dict[str, list[str]] = {}
    for side in sides:
        condition = boundary.get(side, default)
        groups.setdefault(
            condition_text(condition) if condition is not None else "no condition", []
        ).append(side)
    if len(groups) == 1:
        return f"every side: {next(iter(groups))}"
    return "; ".join(f"{', '.join(s)}: {text}" for text, s in groups.items())


def _point_text(point) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in point) + ")"


def domain_text(domain) -> str:
    """'[0, 1] x [0, 2]'; a shape in words: 'disk, centre (0, 0), radius 1', 'union of
    ([0, 1] x [0, 1]) and (...)' (docs/run-spec.md, Domains)."""
    if isinstance(domain, Mapping) and len(domain) == 1:
        ((kind, spec),) = domain.items()
        try:
            if kind == "box":
                return domain_text(spec)
            if kind in ("disk", "sphere"):
                return f"{kind}, centre {_point_text(spec['center'])}, radius {float(spec['radius']):g}"
            if kind == "annulus":
                return (
                    f"annulus, centre {_point_text(spec['center'])}, radii "
                    f"{float(spec['inner']):g} to {float(spec['outer']):g}"
                )
            if kind == "cylinder":
                return (
                    f"cylinder along {spec.get('axis', 'z')}, centre {_point_text(spec['center'])}, "
                    f"radius {float(spec['radius']):g}, length {float(spec['length']):g}"
                )
            if kind == "polygon":
                holes = len(spec.get("holes") or [])
                return (
                    f"polygon of {len(spec['vertices'])} vertices "
                    + " ".join(map(_point_text, spec["vertices"]))
                    + (f", {holes} hole{'s' if holes > 1 else ''}" if holes else "")
                )
            if kind == "union":
                return "union of " + " and ".join(f"({domain_text(d)})" for d in spec)
            if kind == "difference":
                return f"({domain_text(spec[0])}) minus ({domain_text(spec[1])})"
        except (KeyError, TypeError, ValueError, IndexError):
            pass
        return str(domain)
    try:
        return " × ".join(f"[{lo:g}, {hi:g}]" for lo, hi in domain)
    except (TypeError, ValueError):
        return str(domain)


def material_text(problem: Mapping) -> str:
    if "diffusivity" in problem:
        return f"λ = {problem['diffusivity']}"
    names = {"conductivity": "k", "density": "ρ", "heat_capacity": "C"}
    parts = []
    for key, name in names.items():
        value = problem.get(key)
        if isinstance(value, Mapping) and "principal" in value:  # a tensor (sph.problem.anisotropy)
            value = (
                f"R({value.get('angle', 0)}°) diag({', '.join(map(str, value['principal']))}) Rᵀ"
            )
            name = "K"
        elif isinstance(value, (list, tuple)):
            name = "K"
        if value is not None:
            parts.append(f"{name} = {value}")
    return ", ".join(parts) or "–"


def times_text(times) -> str:
    return ", ".join(f"{t:g}" for t in times) if times else "t_end only"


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


def settings_text(mapping: Mapping | None) -> str:
    """'nx = 10, 20, 40; operator = laplace, gradient'."""
    if not mapping:
        return "none"

    def value(v):
        if isinstance(v, (list, tuple)):
            return ", ".join(value(x) for x in v)
        if isinstance(v, Mapping):
            return json.dumps(v, sort_keys=True)
        return f"{v:g}" if isinstance(v, float) else str(v)

    return "; ".join(f"{k} = {value(v)}" for k, v in mapping.items())


# -- the paper's sections ---------------------------------------------------------------------


def assumptions(problems: Mapping[str, Mapping]) -> list[str]:
    """The assumptions of docs/paper-notes.md, with the values of the problems actually
    used filled in."""
    items = [
        "Eq. (24), u^{n+1} = u^{n-1} + dt/2 (D^n + D^{n+1}), spans two steps with the "
        "increment of one: as printed it integrates with half the diffusivity (and, as a "
        "three-level scheme, has a parasitic root of modulus > 1). The runs use 'heun' "
        "(predictor u* = u^n + dt D^n, corrector u^{n+1} = u^n + dt/2 (D^n + D(u*))) as the "
        "consistent reading of the paper's 'velocity Verlet'; 'as_printed' keeps the printed "
        "form for the time-integrator study.",
        "Eq. (30) multiplies a scalar by the vector grad W. The 'gradient' operator is the form "
        "it stands for (Brookshaw 1985; Cleary & Monaghan 1999): du_i/dt = sum_j 4 m_j / "
        "(rho_i rho_j) k_i k_j / (k_i + k_j) (u_i - u_j) x_ij . grad_i W_ij / (r_ij^2 + eta^2), "
        "eta = 0.1 h.",
        "Eq. (9), the viscosity kernel of Mueller et al. (2003), is garbled in print; the "
        "'muller' kernel is defined by what it is for: a Laplacian proportional to (1 - q) on its "
        "support q = r/h < 1 with W(h) = W'(h) = 0, per dimension (Mueller's own form in 3D); "
        "its Laplacian is positive on the whole support. Its support is h, not 2h: at "
        "h = 1.2 dx a particle sees only its nearest lattice neighbours. Every kernel's "
        "normalisation is derived per dimension (the integral of W is 1), not the printed "
        "constants.",
        "Phantom particles (the paper's boundary) are lattice layers beyond each wall holding "
        "the wall value; 'mirror' ghosts (antisymmetric images for Dirichlet, symmetric for "
        "Neumann) are the boundary done right. The paper's small case, '100 real particles and "
        "40 phantoms', is nx = 10 with one phantom layer (ghost_layers: 1); the corner "
        "phantoms make it 44.",
        "Liu's figure 5 is not available: the analytic Fourier series stands in for it.",
    ]
    p1 = problems.get("paper_1d")
    if p1:
        items.insert(
            0,
            f"The paper gives neither lambda nor v(x) for the 1D case: the runs use "
            f"lambda = {p1.get('diffusivity')}, v(x) = {p1.get('initial')} on "
            f"{domain_text(p1.get('domain'))}, t_end = {p1.get('t_end')} (1000 steps of "
            f"dt = 0.001 with nx = 50).",
        )
    p2 = problems.get("paper_2d")
    if p2:
        items.insert(
            1,
            f"The 2D case: square {domain_text(p2.get('domain'))}, u = {p2.get('initial')} "
            f"at t = 0, boundary {boundary_text(p2.get('boundary'), p2.get('dim'))}, "
            f"lambda = {p2.get('diffusivity')}, t_end = {p2.get('t_end')} (1000 steps "
            f"of dt = 5e-5 at nx = ny = 40 in the paper's runs).",
        )
    return items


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


# -- convergence tables -------------------------------------------------------------------------


def _is_value_column(column: str) -> bool:
    return "@" in column or column.startswith("order") or column in ("n_fitted", "note")


def split_note(note, variable: str = "nx") -> list[str]:
    """The items of a convergence note, runs with the same text merged:
    'nx=10, 20, 40: failed (...), not fitted'."""
    if not isinstance(note, str) or not note.strip():
        return []
    items = re.split(rf"; (?={re.escape(variable)}=|fewer than |error not )", note)
    grouped: dict[str, list[str]] = {}
    plain = []
    for item in items:
        m = re.match(rf"{re.escape(variable)}=([^:]+): (.*)$", item, re.S)
        if m:
            grouped.setdefault(m.group(2), []).append(m.group(1))
        else:
            plain.append(item)
    out = [f"{variable}={', '.join(values)}: {text}" for text, values in grouped.items()]
    return out + plain


def convergence_html(conv: pd.DataFrame, study: str, variable: str = "nx") -> str:
    """The convergence table: the columns common to every row stated above it, the fitted
    orders highlighted, a row number per row, and the notes (runs kept out of the fit)
    below it, by row, not in a column."""
    lead = [c for c in conv.columns if not _is_value_column(c)]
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


# -- what a plot measures ---------------------------------------------------------------------


def _reference_text(method: str, options: Mapping | None = None) -> str:
    text = REFERENCES.get(method, method)
    if options:
        text += f" ({settings_text(options)})"
    return f"{text} [{method}]" if method in REFERENCES else text


def _t_end_text(table: pd.DataFrame | None, problem: Mapping | None) -> str:
    steady = (problem or {}).get("t_end") == "steady" or (
        table is not None
        and "t_end" in table
        and len(table)
        and (table["t_end"].astype(str) == "steady").all()
    )
    if steady:
        return "the steady state"
    values = []
    if table is not None and "t_end" in table:
        values = sorted(pd.to_numeric(table["t_end"], errors="coerce").dropna().unique())
    if not values and problem and problem.get("t_end") is not None:
        values = [float(problem["t_end"])]
    if not values:
        return "t_end"
    return (
        f"t_end = {values[0]:g}"
        if len(values) == 1
        else "t_end = " + ", ".join(f"{v:g}" for v in values) + " (per run)"
    )


def measured_text(
    column: str, study: Mapping, table: pd.DataFrame | None = None, problem: Mapping | None = None
) -> str:
    """What a column of a study table measures, against what and when: 'l2_rel, the
    relative l2 error against the exact (Fourier-series) solution [analytic] at t_end = 0.05'."""
    when = _t_end_text(table, problem)
    if column.startswith("heat_drift"):
        return (
            f"|{column}|, the relative change of the heat content sum V rho C u from t = 0 "
            f"to {when}"
        )
    if column.startswith("heat_error"):
        return f"{column}, the heat content against the reference's at {when}"
    base = column
    against = _reference_text(study.get("reference", "analytic"), study.get("reference_options"))
    m = re.search(r"_vs_(\w+)$", base)
    if m:
        method = m.group(1)
        against = _reference_text(method, (study.get("also_options") or {}).get(method))
        base = base[: m.start()]
    elif base.endswith("_semi"):
        against = (
            "the exact solution of the run's own semi-discrete system du/dt = A u + b "
            "(the time-integration error alone)"
        )
        base = base[: -len("_semi")]
    at = f"at {when}"
    if base.endswith("_tmax"):
        base = base[: -len("_tmax")]
        at = f"its largest value over the stored times up to {when}"
    names = {
        "l2_rel": "the relative l2 error",
        "l2": "the l2 error",
        "l1": "the l1 error",
        "linf": "the largest pointwise error",
    }
    return f"{column}, {names.get(base, base)} against {against}, {at}"


def plot_caption(
    name: str, study: Mapping, table: pd.DataFrame | None, problem: Mapping | None
) -> str:
    plot = study.get("plot") or {}
    kind = plot.get("kind", "convergence")
    y = plot.get("y") or {"time": "l2_rel_semi", "heat": "heat_drift"}.get(kind, "l2_rel")
    x = plot.get("x") or {"time": "dt_used"}.get(kind, "nx")
    desc = (study.get("description") or "").strip()
    parts = [desc + ("" if not desc or desc.endswith(".") else ".")] if desc else []
    parts.append(f"Vertical axis: {measured_text(y, study, table, problem)}; horizontal axis: {x}.")
    if kind in ("convergence", "time") and plot.get("slopes", [1, 2]):
        parts.append(
            "Dotted grey: reference slopes of order "
            + ", ".join(f"{s:g}" for s in plot.get("slopes", [1, 2]))
            + ", drawn below the data."
        )
    parts.append(
        "A series that coincides with another is drawn dashed with open markers and "
        "named so in the legend; runs that are not ok are not drawn (listed under the plot)."
    )
    return " ".join(parts)


# -- findings, explained from the tables ----------------------------------------------------------


def single_mode_rate(problem: Mapping | None) -> float | None:
    """k^2 of a problem whose solution is one decaying mode, u = exp(-lambda k^2 t) u0:
    u0 = sin(pi x) [sin(pi y) [sin(pi z)]] on the unit box, u = 0 on every side, a constant
    diffusivity. None for any other problem."""
    if not problem or "diffusivity" not in problem or not _numeric(problem.get("diffusivity")):
        return None
    dim = int(problem.get("dim") or 0)
    factors = re.split(r"\s*\*\s*(?=sin)", str(problem.get("initial", "")).strip())
    axes = [m.group(1) for f in factors if (m := re.fullmatch(r"sin\(pi\s*\*\s*([xyz])\)", f))]
    if dim < 1 or len(axes) != len(factors) or sorted(axes) != sorted("xyz"[:dim]):
        return None
    try:
        if any(float(lo) != 0 or float(hi) != 1 for lo, hi in problem.get("domain")):
            return None
    except (TypeError, ValueError):
        return None
    boundary = problem.get("boundary") or {}
    for side in SIDES[: 2 * dim]:
        c = boundary.get(side, boundary.get("default")) or {}
        if c.get("type") != "dirichlet" or float(c.get("value", 0)) != 0:
            return None
    return dim * math.pi**2


def rate_bias(heat_error: float, problem: Mapping, t_end: float) -> float | None:
    """lambda_eff / lambda - 1 of a single-mode run from its heat_error: its amplitude, and
    so its heat content, is exp(-lambda_eff k^2 t) against exp(-lambda k^2 t)."""
    k2 = single_mode_rate(problem)
    if k2 is None or not (heat_error > -1) or not t_end:
        return None
    return -math.log1p(heat_error) / (float(problem["diffusivity"]) * k2 * float(t_end))


def _numbers(cell) -> dict:
    try:
        value = json.loads(cell) if isinstance(cell, str) else {}
    except ValueError:
        return {}
    return value if isinstance(value, dict) else {}


def _finite(*values) -> bool:
    return all(isinstance(v, (int, float)) and math.isfinite(v) for v in values)


def _case_row(tables: Mapping, case: Mapping | None) -> pd.Series | None:
    from analysis.studies.claims import select

    if not case or case.get("study") not in tables:
        return None
    rows = select(tables[case["study"]], case.get("match"))
    rows = rows[rows["status"] == "ok"]
    return rows.iloc[0] if len(rows) == 1 else None


def claim1_note(
    row, tables: Mapping, settings: Mapping, studies: Mapping, problems: Mapping
) -> str | None:
    """Claim 1: why 'done right' can be further from FD than 'as printed'. Only when it is."""
    claim = settings.get("claim1") or {}
    norm = claim.get("norm", "l2_rel_vs_fd")
    ap, dr = _numbers(row.as_printed_numbers), _numbers(row.done_right_numbers)
    a, d = ap.get(norm, ap.get("l2_rel_vs_fd")), dr.get(norm, dr.get("l2_rel_vs_fd"))
    if not _finite(a, d) or not d > a:
        return None
    text = [f"Claim 1: 'done right' is further from FD ({d:.3g}) than 'as printed' ({a:.3g})."]
    ae, de = ap.get("l2_rel_vs_exact"), dr.get("l2_rel_vs_exact")
    if _finite(ae, de) and ae > 0 and de > 0 and abs(ae / a - 1) < 0.1 and abs(de / d - 1) < 0.1:
        text.append(
            f"FD is not the cause: against the exact solution the two are {de:.3g} and "
            f"{ae:.3g}, so FD and the exact solution are close compared with these errors, and "
            "the difference is the SPH error itself."
        )
    case_dr, case_ap = claim.get("done_right"), claim.get("as_printed")
    run_dr, run_ap = _case_row(tables, case_dr), _case_row(tables, case_ap)
    if run_dr is None or case_dr.get("study") not in studies:
        return " ".join(text)
    problem = problems.get(studies[case_dr["study"]].get("problem"))
    he = pd.to_numeric(run_dr.get("heat_error"), errors="coerce")
    e = pd.to_numeric(run_dr.get("l2_rel"), errors="coerce")
    t_end = pd.to_numeric(run_dr.get("t_end", (problem or {}).get("t_end")), errors="coerce")
    bias = (
        rate_bias(float(he), problem, float(t_end))
        if _finite(float(he), float(t_end)) and problem
        else None
    )
    if bias is None or not _finite(float(e)) or e <= 0 or abs(abs(he) / e - 1) > 0.15:
        return " ".join(text)
    k2 = single_mode_rate(problem) / math.pi**2
    k2 = "" if k2 == 1 else f"{k2:g} "
    operator, h = run_dr.get("operator", "SPH"), run_dr.get("h_factor")
    faster = "fast" if bias > 0 else "slow"
    text.append(
        f"With {run_dr.get('ghosts', 'these')} ghosts the error of the {operator} run is a uniform "
        f"error of the amplitude: it ends with heat_error = {he:+.3g}, the size of its l2_rel "
        f"({e:.3g}). The mode {problem.get('initial')} decays as exp(-lambda {k2}pi^2 t), so at "
        f"t = {t_end:g} that is a decay too {faster} by lambda_eff/lambda - 1 = {bias:+.1%}: the "
        f"lattice bias of the {operator} form at h = {fmt(h)} dx (README, 'What the tests "
        "established'), which the boundary treatment does not remove."
    )
    if run_ap is not None:
        ha = pd.to_numeric(run_ap.get("heat_error"), errors="coerce")
        if _finite(float(ha)) and ha * he < 0:
            text.append(
                f"The as-printed run ({run_ap.get('ghosts', 'paper')} particles) ends with "
                f"heat_error = {ha:+.3g}, of the opposite sign: its walls add an error that offsets "
                "the bias, so its smaller distance from FD is a compensation of two errors, not a "
                "more accurate method."
            )
    return " ".join(text)


def claim_notes(
    claims: pd.DataFrame,
    tables: Mapping,
    settings: Mapping | None,
    studies: Mapping,
    problems: Mapping,
) -> list[str]:
    notes = []
    for row in claims.itertuples(index=False):
        if str(row.claim) == "1":
            note = claim1_note(row, tables, settings or {}, studies, problems)
            if note:
                notes.append(note)
    return notes


def support_notes(table: pd.DataFrame, problem: Mapping | None) -> list[str]:
    """An operator whose error with the muller kernel is near 1 (and far above the other
    kernels'): its support is h, so few neighbours. Numbers from the study table."""
    need = {"kernel", "operator", "nx", "status", "l2_rel", "n_pairs", "n_particles"}
    if not need <= set(table.columns) or "muller" not in set(table["kernel"].astype(str)):
        return []
    ok = table[table["status"] == "ok"].copy()
    for c in ("l2_rel", "nx", "n_pairs", "n_particles", "heat_error", "h_factor", "t_end"):
        if c in ok:
            ok[c] = pd.to_numeric(ok[c], errors="coerce")
    ok["neighbours"] = ok["n_pairs"] / ok["n_particles"]
    notes = []
    for operator, rows in ok.groupby("operator", sort=False):
        muller, others = rows[rows["kernel"] == "muller"], rows[rows["kernel"] != "muller"]
        if muller.empty or others.empty:
            continue
        nx = muller["nx"].max()
        m, o = muller[muller["nx"] == nx].iloc[0], others[others["nx"] == nx]
        if o.empty or not (m["l2_rel"] >= 0.2 and m["l2_rel"] > 5 * o["l2_rel"].max()):
            continue
        text = (
            f"{operator} with the muller kernel: l2_rel = {m['l2_rel']:.3g} at nx = {fmt(nx)}, "
            f"against {o['l2_rel'].min():.2g} to {o['l2_rel'].max():.2g} with the other kernels. "
            f"The muller kernel's support is h, not 2h: at h = {fmt(m.get('h_factor'))} dx a "
            f"particle has {m['neighbours']:.3g} neighbours (n_pairs / n_particles), against "
            f"{o['neighbours'].min():.3g} to {o['neighbours'].max():.3g} with the other kernels: "
            "only its nearest lattice neighbours. Over so few neighbours the lattice sum of the "
            f"kernel's moment is far from the integral the {operator} form is built on, so the "
            "effective diffusivity is far off."
        )
        he, t_end = m.get("heat_error"), m.get("t_end", (problem or {}).get("t_end"))
        bias = (
            rate_bias(float(he), problem, float(t_end))
            if problem and _finite(float(he), float(t_end or 0))
            else None
        )
        if bias is not None and abs(abs(he) / m["l2_rel"] - 1) < 0.15:
            text += (
                f" Here the error is that of the decay rate: heat_error = {he:+.3g}, so the "
                f"mode decays with lambda_eff/lambda = {1 + bias:.2g}."
            )
        notes.append(text)
    return notes


# -- standard cases -----------------------------------------------------------------------------

PASS_COLOUR, FAIL_COLOUR = "#d8f0d8", "#f7d4d4"


def _run_label(row) -> str:
    if row["solver"] != "sph":
        return str(row["run_id"])
    return f"{row['operator']} / {row['kernel']} / nx = {fmt(row['nx'])}"


def _sph_runs(summary: pd.DataFrame) -> pd.DataFrame:
    """The SPH runs of a case's summary, by operator (registry order), kernel, nx."""
    from sph.discretise.operators import OPERATORS

    runs = summary[summary["solver"] == "sph"].copy()
    rank = {name: i for i, name in enumerate(OPERATORS)}
    runs["_op"] = runs["operator"].map(lambda o: rank.get(o, len(rank)))
    runs["nx"] = pd.to_numeric(runs["nx"], errors="coerce")
    return runs.sort_values(["_op", "kernel", "nx"], kind="stable").drop(columns="_op")


def _value_cell(value, passed, unit: str) -> str:
    text = fmt(value, "{:.3f}")
    if passed is None or (isinstance(passed, float) and math.isnan(passed)):
        return f"<td class='num'>{text}</td>"
    colour = PASS_COLOUR if passed else FAIL_COLOUR
    return f"<td class='num' style='background:{colour}'>{text}</td>"


def standard_case_table(rows: pd.DataFrame, summary: pd.DataFrame, case: str) -> str:
    """Quantities down, runs across (operator / kernel / nx, then the checks): the computed
    values, green where within the tolerance, red where not; the verdict and cost below."""
    runs = _sph_runs(summary)
    checks = summary[summary["solver"] != "sph"]
    columns = list(checks.itertuples(index=False)) + list(runs.itertuples(index=False))
    head = (
        "<tr><th>quantity</th><th>unit</th><th>reference</th><th>tolerance</th>"
        + "".join(f"<th>{esc(_run_label(c._asdict()))}</th>" for c in columns)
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


def _group_text(groups: Mapping[str, list[str]]) -> str:
    """{'from nx = 16': ['gradient / cubic_spline', ...]} as 'gradient / cubic_spline and
    ... from nx = 16; ...'."""

    def names(items):
        return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]

    return "; ".join(f"{names(v)} {k}" for k, v in groups.items())


def _round2(value: float) -> str:
    """A projected resolution to two significant figures: 2150 -> '2200'."""
    if not (value > 0 and math.isfinite(value)):
        return "–"
    return f"{round(value, 1 - int(math.floor(math.log10(value)))):.0f}"


def standard_findings(rows: pd.DataFrame, summary: pd.DataFrame, case: str) -> list[str]:
    """Sentences from the case's tables: where each operator and kernel passes, the cheapest
    passing run, the quantities no run passes (with their errors by nx), what an operator
    misses that another passes, and what the reference check says."""
    runs = _sph_runs(summary)
    if runs.empty:
        return ["No SPH run of this case was built."]
    out = []
    groups: dict[str, list[str]] = {}
    for (op, kernel), series in runs.groupby(["operator", "kernel"], sort=False):
        flags = series["passed"].astype(bool).tolist()  # by nx
        if not any(flags):
            key = f"at no nx run ({', '.join(fmt(n) for n in series['nx'])})"
        elif all(flags[flags.index(True) :]):
            key = f"from nx = {fmt(series['nx'].iloc[flags.index(True)])}"
        else:
            key = "at nx = " + ", ".join(fmt(n) for n, f in zip(series["nx"], flags) if f) + " only"
        groups.setdefault(key, []).append(f"{op} / {kernel}")
    out.append("Every quantity within its tolerance: " + _group_text(groups) + ".")
    best = runs[runs["cheapest"].astype(bool)]
    if len(best):
        b = best.iloc[0]
        unit = rows[rows["quantity"] == b["worst_quantity"]]["unit"].iloc[0]
        text = (
            f"The cheapest passing run is {_run_label(b)}: {fmt(b['n_particles'])} particles, "
            f"{fmt(b['n_pairs'])} neighbour pairs, {float(b['wall_s']):.3g} s of wall time "
            f"(worst quantity {b['worst_quantity']}, off by {float(b['worst_abs_error']):.3g} "
            f"{unit}, tolerance {float(b['worst_tolerance']):g})."
        )
        same = runs[
            runs["passed"].astype(bool)
            & (runs.index != b.name)
            & (pd.to_numeric(runs["n_particles"]) == float(b["n_particles"]))
            & (pd.to_numeric(runs["n_pairs"]) == float(b["n_pairs"]))
        ]
        if len(same):
            text += (
                f" {len(same)} other passing runs have as many particles and pairs ("
                + ", ".join(_run_label(r) for _, r in same.iterrows())
                + f", {pd.to_numeric(same['wall_s']).min():.3g} to "
                f"{pd.to_numeric(same['wall_s']).max():.3g} s): they cost the same, and the "
                "wall time that picked this one is within the noise."
            )
        out.append(text)
    else:
        out.append(
            f"No configuration passes the whole case: of {len(runs)} SPH runs, none has "
            "every quantity within its tolerance."
        )
    sph_rows = rows[rows["solver"] == "sph"].copy()
    sph_rows["nx"] = pd.to_numeric(sph_rows["nx"], errors="coerce")
    sph_rows["abs_error"] = pd.to_numeric(sph_rows["abs_error"], errors="coerce")
    passed_by = sph_rows.groupby("quantity", sort=False)["passed"].apply(
        lambda v: v.astype(bool).any()
    )
    for q in passed_by.index[~passed_by]:
        qrows = sph_rows[(sph_rows["quantity"] == q) & sph_rows["abs_error"].notna()]
        if qrows.empty:
            out.append(f"{q}: no run computed it.")
            continue
        unit, tol = qrows["unit"].iloc[0], float(qrows["tolerance"].iloc[0])
        closest = qrows.loc[qrows["abs_error"].idxmin()]
        text = (
            f"{q} passes in no run: the closest is {_run_label(closest)} with "
            f"{closest['value']:.4g} {unit} against {closest['reference']:.4g}, off by "
            f"{closest['abs_error']:.3g} (tolerance {tol:g})"
        )
        series = qrows[
            (qrows["operator"] == closest["operator"]) & (qrows["kernel"] == closest["kernel"])
        ].sort_values("nx")
        if len(series) >= 2:
            text += f"; with {closest['operator']} / {closest['kernel']} it is off by " + ", ".join(
                f"{e:.3g} at nx = {fmt(n)}" for n, e in zip(series["nx"], series["abs_error"])
            )
            (n1, n2), (e1, e2) = series["nx"].iloc[-2:], series["abs_error"].iloc[-2:]
            if 0 < e2 < e1 and n2 > n1:
                order = math.log(e1 / e2) / math.log(n2 / n1)
                text += (
                    f" (observed order {order:.2f}; if that order held, the tolerance would "
                    f"need nx ≈ {_round2(n2 * (e2 / tol) ** (1 / order))})"
                )
        out.append(text + ".")
    if not len(best):  # are the misses the same whatever the operator?
        probes = sph_rows[sph_rows["kind"] == "probe"]
        wide = probes.pivot_table(
            index=["kernel", "nx", "quantity"], columns="operator", values="value", aggfunc="first"
        )
        ops = list(wide.columns)
        pairs = []
        for i, a in enumerate(ops):
            for b_ in ops[i + 1 :]:
                both = (wide[a] - wide[b_]).abs().dropna()
                if len(both):
                    runs_at = both.index.droplevel("quantity").unique()
                    pairs.append(
                        f"{a} and {b_} by at most {both.max():.3g} "
                        f"{probes['unit'].iloc[0]} over {len(runs_at)} kernel and nx "
                        f"pair{'s' if len(runs_at) > 1 else ''}"
                    )
        if pairs:
            out.append(
                "At the same kernel and nx the probe values of the operators differ: "
                + "; ".join(pairs)
                + "."
            )
    # what one operator misses in every run while another operator passes it
    passable = set(passed_by.index[passed_by])
    for op, orows in sph_rows[sph_rows["quantity"].isin(passable)].groupby("operator", sort=False):
        missed = orows.groupby("quantity", sort=False)["passed"].apply(
            lambda v: not v.astype(bool).any()
        )
        missed = list(missed.index[missed])
        if not missed:
            continue
        mrows = orows[orows["quantity"].isin(missed)]
        others = sorted(
            set(
                sph_rows[sph_rows["quantity"].isin(missed) & sph_rows["passed"].astype(bool)][
                    "operator"
                ]
            )
        )
        if len(missed) <= 3:
            what = "; ".join(
                f"{q} ({float(r['reference'].iloc[0]):.4g} ± {float(r['tolerance'].iloc[0]):g} "
                f"{r['unit'].iloc[0]}): "
                + ", ".join(
                    f"{v['value']:.4g} ({v['kernel']}, nx = {fmt(v['nx'])})"
                    for _, v in r.sort_values(["kernel", "nx"]).iterrows()
                )
                for q, r in mrows.groupby("quantity", sort=False)
            )
        else:
            worst = mrows.loc[mrows["abs_error"].idxmax()]
            what = (
                f"{len(missed)} of {len(passed_by)} quantities, off by up to "
                f"{worst['abs_error']:.3g} {worst['unit']} ({worst['quantity']}, "
                f"{worst['kernel']}, nx = {fmt(worst['nx'])})"
            )
        out.append(
            f"{op} misses in every run what {', '.join(others)} pass"
            f"{'es' if len(others) == 1 else ''}: {what}."
        )
    for c in summary[summary["solver"] != "sph"].itertuples(index=False):
        crow = rows[(rows["solver"] == c.solver) & (rows["run_id"] == c.run_id)]
        judged = crow[crow["passed"].notna()]
        if judged.empty:
            continue
        worst = judged.loc[pd.to_numeric(judged["abs_error"]).idxmax()]
        skipped = crow[crow["passed"].isna()]["quantity"].tolist()
        if c.passed:
            text = (
                f"The reference check, {c.run_id} at the probe points, has every probe "
                f"quantity within its tolerance (worst {worst['quantity']}, off by "
                f"{worst['abs_error']:.3g} {worst['unit']}): the problem as set up here gives "
                "the reference values, so where an SPH run misses them the miss is the SPH "
                "run's (its discretisation, resolution or probe evaluation), not the "
                "set-up's."
            )
        else:
            misses = judged[~judged["passed"].astype(bool)]
            text = (
                f"The reference check, {c.run_id} at the probe points, misses "
                + ", ".join(
                    f"{r['quantity']} (off by {r['abs_error']:.3g} {r['unit']})"
                    for _, r in misses.iterrows()
                )
                + ": at those points the set-up or the reference value differs from what "
                "this reference solver gives."
            )
        if skipped:
            text += f" It computes no heat flow ({', '.join(skipped)}: not checked)."
        out.append(text)
    return out


def operators_text(problem: Mapping | None, runs: pd.DataFrame) -> str:
    """Which operators ran on the case, and why the others did not, from the registry."""
    from sph.discretise.operators import OPERATORS

    ran = list(dict.fromkeys(runs["operator"]))
    rest = [o for o in OPERATORS if o not in ran]
    text = f"Operators run: {', '.join(ran) or 'none'}."
    if not rest:
        return text
    varying = False
    if problem:
        try:
            from sph import parse_problem

            varying = parse_problem(problem).conductivity.constant is None
        except SpecError:
            pass
    barred = [o for o in rest if varying and OPERATORS[o].constant_conductivity]
    if barred:
        text += (
            f" The conductivity varies here, so {', '.join(barred)} cannot run this case: "
            "the operator registry marks them constant-conductivity only (they discretise "
            "k Laplacian(u)); the operators it allows for a varying k are "
            + ", ".join(o.name for o in OPERATORS.entries() if not o.constant_conductivity)
            + "."
        )
    others = [o for o in rest if o not in barred]
    if others:
        text += f" Not in this case's studies: {', '.join(others)}."
    return text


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
            f"<h3 id='standard-case-{esc(name)}'>{esc(case.description if case else name)}</h3>"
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
            f"<p class='small'>{esc(operators_text(problems.get(problem_name), _sph_runs(summ)))}</p>"
        )
        for finding in standard_findings(rows, summ, name):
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


def distribution_text(particles, jitter) -> str:
    """'lattice', 'lattice + jitter 0.1', 'relaxed': a particle distribution as the section
    names it (docs/run-spec.md, Domains: particles, jitter)."""
    name = (
        "lattice"
        if particles in (None, "") or (isinstance(particles, float) and math.isnan(particles))
        else str(particles)
    )
    try:
        j = float(jitter)
    except (TypeError, ValueError):
        j = 0.0
    return f"{name} + jitter {j:g}" if j and math.isfinite(j) else name


def _not_ok_text(note, variable: str = "nx") -> str:
    """'diverged at nx = 16, 32, 64' from a convergence note (the runs kept out of the fit)."""
    if not isinstance(note, str):
        return ""
    found: dict[str, list[str]] = {}
    for value, status in re.findall(rf"(?:^|; ){re.escape(variable)}=([^:;]+): (\w+)", note):
        found.setdefault(status, []).append(value)
    return "; ".join(f"{status} at {variable} = {', '.join(v)}" for status, v in found.items())


def domain_orders(studies: Sequence[str], settings: Mapping, parts: Mapping) -> pd.DataFrame:
    """A row per method of the listed studies' convergence tables: study, problem, operator,
    ghosts, distribution, the error at the finest resolution, the fitted orders of the
    study's norm and of linf (all points, and the two finest) and the runs not ok."""
    rows = []
    for study in studies:
        part, setting = parts.get(study) or {}, settings.get(study) or {}
        conv, table = part.get("convergence"), part.get("table")
        if conv is None or not len(conv):
            continue
        convergence = setting.get("convergence") or {}
        variable, norm = convergence.get("variable", "nx"), convergence.get("norm", "l2_rel")
        columns = [c for c in conv.columns if c.startswith(f"{norm}@{variable}=")]
        values = [float(c.split("=", 1)[1]) for c in columns]
        for _, row in conv.iterrows():

            def value(key, default=None):
                if key in row.index:
                    return row[key]
                if table is not None and key in table and table[key].astype(str).nunique() == 1:
                    return table[key].iloc[0]
                return default

            errors = [(v, float(row[c])) for v, c in zip(values, columns) if pd.notna(row[c])]
            finest = max(errors) if errors else (float("nan"), float("nan"))
            out = {
                "study": study,
                "problem": setting.get("problem"),
                "operator": value("operator", "–"),
                "ghosts": value("ghosts", "mirror"),
                "distribution": distribution_text(
                    value("particles", "lattice"), value("jitter", 0)
                ),
                "n_fitted": row.get("n_fitted"),
                "norm": norm,
                "variable": variable,
                f"finest {variable}": finest[0],
                f"{norm} at finest": finest[1],
            }
            out.update({c: row[c] for c in columns})
            for name in dict.fromkeys([norm, "l2", "linf"]):
                for kind in ("order", "order_last"):
                    key = f"{kind}_{name}"
                    if key in row.index:
                        out[key] = row[key]
            for key in [c for c in row.index if c.startswith("order_") and "_vs_" in c]:
                out[key] = row[key]
            out["not ok"] = _not_ok_text(row.get("note"), variable)
            rows.append(out)
    return pd.DataFrame(rows)


def _range_text(rows: pd.DataFrame, column: str) -> str:
    """'1.97 (mirror, lattice + jitter 0.1) to 2.04 (mirror, relaxed)', or one value."""
    rows = rows[pd.to_numeric(rows[column], errors="coerce").notna()]
    if rows.empty:
        return "–"
    rows = rows.assign(_v=pd.to_numeric(rows[column])).sort_values("_v")

    def label(r):
        return f"{r['ghosts']}, {r['distribution']}"

    lo, hi = rows.iloc[0], rows.iloc[-1]
    if len(rows) == 1 or abs(hi["_v"] - lo["_v"]) < 0.005:
        return f"{lo['_v']:.2f}" + (
            f" ({label(lo)})"
            if len(rows) == 1
            else " (both)"
            if len(rows) == 2
            else f" (all {len(rows)})"
        )
    return f"{lo['_v']:.2f} ({label(lo)}) to {hi['_v']:.2f} ({label(hi)})"


def domain_findings(rows: pd.DataFrame) -> list[str]:
    """Per operator of one problem's rows: the range of its fitted orders over the wall
    treatments and distributions, with the combinations at either end, and the
    combinations that gave no order (their runs not ok), every number from the tables."""
    out = []
    if rows.empty:
        return out
    norm = rows["norm"].iloc[0]
    for operator, op_rows in rows.groupby("operator", sort=False):
        fitted = op_rows[pd.to_numeric(op_rows.get(f"order_{norm}"), errors="coerce").notna()]
        text = f"{operator}: "
        if len(fitted):
            text += f"order {_range_text(fitted, f'order_{norm}')} in {norm}" + (
                f", {_range_text(fitted, 'order_linf')} in linf" if "order_linf" in fitted else ""
            )
            if len(op_rows) > 1:
                text += f" over {len(fitted)} of {len(op_rows)} wall treatment x distribution combinations"
            errors = pd.to_numeric(fitted[f"{norm} at finest"], errors="coerce").dropna()
            if len(errors):
                nx = fitted[f"finest {rows['variable'].iloc[0]}"].max()
                text += (
                    f"; {norm} at nx = {fmt(nx)} {errors.min():.2g}"
                    if len(errors) == 1 or errors.min() == errors.max()
                    else f"; {norm} at nx = {fmt(nx)} from {errors.min():.2g} to {errors.max():.2g}"
                )
        else:
            text += "no order in any combination"
        unfitted = op_rows[~op_rows.index.isin(fitted.index)]
        if len(unfitted):
            text += "; no order with " + "; ".join(
                f"{r['ghosts']}, {r['distribution']} ({r['not ok'] or 'fewer than 2 ok runs'})"
                for _, r in unfitted.iterrows()
            )
        rising = []  # a step up in a series whose fitted order is positive (falls overall)
        for _, r in fitted[pd.to_numeric(fitted[f"order_{norm}"], errors="coerce") > 0].iterrows():
            series = sorted(
                (_resolution(c), float(r[c]))
                for c in r.index
                if c.startswith(f"{norm}@") and pd.notna(r[c])
            )
            ups = [(a, b) for a, b in zip(series, series[1:]) if b[1] > a[1]]
            rising += [
                f"{r['ghosts']}, {r['distribution']} from {a[1]:.2g} at nx = {fmt(a[0])} "
                f"to {b[1]:.2g} at nx = {fmt(b[0])}"
                for a, b in ups
            ]
        if rising:
            text += f"; not monotone: {norm} rises with " + "; ".join(rising)
        partly = fitted[fitted["not ok"].astype(bool)]
        if len(partly):
            text += "; fitted without some runs: " + "; ".join(
                f"{r['ghosts']}, {r['distribution']} ({r['not ok']})" for _, r in partly.iterrows()
            )
        out.append(text + ".")
    out += _same_errors(rows)
    return out


SAME_ERRORS = 0.01  # two operators whose errors agree to 1 % at every resolution "coincide"


def _same_errors(rows: pd.DataFrame) -> list[str]:
    """Operators whose errors coincide (within ``SAME_ERRORS`` at every resolution) in the
    same wall treatment and distribution: said once, with the largest relative difference."""
    norm = rows["norm"].iloc[0]
    columns = [c for c in rows.columns if c.startswith(f"{norm}@")]
    if not columns:
        return []
    found: dict[tuple[str, str], list[str]] = {}
    for (ghosts, distribution), group in rows.groupby(["ghosts", "distribution"], sort=False):
        ops = [r for _, r in group.iterrows()]
        for i, a in enumerate(ops):
            for b in ops[i + 1 :]:
                ea = pd.to_numeric(a[columns], errors="coerce").astype(float)
                eb = pd.to_numeric(b[columns], errors="coerce").astype(float)
                both = ea.notna() & eb.notna() & (ea > 0)
                if (
                    both.sum() >= 2
                    and ((ea[both] - eb[both]).abs() / ea[both]).max() <= SAME_ERRORS
                ):
                    diff = float(((ea[both] - eb[both]).abs() / ea[both]).max())
                    found.setdefault((a["operator"], b["operator"]), []).append(
                        f"{ghosts}, {distribution} (within {diff:.1%})"
                    )
    return [
        f"{a} and {b} give the same {norm} at every nx with " + "; ".join(where) + "."
        for (a, b), where in found.items()
    ]


def corner_findings(rows: pd.DataFrame, angle: float) -> list[str]:
    """The re-entrant corner's measured orders against the theory: with the interior angle
    omega the solution behaves as r^lambda, lambda = pi / omega, so on uniform resolution the
    error falls at best as h^lambda pointwise and h^(2 lambda) in L2."""
    lam = 180.0 / float(angle)
    l2 = "order_l2" if "order_l2" in rows else f"order_{rows['norm'].iloc[0]}"
    out = [
        f"Theory: the re-entrant corner's interior angle is {angle:g} degrees, so the solution "
        f"behaves as r^λ near it with λ = π / ω = {lam:.3f} and its gradient is singular; on "
        f"uniform resolution no method converges faster than h^λ pointwise (order {lam:.2f}, "
        f"linf) and h^(2λ) in L2 (order {2 * lam:.2f}), e.g. Strang & Fix 1973, ch. 8."
    ]
    measured = []
    for _, r in rows.iterrows():
        p_inf, p_l2 = r.get("order_linf"), r.get(l2)
        if not (_finite(p_inf) and _finite(p_l2)):
            measured.append(
                f"{r['operator']} / {r['ghosts']}: no order ({r['not ok'] or 'not ok'})"
            )
            continue
        measured.append(
            f"{r['operator']} / {r['ghosts']}: {p_inf:.2f} in linf ({p_inf - lam:+.2f}) "
            f"and {p_l2:.2f} in {l2.removeprefix('order_')} ({p_l2 - 2 * lam:+.2f})"
        )
    out.append(
        "Measured against the exact solution (fitted order, and its difference from the "
        "theory's): " + "; ".join(measured) + "."
    )
    versus = sorted(
        {c.rsplit("_vs_", 1)[1] for c in rows.columns if c.startswith("order_") and "_vs_" in c}
    )
    for method in versus:
        pairs = []
        for _, r in rows.iterrows():
            p_inf, p_l2 = r.get(f"order_linf_vs_{method}"), r.get(f"order_l2_vs_{method}")
            if _finite(p_inf) and _finite(p_l2):
                pairs.append(
                    f"{r['operator']} / {r['ghosts']}: {p_inf:.2f} (linf), {p_l2:.2f} (l2)"
                )
        if pairs:
            out.append(
                f"Against {REFERENCES.get(method, method)} as the reference instead: "
                + "; ".join(pairs)
                + "."
            )
    return out


DOMAIN_COLUMNS = ("operator", "ghosts", "distribution", "n_fitted")


def _resolution(column: str) -> float:
    """The value of 'l2_rel@nx=24': 24.0."""
    try:
        return float(column.rsplit("=", 1)[1])
    except (IndexError, ValueError):
        return math.inf


def _sort_methods(rows: pd.DataFrame) -> pd.DataFrame:
    """Rows by operator (registry order), wall treatment (registry order), distribution
    (lattice, jittered, relaxed)."""
    from sph.discretise.ghosts import GHOSTS
    from sph.discretise.operators import OPERATORS

    ops, ghosts = {n: i for i, n in enumerate(OPERATORS)}, {n: i for i, n in enumerate(GHOSTS)}
    key = pd.DataFrame(
        {
            "op": rows["operator"].map(lambda o: ops.get(o, len(ops))),
            "ghosts": rows["ghosts"].map(lambda g: ghosts.get(g, len(ghosts))),
            "relaxed": rows["distribution"].astype(str).str.startswith("relaxed"),
            "dist": rows["distribution"].astype(str),
        },
        index=rows.index,
    )
    return rows.loc[key.sort_values(["op", "ghosts", "relaxed", "dist"], kind="stable").index]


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
    rows = domain_orders(names, studies, parts)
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
            else _reference_text(method, first.get("reference_options"))
        )
        description = (p.get("description") or "").strip()
        description += "." if description and not description.endswith(".") else ""
        prows = _sort_methods(prows)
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
        errors = sorted((c for c in prows.columns if "@" in c), key=_resolution)
        show = (
            [c for c in DOMAIN_COLUMNS if c in prows]
            + errors
            + [c for c in prows.columns if c.startswith("order")]
            + ["not ok"]
        )
        html_out.append(table_html(prows[show]))
        for finding in domain_findings(prows):
            html_out.append(f"<div class='finding'>{esc(finding)}</div>")
        for study in dict.fromkeys(prows["study"]):
            if study in corners:
                for finding in corner_findings(
                    prows[prows["study"] == study], corners[study]["angle"]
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
    reference = _reference_text(study.get("reference", "analytic"), study.get("reference_options"))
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
        for note in support_notes(table, problem):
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
            + "".join(f"<li>{esc(f)}</li>" for f in findings)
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
        for note in claim_notes(shown_claims, tables, claim_settings, studies, problems):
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
