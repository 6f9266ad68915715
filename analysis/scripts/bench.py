"""Rule bench: results/tables/bench.csv and the bench figures (analysis.bench)."""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow import start  # noqa: E402

smk = snakemake  # noqa: F821
start(smk)
sys.stdout = sys.stderr  # the printed table goes to the rule's log
from analysis import bench  # noqa: E402

bench.main([*smk.params.quick, "--out", smk.output.table,
            "--figures", str(Path(smk.output.scaling).parent)])
