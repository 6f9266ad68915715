"""Rule peclet: SPH against the Eulerian solvers across Péclet numbers
(analysis.studies.peclet): the table, the comparisons at equal unknowns and equal wall
time, and a figure of the errors against Pe."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures.motion import peclet_figure
from analysis.studies import peclet

table = peclet.compare(dict(smk.params.settings), dict(smk.params.problem))
table.to_csv(smk.output.table, index=False, float_format="%.10g")
verdicts = peclet.verdicts(table)
verdicts.to_csv(smk.output.verdicts, index=False, float_format="%.10g")
peclet_figure(table, Path(smk.output.png).with_suffix(""))
for _, row in table.iterrows():
    log.info(
        "Pe %g %s %s nx %d: l2_rel %.3g in %.2f s (%s)",
        row["peclet"],
        row["solver"],
        row["method"],
        row["nx"],
        row["l2_rel"],
        row["wall_s"],
        row["status"],
    )
