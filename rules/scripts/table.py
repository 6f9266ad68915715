"""Rules study_table and study_table_and_plot: results/tables/<study>.csv, a row per run
with its error norms, its convergence table results/tables/<study>_convergence.{csv,md},
and (the second rule) the study's plot results/figures/<study>.{png,svg}."""

from pathlib import Path

from script_job import start

smk = snakemake
start(smk)
from analysis.measure import convergence
from analysis.measure.tables import build_table, write_table

frame = build_table(
    smk.wildcards.study, list(smk.input), dict(smk.params.settings), smk.params.cache
)
write_table(frame, smk.output.table)
settings = dict(smk.params.convergence)
variable, norm = settings.get("variable", "nx"), settings.get("norm", "l2_rel")
table = convergence.convergence_table(
    frame, variable, norm, settings.get("fit_norms", ["l2_rel", "linf"])
)
convergence.write(
    table, smk.output.csv, smk.output.md, f"{smk.wildcards.study}: {norm} against {variable}"
)
if "png" in smk.output.keys():
    from analysis.figures import plots as figures

    # a short title: the description goes in the caption (the report, Snakemake's report)
    figure = figures.study_plot(frame, dict(smk.params.plot), smk.wildcards.study)
    figures.save(figure, Path(smk.output.png).with_suffix(""))
