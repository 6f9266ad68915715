# The workflow profile Snakemake reads by itself (profiles/default) on every local run.
# The project's logger (snakemake_logger_plugin_sph: Snakemake's rich logger with the run
# jobs shown as one rule) draws a progress bar per kind of job on a terminal instead of
# every job's banner, prints a progress line at least every 30 s or 5 % of the jobs when
# the output is not a terminal, and shows the log of a job that fails, by name, with its
# content. Give `--logger` and `--quiet` on the command line to choose otherwise.
logger: sph
quiet: [rules, host, reason]
# The greedy job selector, not Snakemake's default ILP one: with hundreds of small run jobs
# ready at once, solving the ILP each time a job ends cost ~30 ms of the main process's
# CPU per job (415 trivial jobs: 12.8 s against 7.3 s, docs/performance.md). It still
# takes the jobs by priority first.
scheduler: greedy
