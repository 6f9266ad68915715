# The self-contained HTML report (figures embedded). Run `snakemake --report
# results/snakemake-report.html` afterwards for Snakemake's own report of the outputs.


rule report:
    input:
        tables=[f"{OUT}/tables/{s}.csv" for s in SELECTED],
        convergence=[f"{OUT}/tables/{s}_convergence.csv" for s in SELECTED],
        plots=[
            f"{OUT}/figures/{s}.png"
            for s in SELECTED
            if PLAN.studies[s]["plot"]["kind"] != "none"
        ],
        paper_figures=[f"{OUT}/figures/{f}.png" for f in PAPER_FIGURES],
        claims=[f"{OUT}/tables/claims.csv"] if any(True for _ in _claim_cases()) else [],
        bench=BENCH_OUTPUTS if BENCHMARK != "none" else [],
        standard=STANDARD_OUTPUTS[:2] if STANDARD_CASES else [],
        standard_precision=[STANDARD_PRECISION["table"]] + STANDARD_PRECISION["png"]
        if STANDARD_CASES
        else [],
        domain_figures=[f"{OUT}/figures/{f}.png" for f in DOMAIN_FIGURES],
        moving_figures=[f"{OUT}/figures/moving_{s}.png" for s in MOVING_STUDIES],
        peclet=PECLET_OUTPUTS[1:3],
        pair_rules=NONLINEAR_OUTPUTS["pair_rules"][1:3],
        stefan=NONLINEAR_OUTPUTS["stefan"][:2],
        symbol=[p for p in SYMBOL_OUTPUTS if not p.endswith(".svg")],
        scorecard=SCORECARD_OUTPUTS[:1],
        maps=[p for p in MAPS_OUTPUTS if not p.endswith(".svg")],
        wall_accuracy=[f"{OUT}/tables/wall_accuracy.csv"] if WALL_ACCURACY else [],
    output:
        f"{OUT}/report.html",
    log:
        f"{OUT}/logs/report.log",
    params:
        title=config["title"],
        studies={s: PLAN.studies[s] for s in SELECTED},
        problems=report_problems(),
        paper_figures=PAPER_FIGURES,
        notes=[],
        claims=CLAIMS,
        standard_cases=STANDARD_CASES,
        domains={**DOMAINS, "studies": DOMAIN_STUDIES, "figures": DOMAIN_FIGURES},
        moving={"studies": MOVING_STUDIES},
        nonlinear=config["nonlinear"],
        # the config files the report names: the default, then the --configfile ones
        configfiles=[DEFAULT_CONFIG] + [
            str(f) for f in workflow.overwrite_configfiles
            if os.path.realpath(f) != os.path.realpath(DEFAULT_CONFIG)
        ],
        user_configfiles=[
            str(f) for f in workflow.overwrite_configfiles
            if os.path.realpath(f) != os.path.realpath(DEFAULT_CONFIG)
        ],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/report.py"


# Benchmarks (analysis.bench.cases): `snakemake -c2 results/tables/bench.csv`, and in the report
# when the config sets `benchmark: quick` or `full`. The threaded cases hold both cores
# (nothing else may run beside them: they are wall-clock times of 1 and 2 threads); the
# serial ones, one process at a time, run beside other jobs as every run job does.
rule bench_part:
    output:
        f"{OUT}/tables/bench_parts/{{part}}.csv",
    log:
        f"{OUT}/logs/bench_{{part}}.log",
    params:
        quick=["--quick"] if config["benchmark"] != "full" else [],
        code=CODE_VERSION,  # the solver's code: it is timed again when it changes
    wildcard_constraints:
        part="threaded|serial",
    priority: INDEPENDENT_PRIORITY
    threads: lambda wildcards: 2 if wildcards.part == "threaded" else 1
    resources:
        mem_mb=16000,
        runtime=60,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/bench.py"


rule bench:
    input:
        threaded=f"{OUT}/tables/bench_parts/threaded.csv",
        serial=f"{OUT}/tables/bench_parts/serial.csv",
    output:
        table=f"{OUT}/tables/bench.csv",
        scaling=report(f"{OUT}/figures/bench_scaling.png", caption="captions/bench.rst",
                       category="Performance"),
        work_precision=report(f"{OUT}/figures/bench_work_precision.png",
                              caption="captions/bench.rst", category="Performance"),
        roofline=report(f"{OUT}/figures/bench_roofline.png", caption="captions/bench.rst",
                        category="Performance"),
    log:
        f"{OUT}/logs/bench.log",
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/bench.py"
