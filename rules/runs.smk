# One job per run: results/runs/<study>/<run_id>.npz (an sph.Result; a run that is not ok
# is a result too, saved with its status). The job is a small client (analysis/workflow/warm_client.py,
# started without site-packages): a one-thread run is handed to the machine's warm worker,
# which has paid imports and numba's loading once and runs it in a fork; a threaded run
# runs in the job's process.


rule run_sph:
    output:
        f"{OUT}/runs/{{study}}/{{run_id}}.npz",
    log:
        f"{OUT}/logs/runs/{{study}}/{{run_id}}.log",
    params:
        spec=lambda wildcards: json.dumps(run_spec(wildcards)),
        client=WARM_CLIENT,
        warm=WARM_ENV,
    group:
        run_group
    threads: run_threads
    priority: run_priority
    resources:
        mem_mb=run_mem_mb,
        runtime=run_runtime,
    conda:
        "envs/sph.yaml"
    shell:
        "{params.warm}python -S {params.client:q} run --threads {threads} --output {output:q}"
        " --log {log:q} --study {wildcards.study:q} --run-id {wildcards.run_id:q}"
        " --spec {params.spec:q}"
