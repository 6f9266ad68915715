# One job per run: results/runs/<study>/<run_id>.npz (an sph.Result; a run that is not ok
# is a result too, saved with its status).


rule run_sph:
    output:
        f"{OUT}/runs/{{study}}/{{run_id}}.npz",
    log:
        f"{OUT}/logs/runs/{{study}}/{{run_id}}.log",
    params:
        spec=run_spec,
    group:
        run_group
    threads: run_threads
    resources:
        mem_mb=run_mem_mb,
        runtime=run_runtime,
    conda:
        "../analysis/environment.yaml"
    script:
        "../analysis/scripts/run.py"
