"""Rule symbol_runs: results/tables/symbol_runs.csv, the runs on a lattice beside their
symbol's verdict (analysis.studies.symbol.against_runs): did the runs whose symbol grows grow?"""

from script_job import start

smk = snakemake
log = start(smk)
import pandas as pd

from analysis.measure.tables import read_table
from analysis.studies import symbol

runs = pd.concat([read_table(p) for p in smk.input.tables], ignore_index=True)
table = symbol.against_runs(pd.read_csv(smk.input.symbol), runs)
table.to_csv(smk.output[0], index=False)
for growing, part in table.groupby("growing"):
    log.info(
        "symbol %s: %d of %d runs grew",
        "growing" if growing else "stable",
        part["grew"].sum(),
        part["runs"].sum(),
    )
