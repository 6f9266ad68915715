"""Rule study_table: results/tables/<study>.csv, a row per run with its error norms."""

from script_job import start

smk = snakemake
start(smk)
from analysis.measure.tables import build_table, write_table

frame = build_table(
    smk.wildcards.study, list(smk.input), dict(smk.params.settings), smk.params.cache
)
write_table(frame, smk.output[0])
