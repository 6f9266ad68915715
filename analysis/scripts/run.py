"""Rule run_sph: one SPH run of a study to results/runs/<study>/<run_id>.npz."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
from analysis.runner import run_one  # noqa: E402  (after the thread settings)

run_one(dict(smk.params.spec), smk.output[0], smk.wildcards.study, smk.wildcards.run_id)
