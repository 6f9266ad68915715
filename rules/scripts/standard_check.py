"""Rule standard_check: results/standard_checks/<case>.json, a reference solver's values at
a standard case's probe points (analysis.studies.standard.check_values), for rule standard_cases."""

import json
from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
from analysis.studies import standard

case, check = smk.wildcards.case, dict(smk.params.check)
options = dict(check.get("options") or {})
values = standard.check_values(
    standard.CASES[case], dict(smk.params.problem), check["method"], options, smk.params.cache
)
log.info("%s: %s %s at %d probes", case, check["method"], options, len(values))
Path(smk.output[0]).write_text(
    json.dumps({"method": check["method"], "options": options, "values": values}, indent=1)
)
