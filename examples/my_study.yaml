# A small study of your own (docs/workflow-config.md lists every key):
#
#   snakemake -c2 --configfile examples/my_study.yaml
#
# Snakemake merges this file over config/config.yaml, so the default studies are there
# too: `only:` builds just this one (the default paper figures and claims follow their
# studies out), and none of the default's extras (benchmark, maps, symbols, scorecard,
# standard cases, figures of shapes), which this file does not set
# (docs/workflow-config.md, "A config of your own"). Six runs, measured on two cores
# shared with other work (docs/performance.md, 23 Dec 2026): 1 min 7 s from a fresh clone,
# most of it numba compiling the solver once, then 32 to 34 s with fresh results and
# numba's cache warm. All under results/my_study/ (a config given with --configfile has
# its own outputs; the default results/ is left alone): tables/my_mode_2d.csv (a row per
# run), my_mode_2d_convergence.csv and .md (the fitted orders: about 2 for corrected, 0.5
# for gradient), figures/my_mode_2d.png and report.html.
title: "My study: the smooth 2D mode"
problem_catalogue: builtin     # mode_2d comes from sph/problem/problems.yaml (python -m sph list)
only: [my_mode_2d]

studies:
  my_mode_2d:
    description: >-
      Convergence of the gradient and corrected operators on the smooth mode
      sin(pi x) sin(pi y) (u = 0 on the walls, lambda = 1, t = 0.05), cubic spline,
      mirror ghosts, dt = auto, against the exact solution.
    problem: mode_2d
    fixed: {kernel: cubic_spline, h_factor: 1.2, ghosts: mirror, integrator: heun, dt: auto}
    sweep: {nx: [10, 20, 40], operator: [gradient, corrected]}
    plot: {kind: convergence, hue: [operator]}
