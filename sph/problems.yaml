# The built-in problem catalogue: name -> problem mapping (the problem keys of
# docs/run-spec.md). Every problem carries a one-line `description`. Write 5.0e-5, not
# 5e-5 (YAML 1.1 reads the latter as a string).

paper_1d:
  description: "Paper 1D bar (eq. 19): sin(pi x) on [0, 1], u = 0 at both ends, lambda = 0.1 (assumed; the paper gives none), dt 0.001 x 1000 steps"
  dim: 1
  domain: [[0, 1]]
  diffusivity: 0.1
  initial: sin(pi*x)
  boundary: {default: {type: dirichlet, value: 0}}
  t_end: 1.0

paper_2d:
  description: "Paper 2D plate (eq. 25, section VI): square of side 2, u = 1 at t = 0, u = 0 on every side, lambda = 1, dt 5e-5 x 1000 steps"
  dim: 2
  domain: [[0, 2], [0, 2]]
  diffusivity: 1.0
  initial: 1
  boundary: {default: {type: dirichlet, value: 0}}
  t_end: 0.05

mode_2d:
  description: "Smooth single mode sin(pi x) sin(pi y) on the unit square, u = 0 on the sides, lambda = 1: u = exp(-2 pi^2 t) u0"
  dim: 2
  domain: [[0, 1], [0, 1]]
  diffusivity: 1.0
  initial: sin(pi*x)*sin(pi*y)
  boundary: {default: {type: dirichlet, value: 0}}
  t_end: 0.05

cube_3d:
  description: "Single mode sin(pi x) sin(pi y) sin(pi z) on the unit cube, u = 0 on the faces, lambda = 1: u = exp(-3 pi^2 t) u0"
  dim: 3
  domain: [[0, 1], [0, 1], [0, 1]]
  diffusivity: 1.0
  initial: sin(pi*x)*sin(pi*y)*sin(pi*z)
  boundary: {default: {type: dirichlet, value: 0}}
  t_end: 0.02

insulated_2d:
  description: "Insulated unit square (neumann, zero flux), u0 = 1 + cos(pi x) cos(pi y), lambda = 1: the mean stays 1"
  dim: 2
  domain: [[0, 1], [0, 1]]
  diffusivity: 1.0
  initial: 1 + cos(pi*x)*cos(pi*y)
  boundary: {default: {type: neumann, flux: 0}}
  t_end: 0.05

two_material_bar:
  description: "Bar on [0, 1] with k = 1 for x < 0.5 and k = 4 beyond, u = 0 at x = 0, u = 1 at x = 1, from u = 0: steady state 1.6 x | 0.8 + 0.4 (x - 0.5) (transient below 1e-9 at t = 1)"
  dim: 1
  domain: [[0, 1]]
  conductivity: where(x < 0.5, 1, 4)
  density: 1
  heat_capacity: 1
  initial: 0
  boundary:
    x-: {type: dirichlet, value: 0}
    x+: {type: dirichlet, value: 1}
  t_end: 1.0
