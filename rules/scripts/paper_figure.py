"""Rule paper_figure: the paper's figure <fig> (PNG and SVG) beside its error."""

from pathlib import Path

from script_job import start

smk = snakemake
start(smk)
from analysis.figures import plots as figures

entry = dict(smk.params.entry)
kind, title, runs = entry["kind"], entry.get("title") or smk.wildcards.fig, list(smk.input.runs)
if kind == "sph_1d":
    fig = figures.fig_1d_sph(runs[0], title)
elif kind == "reference_1d":
    fig = figures.fig_1d_reference(
        runs[0], entry.get("reference", "fd"), title, entry.get("reference_options") or {}
    )
elif kind == "sph_2d":
    fig = figures.fig_2d_sph(runs[0], title, list(smk.input.peers))
elif kind == "exact_2d":
    fig = figures.fig_2d_exact(runs, entry.get("labels") or [Path(r).stem for r in runs], title)
else:
    raise ValueError(f"unknown paper figure kind {kind!r}")
figures.save(fig, Path(smk.output.png).with_suffix(""))
