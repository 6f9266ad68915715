# The study workflow of the SPH heat-conduction harness (docs/workflow-config.md).
#
#   snakemake -c2                                  every study, figure, table and the report
#   snakemake -c2 --configfile mine.yaml           adds (or replaces, with `only:`) studies
#   snakemake -c2 results/tables/<study>.csv       one study: only its own runs
#   snakemake --report results/snakemake-report.html
#
# The config is checked against config/schema.yaml (defaults filled in) and then by
# analysis.config.make_plan (problem names, run-spec keys, every spec parses) before any
# job runs. Rules live in rules/*.smk; the code they run lives in the analysis package.
import sys

from snakemake.utils import min_version, validate

min_version("8.0")
sys.path.insert(0, workflow.basedir)  # the project's packages, installed or not


configfile: "config/config.yaml"


validate(config, "config/schema.yaml")


include: "rules/common.smk"
include: "rules/runs.smk"
include: "rules/tables.smk"
include: "rules/figures.smk"
include: "rules/report.smk"


localrules:
    all,
    convergence,
    claims,
    study_plot,
    paper_figure,
    report,


rule all:
    input:
        all_targets(),
    default_target: True
