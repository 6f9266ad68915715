"""Rule standard_precision: results/tables/standard_precision.csv (per case and family the
cheapest run whose pass holds at every finer size) and the work-precision figure of each
standard case, results/figures/standard_precision_<case>.png and .svg
(analysis.studies.precision, analysis.figures.precision)."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.figures import precision as figures
from analysis.measure.tables import write_table
from analysis.studies import precision, standard

summary = standard.read(smk.input.summary)
cases = list(smk.params.cases)
write_table(precision.cheapest(summary), smk.output.table)
titles = {c: standard.CASES[c].description if c in standard.CASES else c for c in cases}
stems = {c: Path(png).with_suffix("") for c, png in zip(cases, smk.output.png)}
drawn = figures.draw(summary, titles, stems)
log.info("%d work-precision figures", len(drawn))
