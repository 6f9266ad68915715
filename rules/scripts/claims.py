"""Rule claims: results/tables/claims.{csv,md}, the paper's claims with computed verdicts."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
from analysis.measure.tables import read_table  # noqa: E402
from analysis.studies import claims  # noqa: E402

tables = {Path(p).stem: read_table(p) for p in smk.input.tables}
pairs = dict(smk.params.pairs)  # "study|match" -> ((path, id), (path, id))


def pair_runs(case):
    return pairs.get(claims.case_key(case))


frame = claims.evaluate(dict(smk.params.settings), tables, pair_runs)
frame.to_csv(smk.output.csv, index=False)
Path(smk.output.md).write_text(claims.to_markdown(frame))
