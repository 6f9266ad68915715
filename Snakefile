# The study workflow of the SPH heat-conduction harness (docs/workflow-config.md).
#
#   snakemake -c2                                  every study, figure, table and the report
#   snakemake -c2 --configfile mine.yaml           adds (or replaces, with `only:`) studies;
#                                                  with `only:`, only the extras it sets
#   snakemake -c2 results/tables/<study>.csv       one study: only its own runs
#   snakemake --report results/snakemake-report.html
#
# analysis.workflow.config.make_plan (rules/common.smk) checks the config against
# config/schema.yaml once (defaults filled in), then what a schema cannot (problem names,
# run-spec keys, every spec parses), before any job runs. Rules live in rules/*.smk, their
# scripts in rules/scripts/; the code they run lives in the analysis package.
import os
import sys

from snakemake.utils import min_version

min_version("9.0")  # logger plugins (profiles/default: logger: sph)
sys.path.insert(0, workflow.basedir)  # the project's packages, installed or not


# The default config: config/config.yaml of the working directory if it has one, else the
# project's. A config given with --configfile is merged over it (its outputs: results/<name>).
DEFAULT_CONFIG = (
    "config/config.yaml"
    if os.path.exists("config/config.yaml")
    else os.path.join(workflow.basedir, "config", "config.yaml")
)


configfile: DEFAULT_CONFIG


include: "rules/common.smk"
include: "rules/runs.smk"
include: "rules/tables.smk"
include: "rules/figures.smk"
include: "rules/report.smk"


localrules:
    all,
    compile_solver,
    claims,
    standard_cases,
    standard_precision,
    paper_figure,
    domain_figure,
    report,


rule all:
    input:
        all_targets(),
    default_target: True
