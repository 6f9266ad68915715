"""Rule claims: results/tables/claims.{csv,md}, the paper's claims with computed verdicts."""

from pathlib import Path

from script_job import start

smk = snakemake
start(smk)
from analysis.measure.tables import read_table
from analysis.studies import claims

tables = {Path(p).stem: read_table(p) for p in smk.input.tables}
pairs = dict(smk.params.pairs)  # "study|match" -> ((path, id), (path, id))


def pair_runs(case):
    return pairs.get(claims.case_key(case))


frame = claims.evaluate(dict(smk.params.settings), tables, pair_runs)
frame.to_csv(smk.output.csv, index=False)
Path(smk.output.md).write_text(claims.to_markdown(frame))
