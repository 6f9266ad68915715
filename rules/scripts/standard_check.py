"""Rule standard_check: results/standard_checks/<case>.json, the reference solvers' values at
a standard case's probe points and their degrees of freedom: a solve per check of the case
and per size of that check (analysis.studies.standard.case_checks, check_values,
check_options), for rule standard_cases."""

import json
import math
import time
from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.studies import standard

case, problem = smk.wildcards.case, dict(smk.params.problem)
solves = []
for check in standard.case_checks({"check": smk.params.check}):
    method, name = check["method"], check.get("name")
    for options in standard.check_options(check):
        began = time.perf_counter()
        values = standard.check_values(
            standard.CASES[case], problem, method, options, smk.params.cache
        )
        unknowns = standard.check_unknowns(problem, method, options)
        log.info(
            "%s: %s at %d probes, %g unknowns, %.1f s",
            case,
            standard.check_label(method, options, name),
            len(values),
            unknowns,
            time.perf_counter() - began,
        )
        counted = unknowns if math.isfinite(unknowns) else None  # JSON has no NaN
        solves.append(
            {
                "method": method,
                "name": name,
                "options": options,
                "values": values,
                "unknowns": counted,
            }
        )
Path(smk.output[0]).write_text(json.dumps({"solves": solves}, indent=1))
