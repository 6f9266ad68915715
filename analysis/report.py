"""The self-contained report ``results/report.html`` (figures embedded, readable offline).

Sections: the problem set-up, the assumptions the paper leaves open (written up with the
paper's set-up, equation numbers and errata in docs/paper-notes.md; here with the values
actually used read from the problems), the claims table (verdicts computed by
``analysis.claims``), the paper's figures 1-5 with captions, then every study with its
plot, convergence table and full table (folded). Nothing is fetched from the network.
The spec keys and run statuses the tables show are those of docs/run-spec.md; the
workflow config that lists the studies and the outputs is docs/workflow-config.md.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Mapping, Sequence

import pandas as pd

from .tables import SUMMARY_COLUMNS

VERDICT_COLOURS = {"supported": "#d8f0d8", "partly": "#fff2c4", "refuted": "#f7d4d4",
                   "not evaluated": "#e8e8e8"}

CSS = """
body { font-family: system-ui, sans-serif; max-width: 1200px; margin: 2em auto; padding: 0 1em;
       line-height: 1.45; color: #222; }
h1, h2, h3 { line-height: 1.2; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.82em; }
th, td { border: 1px solid #bbb; padding: 3px 6px; vertical-align: top; }
th { background: #f0f0f0; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #333; margin-top: 0.3em; }
details { margin: 0.5em 0 1.5em; }
.verdict { font-weight: bold; }
.small { font-size: 0.85em; color: #555; }
code { background: #f4f4f4; padding: 0 2px; }
"""


def esc(text) -> str:
    return html.escape(str(text))


def embed_png(path: str | Path) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img alt="{esc(Path(path).stem)}" src="data:image/png;base64,{data}">'


def figure(path: str | Path, caption: str) -> str:
    return f"<figure>{embed_png(path)}<figcaption>{esc(caption)}</figcaption></figure>"


def table_html(frame: pd.DataFrame, float_format: str = "{:.4g}") -> str:
    def cell(v):
        if isinstance(v, float):
            return "–" if pd.isna(v) else float_format.format(v)
        return esc(v)
    head = "".join(f"<th>{esc(c)}</th>" for c in frame.columns)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>"
                   for row in frame.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def problems_html(problems: Mapping[str, Mapping]) -> str:
    rows = []
    for name, p in problems.items():
        material = ({"diffusivity": p["diffusivity"]} if "diffusivity" in p else
                    {k: p[k] for k in ("conductivity", "density", "heat_capacity") if k in p})
        rows.append({"problem": name, "description": p.get("description", ""), "dim": p.get("dim"),
                     "domain": json.dumps(p.get("domain")), "material": json.dumps(material),
                     "initial": p.get("initial"), "boundary": json.dumps(p.get("boundary")),
                     "t_end": p.get("t_end"), "output_times": json.dumps(p.get("output_times", []))})
    return table_html(pd.DataFrame(rows)) if rows else "<p>No problems.</p>"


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
        items.insert(0, f"The paper gives neither lambda nor v(x) for the 1D case: the runs use "
                        f"lambda = {p1.get('diffusivity')}, v(x) = {p1.get('initial')} on "
                        f"{p1.get('domain')}, t_end = {p1.get('t_end')} (1000 steps of dt = 0.001 "
                        f"with nx = 50).")
    p2 = problems.get("paper_2d")
    if p2:
        items.insert(1, f"The 2D case: square {p2.get('domain')}, u = {p2.get('initial')} at "
                        f"t = 0, boundary {json.dumps(p2.get('boundary'))}, lambda = "
                        f"{p2.get('diffusivity')}, t_end = {p2.get('t_end')} (1000 steps of "
                        f"dt = 5e-5 at nx = ny = 40 in the paper's runs).")
    return items


def claims_html(claims: pd.DataFrame) -> str:
    rows = []
    for r in claims.itertuples(index=False):
        def verdict(v):
            return (f'<td class="verdict" style="background:{VERDICT_COLOURS.get(v, "#fff")}">'
                    f"{esc(v)}</td>")
        rows.append(f"<tr><td>{esc(r.claim)}</td><td>{esc(r.statement)}</td>"
                    f"<td>{esc(r.as_printed_evidence)}<br><span class='small'>study "
                    f"{esc(r.as_printed_study)}</span></td>{verdict(r.as_printed_verdict)}"
                    f"<td>{esc(r.done_right_evidence)}<br><span class='small'>study "
                    f"{esc(r.done_right_study)}</span></td>{verdict(r.done_right_verdict)}</tr>")
    head = ("<tr><th>#</th><th>claim of the paper</th><th>evidence, as printed</th>"
            "<th>verdict</th><th>evidence, done right</th><th>verdict</th></tr>")
    return f'<table id="claims"><thead>{head}</thead><tbody>{"".join(rows)}</tbody></table>'


def build(*, title: str, problems: Mapping, studies: Mapping[str, Mapping],
          claims: pd.DataFrame | None, paper_figures: Sequence[tuple[str, str, str]],
          study_parts: Mapping[str, Mapping], notes: Sequence[str] = (),
          performance: pd.DataFrame | None = None,
          performance_figures: Sequence[tuple[str, str]] = ()) -> str:
    """The report HTML. ``paper_figures``: (name, png, caption); ``study_parts[study]``:
    {"plot": png or None, "convergence": DataFrame, "table": DataFrame}; ``performance``:
    the table of ``analysis.bench`` with its (png, caption) figures, when built."""
    out = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>{esc(title)}"
           f"</title><style>{CSS}</style></head><body>", f"<h1>{esc(title)}</h1>"]
    out.append("<p class='small'>Generated by the Snakemake workflow of this project "
               "(<code>snakemake -c2</code>). Errors are volume-weighted norms of the SPH field "
               "minus the study's reference at the particle positions (l1 = sum V|e|, "
               "l2 = sqrt(sum V e^2), linf = max|e|, l2_rel = l2(e)/l2(u_ref)); orders are "
               "least-squares slopes on log-log. Runs whose status is not ok are recorded and "
               "kept out of every fit.</p>")
    out.append("<h2>Contents</h2><ul><li><a href='#setup'>Problem set-up</a></li>"
               "<li><a href='#assumptions'>Assumptions</a></li><li><a href='#claims-sec'>"
               "Claims</a></li><li><a href='#figures'>The paper's figures</a></li>"
               "<li><a href='#studies'>Studies</a></li>"
               + ("<li><a href='#performance'>Performance</a></li>" if performance is not None else "")
               + "</ul>")
    out.append("<h2 id='setup'>Problem set-up</h2>" + problems_html(problems))
    out.append("<h2 id='assumptions'>Assumptions the paper leaves open</h2>"
               "<p class='small'>Each is argued, with the paper's equations and errata, in "
               "<code>docs/paper-notes.md</code> of this repository.</p><ul>"
               + "".join(f"<li>{esc(a)}</li>" for a in assumptions(problems)) + "</ul>")
    out.append("<h2 id='claims-sec'>Claims of the paper</h2>")
    if claims is not None and len(claims):
        out.append("<p>Each verdict is computed from the study tables by "
                   "<code>analysis.claims</code> with the thresholds stated in the evidence; "
                   "'as printed' is the paper's set-up (phantom particles, eq. 22, eq. 24 as "
                   "printed), 'done right' the consistent one (mirror ghosts, heun).</p>")
        out.append(claims_html(claims))
    else:
        out.append("<p>No claims evaluated.</p>")
    out.append("<h2 id='figures'>The paper's figures</h2>")
    if not paper_figures:
        out.append("<p>No paper figures in this workflow.</p>")
    for _name, png, caption in paper_figures:
        out.append(figure(png, caption))
    out.append("<h2 id='studies'>Studies</h2>")
    for name, study in studies.items():
        part = study_parts.get(name, {})
        out.append(f"<h3 id='study-{esc(name)}'>{esc(name)}</h3>")
        desc = study.get("description") or ""
        out.append(f"<p>{esc(desc)}</p><p class='small'>problem <code>{esc(study.get('problem'))}"
                   f"</code>, reference <code>{esc(study.get('reference'))}</code>, fixed "
                   f"<code>{esc(json.dumps(study.get('fixed', {})))}</code>, sweep "
                   f"<code>{esc(json.dumps(study.get('sweep', {})))}</code>"
                   + (f", {len(study.get('runs') or [])} explicit runs" if study.get("runs") else "")
                   + "</p>")
        if part.get("plot"):
            out.append(figure(part["plot"], f"{name}: {desc}"))
        conv = part.get("convergence")
        if conv is not None and len(conv):
            var = (study.get("convergence") or {}).get("variable", "nx")
            out.append(f"<p><b>Convergence in {esc(var)}</b> (orders fitted on the ok runs):</p>")
            out.append(table_html(conv))
        table = part.get("table")
        if table is not None and len(table):
            counts = table["status"].value_counts().to_dict()
            out.append(f"<p class='small'>runs by status: {esc(counts)}</p>")
            bad = table[table["status"] != "ok"]
            if len(bad):
                out.append("<p class='small'>Not ok (recorded, not fitted): " + esc("; ".join(
                    f"{r.run_id}: {r.status} {r.message if isinstance(r.message, str) else ''}"
                    for r in bad.itertuples())) + "</p>")
            cols = [c for c in SUMMARY_COLUMNS if c in table]
            out.append(f"<details><summary>table ({len(table)} runs)</summary>"
                       + table_html(table[cols]) + "</details>")
    if performance is not None:
        out.append("<h2 id='performance'>Performance</h2><p>Measured by "
                   "<code>python -m analysis.bench</code> on the machine that built this "
                   "report: wall-clock figures, each beside its baseline of the same run.</p>")
        for png, caption in performance_figures:
            out.append(figure(png, caption))
        out.append(table_html(performance))
    for note in notes:
        out.append(f"<p class='small'>{esc(note)}</p>")
    out.append("</body></html>")
    return "\n".join(out)
