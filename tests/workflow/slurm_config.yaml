# The small study that tests/test_slurm.py runs twice, once locally (snakemake -c2) and
# once through profiles/slurm on a real single-node SLURM (.ci/slurm-up.sh), and whose
# tables must come out equal. A whole workflow config (the test copies it to
# <workdir>/config/config.yaml), with its own problem; seconds per run.
#   snakemake -c2 results/tables/slurm_smoke.csv     (in such a working directory)
title: SLURM smoke study
# chunks of two runs, so that the cluster run has several run jobs to group
resources: {chunk_runs: 2}
problem_catalogue: ""
problems:
  slurm_bar:
    description: 1D sine mode, Dirichlet walls, lambda = 0.1
    dim: 1
    domain: [[0, 1]]
    diffusivity: 0.1
    initial: sin(pi*x)
    boundary: {default: {type: dirichlet, value: 0}}
    t_end: 0.2
    output_times: [0.1]
studies:
  slurm_smoke:
    description: cluster smoke test, 1D convergence of two operators (6 runs)
    problem: slurm_bar
    fixed: {kernel: cubic_spline, ghosts: mirror, dt: auto}
    sweep: {nx: [10, 20, 40], operator: [gradient, corrected]}
    plot: {kind: none}
