"""Rule report: the self-contained results/report.html."""

import os
from pathlib import Path

from script_job import ROOT, start

smk = snakemake
start(smk)
import pandas as pd

from analysis.measure.tables import read_table
from analysis.report import page as report
from analysis.report.provenance import provenance
from analysis.studies import standard, verdicts
from analysis.studies.findings import key_findings, study_results


def by_stem(paths, suffix=""):
    return {Path(p).stem.removesuffix(suffix): p for p in paths}


studies = dict(smk.params.studies)
tables, conv = by_stem(smk.input.tables), by_stem(smk.input.convergence, "_convergence")
plots, paper = by_stem(smk.input.plots), by_stem(smk.input.paper_figures)
parts = {
    name: {
        "table": read_table(tables[name]),
        "convergence": pd.read_csv(conv[name]),
        "plot": plots.get(name),
    }
    for name in studies
}
claims = pd.read_csv(smk.input.claims[0], dtype={"claim": str}) if smk.input.claims else None
figs = [
    (name, paper[name], entry.get("caption") or name)
    for name, entry in dict(smk.params.paper_figures).items()
    if name in paper
]
bench = pd.read_csv(smk.input.bench[0]) if smk.input.bench else None
domains = dict(smk.params.domains)
domain_pngs = by_stem(smk.input.domain_figures)
domain_figs = [
    (name, domain_pngs[name], entry.get("caption") or name)
    for name, entry in dict(domains.get("figures") or {}).items()
    if name in domain_pngs
]
standard_tables = (
    {"table": standard.read(smk.input.standard[0]), "summary": standard.read(smk.input.standard[1])}
    if smk.input.standard
    else None
)
if standard_tables is not None and smk.input.standard_precision:
    standard_tables["precision"] = pd.read_csv(smk.input.standard_precision[0])
    standard_tables["precision_figures"] = {
        Path(p).stem.removeprefix("standard_precision_"): p
        for p in smk.input.standard_precision[1:]
    }
bench_figs = [
    (p, caption)
    for p, caption in zip(
        smk.input.bench[1:],
        (
            "Time per explicit stage against the particle count N, serial and threaded (2D filled "
            "markers, 3D open); the slope of each line is its fitted exponent of N.",
            "Work-precision: the L2 error at t_end against the exact solution, against wall time, for "
            "SPH operators, FD (py-pde) and FEM (scikit-fem). Each point is labelled with its "
            "resolution (nx, or n elements per axis for FEM) and a method's points are joined in the "
            "order of resolution: where a line turns back, the larger run was not slower (the fixed "
            "costs of a run dominate at these small sizes).",
            report.ROOFLINE_CAPTION,
        ),
    )
]


def shown(path):
    """A config file as the user would type it: relative to the working directory if in it."""
    rel = os.path.relpath(path)
    return rel if not rel.startswith("..") else str(path)


SYMBOL_CAPTIONS = (
    "λ_eff/λ of the smooth modes against h / dx, a panel per kernel, a colour per operator, a "
    "line style per dimension: where a line crosses 1 the lattice bias vanishes. An operator "
    "whose curves equal another's is drawn as × marks on that one's line.",
    "The symbol's largest real part over the Brillouin zone (times dx²/λ, symmetric log "
    "scale): above zero the operator has a growing mode on the lattice.",
    "σ(k)/(-λ|k|²) along axis 0 (solid) and the diagonal (dashed) for every operator: 1 is "
    "the exact Laplacian; the value at k → 0 is λ_eff/λ. An operator that does not map a "
    "constant to zero (σ(0) ≠ 0) has a ratio that grows without bound as k → 0: it is drawn "
    "on an axis of its own, so that the others' scale shows their differences.",
)
MAP_CAPTIONS = (
    "log10 of the smooth mode's relative L2 error over nx (columns of each panel) and h/dx "
    "(rows), a panel per operator (rows) and kernel x jitter (columns), on one colour scale; "
    "hatched: no ok run.",
    "The periodic lattice's largest real eigenvalue (times dx²/λ, worst over the seeds), a "
    "panel per jitter: a row per kernel x operator, a column per h/dx; above zero (red) a "
    "growing mode.",
)


def tables_and_figures(paths, names, captions):
    """The tables ``names`` (the first len(names) of ``paths``) and the figures after them
    with their ``captions``; None when the part was not built."""
    if not paths:
        return None
    paths = list(paths)
    part = {name: pd.read_csv(p) for name, p in zip(names, paths)}
    return {**part, "figures": list(zip(paths[len(names) :], captions))}


symbols = tables_and_figures(smk.input.symbol, ("table", "unbiased", "runs"), SYMBOL_CAPTIONS)
maps = tables_and_figures(smk.input.maps, ("error", "fit", "stability"), MAP_CAPTIONS)
card = pd.read_csv(smk.input.scorecard[0]) if smk.input.scorecard else None
wall_accuracy = pd.read_csv(smk.input.wall_accuracy[0]) if smk.input.wall_accuracy else None
problems = dict(smk.params.problems)
summary = standard_tables["summary"] if standard_tables else None
verdict_table = verdicts.verdicts(
    verdicts.cases(studies, parts, problems), summary, symbols["table"] if symbols else None
)
nonlinear = {
    "settings": dict(smk.params.nonlinear),
    "pair_rules": pd.read_csv(smk.input.pair_rules[0]) if smk.input.pair_rules else None,
    "pair_rules_png": smk.input.pair_rules[1] if smk.input.pair_rules else None,
    "stefan": pd.read_csv(smk.input.stefan[0]) if smk.input.stefan else None,
    "stefan_png": smk.input.stefan[1] if smk.input.stefan else None,
}
findings = key_findings(
    card,
    claims,
    summary,
    symbols["runs"] if symbols else None,
    verdict_table,
    study_results(studies, parts) if card is None else None,
    nonlinear,
)
user_configfiles = [shown(f) for f in smk.params.user_configfiles]
configfiles = [shown(f) for f in smk.params.configfiles]
out = Path(smk.output[0]).parent.as_posix()  # the results root: OUT/report.html
prov = provenance(ROOT, configfiles, out, user_configfiles)
html = report.build(
    title=smk.params.title,
    problems=problems,
    studies=studies,
    claims=claims,
    paper_figures=figs,
    study_parts=parts,
    notes=list(smk.params.notes),
    performance=bench,
    performance_figures=bench_figs,
    provenance=prov,
    out=out,
    user_configfiles=user_configfiles,
    claim_settings=dict(smk.params.claims),
    standard=standard_tables,
    standard_settings=dict(smk.params.standard_cases),
    domains=domains,
    domain_figures=domain_figs,
    moving={
        **dict(smk.params.moving),
        "figures": {Path(p).stem.removeprefix("moving_"): p for p in smk.input.moving_figures},
        "peclet": pd.read_csv(smk.input.peclet[0]) if smk.input.peclet else None,
        "peclet_png": smk.input.peclet[1] if smk.input.peclet else None,
    },
    nonlinear=nonlinear,
    symbols=symbols,
    scorecard=card,
    findings=findings,
    maps=maps,
    wall_accuracy=wall_accuracy,
    verdicts=verdict_table,
)
Path(smk.output[0]).write_text(html, encoding="utf-8")
