# The workflow profile Snakemake reads by itself (profiles/default) on every local run.
# The rich logger (snakemake-logger-plugin-rich) draws one progress bar on a terminal
# instead of every job's banner, and shows the log of a job that fails, by name, with its
# content. Give `--logger` and `--quiet` on the command line to choose otherwise.
logger: rich
quiet: [rules, host, reason]
# The greedy job selector, not Snakemake's default ILP one: with hundreds of small run jobs
# ready at once, solving the ILP each time a job ends cost ~30 ms of the main process's
# CPU per job (415 trivial jobs: 12.8 s against 7.3 s, docs/performance.md). It still
# takes the jobs by priority first.
scheduler: greedy
