# JSON schema of the workflow config (docs/workflow-config.md), checked by
# snakemake.utils.validate before any job runs; the defaults are filled in from here and
# only from here. analysis.workflow.config.make_plan then checks what a schema cannot: known
# problem names, reference methods (reference.METHODS), claims (analysis.studies.claims.CLAIMS),
# run-spec keys, and that every run spec parses.
$schema: "https://json-schema.org/draft/2020-12/schema"
description: SPH heat-conduction study workflow
type: object
additionalProperties: false
required: [studies]

properties:
  title:
    type: string
    default: "SPH diffusion operator study: reproduction of Nait El Kaid & Mangoub"
  results:
    description: >-
      the folder of this config's outputs (runs, tables, figures, report); "" means
      results/ for the default config and results/<name>/ for a config file given with
      --configfile (<name> its file name without .yaml)
    type: string
    default: ""
  problem_catalogue:
    description: >-
      named problems: builtin (the catalogue shipped in sph/problem/problems.yaml), "" for none, or
      a YAML file of name -> problem keys; relative paths are looked up in the working
      directory, then beside the Snakefile
    type: string
    default: builtin
  problems:
    description: problems defined (or overriding the catalogue) in the config itself
    type: object
    default: {}
    additionalProperties: {type: object}
  only:
    description: >-
      build only these studies (default all); set in a config of your own (--configfile,
      --config), also only the extras that config sets itself or whose studies it selects
      (docs/workflow-config.md, "A config of your own")
    type: array
    items: {type: string}
    default: []
  benchmark:
    description: >-
      run analysis.bench.cases (results/tables/bench.csv, bench figures) and give the report a
      performance section: none, quick (about two minutes) or full (about ten); a config of
      your own with only runs none unless it sets this key
    type: string
    enum: [none, quick, full]
    default: none
  run_cache:
    description: >-
      folder of the run cache (a run's result by its spec and the solver's code version,
      analysis.workflow.runcache); null keeps no cache
    type: [string, "null"]
    default: results/cache/runs
  resources:
    description: run jobs' sizes and resources (docs/workflow-config.md)
    type: object
    additionalProperties: false
    default: {}
    properties:
      mem_mb_min: {type: integer, minimum: 100, default: 1000}
      mem_mb_per_pair:
        description: MB per neighbour pair on top of 400 MB; unset, sph.estimate gives the memory
        type: number
        minimum: 0
      runtime_min: {type: integer, minimum: 1, default: 2}
      max_threads: {type: integer, minimum: 1, default: 8}
      small_run_work:
        description: a one-thread run of at most this many pair products is small (packed into chunks)
        type: number
        minimum: 0
        default: 1.0e+10
      chunk_runs:
        description: small runs per chunk job at most
        type: integer
        minimum: 1
        default: 50
      chunk_work:
        description: pair products per chunk job at most (a larger small run is a chunk alone)
        type: number
        minimum: 0
        default: 2.0e+10
  studies:
    type: object
    additionalProperties: {$ref: "#/$defs/study"}
  paper_figures:
    type: object
    default: {}
    additionalProperties: {$ref: "#/$defs/paper_figure"}
  claims:
    description: the paper's claims to judge, claim1 ... (analysis.studies.claims.CLAIMS)
    type: object
    default: {}
    additionalProperties: {$ref: "#/$defs/claim"}
  standard_cases:
    description: >-
      the standard cases to judge (analysis.studies.standard.CASES), each with the studies that run
      it: results/tables/standard_cases.csv, its summary and the report's Standard cases
    type: object
    default: {}
    additionalProperties: {$ref: "#/$defs/standard_case"}
  scorecard:
    description: >-
      the operator scorecard (analysis.studies.scorecard): results/tables/scorecard.csv and .md, a
      row per registered operator x kernel from the studies' tables, the symbols and the
      standard cases, and the report's Key findings; not built when empty (needs symbol);
      a key left out takes analysis.studies.scorecard.DEFAULTS
    type: object
    additionalProperties: false
    default: {}
    properties:
      lattice: {$ref: "#/$defs/score_source", description: the study and rows of the order on the lattice}
      jitter: {$ref: "#/$defs/score_source", description: the study and rows of the order on jittered particles}
      conservation: {$ref: "#/$defs/score_source", description: the study whose runs' heat drift is read}
      flow: {$ref: "#/$defs/score_source", description: the study of particles a flow disorders whose order and heat drift are read}
      symbol:
        type: object
        additionalProperties: false
        properties:
          dim: {enum: [1, 2, 3]}
          h_factor: {type: number, exclusiveMinimum: 0}
      geometry:
        description: studies on shapes; one counts as passed when the operator converges there at order >= min_order
        type: array
        items: {type: string}
      min_order: {type: number}
      norm: {type: string}
  maps:
    description: >-
      error and stability maps (analysis.studies.maps): the smooth mode's error over nx x h / dx x
      jitter per kernel and operator with the fitted truncation-error model, and the
      periodic lattice's largest real eigenvalue over kernel x operator x h / dx x jitter x
      seed: results/tables/error_map.csv, truncation_fit.csv, stability_map.csv, their
      figures and the report's "Error and stability maps"; not built when empty; a key
      left out takes the function's default (analysis.studies.maps)
    type: object
    additionalProperties: false
    default: {}
    properties:
      error:
        type: object
        additionalProperties: false
        properties:
          kernels: {type: array, items: {type: string}, minItems: 1}
          operators: {type: array, items: {type: string}, minItems: 1}
          nxs: {type: array, items: {type: integer, minimum: 2}, minItems: 2}
          h_factors: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
          jitters: {type: array, items: {type: number, minimum: 0}, minItems: 1}
          seed: {type: integer}
      stability:
        type: object
        additionalProperties: false
        properties:
          kernels: {type: array, items: {type: string}, minItems: 1}
          operators: {type: array, items: {type: string}, minItems: 1}
          h_factors: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
          jitters: {type: array, items: {type: number, minimum: 0}, minItems: 1}
          seeds: {type: array, items: {type: integer}, minItems: 1}
          nx: {type: integer, minimum: 4}
  symbol:
    description: >-
      the lattice Fourier symbols of every registered operator and kernel
      (analysis.studies.symbol): results/tables/symbol.csv, symbol_unbiased.csv, the figures
      symbol_bias, symbol_growth, symbol_dispersion and the report's "Fourier symbols";
      not built when empty; a key left out takes analysis.studies.symbol.DEFAULTS
    type: object
    additionalProperties: false
    default: {}
    properties:
      dims:
        type: array
        items: {enum: [1, 2, 3]}
        minItems: 1
      h_factor:
        description: the grid of h / dx, start to stop inclusive
        type: object
        additionalProperties: false
        properties:
          start: {type: number, exclusiveMinimum: 0}
          stop: {type: number, exclusiveMinimum: 0}
          step: {type: number, exclusiveMinimum: 0}
      dispersion:
        description: the kernel, dimension and h / dx of the dispersion figure
        type: object
        additionalProperties: false
        properties:
          kernel: {type: string}
          dim: {enum: [1, 2, 3]}
          h_factor: {type: number, exclusiveMinimum: 0}
  peclet:
    description: >-
      Lagrangian SPH against Eulerian solvers across Péclet numbers
      (analysis.studies.peclet; results/tables/peclet.csv, the report's "Moving particles"):
      a problem with a velocity whose diffusivity is set to U L / Pe for each Pe
    type: object
    additionalProperties: false
    default: {}
    properties:
      problem: {type: string, description: a problem of the catalogue or of problems, with a velocity}
      peclet: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
      nx: {type: integer, minimum: 2, description: the SPH runs' nx}
      methods:
        description: the SPH methods, each a mapping of method keys
        type: array
        items: {type: object}
        minItems: 1
      eulerian:
        description: "solver -> {nx: [...]}: reference methods that pose the advection term"
        type: object
        additionalProperties:
          type: object
          additionalProperties: false
          required: [nx]
          properties:
            nx: {type: array, items: {type: integer, minimum: 2}, minItems: 1}
      reference:
        type: object
        additionalProperties: false
        required: [method]
        properties:
          method: {type: string}
          options: {type: object, default: {}}
  nonlinear:
    description: >-
      the report's "Nonlinear conduction" (rule nonlinear): the pair conductivity rules on a
      conductivity of T (analysis.studies.pair_rules; results/tables/pair_rules.csv) and the
      enthalpy method's melting front against Neumann's solution (analysis.studies.stefan;
      results/tables/stefan.csv)
    type: object
    additionalProperties: false
    default: {}
    dependentRequired:
      operators: [pair_conductivity, slab, manufactured]
      pair_conductivity: [operators]
      slab: [operators]
      manufactured: [operators]
    properties:
      studies:
        description: studies of nonlinear problems (e.g. radiation walls) the section links to
        type: array
        items: {type: string}
        default: []
      operators:
        description: the pairwise operators run on the k(T) problems
        type: array
        items: {type: string}
        minItems: 1
      pair_conductivity:
        description: the pair rules compared (method key pair_conductivity)
        type: array
        items: {type: string, enum: [harmonic, arithmetic, kirchhoff]}
        minItems: 1
      slab:
        description: the steady slab k = 1 + beta T between T = 0 and 1, against its closed form
        type: object
        additionalProperties: false
        required: [beta, nx]
        properties:
          beta: {type: array, items: {type: number}, minItems: 1}
          nx: {type: array, items: {type: integer, minimum: 2}, minItems: 1}
      manufactured:
        description: >-
          the transient T = 1 + sin(pi x) e^-t / 2 with k = 1 + beta T, rho C = 1 +
          heat_capacity T and its source, compared at t_end
        type: object
        additionalProperties: false
        required: [beta, nx, heat_capacity, t_end, integrator]
        properties:
          beta: {type: array, items: {type: number}, minItems: 1}
          nx: {type: array, items: {type: integer, minimum: 2}, minItems: 1}
          heat_capacity: {type: number}
          t_end: {type: number, exclusiveMinimum: 0}
          integrator: {type: string}
      stefan:
        description: the melting slab of analysis.studies.stefan against Neumann's solution
        type: object
        additionalProperties: false
        required: [operators, stefan_numbers, T_0, nx, default_nx]
        properties:
          operators: {type: array, items: {type: string}, minItems: 1}
          stefan_numbers: {type: array, items: {type: number, exclusiveMinimum: 0}, minItems: 1}
          T_0:
            description: "the solid's initial temperature: 0, the melting one, for the one-phase problem, below it for the two-phase one"
            type: array
            items: {type: number, maximum: 0}
            minItems: 1
          mushy_range:
            description: >-
              widths w of the melting range [T_m, T_m + w] (0: a sharp front),
              each judged against the sharp front of Neumann's solution
            type: array
            items: {type: number, minimum: 0}
            minItems: 1
            default: [0]
          nx: {type: array, items: {type: integer, minimum: 2}, minItems: 2}
          default_nx: {type: integer, minimum: 2, description: the nx (one of nx) at which the findings state the front error}
  moving:
    description: >-
      the report's "Moving particles": the studies of particles carried by a flow (problems
      with a velocity) whose orders, heat drift and disorder it states per flow
    type: object
    additionalProperties: false
    default: {}
    properties:
      studies:
        description: studies whose convergence tables the section reads (each with a velocity)
        type: array
        items: {type: string}
        default: []
  domains:
    description: >-
      the report's "Domains beyond boxes": the studies on shapes whose orders it states, the
      re-entrant corners whose orders it sets against the theory, and the figures of shapes
      (particles and ghosts, error maps) it shows
    type: object
    additionalProperties: false
    default: {}
    properties:
      studies:
        description: studies whose convergence tables the section reads (each on a shape)
        type: array
        items: {type: string}
        default: []
      corners:
        description: >-
          study -> {angle}: the interior angle in degrees (above 180) of the re-entrant corner
          of the study's problem; the section sets its orders against the theory's pi / angle
          (pointwise) and 2 pi / angle (L2)
        type: object
        default: {}
        additionalProperties:
          type: object
          additionalProperties: false
          required: [angle]
          properties:
            angle: {type: number, exclusiveMinimum: 180, maximum: 360}
      wall_accuracy:
        description: >-
          claim 7's evidence (results/tables/wall_accuracy.csv, analysis.studies.wall_accuracy): on
          a problem on a shape with an exact solution, the error within band equivalent
          spacings of the wall of each SPH configuration at each nx and of P1 and P2 finite
          elements at each n, with their unknowns and wall times
        type: object
        additionalProperties: false
        required: [problem, nx, configs, fem_n]
        properties:
          problem: {type: string, description: a problem on a shape with an analytic solution}
          fixed: {type: object, default: {}, description: run-spec keys of every SPH run}
          nx: {type: array, items: {type: integer, minimum: 2}, minItems: 2}
          configs:
            description: the SPH configurations, each a mapping of run-spec keys
            type: array
            items: {type: object}
            minItems: 1
          fem_orders:
            type: array
            items: {enum: [1, 2]}
            default: [1, 2]
          fem_n:
            description: elements per length of the bounding box's axis 0 (reference.fem's n)
            type: array
            items: {type: integer, minimum: 2}
            minItems: 2
          band:
            description: the width of the wall band, in equivalent spacings (|domain| / N)^(1/dim)
            type: number
            exclusiveMinimum: 0
            default: 2
      figures:
        description: figure name -> a figure of a 2D shape (results/figures/<name>.png)
        type: object
        default: {}
        additionalProperties: {$ref: "#/$defs/domain_figure"}

$defs:
  domain_figure:
    type: object
    additionalProperties: false
    required: [kind, problem]
    properties:
      kind:
        description: >-
          particles: the particles and ghosts per distribution x wall treatment; error_maps:
          |u - reference| per particle, a panel per operator
        enum: [particles, error_maps]
      problem: {type: string, description: a name of the problem catalogue or of problems (2D)}
      fixed: {type: object, default: {}, description: run-spec keys over the problem (nx, kernel, ...)}
      operators: {type: array, items: {type: string}, minItems: 1, default: [gradient, corrected]}
      distributions: {type: array, items: {type: string}, minItems: 1, default: [lattice, relaxed]}
      treatments: {type: array, items: {type: string}, minItems: 1, default: [mirror, wall]}
      reference:
        description: error_maps, the solution the errors are taken against (as a study's reference)
        type: string
        default: analytic
      reference_options: {type: object, default: {}}
      title: {type: string, default: ""}
      caption: {type: string, default: ""}

  study:
    type: object
    additionalProperties: false
    required: [problem]
    properties:
      description: {type: string, default: ""}
      problem: {type: string, description: a name of the problem catalogue or of problems}
      reference:
        description: >-
          a method of reference.solve (reference.METHODS), or exact: the closed form given as
          reference_options {u: <expression of x, y, z, t>} (analysis.measure.references)
        type: string
        default: analytic
      reference_options:
        description: resolution options passed to reference.solve (for exact, u)
        type: object
        default: {}
      also_against:
        description: further references; adds the norms with suffix _vs_<method>
        type: array
        items: {type: string}
        default: []
      also_options:
        description: "options per further reference, e.g. {fd: {nx: 50}}"
        type: object
        default: {}
      semidiscrete:
        description: add the norms against the exact solution of the run's own ODE (suffix _semi)
        type: boolean
        default: false
      fixed:
        description: run-spec keys shared by every run (docs/run-spec.md; dotted keys allowed)
        type: object
        default: {}
      sweep:
        description: key -> list of values; the Cartesian product gives one run each
        type: object
        default: {}
        additionalProperties: {type: array, minItems: 1}
      runs:
        description: explicit runs, each a mapping of run-spec keys over fixed (optional id)
        type: array
        default: []
        items: {type: object}
      convergence:
        type: object
        additionalProperties: false
        default: {}
        properties:
          variable: {enum: [nx, dt], default: nx}
          norm: {type: string, default: l2_rel}
          fit_norms:
            type: array
            items: {type: string}
            default: [l2_rel, linf]
      plot:
        type: object
        additionalProperties: false
        default: {}
        properties:
          kind: {enum: [convergence, parameter, time, heat, none], default: convergence}
          x: {type: string}
          y: {type: string}
          hue: {type: array, items: {type: string}, default: [operator]}
          facet: {type: string}
          logx: {type: boolean}
          logy: {type: boolean}
          sharey: {type: boolean, default: true}
          slopes: {type: array, items: {type: number}, default: [1, 2]}

  standard_case:
    type: object
    additionalProperties: false
    required: [studies]
    properties:
      studies:
        description: the studies whose runs are judged on the case's tabulated quantities
        type: array
        items: {type: string}
        minItems: 1
      check:
        description: >-
          a reference solver evaluated at the case's probe points beside the runs (is the
          set-up itself the standard's?), or a list of them (each a family of its own in the
          work precision, e.g. finite elements on a uniform and on a graded mesh); no heat
          flows
        # if/then/else, not oneOf: a mistake is reported by the branch its type takes, and
        # only that branch fills in defaults
        if: {type: array}
        then: {items: {$ref: "#/$defs/reference_check"}, minItems: 1}
        else: {$ref: "#/$defs/reference_check"}

  reference_check:
    type: object
    additionalProperties: false
    required: [method]
    properties:
      method: {type: string, description: a method of reference.solve (reference.METHODS)}
      name:
        description: >-
          the check's label in the tables beside its method, in place of its options that
          are mappings or lists (fem's resolution): fem (graded, n = 50, order = 1)
        type: string
        pattern: "^[^(),=\\s]([^(),=]*[^(),=\\s])?$"
      options: {type: object, default: {}, description: its resolution options}
      sizes:
        description: >-
          a solve per size: the method's resolution option (n for fem, nx for fd) and
          its values, e.g. {n: [20, 40, 80]}, each solve with the other options; the
          option is then not in options
        type: object
        minProperties: 1
        maxProperties: 1
        propertyNames: {enum: [n, nx]}
        additionalProperties:
          type: array
          items: {type: integer, minimum: 1}
          minItems: 1
          uniqueItems: true

  paper_figure:
    type: object
    additionalProperties: false
    required: [kind, study, runs]
    properties:
      kind: {enum: [sph_1d, reference_1d, sph_2d, exact_2d]}
      study: {type: string}
      runs: {type: array, items: {type: string}, minItems: 1}
      labels: {type: array, items: {type: string}, default: []}
      reference: {type: string, default: fd}
      reference_options: {type: object, default: {}}
      title: {type: string, default: ""}
      caption: {type: string, default: ""}

  case:
    type: object
    additionalProperties: false
    required: [study]
    properties:
      study: {type: string}
      match: {type: object, default: {}}
      compare:
        description: claim 2, the key and the two values compared (laplace, gradient)
        type: object
      contrast: {type: object, description: claim 5, rows reported for contrast}

  score_source:
    type: object
    additionalProperties: false
    required: [study]
    properties:
      study: {type: string}
      match: {type: object, default: {}}

  claim:
    type: object
    additionalProperties: false
    properties:
      as_printed: {$ref: "#/$defs/case"}
      done_right: {$ref: "#/$defs/case"}
      norm: {type: string}
      tolerance: {type: number, exclusiveMinimum: 0}
      min_gain: {type: number, exclusiveMinimum: 0}
      plateau_order: {type: number}
      max_order: {type: number, exclusiveMinimum: 0}
      band: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
