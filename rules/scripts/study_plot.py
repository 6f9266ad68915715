"""Rule study_plot: results/figures/<study>.{png,svg} from the study table."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
from analysis.figures import plots as figures  # noqa: E402
from analysis.measure.tables import read_table  # noqa: E402

frame = read_table(smk.input[0])
plot = dict(smk.params.plot)
# a short title: the description goes in the caption (the report, Snakemake's report)
fig = figures.study_plot(frame, plot, smk.wildcards.study)
figures.save(fig, Path(smk.output.png).with_suffix(""))
