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
  description: "Bar on [0, 1] with k = 1 for x < 0.5 and k = 4 beyond (two material regions), u = 0 at x = 0, u = 1 at x = 1, from u = 0: steady state 1.6 x | 0.8 + 0.4 (x - 0.5) (transient below 1e-9 at t = 1)"
  dim: 1
  domain: [[0, 1]]
  materials:
    - {name: left, where: "x < 0.5", conductivity: 1}
    - {name: right, conductivity: 4}
  initial: 0
  boundary:
    x-: {type: dirichlet, value: 0}
    x+: {type: dirichlet, value: 1}
  t_end: 1.0

two_layer_slab:
  description: "Slab on [0, 1] of two layers, k = 1, rho C = 1 for x < 0.7 and k = 10, rho C = 4 beyond, u = 0 at x = 0, u = 1 at x = 1, from u = x + sin(pi x), to t = 0.05: the layered eigenfunction series (reference.layered) is exact"
  dim: 1
  domain: [[0, 1]]
  materials:
    - {name: below, where: "x < 0.7", conductivity: 1}
    - {name: above, conductivity: 10, density: 4}
  initial: x + sin(pi*x)
  boundary:
    x-: {type: dirichlet, value: 0}
    x+: {type: dirichlet, value: 1}
  t_end: 0.05

# -- standard cases (analysis/studies/standard.py holds their tabulated values and tolerances) ------
iso10211_case1:
  description: "ISO 10211 test reference case 1: x in [0, 1], y in [0, 2], k = 1, u = 20 on y = 2, u = 0 on x = 0 and y = 0, x = 1 adiabatic (symmetry plane); steady; probes at the standard's 28 points"
  dim: 2
  domain: [[0, 1], [0, 2]]
  conductivity: 1.0
  initial: 0
  boundary:
    y+: {type: dirichlet, value: 20}
    x-: {type: dirichlet, value: 0}
    y-: {type: dirichlet, value: 0}
    x+: {type: neumann, flux: 0}
  t_end: steady
  probes:
    "(0.25, 0.25)": [0.25, 0.25]
    "(0.25, 0.5)": [0.25, 0.5]
    "(0.25, 0.75)": [0.25, 0.75]
    "(0.25, 1.0)": [0.25, 1.0]
    "(0.25, 1.25)": [0.25, 1.25]
    "(0.25, 1.5)": [0.25, 1.5]
    "(0.25, 1.75)": [0.25, 1.75]
    "(0.5, 0.25)": [0.5, 0.25]
    "(0.5, 0.5)": [0.5, 0.5]
    "(0.5, 0.75)": [0.5, 0.75]
    "(0.5, 1.0)": [0.5, 1.0]
    "(0.5, 1.25)": [0.5, 1.25]
    "(0.5, 1.5)": [0.5, 1.5]
    "(0.5, 1.75)": [0.5, 1.75]
    "(0.75, 0.25)": [0.75, 0.25]
    "(0.75, 0.5)": [0.75, 0.5]
    "(0.75, 0.75)": [0.75, 0.75]
    "(0.75, 1.0)": [0.75, 1.0]
    "(0.75, 1.25)": [0.75, 1.25]
    "(0.75, 1.5)": [0.75, 1.5]
    "(0.75, 1.75)": [0.75, 1.75]
    "(1.0, 0.25)": [1.0, 0.25]
    "(1.0, 0.5)": [1.0, 0.5]
    "(1.0, 0.75)": [1.0, 0.75]
    "(1.0, 1.0)": [1.0, 1.0]
    "(1.0, 1.25)": [1.0, 1.25]
    "(1.0, 1.5)": [1.0, 1.5]
    "(1.0, 1.75)": [1.0, 1.75]

