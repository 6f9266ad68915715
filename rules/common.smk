# Shared helpers of the study workflow: the checked plan (studies -> runs), input
# functions and resource estimates. No rules here (snakemake --lint: keep functions apart).
# Solver facts (sizes, steps, threads) come from sph.estimate, config defaults from the
# schema (filled in by make_plan), claim ids from analysis.studies.claims.
import functools
import json
import re

from snakemake.exceptions import WorkflowError

import sph
from sph.problem.errors import SpecError
from sph.sizing import BASE_BYTES
from sph.problem.spec import METHOD_DEFAULTS

from analysis.studies.claims import CASES, CLAIMS as CLAIM_DEFINITIONS, case_key, config_key
from analysis.workflow import chunks, runcache
from analysis.workflow.config import ConfigError, make_plan, results_root, user_config
from analysis.measure.keys import problem_part

# What the user's own config sets (--configfile files and --config values; None for the
# default config alone): with `only:` in it, it gets only the extras it asks for
# (analysis.workflow.config.extras, PLAN.extras).
USER_CONFIG = user_config(workflow.overwrite_configfiles, DEFAULT_CONFIG,
                          getattr(workflow.config_settings, "config", None))
try:
    PLAN = make_plan(config, workflow.basedir,
                     results_root(config, workflow.overwrite_configfiles, DEFAULT_CONFIG),
                     USER_CONFIG)
except ConfigError as err:  # every mistake, a line each, before any job
    raise WorkflowError("invalid workflow config:\n  " + "\n  ".join(err.lines)) from None
config.update(PLAN.config)  # checked against config/schema.yaml, its defaults filled in

OUT = PLAN.root  # results/ for the default config, results/<name>/ for another one
SELECTED = PLAN.selected
STUDIES = list(SELECTED)  # the studies with rules (only:, else all): their runs are sized at start
PAPER_FIGURES = {
    name: entry for name, entry in config["paper_figures"].items() if entry["study"] in SELECTED
}
CLAIMS = config["claims"]
# What this build makes beside the studies (analysis.workflow.config.Extras): the rules
# below stay for a target asked for by name, with the config's settings.
EXTRAS = PLAN.extras
BENCHMARK = EXTRAS.benchmark  # the benchmark of the target all and the report
BENCH_OUTPUTS = [f"{OUT}/tables/bench.csv", f"{OUT}/figures/bench_scaling.png",
                 f"{OUT}/figures/bench_work_precision.png", f"{OUT}/figures/bench_roofline.png"]
RESOURCES = config["resources"]
# The standard cases with a selected study (analysis.studies.standard; each lists the studies that
# run it, reduced to the selected ones).
STANDARD_CASES = EXTRAS.standard_cases
# the cases with a reference check (rule standard_check)
CHECKED_CASES = [name for name, entry in STANDARD_CASES.items() if entry.get("check")]
STANDARD_OUTPUTS = [f"{OUT}/tables/standard_cases.csv", f"{OUT}/tables/standard_cases_summary.csv",
                    f"{OUT}/tables/standard_cases.md"]
# their work-precision table (the cheapest passing run per family) and a figure per case
# (rule standard_precision)
STANDARD_PRECISION = {
    "table": f"{OUT}/tables/standard_precision.csv",
    "png": [f"{OUT}/figures/standard_precision_{name}.png" for name in STANDARD_CASES],
    "svg": [f"{OUT}/figures/standard_precision_{name}.svg" for name in STANDARD_CASES],
}
# The report's "Domains beyond boxes" (domains: of the config): its selected studies, and its
# figures of shapes, drawn when one of its studies is selected (or it names none, or a
# user's config with `only:` sets the figure).
DOMAINS = config["domains"]
DOMAIN_STUDIES = EXTRAS.domain_studies
DOMAIN_FIGURES = {name: DOMAINS["figures"][name] for name in EXTRAS.domain_figures}
# The report's "Moving particles" (moving: of the config): its studies that are built, and
# the comparison with the Eulerian solvers over Péclet numbers (peclet:, rule peclet).
MOVING_STUDIES = [s for s in config["moving"]["studies"] if s in SELECTED]
PECLET_OUTPUTS = ([f"{OUT}/tables/peclet.csv", f"{OUT}/tables/peclet_verdicts.csv",
                   f"{OUT}/figures/peclet.png", f"{OUT}/figures/peclet.svg"]
                  if EXTRAS.peclet else [])
