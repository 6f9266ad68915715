"""Rule wall_accuracy: results/tables/wall_accuracy.csv, claim 7's evidence: the error near
the wall of SPH configurations and of P1 and P2 finite elements on one shape
(analysis.studies.wall_accuracy)."""

from script_job import start

smk = snakemake
log = start(smk)
from analysis.studies import wall_accuracy

entry, spec = dict(smk.params.entry), dict(smk.params.spec)
table = wall_accuracy.measure(
    spec, entry["nx"], entry["configs"], entry["fem_orders"], entry["fem_n"], entry["band"]
)
for row in table.itertuples():
    log.info(
        "%s %s: N = %d, %.3g s, wall error %.3g, interior %.3g",
        row.method,
        row.operator if row.method == "sph" else f"n={row.n:g}",
        row.unknowns,
        row.wall_s,
        row.wall_error,
        row.interior_error,
    )
table.to_csv(smk.output.csv, index=False)
