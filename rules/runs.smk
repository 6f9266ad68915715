# The run jobs: results/runs/<study>/<run_id>.npz and results/logs/runs/<study>/<run_id>.log
# (an sph.Result per run; a run that is not ok is a result too, saved with its status).
# One rule per job of analysis.workflow.chunks: a chunk of small runs in one process, or one
# large run with its threads. A job's parameters are its run ids, a digest of their specs
# (a changed spec reruns the job) and the solver's code version (an edit of the solver
# reruns every job); each run is taken from the run cache (run_cache:) when the same spec
# was solved by the same code. The compile job comes first: jobs side by side would
# otherwise compile the same functions on a cold numba cache.


rule compile_solver:
    output:
        touch(COMPILED),
    log:
        f"{OUT}/logs/compile_solver.log",
    threads: 1
    priority: COMPILE_PRIORITY
    resources:
        mem_mb=2000,
        runtime=10,
    conda:
        "envs/sph.yaml"
    script:
        "scripts/compile_solver.py"


for job in RUN_JOBS:

    rule:
        name:
            job.name
        input:
            COMPILED,
        output:
            [run.output for run in job.runs],
        log:
            [run.log for run in job.runs],
        params:
            study=job.study,
            run_ids=job.run_ids,
            digest=job.digest,
            code=CODE_VERSION,
            stamp=CODE_STAMP,
            cache=RUN_CACHE,
        group:
            job.group
        threads: job.threads
        priority: job.priority(INDEPENDENT_PRIORITY)
        resources:
            **_job_resources(job),
        conda:
            "envs/sph.yaml"
        script:
            "scripts/run_job.py"
