# The workflow profile Snakemake reads by itself (profiles/default) on every local run.
# The rich logger (snakemake-logger-plugin-rich) draws one progress bar on a terminal
# instead of every job's banner, and shows the log of a job that fails, by name, with its
# content. Give `--logger` and `--quiet` on the command line to choose otherwise.
logger: rich
quiet: [rules, host, reason]
