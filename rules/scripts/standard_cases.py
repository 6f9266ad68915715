"""Rule standard_cases: results/tables/standard_cases.csv (a row per case x quantity x run,
and per reference check of rule standard_check), its summary per case and run
(standard_cases_summary.csv, with the cheapest passing run) and standard_cases.md."""

import json
import math
from pathlib import Path

from script_job import start

smk = snakemake
log = start(smk)
import sph
from analysis.measure.tables import write_table
from analysis.studies import standard

cases = dict(smk.params.cases)  # case -> {studies: [...], check: a check or a list of them}
records = {name: [] for name in cases}
for path in map(Path, smk.input.runs):  # OUT/runs/<study>/<run_id>.npz
    study, run_id = path.parent.name, path.stem
    result = sph.Result.load(path)
    for name, entry in cases.items():
        if study in entry["studies"]:
            records[name].append(standard.run_record(result, study, run_id))
for path in map(Path, smk.input.checks):  # OUT/standard_checks/<case>.json
    for solve in json.loads(path.read_text())["solves"]:  # per check and size of it
        records[path.stem].append(
            standard.check_record(
                solve["method"],
                solve["options"],
                solve["values"],
                math.nan if solve.get("unknowns") is None else solve["unknowns"],
                solve.get("name"),
            )
        )
for name in cases:
    log.info("%s: %d records", name, len(records[name]))
table = standard.standard_table(records)
summary = standard.summary(table)
write_table(table, smk.output.csv)
write_table(summary, smk.output.summary)
Path(smk.output.md).write_text(standard.to_markdown(table, summary))
