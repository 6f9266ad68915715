# A tiny study config for tests/test_workflow.py: every kind of target, seconds to run.
# Problems are defined here (not taken from the built-in catalogue, sph/problem/problems.yaml) so the test stands alone.
title: tiny test study
problem_catalogue: ""
problems:
  tiny_1d:
    description: 1D sine mode, Dirichlet walls
    dim: 1
    domain: [[0, 1]]
    diffusivity: 0.1
    initial: sin(pi*x)
    boundary: {default: {type: dirichlet, value: 0}}
    t_end: 0.2
    output_times: [0.1]
  tiny_plate:
    description: 2D plate, u = 1 inside, u = 0 on the walls
    dim: 2
    domain: [[0, 2], [0, 2]]
    diffusivity: 1.0
    initial: 1
    boundary: {default: {type: dirichlet, value: 0}}
    t_end: 0.01
  tiny_insulated:
    description: 2D cosine bump, insulated walls
    dim: 2
    domain: [[0, 1], [0, 1]]
    diffusivity: 1.0
    initial: 1 + cos(pi*x)*cos(pi*y)
    boundary: {default: {type: neumann, flux: 0}}
    t_end: 0.01
studies:
  conv_1d:
    description: 1D convergence of the corrected and gradient operators
    problem: tiny_1d
    also_against: [fd]
    also_options: {fd: {nx: 20}}
    fixed: {kernel: cubic_spline, ghosts: mirror}
    sweep: {nx: [10, 20, 40], operator: [corrected]}
    runs:
      - {nx: 20, operator: laplace}
  plate:
    description: 2D plate with phantom particles
    problem: tiny_plate
    fixed: {ghosts: phantom, ghost_layers: 1, dt: 5.0e-5}
    sweep: {nx: [10, 20], operator: [laplace, gradient]}
  heat:
    description: heat balance on insulated walls
    problem: tiny_insulated
    fixed: {nx: 10}
    sweep: {operator: [laplace_naive, laplace, gradient]}
    plot: {kind: heat, x: nx, hue: [operator]}
  time:
    description: time error against dt
    problem: tiny_insulated
    semidiscrete: true
    fixed: {nx: 10, operator: gradient}
    sweep: {integrator: [heun, as_printed], dt: [0.002, 0.001]}
    convergence: {variable: dt, norm: l2_rel_semi}
    plot: {kind: time, hue: [integrator]}
paper_figures:
  fig1:
    kind: sph_1d
    study: conv_1d
    runs: [nx=20_operator=laplace]
    caption: "Figure 1 (tiny): 1D Laplace SPH beside its error."
  fig2:
    kind: reference_1d
    study: conv_1d
    runs: [nx=20_operator=laplace]
    reference: fd
    reference_options: {nx: 20}
    caption: "Figure 2 (tiny): finite differences beside their error."
  fig3:
    kind: sph_2d
    study: plate
    runs: [nx=20_operator=gradient]
    caption: "Figure 3 (tiny): 2D plate, gradient."
  fig5:
    kind: exact_2d
    study: plate
    runs: [nx=20_operator=gradient, nx=20_operator=laplace]
    labels: [gradient, laplace]
    caption: "Figure 5 (tiny): exact solution and centre-line profiles."
claims:
  claim1:
    as_printed: {study: conv_1d, match: {operator: laplace, nx: 20}}
    tolerance: 0.05
  claim2:
    as_printed: {study: plate, match: {nx: 10, ghost_layers: 1}, compare: {operator: [laplace, gradient]}}
    tolerance: 0.05
  claim3:
    as_printed: {study: plate, match: {operator: laplace}}
  claim4:
    as_printed: {study: plate, match: {operator: gradient}}
  claim5:
    as_printed: {study: heat, match: {operator: laplace}, contrast: {operator: laplace_naive}}
    done_right: {study: heat, match: {operator: gradient}}
  claim6:
    as_printed: {study: time, match: {integrator: as_printed}}
    done_right: {study: time, match: {integrator: heun}}