iso10211_case2:
  description: "ISO 10211 test reference case 2: a 2D composite 500 mm x 47.5 mm in m (concrete, wood, an aluminium section, insulation), exterior y = 0.0475 at 0 C through Rse = 0.06, interior y = 0 at 20 C through Rsi = 0.11, x = 0 and x = 0.5 adiabatic; steady; probes at the points A to I"
  dim: 2
  domain: [[0, 0.5], [0, 0.0475]]
  materials:
    - {name: concrete, where: "y >= 0.0415", conductivity: 1.15}
    - {name: wood, where: "(x <= 0.015) & (y >= 0.0365)", conductivity: 0.12}
    - {name: aluminium lower flange, where: "y <= 0.0015", conductivity: 230}
    - {name: aluminium web, where: "(x <= 0.0015) & (y <= 0.0365)", conductivity: 230}
    - {name: aluminium upper flange, where: "(x <= 0.015) & (y >= 0.035) & (y <= 0.0365)", conductivity: 230}
    - {name: insulation, conductivity: 0.029}
  initial: 0
  boundary:
    y+: {type: robin, resistance: 0.06, T_inf: 0}
    y-: {type: robin, resistance: 0.11, T_inf: 20}
    x-: {type: neumann, flux: 0}
    x+: {type: neumann, flux: 0}
  t_end: steady
  probes:
    A: [0, 0.0475]
    B: [0.5, 0.0475]
    C: [0, 0.0415]
    D: [0.015, 0.0415]
    E: [0.5, 0.0415]
    F: [0, 0.0365]
    G: [0.015, 0.0365]
    H: [0, 0]
    I: [0.5, 0]

iso10211_case3:
  description: "ISO 10211 test reference case 3 (3D), in m: a building corner, two walls 2.15 m high (external leaf 0.1 m, k = 1.0; insulation 0.05 m, k = 0.04; internal leaf 0.15 m, k = 0.7) whose insulation the floor slab (0.15 m, k = 2.5) pierces on the y side to a balcony 0.6 m deep, with a floor layer (0.05 m, k = 1.0) on the slab; exterior 0 C through Rse = 0.05 (the outer faces and the balcony), the lower room 20 C and the upper room 15 C through Rsi = 0.2, the cut planes x = 1.2, y = 1.2, z = 0 and z = 2.15 adiabatic; steady; probes at the rooms' corners where the walls meet the slab"
  dim: 3
  # the last four members (the external leaves and the insulation) lie inside the first
  # two: the shape is the same, and a mesh of it has element faces on those layers
  domain: {union: [[[-0.1, 0.2], [-0.1, 1.2], [0, 2.15]], [[-0.1, 1.2], [-0.1, 0.2], [0, 2.15]],
                   [[0.05, 1.2], [-0.7, 1.2], [1.0, 1.15]], [[0.2, 1.2], [0.2, 1.2], [1.15, 1.2]],
                   [[-0.1, 0], [-0.1, 1.2], [0, 2.15]], [[0, 0.05], [-0.1, 1.2], [0, 2.15]],
                   [[-0.1, 1.2], [-0.1, 0], [0, 2.15]], [[-0.1, 1.2], [0, 0.05], [0, 2.15]]]}
  materials:
    - {name: slab, where: "(x >= 0.05) & (z >= 1.0) & (z <= 1.15)", conductivity: 2.5}
    - {name: floor, where: "(x >= 0.2) & (y >= 0.2) & (z > 1.15)", conductivity: 1.0}
    - {name: external leaf, where: "(x <= 0) | (y <= 0)", conductivity: 1.0}
    - {name: insulation, where: "(x <= 0.05) | (y <= 0.05)", conductivity: 0.04}
    - {name: internal leaf, conductivity: 0.7}
  initial: 0
  boundary:
    default:
      - {where: "(x > 1.2 - 1e-9) | (y > 1.2 - 1e-9) | (z < 1e-9) | (z > 2.15 - 1e-9)", type: neumann, flux: 0, name: cut}
      - {where: "(x < -0.1 + 1e-9) | (y < -0.1 + 1e-9)", type: robin, resistance: 0.05, T_inf: 0, name: exterior}
      - {where: "z < 1.0 + 1e-9", type: robin, resistance: 0.2, T_inf: 20, name: lower_room}
      - {type: robin, resistance: 0.2, T_inf: 15, name: upper_room}
  t_end: steady
  probes:
    lower_corner: [0.2, 0.2, 1.0]
    upper_corner: [0.2, 0.2, 1.2]

