"""Rule standard_check: results/standard_checks/<case>.json, a reference solver's values at
a standard case's probe points (analysis.studies.standard.check_values), for rule standard_cases."""

import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(snakemake.scriptdir).resolve().parents[1]))  # noqa: F821
from analysis.workflow.jobs import start  # noqa: E402

smk = snakemake  # noqa: F821
log = start(smk)
from analysis.studies import standard  # noqa: E402

case, check = smk.wildcards.case, dict(smk.params.check)
options = dict(check.get("options") or {})
values = standard.check_values(
    standard.CASES[case], dict(smk.params.problem), check["method"], options, smk.params.cache
)
log.info("%s: %s %s at %d probes", case, check["method"], options, len(values))
Path(smk.output[0]).write_text(
    json.dumps({"method": check["method"], "options": options, "values": values}, indent=1)
)
