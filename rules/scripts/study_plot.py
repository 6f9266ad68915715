"""Rule study_plot: results/figures/<study>.{png,svg} from the study table."""

from pathlib import Path

from script_job import start

smk = snakemake
start(smk)
from analysis.figures import plots as figures
from analysis.measure.tables import read_table

frame = read_table(smk.input[0])
plot = dict(smk.params.plot)
# a short title: the description goes in the caption (the report, Snakemake's report)
fig = figures.study_plot(frame, plot, smk.wildcards.study)
figures.save(fig, Path(smk.output.png).with_suffix(""))
