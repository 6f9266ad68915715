"""Rule stefan: the enthalpy method's melting front against Neumann's solution
(analysis.studies.stefan): the table of front errors and a figure of them against nx."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures.nonlinear import stefan_figure
from analysis.studies import stefan

table = stefan.study_table(dict(smk.params.settings))
table.to_csv(smk.output.table, index=False, float_format="%.10g")
stefan_figure(table, Path(smk.output.png).with_suffix(""))
for _, row in table.iterrows():
    log.info(
        "%s T_0 %g St %g nx %d: volume %.3g, jumps %.3g, %d steps in %.2f s",
        row["operator"],
        row["T_0"],
        row["st"],
        row["nx"],
        row["volume"],
        row["jumps"],
        row["steps"],
        row["wall_s"],
    )
