# A small config for tests/test_domains.py: the report's "Domains beyond boxes" on two of the
# default studies' problems (sph/problem/problems.yaml), cut to seconds: the disk's Bessel mode and
# the L-shape's re-entrant corner against its exact solution, and one figure of each kind.
title: domains test
problem_catalogue: builtin
studies:
  disk:
    description: the disk's Bessel mode, gradient and corrected with the generalised mirror
    problem: disk_mode
    fixed: {kernel: cubic_spline, h_factor: 1.2}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror]
    plot: {kind: none}
  corner:
    description: the L-shape's re-entrant corner against its exact solution
    problem: l_corner
    reference: exact
    reference_options:
      u: "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"
    fixed: {kernel: cubic_spline, h_factor: 1.2, operator: corrected}
    sweep: {nx: [16, 32, 64]}
    convergence: {fit_norms: [l2_rel, l2, linf]}
    plot: {kind: convergence}
domains:
  studies: [disk, corner]
  corners:
    corner: {angle: 270}
  figures:
    disk_particles:
      kind: particles
      problem: disk_mode
      fixed: {nx: 8}
      distributions: [lattice]
      caption: "Particles of the disk (test)."
    corner_errors:
      kind: error_maps
      problem: l_corner
      reference: exact
      reference_options:
        u: "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"
      fixed: {nx: 16}
      operators: [corrected]
      caption: "Errors on the L-shape (test)."