# The report's "Nonlinear conduction" (nonlinear: of the config): the pair rules on k(T)
# (rule pair_rules) and the Stefan fronts (rule stefan), each a table and a figure.
NONLINEAR_PATHS = {
    "pair_rules": [f"{OUT}/tables/pair_rules.csv", f"{OUT}/tables/pair_rules_orders.csv",
                   f"{OUT}/figures/pair_rules.png", f"{OUT}/figures/pair_rules.svg"],
    "stefan": [f"{OUT}/tables/stefan.csv", f"{OUT}/figures/stefan.png",
               f"{OUT}/figures/stefan.svg"],
}
# built when the config sets their keys: `operators` (and the rest) for the pair rules,
# `stefan` for the fronts
NONLINEAR_OUTPUTS = {
    name: paths if EXTRAS.nonlinear and key in config["nonlinear"] else []
    for (name, paths), key in zip(NONLINEAR_PATHS.items(), ("operators", "stefan"))
}


# the studies whose table job also draws their plot (rule study_table_and_plot)
PLOTTED = [s for s in STUDIES if PLAN.studies[s]["plot"]["kind"] != "none"]
UNPLOTTED = [s for s in STUDIES if s not in PLOTTED]


def _alternatives(names):
    return "|".join(re.escape(n) for n in names) if names else "(?!x)x"


wildcard_constraints:
    study=_alternatives(STUDIES),
    run_id=r"[^/]+",
    fig=_alternatives(list(config["paper_figures"])),
    domfig=_alternatives(list(DOMAINS["figures"])),
    case=_alternatives(CHECKED_CASES),


def run_files(wildcards):
    return PLAN.run_paths(wildcards.study)


def study_settings(wildcards):
    study = PLAN.studies[wildcards.study]
    keys = ("reference", "reference_options", "also_against", "also_options", "semidiscrete")
    return {k: study[k] for k in keys}


def _estimate(spec):
    try:
        return sph.estimate(spec)
    except SpecError:  # the solver will refuse the run (a result: failed); size its job
        return sph.estimate({**spec, "operator": METHOD_DEFAULTS["operator"]})  # as a plain one


def _memory_bytes(size):
    """The estimate's memory, or resources.mem_mb_per_pair's rule when the config sets it."""
    per_pair = RESOURCES.get("mem_mb_per_pair")
    return None if per_pair is None else BASE_BYTES + per_pair * 1e6 * size.n_pairs


def _planned(run):
    size = _estimate(PLAN.full[(run.study, run.run_id)])
    return chunks.planned(run.study, run.run_id, run.spec, OUT, size, RESOURCES["max_threads"],
                          _memory_bytes(size))


# The run jobs (analysis.workflow.chunks): small runs packed into chunks, each large run a
# job of its own; every job keyed in the run cache by the solver's code version.
RUN_JOBS = chunks.pack(
    (_planned(run) for study in STUDIES for run in PLAN.runs[study]),
    RESOURCES["small_run_work"],
    RESOURCES["chunk_runs"],
    RESOURCES["chunk_work"],
)
CODE_VERSION = runcache.code_version()
CODE_STAMP = runcache.code_stamp()
RUN_CACHE = config["run_cache"] or None
def _job_resources(job):
    """A job's memory and time, scaled by the attempt (the cluster retries once)."""
    return {
        "mem_mb": lambda wildcards, attempt: job.mem_mb(RESOURCES["mem_mb_min"], attempt),
        "runtime": lambda wildcards, attempt: job.runtime_min(RESOURCES["runtime_min"], attempt),
        "slots": 1,  # profiles/slurm: the members of a group job run one after another
    }


# The solver's compiled functions, compiled (or loaded from numba's cache) by one job
# before the jobs that run the solver (rule compile_solver).
COMPILED = f"{OUT}/logs/compile_solver.done"

# The long jobs that need no run (the symbols, the maps, claim 7's comparison, the bench:
# 15 s to 4 min each) start before every run, so that they overlap the runs instead of
# ending the workflow; a run job's priority (RunJob.priority) stays below it. The compile
# job starts first, then the symbols, which compile little and run beside it; the maps,
# claim 7's comparison and the run jobs wait for it.
INDEPENDENT_PRIORITY = 20
SYMBOL_PRIORITY = INDEPENDENT_PRIORITY + 1
COMPILE_PRIORITY = INDEPENDENT_PRIORITY + 2


def paper_figure_inputs(wildcards):
    entry = config["paper_figures"][wildcards.fig]
    return [f"{OUT}/runs/{entry['study']}/{run_id}.npz" for run_id in entry["runs"]]


# The lattice Fourier symbols (symbol: of the config), built when configured (and, with a
# user's `only:`, asked for: EXTRAS).
SYMBOL = config["symbol"]
SYMBOL_OUTPUTS = ([f"{OUT}/tables/symbol.csv", f"{OUT}/tables/symbol_unbiased.csv",
                   f"{OUT}/tables/symbol_runs.csv"]
                  + [f"{OUT}/figures/symbol_{f}.{ext}" for f in ("bias", "growth", "dispersion")
                     for ext in ("png", "svg")]) if EXTRAS.symbol else []
