"""Study analysis of the SPH heat-conduction harness (docs/run-spec.md, docs/workflow-config.md).

Small single-purpose modules, each usable from Python and called by the workflow rules:

* ``studies``     expand a study of ``config/config.yaml`` into run ids and run specs
* ``config``      load the problem catalogue and check a workflow config (after the schema)
* ``runner``      one SPH run to ``results/runs/<study>/<run_id>.npz``
* ``references``  reference values at the particles (``reference.solve``, semi-discrete exact)
* ``norms``       volume-weighted error norms l1, l2, linf, l2_rel
* ``tables``      the per-study table, a row per run
* ``convergence`` observed orders fitted on log-log, CSV and Markdown
* ``figures``     the paper's figures 1-5 and the study plots
* ``style``       one colour per operator, one marker per kernel, in every figure
* ``claims``      the paper's claims with measured evidence and computed verdicts
* ``report``      the self-contained ``results/report.html``
* ``workflow``    glue for the rules' scripts (``rules/scripts/``): logs, threads, sys.path
* ``summary``     the lines ``python -m sph run`` adds from these layers (entry point)
* ``bench``       benchmarks: throughput, scaling, work-precision (``results/tables/bench.csv``)

The workflow itself (``Snakefile``, ``rules/``) and how to use it: ``analysis/README.md``.
"""
