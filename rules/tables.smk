# Per-study tables: a row per run with its error norms, the convergence table and the
# study's plot when it has one (one job: they share its imports); the claims table; the standard cases (analysis.studies.standard), a row per case x quantity x run.


rule study_table:
    input:
        run_files,
    output:
        table=report(
            f"{OUT}/tables/{{study}}.csv",
            caption="captions/study_table.rst",
            category="Tables",
            subcategory="{study}",
            labels={"study": "{study}", "table": "runs"},
        ),
        csv=report(
            f"{OUT}/tables/{{study}}_convergence.csv",
            caption="captions/convergence.rst",
            category="Tables",
            subcategory="{study}",
            labels={"study": "{study}", "table": "convergence"},
        ),
        md=f"{OUT}/tables/{{study}}_convergence.md",
    log:
        f"{OUT}/logs/tables/{{study}}.log",
    wildcard_constraints:
        study=_alternatives(UNPLOTTED),
    params:
        settings=study_settings,
        cache="results/reference",
        convergence=lambda wildcards: PLAN.studies[wildcards.study]["convergence"],
    threads: 1
    resources:
        mem_mb=4000,
        runtime=30,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/table.py"


use rule study_table as study_table_and_plot with:
    output:
        table=report(
            f"{OUT}/tables/{{study}}.csv",
            caption="captions/study_table.rst",
            category="Tables",
            subcategory="{study}",
            labels={"study": "{study}", "table": "runs"},
        ),
        csv=report(
            f"{OUT}/tables/{{study}}_convergence.csv",
            caption="captions/convergence.rst",
            category="Tables",
            subcategory="{study}",
            labels={"study": "{study}", "table": "convergence"},
        ),
        md=f"{OUT}/tables/{{study}}_convergence.md",
        png=report(
            f"{OUT}/figures/{{study}}.png",
            caption="captions/study_plot.rst",
            category="Study plots",
            labels={"study": "{study}"},
        ),
        svg=f"{OUT}/figures/{{study}}.svg",
    wildcard_constraints:
        study=_alternatives(PLOTTED),
    params:
        settings=study_settings,
        cache="results/reference",
        convergence=lambda wildcards: PLAN.studies[wildcards.study]["convergence"],
        plot=lambda wildcards: PLAN.studies[wildcards.study]["plot"],


rule claims:
    input:
        tables=claim_tables,
        runs=claim_pair_runs,
    output:
        csv=report(
            f"{OUT}/tables/claims.csv",
            caption="captions/claims.rst",
            category="Claims",
            labels={"table": "claims"},
        ),
        md=f"{OUT}/tables/claims.md",
    log:
        f"{OUT}/logs/claims.log",
    params:
        settings=CLAIMS,
        pairs=claim_pairs(),
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/claims.py"


rule symbol:
    output:
        table=report(
            f"{OUT}/tables/symbol.csv",
            caption="captions/symbol.rst",
            category="Fourier symbols",
            labels={"table": "symbol"},
        ),
        unbiased=f"{OUT}/tables/symbol_unbiased.csv",
        bias=f"{OUT}/figures/symbol_bias.png",
        bias_svg=f"{OUT}/figures/symbol_bias.svg",
        growth=f"{OUT}/figures/symbol_growth.png",
        growth_svg=f"{OUT}/figures/symbol_growth.svg",
        dispersion=f"{OUT}/figures/symbol_dispersion.png",
        dispersion_svg=f"{OUT}/figures/symbol_dispersion.svg",
    log:
        f"{OUT}/logs/symbol.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        settings=SYMBOL,
    priority: SYMBOL_PRIORITY
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/symbol.py"


rule maps:
    input:
        COMPILED,
    output:
        error=report(
            f"{OUT}/tables/error_map.csv",
            caption="captions/maps.rst",
            category="Error and stability maps",
            labels={"table": "error_map"},
        ),
        fit=f"{OUT}/tables/truncation_fit.csv",
        stability=f"{OUT}/tables/stability_map.csv",
        error_png=f"{OUT}/figures/error_maps.png",
        error_svg=f"{OUT}/figures/error_maps.svg",
        stability_png=f"{OUT}/figures/stability_map.png",
        stability_svg=f"{OUT}/figures/stability_map.svg",
    log:
        f"{OUT}/logs/maps.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        settings=MAPS,
    priority: INDEPENDENT_PRIORITY
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/maps.py"


rule symbol_runs:
    input:
        symbol=f"{OUT}/tables/symbol.csv",
        tables=[f"{OUT}/tables/{s}.csv" for s in SELECTED],
    output:
        f"{OUT}/tables/symbol_runs.csv",
    log:
        f"{OUT}/logs/symbol_runs.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/symbol_runs.py"


rule scorecard:
    input:
        convergence=[f"{OUT}/tables/{s}_convergence.csv" for s in SELECTED],
        runs=[
            f"{OUT}/tables/{SCORECARD[source]['study']}.csv"
            for source in ("conservation", "flow")
            if SCORECARD.get(source) and SCORECARD[source]["study"] in SELECTED
        ],
        symbol=f"{OUT}/tables/symbol.csv",
        symbol_runs=f"{OUT}/tables/symbol_runs.csv",
        standard=STANDARD_OUTPUTS[1:2] if STANDARD_CASES else [],
        stability=[p for p in MAPS_OUTPUTS if p.endswith("stability_map.csv")],
    output:
        csv=report(
            f"{OUT}/tables/scorecard.csv",
            caption="captions/scorecard.rst",
            category="Scorecard",
            labels={"table": "scorecard"},
        ),
        md=f"{OUT}/tables/scorecard.md",
    log:
        f"{OUT}/logs/scorecard.log",
    params:
        settings=SCORECARD,
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/scorecard.py"


rule wall_accuracy:
    input:
        COMPILED,
    output:
        csv=report(
            f"{OUT}/tables/wall_accuracy.csv",
            caption="captions/wall_accuracy.rst",
            category="Claims",
            labels={"table": "wall_accuracy"},
        ),
    log:
        f"{OUT}/logs/wall_accuracy.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        entry=DOMAINS.get("wall_accuracy"),
        spec=PLAN.wall_accuracy,
    priority: INDEPENDENT_PRIORITY
    threads: 1
    resources:
        mem_mb=2000,
        runtime=15,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/wall_accuracy.py"


rule standard_check:
    output:
        f"{OUT}/standard_checks/{{case}}.json",
    log:
        f"{OUT}/logs/standard_checks/{{case}}.log",
    params:
        code=CODE_VERSION,  # the solver's code: its runs are redone when it changes
        check=lambda wildcards: STANDARD_CASES[wildcards.case]["check"],
        problem=lambda wildcards: standard_case_problems()[wildcards.case],
        cache="results/reference",
    priority: INDEPENDENT_PRIORITY
    threads: 1
    resources:
        mem_mb=4000,
        runtime=15,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/standard_check.py"


rule standard_cases:
    input:
        runs=standard_case_runs,
        checks=standard_check_files,
    output:
        csv=report(
            f"{OUT}/tables/standard_cases.csv",
            caption="captions/standard_cases.rst",
            category="Standard cases",
            labels={"table": "standard cases"},
        ),
        summary=f"{OUT}/tables/standard_cases_summary.csv",
        md=f"{OUT}/tables/standard_cases.md",
    log:
        f"{OUT}/logs/standard_cases.log",
    params:
        cases=STANDARD_CASES,
    threads: 1
    resources:
        mem_mb=4000,
        runtime=10,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/standard_cases.py"