# The error and stability maps (maps: of the config), built when configured (likewise).
MAPS = config["maps"]
MAPS_OUTPUTS = ([f"{OUT}/tables/{t}.csv" for t in ("error_map", "truncation_fit", "stability_map")]
                + [f"{OUT}/figures/{f}.{ext}" for f in ("error_maps", "stability_map")
                   for ext in ("png", "svg")]) if EXTRAS.maps else []
# The operator scorecard (scorecard: of the config), built with the symbols.
SCORECARD = (config["scorecard"] or {}) if SYMBOL else {}
SCORECARD_OUTPUTS = ([f"{OUT}/tables/scorecard.csv", f"{OUT}/tables/scorecard.md"]
                     if EXTRAS.scorecard else [])
# Tables a claim may read that are not a study's: claim 7's comparison of SPH and finite
# elements at the wall (domains.wall_accuracy), made when configured and a domain study runs
# (or a user's `only:` config sets it).
WALL_ACCURACY = DOMAINS.get("wall_accuracy") if EXTRAS.wall_accuracy else None
CLAIM_ONLY_TABLES = {"wall_accuracy"} if WALL_ACCURACY else set()


def _claim_cases():
    for cid in CLAIM_DEFINITIONS:
        claim = CLAIMS.get(config_key(cid)) or {}
        for case_name in CASES:
            case = claim.get(case_name)
            if case and (case.get("study") in SELECTED or case.get("study") in CLAIM_ONLY_TABLES):
                yield cid, case


def claim_tables(wildcards):
    studies = sorted({case["study"] for _cid, case in _claim_cases()})
    return [f"{OUT}/tables/{s}.csv" for s in studies]


def claim_pairs():
    """The two runs a claim compares (claim 2), found from the specs at DAG time."""
    pairs = {}
    for cid, case in _claim_cases():
        if CLAIM_DEFINITIONS[cid].compares_runs:
            pair = PLAN.pair(case)
            if pair is not None:
                pairs[case_key(case)] = pair
    return pairs


def claim_pair_runs(wildcards):
    return sorted({path for pair in claim_pairs().values() for path, _id in pair})


def standard_case_runs(wildcards):
    """The run files of every study of a standard case."""
    return sorted({path for entry in STANDARD_CASES.values() for study in entry["studies"]
                   for path in PLAN.run_paths(study)})


def standard_check_files(wildcards):
    """The reference solver's values of each standard case that has a check (rule
    standard_check: needs no run, so it starts with the other independent jobs)."""
    return [f"{OUT}/standard_checks/{name}.json" for name in CHECKED_CASES]


@functools.lru_cache(maxsize=None)
def standard_case_problems():
    """case -> the problem its first study runs (its probes: where a check is evaluated)."""
    out = {}
    for name, entry in STANDARD_CASES.items():
        study = entry["studies"][0]
        out[name] = problem_part(PLAN.full[(study, PLAN.run_ids(study)[0])])
    return out


def report_problems():
    used = {PLAN.studies[s]["problem"] for s in SELECTED}
    return {name: PLAN.problems[name] for name in sorted(used)}


def study_targets(study):
    targets = [f"{OUT}/tables/{study}.csv", f"{OUT}/tables/{study}_convergence.csv",
               f"{OUT}/tables/{study}_convergence.md"]
    if PLAN.studies[study]["plot"]["kind"] != "none":
        targets += [f"{OUT}/figures/{study}.png", f"{OUT}/figures/{study}.svg"]
    return targets


def all_targets():
    targets = [t for s in SELECTED for t in study_targets(s)]
    targets += [f"{OUT}/figures/{f}.{ext}" for f in PAPER_FIGURES for ext in ("png", "svg")]
    if any(True for _ in _claim_cases()):
        targets += [f"{OUT}/tables/claims.csv", f"{OUT}/tables/claims.md"]
    if STANDARD_CASES:
        targets += STANDARD_OUTPUTS + [STANDARD_PRECISION["table"]]
        targets += STANDARD_PRECISION["png"] + STANDARD_PRECISION["svg"]
    targets += [f"{OUT}/figures/{f}.{ext}" for f in DOMAIN_FIGURES for ext in ("png", "svg")]
    targets += SYMBOL_OUTPUTS + SCORECARD_OUTPUTS + MAPS_OUTPUTS + PECLET_OUTPUTS
    targets += NONLINEAR_OUTPUTS["pair_rules"] + NONLINEAR_OUTPUTS["stefan"]
    if BENCHMARK != "none":
        targets += BENCH_OUTPUTS
    targets.append(f"{OUT}/report.html")
    return targets
