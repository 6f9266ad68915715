# Figures (PNG and SVG): the paper's figures 1-5, the figures of shapes (domains.figures);
# a study's plot is made with its table (rules/tables.smk). Cheap, run locally.


rule paper_figure:
    input:
        runs=paper_figure_inputs,
        # the runs of the study's other maps (kind sph_2d): figures 3 and 4 share their
        # colour scales, so that they can be compared
        peers=lambda wildcards: [
            f"{OUT}/runs/{other['study']}/{run_id}.npz"
            for name, other in PAPER_FIGURES.items()
            if config["paper_figures"][wildcards.fig]["kind"] == "sph_2d"
            and name != wildcards.fig
            and other["kind"] == "sph_2d"
            and other["study"] == config["paper_figures"][wildcards.fig]["study"]
            for run_id in other["runs"]
        ],
    output:
        png=report(
            f"{OUT}/figures/{{fig}}.png",
            caption="captions/paper_figure.rst",
            category="Paper figures",
            labels={"figure": "{fig}"},
        ),
        svg=f"{OUT}/figures/{{fig}}.svg",
    log:
        f"{OUT}/logs/figures/{{fig}}.log",
    params:
        entry=lambda wildcards: config["paper_figures"][wildcards.fig],
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/paper_figure.py"


# A figure of a 2D shape (domains.figures): its particles and ghosts, or per-operator error
# maps. It runs its own small SPH runs (analysis.figures.domains), a few seconds.
rule domain_figure:
    output:
        png=report(
            f"{OUT}/figures/{{domfig}}.png",
            caption="captions/domain_figure.rst",
            category="Domains beyond boxes",
            labels={"figure": "{domfig}"},
        ),
        svg=f"{OUT}/figures/{{domfig}}.svg",
    log:
        f"{OUT}/logs/figures/{{domfig}}.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        entry=lambda wildcards: DOMAINS["figures"][wildcards.domfig],
        spec=lambda wildcards: PLAN.domain_figures[wildcards.domfig],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/domain_figure.py"


# The figure of a study of moving particles (moving.studies): one run's particles at its stored
# times coloured by temperature, and each method's error against time (analysis.figures.motion).
rule moving_figure:
    input:
        runs=run_files,
    output:
        png=report(
            f"{OUT}/figures/moving_{{study}}.png",
            caption="captions/moving_figure.rst",
            category="Moving particles",
            labels={"figure": "{study}"},
        ),
        svg=f"{OUT}/figures/moving_{{study}}.svg",
    log:
        f"{OUT}/logs/figures/moving_{{study}}.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        reference=lambda wildcards: PLAN.studies[wildcards.study]["reference"],
        options=lambda wildcards: PLAN.studies[wildcards.study]["reference_options"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/moving_figure.py"


# SPH against the Eulerian solvers across Péclet numbers (peclet:, analysis.studies.peclet):
# its own SPH runs and grid solves, a few tens of seconds.
rule peclet:
    output:
        table=report(
            f"{OUT}/tables/peclet.csv",
            caption="captions/peclet.rst",
            category="Moving particles",
            labels={"table": "peclet"},
        ),
        verdicts=f"{OUT}/tables/peclet_verdicts.csv",
        png=f"{OUT}/figures/peclet.png",
        svg=f"{OUT}/figures/peclet.svg",
    log:
        f"{OUT}/logs/peclet.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        settings=config["peclet"],
        problem=lambda wildcards: PLAN.problems[config["peclet"]["problem"]],
    threads: 1
    resources:
        mem_mb=4000,
        runtime=20,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/peclet.py"


# The standard cases' work precision (analysis.studies.precision): per case the largest
# error over the tabulated values divided by its tolerance against the unknowns, a line
# per SPH configuration and per reference family; the cheapest passing run per family.
rule standard_precision:
    input:
        summary=STANDARD_OUTPUTS[1],
    output:
        table=report(
            STANDARD_PRECISION["table"],
            caption="captions/standard_precision.rst",
            category="Standard cases",
            labels={"table": "work precision"},
        ),
        png=STANDARD_PRECISION["png"],
        svg=STANDARD_PRECISION["svg"],
    log:
        f"{OUT}/logs/figures/standard_precision.log",
    params:
        cases=list(STANDARD_CASES),
    threads: 1
    resources:
        mem_mb=1500,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/standard_precision.py"


# The pair conductivity rules on a conductivity of T (nonlinear:, analysis.studies.pair_rules):
# its own runs, every operator x rule x beta x nx on the slab and the manufactured transient.
rule pair_rules:
    output:
        table=report(
            NONLINEAR_PATHS["pair_rules"][0],
            caption="captions/pair_rules.rst",
            category="Nonlinear conduction",
            labels={"table": "pair rules"},
        ),
        orders=NONLINEAR_PATHS["pair_rules"][1],
        png=NONLINEAR_PATHS["pair_rules"][2],
        svg=NONLINEAR_PATHS["pair_rules"][3],
    log:
        f"{OUT}/logs/pair_rules.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        settings=config["nonlinear"],
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/pair_rules.py"


# The enthalpy method's melting front against Neumann's solution (nonlinear: stefan:,
# analysis.studies.stefan): its own runs, per operator, initial solid temperature, St and nx.
rule stefan:
    output:
        table=report(
            NONLINEAR_PATHS["stefan"][0],
            caption="captions/stefan.rst",
            category="Nonlinear conduction",
            labels={"table": "stefan"},
        ),
        png=NONLINEAR_PATHS["stefan"][1],
        svg=NONLINEAR_PATHS["stefan"][2],
    log:
        f"{OUT}/logs/stefan.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        settings=config["nonlinear"].get("stefan", {}),
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/stefan.py"
