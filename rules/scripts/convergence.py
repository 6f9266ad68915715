"""Rule convergence: results/tables/<study>_convergence.{csv,md}."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
from analysis.measure import convergence  # noqa: E402
from analysis.measure.tables import read_table  # noqa: E402

settings = dict(smk.params.convergence)
frame = read_table(smk.input[0])
table = convergence.convergence_table(
    frame,
    settings.get("variable", "nx"),
    settings.get("norm", "l2_rel"),
    settings.get("fit_norms", ["l2_rel", "linf"]),
)
convergence.write(
    table,
    smk.output.csv,
    smk.output.md,
    f"{smk.wildcards.study}: {settings.get('norm', 'l2_rel')} against "
    f"{settings.get('variable', 'nx')}",
)
