"""Rule scorecard: results/tables/scorecard.{csv,md}, a row per operator x kernel
(analysis.studies.scorecard)."""

from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
import pandas as pd

from analysis.measure.tables import read_table
from analysis.studies import scorecard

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
