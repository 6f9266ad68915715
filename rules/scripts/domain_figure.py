"""Rule domain_figure: a figure of a 2D shape (PNG and SVG) for the report's "Domains beyond
boxes": its particles and ghosts per distribution x wall treatment, or |u - reference| per
particle and operator (analysis.figures.domains)."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
import numpy as np

from analysis.figures import domains as geometry_figures
from analysis.measure import references
from analysis.measure.keys import problem_part
from sph import parse_problem

entry, spec = dict(smk.params.entry), dict(smk.params.spec)
stem = Path(smk.output.png).with_suffix("")
if entry["kind"] == "particles":
    _paths, counts = geometry_figures.particles(
        spec, stem, entry["distributions"], entry["treatments"]
    )
    for (distribution, treatment), (n_real, n_ghosts) in counts.items():
        log.info(
            "particles %s, ghosts %s: %d particles, %d ghosts",
            distribution,
            treatment,
            n_real,
            n_ghosts,
        )
else:
    problem = problem_part(spec)
    steady = parse_problem(problem).steady
    method, options = entry["reference"], dict(entry["reference_options"])

    def exact(x, t):
        times = np.array([np.inf if steady else t])
        return references.solve(problem, x, times, method, options)[0]

    _paths, worst = geometry_figures.error_maps(
        spec, exact, entry["operators"], stem, entry.get("title") or ""
    )
    for operator, value in worst.items():
        log.info("%s: max |u - %s| = %.3g", operator, method, value)