iso10211_case4:
  description: "ISO 10211 test reference case 4 (3D): an insulation layer 1 m x 0.2 m x 1 m (k = 0.1) pierced by an iron bar 0.1 m x 0.05 m (k = 50) that runs from the exterior face y = 0 to y = 0.6, 0.4 m into the interior; exterior at 0 C through Rse = 0.1 on y = 0, interior at 1 C through Rsi = 0.1 on the insulation's face y = 0.2 and on the bar's faces beyond it, the cut faces x = 0, 1 and z = 0, 1 adiabatic; steady; probe at the centre of the bar's exterior end, where the exterior surface is warmest"
  dim: 3
  domain: {union: [[[0, 1], [0, 0.2], [0, 1]], [[0.45, 0.55], [0, 0.6], [0.475, 0.525]]]}
  materials:
    - {name: iron, where: "(x >= 0.45) & (x <= 0.55) & (z >= 0.475) & (z <= 0.525)", conductivity: 50}
    - {name: insulation, conductivity: 0.1}
  initial: 0
  boundary:
    y-: {type: robin, resistance: 0.1, T_inf: 0}
    default:
      - {where: "(x < 1e-9) | (x > 1 - 1e-9) | (z < 1e-9) | (z > 1 - 1e-9)", type: neumann, flux: 0, name: cut}
      - {type: robin, resistance: 0.1, T_inf: 1, name: interior}
  t_end: steady
  probes:
    warmest: [0.5, 0, 0.5]

nafems_t4:
  description: "NAFEMS T4: plate 0.6 m (x) by 1.0 m (y), k = 52, u = 100 C on y = 0, x = 0 adiabatic, x = 0.6 and y = 1.0 convective (h = 750 W/m2K to 0 C); steady; probe E at (0.6, 0.2), published 18.25 C"
  dim: 2
  domain: [[0, 0.6], [0, 1.0]]
  conductivity: 52.0
  initial: 0
  boundary:
    y-: {type: dirichlet, value: 100}
    x-: {type: neumann, flux: 0}
    x+: {type: robin, h: 750, T_inf: 0}
    y+: {type: robin, h: 750, T_inf: 0}
  t_end: steady
  probes:
    E: [0.6, 0.2]

nafems_t3:
  description: "NAFEMS T3: a steel bar 0.1 m long (k = 35, rho = 7200, C = 440.5), at 0 C at t = 0, x = 0 held at 0 C, x = 0.1 at 100 sin(pi t / 40) C; probe P at x = 0.08 at t = 32 s, published 36.60 C"
  dim: 1
  domain: [[0, 0.1]]
  conductivity: 35.0
  density: 7200.0
  heat_capacity: 440.5
  initial: 0
  boundary:
    x-: {type: dirichlet, value: 0}
    x+: {type: dirichlet, value: "100*sin(pi*t/40)"}
  t_end: 32.0
  probes:
    P: [0.08]

# -- domains beyond boxes (docs/run-spec.md, Domains; the report's "Domains beyond boxes") --
disk_mode:
  description: "Unit disk, u = 0 on its wall, lambda = 1, from the first Bessel mode J0(j01 r) (j01 = 2.404825557695773, the first zero of J0): u = exp(-j01^2 t) J0(j01 r), exact (reference analytic)"
  dim: 2
  domain: {disk: {center: [0, 0], radius: 1}}
  diffusivity: 1.0
  initial: j0(2.404825557695773*sqrt(x**2 + y**2))
  boundary: {wall: {type: dirichlet, value: 0}}
  t_end: 0.05

