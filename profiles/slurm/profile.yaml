# Workflow profile for a SLURM cluster, through Snakemake's own SLURM executor plugin
# (snakemake-executor-plugin-slurm; install with `pip install -e ".[slurm]"`):
#
#   SPH_SLURM_PARTITION=<partition> SPH_SLURM_ACCOUNT=<account> \
#       snakemake --workflow-profile profiles/slurm
#
# Run it on the cluster's login node, from the project directory, on a file system that
# the compute nodes share. Each key is the command-line option of the same name; an
# option given on the command line replaces the whole key here. docs/cluster.md tells
# what a site sets and why each value is what it is.

executor: slurm
# Cluster jobs in the queue or running at once (a group of runs is one job).
jobs: 100
# The cheap rules (tables' convergence fits, figures, claims, report) are `localrules`
# in the Snakefile and run on the login node: at most this many cores for them.
local-cores: 2
# Shared file systems may show a job's outputs to the login node late.
latency-wait: 60
# One failed run does not stop the sweep; a job is retried once, with the memory and time
# that rules/common.smk scales by `attempt`.
keep-going: true
retries: 1
rerun-incomplete: true

# What a job asks for when its rule says nothing. A run job sets mem_mb and runtime from
# its runs' sizes (analysis.workflow.chunks); partition and account come from the
# environment (unset: the cluster's default partition, and the plugin guesses the account).
default-resources:
  mem_mb: 2000
  runtime: 30
  slurm_partition: "__import__('os').environ.get('SPH_SLURM_PARTITION') or None"
  slurm_account: "__import__('os').environ.get('SPH_SLURM_ACCOUNT') or None"

# Many small runs, few submissions: small runs are packed into chunk jobs of up to 50 runs
# (resources.chunk_runs), and chunk jobs into group jobs of up to 4 chunks: a sweep of
# 10,000 small runs is about 50 SLURM jobs. Inside a group job the SLURM plugin runs the
# members one after another; the `slots` resource (1 per run job, rules/runs.smk) makes
# Snakemake size the group that way (1 CPU, the largest member's memory, the members'
# runtimes added) instead of asking for a CPU per member that it would leave idle.
group-components:
  sph_small: 4
resources:
  - slots=1
set-resource-scopes:
  - slots=local
