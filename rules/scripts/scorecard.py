"""Rule scorecard: results/tables/scorecard.{csv,md}, a row per operator x kernel
(analysis.studies.scorecard)."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
log = start(smk)
import pandas as pd  # noqa: E402

from analysis.measure.tables import read_table  # noqa: E402
from analysis.studies import scorecard  # noqa: E402

convergence = {
    Path(p).stem.removesuffix("_convergence"): pd.read_csv(p) for p in smk.input.convergence
}
runs = {Path(p).stem: read_table(p) for p in smk.input.runs}
summary = pd.read_csv(smk.input.standard[0]) if smk.input.standard else None
stability = pd.read_csv(smk.input.stability[0]) if smk.input.stability else None
card = scorecard.scorecard(
    dict(smk.params.settings), convergence, runs, pd.read_csv(smk.input.symbol), summary, stability
)
card.to_csv(smk.output.csv, index=False)
Path(smk.output.md).write_text(scorecard.to_markdown(card))
log.info("%d rows; first: %s with %s", len(card), card.iloc[0]["operator"], card.iloc[0]["kernel"])
