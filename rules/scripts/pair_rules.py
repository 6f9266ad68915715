"""Rule pair_rules: every operator x pair conductivity rule on the k(T) problems
(analysis.studies.pair_rules): the runs' table, the fitted orders and biases, a figure."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures.nonlinear import pair_rules_figure
from analysis.studies import pair_rules

table = pair_rules.study(dict(smk.params.settings))
table.to_csv(smk.output.table, index=False, float_format="%.10g")
orders = pair_rules.orders(table)
orders.to_csv(smk.output.orders, index=False, float_format="%.10g")
pair_rules_figure(table, Path(smk.output.png).with_suffix(""))
for _, row in orders.iterrows():
    log.info(
        "%s %s %s beta %g: order %.3g, error %.3g at nx %d, bias %.3g",
        row["problem"],
        row["operator"],
        row["pair_conductivity"],
        row["beta"],
        row["order"],
        row["error_at_finest"],
        row["finest_nx"],
        row["bias_at_finest"],
    )
