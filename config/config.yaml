# The default studies of the SPH diffusion study (docs/workflow-config.md). `snakemake -c2`
# builds them all; `snakemake -c2 --configfile mine.yaml` adds (or, with `only: [...]`,
# selects) studies; with `only:` it builds only the extras below (benchmark, maps, symbol,
# scorecard, ...) that mine.yaml sets itself or whose studies it selects. The schema (config/schema.yaml) lists every key and its default.
#
# A study: `problem` (the built-in catalogue, sph/problem/problems.yaml, or `problems:` here),
# `reference` (analytic, fd, fem), `fixed` run-spec keys, a `sweep` (Cartesian product, one run each) and/or
# explicit `runs`. Write 5.0e-5, not 5e-5 (YAML 1.1 reads the latter as a string; the
# workflow converts it anyway).

title: "SPH diffusion operator study: Nait El Kaid & Mangoub, as printed and done right"
problem_catalogue: builtin
benchmark: quick   # none | quick | full: analysis.bench.cases tables, figures and the report's performance section

studies:
  # -- the paper's cases ----------------------------------------------------------------
  paper_1d:
    description: >-
      The paper's 1D bar (figs. 1-2): nx = 50, dt = 0.001, 1000 steps, Laplace and gradient
      operators with the paper's phantom particles and with mirror ghosts; errors against
      the exact solution and against finite differences on the paper's 50-cell grid.
    problem: paper_1d
    also_against: [fd]
    also_options: {fd: {nx: 50}}
    fixed: {nx: 50, dt: 0.001, kernel: cubic_spline, h_factor: 1.2, integrator: heun,
            output_times: [0.1, 0.25, 0.5, 0.75]}
    sweep: {ghosts: [phantom, mirror], operator: [laplace, gradient]}
    plot: {kind: none}

  paper_2d_as_printed:
    description: >-
      The paper's 2D plate as printed: phantom particles, dt = 5e-5 (1000 steps),
      cubic spline, h = 1.2 dx; nx from 10 to 160 with the Laplace and the gradient
      operator; the small case '100 real particles and 40 phantoms' (nx = 10, one phantom
      layer); and eq. (24) as printed at nx = 40.
    problem: paper_2d
    fixed: {dt: 5.0e-5, ghosts: phantom, integrator: heun, kernel: cubic_spline, h_factor: 1.2}
    sweep: {nx: [10, 20, 40, 80, 160], operator: [laplace, gradient]}
    runs:
      - {id: small_laplace, nx: 10, ghost_layers: 1, operator: laplace}
      - {id: small_gradient, nx: 10, ghost_layers: 1, operator: gradient}
      - {id: eq24_laplace, nx: 40, operator: laplace, integrator: as_printed}
      - {id: eq24_gradient, nx: 40, operator: gradient, integrator: as_printed}
    plot: {kind: convergence, hue: [operator]}

  paper_2d_mirror:
    description: >-
      The paper's 2D plate done right: mirror (antisymmetric) ghosts instead of phantoms,
      otherwise as printed (dt = 5e-5, 1000 steps, cubic spline, h = 1.2 dx).
    problem: paper_2d
    fixed: {dt: 5.0e-5, ghosts: mirror, integrator: heun, kernel: cubic_spline, h_factor: 1.2}
    sweep: {nx: [10, 20, 40, 80, 160], operator: [laplace, gradient]}
    plot: {kind: convergence, hue: [operator]}

  # -- operator x kernel convergence --------------------------------------------------------
  plate_operators:
    description: >-
      Convergence on the paper's plate (discontinuous start, corner singularities): every
      operator and kernel, mirror ghosts, dt = auto (0.9 x the stability limit), heun.
    problem: paper_2d
    fixed: {dt: auto, ghosts: mirror, integrator: heun, h_factor: 1.2}
    sweep:
      nx: [10, 20, 40, 80, 160]
      operator: [laplace_naive, laplace, gradient, corrected]
      kernel: [cubic_spline, quintic_spline, wendland_c2, wendland_c4, gaussian, muller]
    plot: {kind: convergence, hue: [operator], facet: kernel}

  mode_operators:
    description: >-
      Convergence on the smooth mode sin(pi x) sin(pi y): every operator and kernel,
      mirror ghosts, dt = auto, heun.
    problem: mode_2d
    fixed: {dt: auto, ghosts: mirror, integrator: heun, h_factor: 1.2}
    sweep:
      nx: [10, 20, 40, 80, 160]
      operator: [laplace_naive, laplace, gradient, corrected]
      kernel: [cubic_spline, quintic_spline, wendland_c2, wendland_c4, gaussian, muller]
    plot: {kind: convergence, hue: [operator], facet: kernel}

  # -- disorder, smoothing length, 3D, heterogeneous material --------------------------
  jitter:
    description: >-
      Disordered particles: uniform jitter of 0 to 0.2 dx (seed 0) on the smooth mode,
      every operator, cubic spline, mirror ghosts, dt = auto.
    problem: mode_2d
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2, seed: 0}
    sweep:
      nx: [20, 40, 80]
      jitter: [0.0, 0.05, 0.1, 0.2]
      operator: [laplace_naive, laplace, gradient, corrected]
    plot: {kind: parameter, x: jitter, hue: [operator], facet: nx, logx: false}

  h_factor:
    description: >-
      Smoothing length h = 1.0 to 2.0 dx on the smooth mode, cubic spline, mirror ghosts,
      dt = auto: the lattice bias of the Laplace and gradient operators depends on h / dx.
    problem: mode_2d
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline}
    sweep:
      nx: [20, 40, 80]
      h_factor: [1.0, 1.2, 1.5, 2.0]
      operator: [laplace, gradient, corrected]
    plot: {kind: parameter, x: h_factor, hue: [operator], facet: nx, logx: false}

  cube_3d:
    description: >-
      The unit cube, single mode: Laplace, gradient and corrected operators, cubic spline,
      mirror ghosts, dt = auto.
    problem: cube_3d
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2}
    sweep: {nx: [10, 20, 40], operator: [laplace, gradient, corrected]}
    plot: {kind: convergence, hue: [operator]}

  two_material_bar:
    description: >-
      A bar of two material regions (k = 1 | 4, eq. 15) to the steady state, against its
      exact series; the gradient and corrected operators, mirror ghosts. A pair across the
      interface takes the series conductance of its segment, so the piecewise-linear
      steady state is exact at every nx (errors at the level of the transient left at
      t = 1, no order to fit); the same jump written as where() in conductivity takes the
      harmonic mean of the pair's ends and is first order (1.04).
    problem: two_material_bar
    reference: analytic
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2}
    sweep: {nx: [10, 20, 40, 80, 160], operator: [gradient, corrected]}
    plot: {kind: convergence, hue: [operator]}

  two_layer_slab:
    description: >-
      The transient of a slab of two layers (k 1 | 10, rho C 1 | 4) against its exact
      eigenfunction series, the interface at x = 0.7 cutting each cell 0.2 dx beyond its
      particle at every nx (nx = 10 m + 1): corrected and gradient, rk4, mirror ghosts.
      The cut cells hold the volume-weighted rho C of their contents.
    problem: two_layer_slab
    reference: analytic
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2, integrator: rk4}
    sweep: {nx: [11, 21, 41, 81, 161], operator: [gradient, corrected]}
    plot: {kind: convergence, hue: [operator]}

  # -- conservation and time integration ----------------------------------------------
  insulated_heat:
    description: >-
      Heat balance on the insulated square: the relative change of sum V u over the run
      for every operator, on the lattice and jittered by 0.1 dx.
    problem: insulated_2d
    fixed: {dt: auto, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2}
    sweep: {nx: [10, 20, 40], jitter: [0.0, 0.1], operator: [laplace_naive, laplace, gradient, corrected]}
    plot: {kind: heat, x: nx, hue: [operator], facet: jitter, logx: true}

  integrators:
    description: >-
      Time integrators on the smooth mode (nx = 20, gradient operator, cubic spline): the
      error against the exact solution of the semi-discrete system (the time error alone)
      against dt, including eq. (24) as printed.
    problem: mode_2d
    semidiscrete: true
    fixed: {nx: 20, operator: gradient, ghosts: mirror, kernel: cubic_spline, h_factor: 1.2}
    sweep:
      integrator: [euler, heun, as_printed, rk4, crank_nicolson]
      dt: [0.001, 0.0005, 0.00025, 0.000125]
    convergence: {variable: dt, norm: l2_rel_semi, fit_norms: [l2_rel_semi, linf_semi]}
    plot: {kind: time, hue: [integrator], slopes: [1, 2, 4]}

  # -- standard cases (the report's Standard cases; analysis/studies/standard.py) ------------------
  iso10211_case1:
    description: >-
      ISO 10211 test reference case 1 (steady, k = 1, u = 20 on y = 2, 0 on x = 0 and y = 0,
      x = 1 adiabatic): the 28 temperatures of the standard against its series, the
      consistent operators with two kernels, and laplace_naive (inconsistent) once for
      contrast; field errors against finite differences (160 x 320 cells).
    problem: iso10211_case1
    reference: fd
    reference_options: {nx: 160}
    fixed: {ghosts: mirror, h_factor: 1.2}
    sweep:
      nx: [8, 16, 32]
      operator: [laplace, gradient, corrected]
      kernel: [cubic_spline, wendland_c2]
    runs:
      - {nx: 16, operator: laplace_naive, kernel: cubic_spline}
    plot: {kind: convergence, hue: [operator], facet: kernel}

  iso10211_case2:
    description: >-
      ISO 10211 test reference case 2 (a steady composite: concrete, wood, an aluminium
      section and insulation between convective faces): the temperatures at A to I and the
      heat flow through the interior face. Only the operators the registry allows for a
      varying conductivity; dx = 0.5 mm (nx = 1000, the coarsest lattice on the material
      interfaces) with two kernels, 0.25 mm with corrected and the cubic spline; and
      corrected graded towards G (finest dx / 4, grading 1.5) with cell faces on every
      planar interface (resolution.planes) at nx = 800, 1000, 1200. Field errors against
      finite differences on the 0.5 mm grid.
    problem: iso10211_case2
    reference: fd
    reference_options: {nx: 1000}
    fixed: {ghosts: mirror, h_factor: 1.2}
    sweep:
      nx: [1000]
      operator: [gradient, corrected, brookshaw_tensor]
      kernel: [cubic_spline, wendland_c2]
    runs:
      - {nx: 2000, operator: corrected, kernel: cubic_spline}
      - &graded_g
        nx: 800
        operator: corrected
        kernel: cubic_spline
        resolution:
          points: [[0.015, 0.0365]]
          finest: 0.25
          grading: 1.5
          planes: {x: [0.0015, 0.015], y: [0.0015, 0.035, 0.0365, 0.0415]}
      - {<<: *graded_g, nx: 1000}
      - {<<: *graded_g, nx: 1200}
    plot: {kind: none}

  iso10211_case3:
    description: >-
      ISO 10211 test reference case 3 (3D, a building corner whose floor slab pierces the
      insulation to a balcony, three environments through surface resistances): the heat
      flows to the exterior and from each room and each room's lowest surface temperature,
      corrected at nx = 52 (dx = 25 mm, the 50 mm layers two spacings thick), generalised
      mirror, cubic spline. Field errors against P2 finite elements at h = 0.1 m, on a mesh
      whose element faces follow the external leaves and the insulation (the problem's
      domain lists them as members; docs/results.md, case 3).
    problem: iso10211_case3
    reference: fem
    reference_options: {n: 13, order: 2}
    fixed: {ghosts: mirror, h_factor: 1.2, kernel: cubic_spline, operator: corrected}
    sweep:
      nx: [52]
    plot: {kind: none}

  iso10211_case4:
    description: >-
      ISO 10211 test reference case 4 (3D, an iron bar through an insulation layer, convective
      faces): the warmest exterior surface temperature and the heat flow through the exterior
      face, corrected and gradient at nx = 40 and 80 (dx = 25 and 12.5 mm, on the bar's faces),
      generalised mirror, cubic spline; and corrected graded towards the bar's four edges
      (finest dx / 2 within 30 mm of them and of the exterior face, grading 2; a cell face
      on every face of the bar) at nx = 60, 70, 80: the heat flow passes from nx = 60, the
      bar end's temperature not (0.815 C at nx = 80). Field errors against P2 finite
      elements at h = 50 mm (a conforming gmsh mesh, element-wise materials).
    problem: iso10211_case4
    reference: fem
    reference_options: {n: 20}
    fixed: {ghosts: mirror, h_factor: 1.2, kernel: cubic_spline}
    sweep:
      nx: [40, 80]
      operator: [gradient, corrected]
    runs:
      - &graded_bar
        nx: 60
        operator: corrected
        resolution:
          points: [[0.45, 0, 0.475], [0.55, 0, 0.525]]
          finest: 0.5
          band: 0.03
          grading: 2
      - {<<: *graded_bar, nx: 70}
      - {<<: *graded_bar, nx: 80}
    plot: {kind: none}

  nafems_t3:
    description: >-
      NAFEMS T3 (a bar whose end follows 100 sin(pi t / 40) C): the temperature at
      x = 0.08 m at t = 32 s against the published 36.60 C, three operators by resolution;
      field errors against finite differences (400 cells).
    problem: nafems_t3
    reference: fd
    reference_options: {nx: 400}
    fixed: {ghosts: mirror, h_factor: 1.2, kernel: cubic_spline}
    sweep:
      nx: [10, 20, 40, 80]
      operator: [laplace, gradient, corrected]
    plot: {kind: convergence, hue: [operator]}

  nafems_t4:
    description: >-
      NAFEMS T4 (steady plate, u = 100 on y = 0, convective x = 0.6 and y = 1): the
      temperature at E = (0.6, 0.2) against the published 18.25 C, the consistent operators
      with two kernels, and laplace_naive (inconsistent) once for contrast; field errors
      against finite differences (120 x 200 cells).
    problem: nafems_t4
    reference: fd
    reference_options: {nx: 120}
    fixed: {ghosts: mirror, h_factor: 1.2}
    sweep:
      nx: [12, 24, 48]
      operator: [laplace, gradient, corrected]
      kernel: [cubic_spline, wendland_c2]
    runs:
      - {nx: 24, operator: laplace_naive, kernel: cubic_spline}
    plot: {kind: convergence, hue: [operator], facet: kernel}

  # -- nonlinear conduction (the report's "Nonlinear conduction"; nonlinear: below) ---------
  radiating_plate:
    description: >-
      A plate held at 1000 K on one side and radiating from the opposite one to surroundings
      whose temperature varies along the wall, steady (Newton's method), against P2 finite
      elements at 32 elements a side (Newton on the weak form): gradient and corrected,
      cubic spline, mirror ghosts.
    problem: radiating_plate
    reference: fem
    reference_options: {n: 32, order: 2}
    fixed: {kernel: cubic_spline, h_factor: 1.2, ghosts: mirror}
    sweep:
      nx: [20, 40, 80]
      operator: [gradient, corrected]
    plot: {kind: none}

  # -- moving particles (the report's "Moving particles"; moving: and peclet: below) ----------
  # Particles carried by a prescribed flow (docs/moving-particles.md), heun, cubic spline,
  # h = 1.2 dx, dt = auto (the advective limit 0.25 h / max|v| binds); each error taken where
  # the particles stood at each stored time.
  moving_translation:
    description: >-
      The mode sin(2 pi x) cos(2 pi y) carried at (1, -0.5) across the periodic unit square,
      against the shifted exact series: the lattice moves rigidly, so each operator's error
      is its error at rest.
    problem: translated_mode
    fixed: {integrator: heun, kernel: cubic_spline, h_factor: 1.2, output_times: [0, 0.5]}
    sweep:
      nx: [16, 24, 32]
      operator: [laplace, gradient, brookshaw_tensor, corrected]
    plot: {kind: none}

  moving_shear:
    description: >-
      A Gaussian pulse in the linear shear v = (1.5 y, 0) between insulated walls that move
      with it, against its closed form: the lattice is sheared (a lattice again whenever
      1.5 t is a whole number); laplace, gradient, brookshaw_tensor and corrected on the
      lattice and jittered by 0.1 dx.
    problem: shear_pulse
    reference: pulse
    reference_options: {center: [0, 0], width: 0.1}
    fixed: {integrator: heun, kernel: cubic_spline, h_factor: 1.2, seed: 0, output_times: [0, 0.33, 0.67]}
    sweep:
      nx: [32, 48, 64]
      operator: [laplace, gradient, brookshaw_tensor, corrected]
      jitter: [0.0, 0.1]
    plot: {kind: none}

  moving_rotation:
    description: >-
      A Gaussian pulse at (0.5, 0) in a disk of radius 1.5 turning as a solid body, against
      its closed form: the clipped lattice turns rigidly, its mirror ghosts rebuilt from the
      particles at every stage.
    problem: rotating_pulse
    reference: pulse
    reference_options: {center: [0.5, 0], width: 0.1}
    fixed: {integrator: heun, kernel: cubic_spline, h_factor: 1.2, output_times: [0, 0.5]}
    sweep:
      nx: [36, 54, 72]
      operator: [gradient, corrected]
    plot: {kind: none}

  moving_taylor_green:
    description: >-
      A blob on the stagnation point of the Taylor-Green cells (Peclet number 100), drawn out
      along the separatrices, where the particles pile up: laplace, gradient, brookshaw_tensor
      and corrected with four kernels, without and with Fickian shifting, against the
      spectral reference.
    problem: taylor_green
    reference: spectral
    fixed: {integrator: heun, h_factor: 1.2, output_times: [0, 0.25, 0.5, 0.75]}
    sweep:
      nx: [16, 24, 32]
      operator: [laplace, gradient, brookshaw_tensor, corrected]
      kernel: [cubic_spline, quintic_spline, wendland_c2, wendland_c4]
      shifting: [none, lind]
    plot: {kind: none}

  # -- domains beyond boxes (the report's "Domains beyond boxes"; domains: below) --------------
  # The consistent operators x wall treatment (the generalised mirror, wall particles) x
  # particle distribution: the clipped lattice, the lattice jittered by 0.1 dx (seed 0), and
  # the relaxed particles (a study of their own: a sweep's jitter would jitter them too);
  # laplace and laplace_naive once each (mirror, lattice) for contrast, to keep the added
  # wall time of `snakemake -c2` near 90 s.
  disk_lattice:
    description: >-
      The unit disk's first Bessel mode J0(j01 r), which decays as exp(-j01^2 t), to t = 0.05
      against the exact solution: gradient and corrected with the generalised mirror and with
      wall particles, on the clipped lattice and jittered by 0.1 dx; laplace and laplace_naive
      (inconsistent) with the mirror on the lattice, for contrast. Cubic spline, h = 1.2 dx,
      dt = auto, heun.
    problem: disk_mode
    fixed: {dt: auto, kernel: cubic_spline, h_factor: 1.2, particles: lattice, seed: 0}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
      jitter: [0.0, 0.1]
    runs:
      - {nx: 16, operator: laplace}
      - {nx: 32, operator: laplace}
      - {nx: 64, operator: laplace}
      - {nx: 16, operator: laplace_naive}
      - {nx: 32, operator: laplace_naive}
      - {nx: 64, operator: laplace_naive}
    plot: {kind: convergence, hue: [operator, jitter], facet: ghosts}

  disk_relaxed:
    description: >-
      The disk's Bessel mode as in disk_lattice, on relaxed particles (the clipped lattice
      shifted down its kernel-sum gradient against the wall's mirror): gradient and corrected
      with the generalised mirror and with wall particles.
    problem: disk_mode
    fixed: {dt: auto, kernel: cubic_spline, h_factor: 1.2, particles: relaxed}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
    plot: {kind: convergence, hue: [operator], facet: ghosts}

  annulus_lattice:
    description: >-
      The annulus 0.5 < r < 1 with u = 1 inside and 0 outside, steady, against its exact
      logarithmic profile: gradient and corrected with the generalised mirror and with wall
      particles, on the clipped lattice and jittered by 0.1 dx; laplace and laplace_naive with
      the mirror on the lattice, for contrast. Cubic spline, h = 1.2 dx.
    problem: annulus_steady
    fixed: {kernel: cubic_spline, h_factor: 1.2, particles: lattice, seed: 0}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
      jitter: [0.0, 0.1]
    runs:
      - {nx: 16, operator: laplace}
      - {nx: 32, operator: laplace}
      - {nx: 64, operator: laplace}
      - {nx: 16, operator: laplace_naive}
      - {nx: 32, operator: laplace_naive}
      - {nx: 64, operator: laplace_naive}
    plot: {kind: convergence, hue: [operator, jitter], facet: ghosts}

  annulus_relaxed:
    description: >-
      The annulus' steady state as in annulus_lattice, on relaxed particles: gradient and
      corrected with the generalised mirror and with wall particles.
    problem: annulus_steady
    fixed: {kernel: cubic_spline, h_factor: 1.2, particles: relaxed}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
    plot: {kind: convergence, hue: [operator], facet: ghosts}

  l_corner:
    description: >-
      The L-shape's re-entrant corner (270 degrees), steady, with u = r^(2/3) sin(2 theta / 3)
      on its walls: errors against that exact harmonic solution, and against finite
      elements (P2 on a gmsh mesh of 64 elements per width, suffix _vs_fem).
      Gradient and corrected with the generalised mirror and with wall particles, on the
      clipped lattice; cubic spline, h = 1.2 dx.
    problem: l_corner
    reference: exact
    reference_options:
      u: "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"
    also_against: [fem]
    also_options: {fem: {n: 64}}
    fixed: {kernel: cubic_spline, h_factor: 1.2, particles: lattice}
    sweep:
      nx: [16, 32, 64]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
    convergence: {fit_norms: [l2_rel, l2, linf, l2_vs_fem, linf_vs_fem]}
    plot: {kind: convergence, hue: [operator], facet: ghosts}

  fin_3d:
    description: >-
      A 3D composite of two boxes (a fin on a base plate), its base held at u = 1 and every
      other face convective (h = 2 to 0), steady, against finite elements (P2 on a gmsh mesh
      of 16 elements per unit length): gradient and corrected with the generalised mirror
      and with wall particles, cubic spline, h = 1.2 dx. nx is a multiple of 8, so that the
      lattice's cells end on every face (x = 0.375, 0.625; y, z = 0.25).
    problem: fin_3d
    reference: fem
    reference_options: {n: 16}
    fixed: {kernel: cubic_spline, h_factor: 1.2}
    sweep:
      nx: [16, 24, 32]
      operator: [gradient, corrected]
      ghosts: [mirror, wall]
    plot: {kind: convergence, hue: [operator], facet: ghosts}

  # -- anisotropic conduction (docs/workflow-config.md, "Anisotropic conduction") --
  aniso_mode:
    description: >-
      The rotated Fourier mode cos(2 pi (x + 2 y)) in the periodic unit square under a
      conductivity tensor K = R(angle) diag(1, 1/ratio) R^T: isotropic; ratio 10 at 0, 30 and
      45 degrees; ratio 100 at 30 degrees. The three operators that take a tensor
      (corrected, brookshaw_tensor, two_derivatives), on the lattice and jittered by 0.1 dx,
      cubic spline, h = 1.2 dx, RK4 at 0.9 of the stable step, against the exact decay
      exp(-(k . K k) t). The table's dt_limit is each scheme's largest stable step.
    problem: aniso_mode
    reference: analytic
    fixed: {kernel: cubic_spline, h_factor: 1.2, integrator: rk4}
    sweep:
      conductivity:
        - {principal: [1.0, 1.0], angle: 0}
        - {principal: [1.0, 0.1], angle: 0}
        - {principal: [1.0, 0.1], angle: 30}
        - {principal: [1.0, 0.1], angle: 45}
        - {principal: [1.0, 0.01], angle: 30}
      operator: [corrected, brookshaw_tensor, two_derivatives]
      jitter: [0.0, 0.1]
      nx: [16, 32, 64]
    plot: {kind: convergence, hue: [operator, jitter], facet: conductivity}

  aniso_pulse:
    description: >-
      A Gaussian pulse in the periodic unit square under K = R(30 deg) diag(1, 0.1) R^T, started
      narrow (t0 = 1/392) and run to t = 0.005, against the image sum (reference analytic):
      the three tensor operators on the lattice and jittered by 0.1 dx, cubic spline,
      h = 1.2 dx, RK4. The pulse stays positive, so mp_violations counts the negative
      temperatures each scheme makes.
    problem: aniso_pulse
    reference: analytic
    fixed: {kernel: cubic_spline, h_factor: 1.2, integrator: rk4}
    sweep:
      operator: [corrected, brookshaw_tensor, two_derivatives]
      jitter: [0.0, 0.1]
      nx: [32, 64, 128]
    plot: {kind: convergence, hue: [operator], facet: jitter}

  aniso_linear:
    description: >-
      The steady linear field u = x + 2 y under K = R(30 deg) diag(1, 0.1) R^T with that field
      on every wall of the unit square (reference exact): corrected and brookshaw_tensor with
      mirror ghosts, on the lattice and jittered by 0.1 dx.
    problem: aniso_linear
    reference: exact
    reference_options: {u: "x + 2*y"}
    fixed: {kernel: cubic_spline, h_factor: 1.2, ghosts: mirror}
    sweep:
      operator: [corrected, brookshaw_tensor]
      jitter: [0.0, 0.1]
      nx: [16, 32]
    plot: {kind: none}

paper_figures:
  fig1:
    kind: sph_1d
    study: paper_1d
    runs: [ghosts=phantom_operator=laplace]
    title: "Fig. 1: Laplace SPH method, DT = 0.001, NX = 50, NDT = 1000"
    caption: >-
      Paper figure 1: the 1D bar (lambda = 0.1, v(x) = sin(pi x), assumed) by the Laplace
      SPH method (eq. 22) with phantom particles, nx = 50, dt = 0.001, 1000 steps, at the
      stored times; right: its error against the exact solution.
  fig2:
    kind: reference_1d
    study: paper_1d
    runs: [ghosts=phantom_operator=laplace]
    reference: fd
    reference_options: {nx: 50}
    title: "Fig. 2: finite difference method, NX = 50"
    caption: >-
      Paper figure 2: the same problem by finite differences (py-pde, 50 cells, BDF in
      time) at the SPH particle positions; right: its error against the exact solution.
  fig3:
    kind: sph_2d
    study: paper_2d_as_printed
    runs: [nx=40_operator=gradient]
    title: "Fig. 3: gradient method, nx = ny = 40, dt = 5e-5, 1000 steps"
    caption: >-
      Paper figure 3: the plate at t = 0.05 by the gradient operator (eq. 30 in the
      Brookshaw form) with phantom particles, nx = 40, dt = 5e-5, 1000 steps; right: its
      error against the exact Fourier series.
  fig4:
    kind: sph_2d
    study: paper_2d_as_printed
    runs: [nx=40_operator=laplace]
    title: "Fig. 4: Laplace method, nx = ny = 40, dt = 5e-5, 1000 steps"
    caption: >-
      Paper figure 4: the same by the Laplace operator (eq. 28); right: its error against
      the exact Fourier series.
  fig5:
    kind: exact_2d
    study: paper_2d_as_printed
    runs: [nx=40_operator=gradient, nx=40_operator=laplace]
    labels: [gradient (fig. 3), laplace (fig. 4)]
    title: "Fig. 5: the exact solution in place of Liu's"
    caption: >-
      Paper figure 5 (Liu's result is not available): the exact Fourier-series solution at
      t = 0.05 at the same particles; right: the centre-line profiles of the exact solution
      and of figures 3 and 4.

claims:
  claim1:
    as_printed: {study: paper_1d, match: {operator: laplace, ghosts: phantom}}
    done_right: {study: paper_1d, match: {operator: laplace, ghosts: mirror}}
    norm: l2_rel_vs_fd
    tolerance: 0.02
  claim2:
    as_printed:
      study: paper_2d_as_printed
      match: {nx: 10, ghost_layers: 1}
      compare: {operator: [laplace, gradient]}
    done_right:
      study: paper_2d_mirror
      match: {nx: 10}
      compare: {operator: [laplace, gradient]}
    tolerance: 0.05
  claim3:
    as_printed: {study: paper_2d_as_printed, match: {operator: laplace, ghost_layers: auto, integrator: heun}}
    done_right: {study: paper_2d_mirror, match: {operator: laplace}}
    min_gain: 2.0
    plateau_order: 0.5
  claim4:
    as_printed: {study: paper_2d_as_printed, match: {operator: gradient, ghost_layers: auto, integrator: heun}}
    done_right: {study: paper_2d_mirror, match: {operator: gradient}}
    max_order: 0.25
  claim5:
    as_printed: {study: insulated_heat, match: {operator: laplace}, contrast: {operator: laplace_naive}}
    done_right: {study: insulated_heat, match: {operator: gradient}, contrast: {operator: corrected}}
    tolerance: 1.0e-9
  claim6:
    as_printed: {study: integrators, match: {integrator: as_printed}}
    done_right: {study: integrators, match: {integrator: heun}}
    band: [1.7, 2.3]
  claim7:  # the table of domains.wall_accuracy; done right: the best of its configurations
    as_printed: {study: wall_accuracy, match: {operator: laplace}}
    done_right: {study: wall_accuracy, match: {}}

# The report's "Domains beyond boxes": the orders of the studies on shapes per operator x wall
# treatment x particle distribution, the re-entrant corner against the theory, and figures
# of shapes (results/figures/<name>.png).
# The operator scorecard (analysis.studies.scorecard; results/tables/scorecard.csv, the report's
# Key findings): a row per operator x kernel from these studies, the symbols and the
# standard cases.
scorecard:
  lattice: {study: mode_operators, match: {h_factor: 1.2}}
  jitter: {study: jitter, match: {jitter: 0.1}}
  conservation: {study: insulated_heat}
  flow: {study: moving_taylor_green, match: {shifting: none}}
  symbol: {dim: 2, h_factor: 1.2}
  geometry: [disk_lattice, disk_relaxed, annulus_lattice, annulus_relaxed, l_corner, fin_3d]
  min_order: 1.0

# Error and stability maps (analysis.studies.maps; the report's "Error and stability maps"): the
# smooth mode's error over nx x h / dx, on the lattice and jittered by 0.1 dx, for the
# cubic spline and Wendland C2 and every operator, with the truncation model of Quinlan,
# Basa & Lastiwka (2006) fitted; the periodic lattice's spectrum for every kernel and
# operator, three seeds of jitter.
maps:
  error:
    kernels: [cubic_spline, wendland_c2]
    nxs: [16, 32, 64]
    h_factors: [1.0, 1.2, 1.5, 2.0]
    jitters: [0.0, 0.1]
  stability:
    h_factors: [0.8, 1.0, 1.2, 1.5, 2.0]
    jitters: [0.0, 0.1]
    seeds: [0, 1, 2]
    nx: 12

# The lattice Fourier symbols of every registered operator and kernel (analysis.studies.symbol;
# the report's "Fourier symbols"): 1D to 3D, h / dx from 0.5 to 2.5 by 0.05.
symbol:
  dims: [1, 2, 3]
  h_factor: {start: 0.5, stop: 2.5, step: 0.05}
  dispersion: {kernel: cubic_spline, dim: 2, h_factor: 1.2}

# The report's "Moving particles" (analysis.studies.moving_findings): the studies of particles
# carried by a flow whose errors, orders, heat drift and disorder it states per flow, each
# with its figure (the particles at the stored times, the error over time).
moving:
  studies: [moving_translation, moving_shear, moving_rotation, moving_taylor_green]

# Lagrangian SPH against Eulerian finite differences over Peclet numbers (analysis.studies.peclet):
# the Taylor-Green cells with lambda = U L / Pe, SPH at nx = 32 (1024 particles), py-pde's
# central differences at 16^2, 32^2 and 64^2 cells, all against the spectral reference.
peclet:
  problem: taylor_green
  peclet: [1, 100, 1000]
  nx: 32
  methods:
    - {operator: gradient, integrator: heun}
    - {operator: corrected, integrator: heun, shifting: lind}
  eulerian: {fd: {nx: [16, 32, 64]}}
  reference: {method: spectral, options: {n: 256}}

# The report's "Nonlinear conduction" (rule nonlinear): every pairwise operator x pair rule
# on the steady slab of k = 1 + beta T and on a manufactured transient with k(T) and rho C(T)
# (analysis.studies.pair_rules), and the enthalpy method's melting front against Neumann's
# solution, one-phase and two-phase, with a sharp front and melting over a range of 0.2
# about the melting temperature (analysis.studies.stefan). About five minutes of runs.
nonlinear:
  studies: [radiating_plate]
  operators: [gradient, corrected, brookshaw_tensor]
  pair_conductivity: [harmonic, arithmetic, kirchhoff]
  slab: {beta: [-0.5, 0.5, 2], nx: [10, 20, 40, 80]}
  manufactured: {beta: [-0.5, 0.5, 2], nx: [10, 20, 40], heat_capacity: 0.2, t_end: 0.2, integrator: rk4}
  stefan:
    operators: [gradient, corrected]
    stefan_numbers: [0.1, 1, 10]
    T_0: [0, -0.5]
    mushy_range: [0, 0.2]
    nx: [20, 40, 80, 160]
    default_nx: 40

domains:
  studies: [disk_lattice, disk_relaxed, annulus_lattice, annulus_relaxed, l_corner, fin_3d]
  # claim 7: the error within two spacings of the wall, SPH against P1 and P2 finite
  # elements on the disk's Bessel mode, at equal unknowns and at equal wall time
  wall_accuracy:
    problem: disk_mode
    fixed: {kernel: cubic_spline, h_factor: 1.2, dt: auto}
    nx: [16, 32, 64]
    configs:
      - {operator: corrected, ghosts: mirror, particles: lattice}
      - {operator: corrected, ghosts: mirror, particles: relaxed}
      - {operator: corrected, ghosts: wall, particles: relaxed}
      - {operator: gradient, ghosts: mirror, particles: relaxed}
      - {operator: laplace, ghosts: mirror, particles: lattice}
    fem_orders: [1, 2]
    fem_n: [8, 16, 32, 64]
    band: 2
  corners:
    l_corner: {angle: 270}
  figures:
    shapes_particles:
      kind: particles
      problem: disk_mode
      fixed: {nx: 12}
      caption: >-
        The unit disk at nx = 12 (dx = 1/6): its particles (filled) on the clipped lattice and
        relaxed (columns), with the generalised mirror's ghosts beyond the wall (top; grey
        lines join a few ghosts to their images inside, through their nearest wall points)
        and with wall particles instead (bottom); the wall drawn from the shape's samples.
    shapes_errors_disk:
      kind: error_maps
      problem: disk_mode
      fixed: {nx: 32}
      operators: [laplace, gradient, corrected]
      title: "Disk, Bessel mode at t = 0.05, nx = 32, mirror ghosts, lattice"
      caption: >-
        Where the error sits on the disk: |u - exact| at every particle at t = 0.05 (the
        Bessel mode, nx = 32, generalised mirror, clipped lattice, cubic spline), a panel per
        operator on one log scale. laplace and gradient carry the lattice bias of their
        effective diffusivity: their error follows the mode, largest at the centre. corrected's
        largest errors sit within a spacing of the wall, where the clipped lattice leaves
        particles at any distance from it (down to a few hundredths of dx), above a smaller
        error over the interior.
    shapes_errors_corner:
      kind: error_maps
      problem: l_corner
      reference: exact
      reference_options:
        u: "(x**2 + y**2)**(1/3) * sin(2/3*where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x)))"
      fixed: {nx: 32}
      operators: [gradient, corrected]
      title: "L-shape, r^(2/3) sin(2 theta / 3), steady, nx = 32, mirror ghosts"
      caption: >-
        Where the error sits on the L-shape: |u - exact| at every particle of the steady
        re-entrant corner problem (nx = 32, generalised mirror, clipped lattice), a panel per
        operator on one log scale: the error is largest at the re-entrant corner, where the
        solution's gradient is singular.

# The standard cases judged on their tabulated quantities (analysis.studies.standard.CASES): the
# studies that run each, and reference solvers at the case's probe points (is the set-up
# the standard's?), a solve per size (sizes: the work-precision figures' finite elements);
# cases 2 and 4 also on a graded mesh (the fem option resolution), a family of its own.
standard_cases:
  nafems_t3:
    studies: [nafems_t3]
    check: {method: fem, sizes: {n: [50, 100, 200]}}
  iso10211_case1:
    studies: [iso10211_case1]
    check: {method: fem, sizes: {n: [16, 32, 64]}}
  iso10211_case2:
    studies: [iso10211_case2]
    check:
      - {method: fem, options: {order: 1}, sizes: {n: [250, 500, 1000]}}
      - method: fem
        name: graded
        options:
          order: 1
          # the corners of the aluminium section and the wood, G among them, at 1/32 of h
          resolution:
            points: [[0.0015, 0.0015], [0.015, 0.035], [0.015, 0.0365], [0.015, 0.0415]]
            finest: 0.03125
            grading: 2
        sizes: {n: [50, 100, 200]}
  iso10211_case3:
    studies: [iso10211_case3]
  iso10211_case4:
    studies: [iso10211_case4]
    check:
      - {method: fem, sizes: {n: [10, 20, 40]}}
      - method: fem
        name: graded
        # the bar's exterior end, the probe, at h / 8 within 50 mm
        options: {resolution: {points: [[0.5, 0, 0.5]], finest: 0.125, band: 0.05, grading: 2}}
        sizes: {n: [5, 10, 20]}
  nafems_t4:
    studies: [nafems_t4]
    check: {method: fem, sizes: {n: [15, 30, 60]}}
