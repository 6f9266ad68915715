"""Rules bench_part and bench (analysis.bench.cases): a part's table, results/tables/bench_parts/
<part>.csv (threaded or serial), or the two joined into results/tables/bench.csv with the
bench figures."""

import sys
from pathlib import Path

from script_job import start

smk = snakemake
start(smk)
sys.stdout = sys.stderr  # the printed table goes to the rule's log
from analysis.bench import cases as bench

if smk.rule == "bench":
    bench.main(
        [
            "--merge",
            smk.input.threaded,
            smk.input.serial,
            "--out",
            smk.output.table,
            "--figures",
            str(Path(smk.output.scaling).parent),
        ]
    )
else:
    bench.main([*smk.params.quick, "--part", smk.wildcards.part, "--out", smk.output[0]])
