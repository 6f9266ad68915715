"""Rule standard_check: results/standard_checks/<case>.json, a reference solver's values at
a standard case's probe points and its degrees of freedom, a solve per size of the check
(analysis.studies.standard.check_values, check_options), for rule standard_cases."""

import json
import math
from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.studies import standard

case, check = smk.wildcards.case, dict(smk.params.check)
problem = dict(smk.params.problem)
solves = []
for options in standard.check_options(check):
    values = standard.check_values(
        standard.CASES[case], problem, check["method"], options, smk.params.cache
    )
    unknowns = standard.check_unknowns(problem, check["method"], options)
    log.info(
        "%s: %s %s at %d probes, %g unknowns", case, check["method"], options, len(values), unknowns
    )
    counted = unknowns if math.isfinite(unknowns) else None  # JSON has no NaN
    solves.append({"options": options, "values": values, "unknowns": counted})
Path(smk.output[0]).write_text(json.dumps({"method": check["method"], "solves": solves}, indent=1))
