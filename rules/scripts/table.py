"""Rule study_table: results/tables/<study>.csv, a row per run with its error norms."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
from analysis.measure.tables import build_table, write_table  # noqa: E402

frame = build_table(
    smk.wildcards.study, list(smk.input), dict(smk.params.settings), smk.params.cache
)
write_table(frame, smk.output[0])
