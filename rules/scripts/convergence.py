"""Rule convergence: results/tables/<study>_convergence.{csv,md}."""

from script_job import start

smk = snakemake
start(smk)
from analysis.measure import convergence
from analysis.measure.tables import read_table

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
