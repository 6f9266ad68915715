# The self-contained HTML report (figures embedded). Run `snakemake --report
# results/snakemake-report.html` afterwards for Snakemake's own report of the outputs.


rule report:
    input:
        tables=[f"results/tables/{s}.csv" for s in SELECTED],
        convergence=[f"results/tables/{s}_convergence.csv" for s in SELECTED],
        plots=[
            f"results/figures/{s}.png"
            for s in SELECTED
            if PLAN.studies[s].get("plot", {}).get("kind", "convergence") != "none"
        ],
        paper_figures=[f"results/figures/{f}.png" for f in PAPER_FIGURES],
        claims=["results/tables/claims.csv"] if any(True for _ in _claim_cases()) else [],
    output:
        "results/report.html",
    log:
        "results/logs/report.log",
    params:
        title=config.get("title", "SPH diffusion study"),
        studies={s: PLAN.studies[s] for s in SELECTED},
        problems=report_problems(),
        paper_figures=PAPER_FIGURES,
        notes=[],
    threads: 1
    resources:
        mem_mb=1000,
        runtime=5,
    conda:
        "../analysis/environment.yaml"
    script:
        "../analysis/scripts/report.py"
