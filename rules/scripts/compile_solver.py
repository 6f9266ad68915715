"""Rule compile_solver: the solver's compiled functions, compiled once (or loaded from
numba's cache) before the jobs that run the solver (analysis.workflow.compile)."""

from script_job import start

smk = snakemake
log = start(smk)
from analysis.workflow.compile import compile_solver

compile_solver(log)
