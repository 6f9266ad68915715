"""A run job: its study's specs made again from the config (analysis.workflow.config), then
its runs one after another, each to its result and its log, through the run cache
(analysis.workflow.chunks.run_job)."""

from script_job import ROOT, start

smk = snakemake
start(smk)
from analysis.workflow.chunks import job_runs, run_job
from analysis.workflow.expansion import study_specs

p = smk.params
specs = study_specs(smk.config, p.study, ROOT)
runs = job_runs(specs, p.study, p.run_ids, p.digest, smk.output, smk.log)
raise SystemExit(run_job(runs, p.cache, (p.code, p.stamp)))