annulus_steady:
  description: "Annulus 0.5 < r < 1, k = 1, u = 1 on the inner wall and u = 0 on the outer; steady: u = ln(r) / ln(0.5), exact (reference analytic), the heat flow 2 pi / ln 2 = 9.0647 through each wall"
  dim: 2
  domain: {annulus: {center: [0, 0], inner: 0.5, outer: 1}}
  conductivity: 1.0
  initial: 0
  boundary:
    inner: {type: dirichlet, value: 1}
    outer: {type: dirichlet, value: 0}
  t_end: steady

l_corner:
  description: "L-shape (-1, 1)^2 minus the fourth quadrant (a re-entrant corner of 270 degrees at the origin), k = 1, u = r^(2/3) sin(2 theta / 3) on every wall (theta in [0, 2 pi)); steady: that harmonic function is the solution, its gradient singular at the corner as r^(-1/3)"
  dim: 2
  domain: {difference: [[[-1, 1], [-1, 1]], [[0, 1], [-1, 0]]]}
  conductivity: 1.0
  initial: 0
  boundary:
    default: {type: dirichlet, value: "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"}
  t_end: steady

fin_3d:
  description: "3D composite of two boxes, a base plate [0, 1] x [0, 0.25] x [0, 0.25] and a fin [0.375, 0.625] x [0, 0.25] x [0.25, 1] on it, k = 1; its base z = 0 held at u = 1, every other face convective (-k du/dn = h u, h = 2, T_inf = 0); steady, no closed form (reference fem)"
  dim: 3
  domain: {union: [[[0, 1], [0, 0.25], [0, 0.25]], [[0.375, 0.625], [0, 0.25], [0.25, 1]]]}
  conductivity: 1.0
  initial: 0
  boundary:
    default: {type: robin, h: 2, T_inf: 0}
    z-: {type: dirichlet, value: 1}
  t_end: steady

# -- anisotropic conduction (docs/run-spec.md, "Anisotropic conduction"; the report's "Anisotropic conduction") --
aniso_mode:
  description: "Periodic unit square, K = R(30 deg) diag(1, 0.1) R^T (principal values 1 and 0.1, the first axis at 30 degrees from x), rho = C = 1; the Fourier mode u = cos(2 pi (x + 2 y)), k = 2 pi (1, 2), decays as exp(-(k . K k) t): exact for any K (reference analytic)"
  dim: 2
  domain: [[0, 1], [0, 1]]
  conductivity: {principal: [1.0, 0.1], angle: 30}
  initial: cos(2*pi*(x + 2*y))
  boundary: {default: {type: periodic}}
  t_end: 0.01

aniso_pulse:
  description: "Periodic unit square, K = R(30 deg) diag(1, 0.1) R^T; a Gaussian pulse of peak 1 at (0.5, 0.5) started at t0 = 1/392 (its width along the first axis 1/14 of the box, so the images are below 1e-10 of the peak): u = exp(-(x - x0) . K^-1 (x - x0) / (4 t0)), then the image sum of the same pulse at t + t0 (reference analytic). It stays positive: a negative temperature breaks the maximum principle"
  dim: 2
  domain: [[0, 1], [0, 1]]
  conductivity: {principal: [1.0, 0.1], angle: 30}
  initial: "exp(-(318.5*(x - 0.5)**2 - 763.8344061*(x - 0.5)*(y - 0.5) + 759.5*(y - 0.5)**2))"
  boundary: {default: {type: periodic}}
  t_end: 0.005

aniso_linear:
  description: "Unit square, K = R(30 deg) diag(1, 0.1) R^T, u = x + 2 y on every wall; steady: that linear field is the solution for any constant K, its flux -K (1, 2) (reference exact)"
  dim: 2
  domain: [[0, 1], [0, 1]]
  conductivity: {principal: [1.0, 0.1], angle: 30}
  initial: 0
  boundary: {default: {type: dirichlet, value: x + 2*y}}
  t_end: steady

