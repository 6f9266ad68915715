# The paper's 2D plate (section VI): side 2, u = 1 at t = 0, u = 0 on every side,
# lambda = 1, dt = 5e-5, 1000 steps, nx = ny = 40, phantom particles.
dim: 2
domain: [[0, 2], [0, 2]]
diffusivity: 1.0
initial: 1
boundary: {default: {type: dirichlet, value: 0}}
t_end: 0.05
nx: 40
kernel: cubic_spline
h_factor: 1.2
operator: gradient
ghosts: phantom
integrator: heun
dt: 5.0e-5
