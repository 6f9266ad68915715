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
        bench=BENCH_OUTPUTS if config["benchmark"] != "none" else [],
        standard=STANDARD_OUTPUTS[:2] if STANDARD_CASES else [],
        domain_figures=[f"{OUT}/figures/{f}.png" for f in DOMAIN_FIGURES],
        symbol=[p for p in SYMBOL_OUTPUTS if not p.endswith(".svg")],
        scorecard=SCORECARD_OUTPUTS[:1],
        maps=[p for p in MAPS_OUTPUTS if not p.endswith(".svg")],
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
        "../analysis/environment.yaml"
    script:
        "../analysis/scripts/report.py"


# Benchmarks (analysis.bench): `snakemake -c2 results/tables/bench.csv`, and in the report
# when the config sets `benchmark: quick` or `full`. Two cores, nothing else running: the
# figures are wall-clock times.
rule bench:
    output:
        table=f"{OUT}/tables/bench.csv",
        scaling=report(f"{OUT}/figures/bench_scaling.png", caption="../analysis/captions/bench.rst",
                       category="Performance"),
        work_precision=report(f"{OUT}/figures/bench_work_precision.png",
                              caption="../analysis/captions/bench.rst", category="Performance"),
        roofline=report(f"{OUT}/figures/bench_roofline.png", caption="../analysis/captions/bench.rst",
                        category="Performance"),
    log:
        f"{OUT}/logs/bench.log",
    params:
        quick=["--quick"] if config["benchmark"] != "full" else [],
    priority: INDEPENDENT_PRIORITY
    threads: 2  # it times 1 and 2 threads: nothing else may run beside it
    resources:
        mem_mb=16000,
        runtime=60,
    conda:
        "../analysis/environment.yaml"
    script:
        "../analysis/scripts/bench.py"