# -- a moving material (docs/run-spec.md, "A moving material"): u_t + v . grad u = lambda Laplacian(u) --
taylor_green:
  description: "Periodic unit square in the steady Taylor-Green cells v = U (sin 2 pi x cos 2 pi y, -cos 2 pi x sin 2 pi y), U = 1, lambda = 0.01 (Peclet number U L / lambda = 100, L the side), from the periodic blob u0 = exp(-4 (cos 2 pi x + cos 2 pi y + 2)) of peak 1 on the stagnation point (0.5, 0.5), drawn out along the separatrices into the four cells; to t = 1, no closed form (reference spectral, its own error about 1e-8 at n = 128)"
  dim: 2
  domain: [[0, 1], [0, 1]]
  diffusivity: 0.01
  initial: exp(-4*(cos(2*pi*x) + cos(2*pi*y) + 2))
  boundary: {default: {type: periodic}}
  t_end: 1.0
  velocity: {flow: taylor_green, amplitude: 1.0}

shear_pulse:
  description: "Gaussian pulse of peak 1 and width 0.1 at the origin in the linear shear v = (1.5 y, 0), x periodic on [-1, 1], insulated walls at y = -0.75 and 0.75 that move with the flow, lambda = 2.0e-3 (Peclet number 1.5 x 0.75 x 2 / lambda = 1125); to t = 1 it tilts and stretches along x and stays below 1e-8 of its peak on the walls: the closed form (reference pulse, center [0, 0], width 0.1)"
  dim: 2
  domain: [[-1, 1], [-0.75, 0.75]]
  diffusivity: 2.0e-3
  initial: exp(-(x**2 + y**2) / (2*0.1**2))
  boundary:
    x-: {type: periodic}
    x+: {type: periodic}
    y-: {type: neumann, flux: 0}
    y+: {type: neumann, flux: 0}
  t_end: 1.0
  velocity: {flow: shear, rate: 1.5}

rotating_pulse:
  description: "Gaussian pulse of peak 1 and width 0.1 at (0.5, 0) in a disk of radius 1.5 turning as a solid body at rate 1 about its centre, insulated wall, lambda = 2.0e-3 (Peclet number 1.5 x 3 / lambda = 2250 at the wall); to t = 1, one radian round: the closed form (reference pulse, center [0.5, 0], width 0.1)"
  dim: 2
  domain: {disk: {center: [0, 0], radius: 1.5}}
  diffusivity: 2.0e-3
  initial: exp(-((x - 0.5)**2 + y**2) / (2*0.1**2))
  boundary: {default: {type: neumann, flux: 0}}
  t_end: 1.0
  velocity: {flow: rotation, rate: 1.0}

translated_mode:
  description: "Periodic unit square carried at the uniform velocity (1, -0.5), lambda = 0.01 (Peclet number |v| L / lambda = 112), from u0 = sin(2 pi x) cos(2 pi y): u = exp(-8 pi^2 lambda t) u0(x - v t), exact (reference analytic, the shifted series)"
  dim: 2
  domain: [[0, 1], [0, 1]]
  diffusivity: 0.01
  initial: sin(2*pi*x)*cos(2*pi*y)
  boundary: {default: {type: periodic}}
  t_end: 1.0
  velocity: {flow: translation, speed: [1.0, -0.5]}

radiating_plate:
  description: "Unit square plate (k = 50 W/m/K) held at 1000 K at x = 0, radiating at x = 1 with emissivity 0.8 to surroundings at 300 + 600 y K, its other sides insulated, steady: the heat leaves by e sigma (T^4 - T_inf^4), nonlinear in the wall temperature; against finite elements (reference fem, Newton on the weak form)"
  dim: 2
  domain: [[0, 1], [0, 1]]
  conductivity: 50
  initial: 1000
  boundary:
    x-: {type: dirichlet, value: 1000}
    x+: {type: radiation, emissivity: 0.8, T_inf: "300 + 600*y"}
    default: {type: neumann, flux: 0}
  t_end: steady
