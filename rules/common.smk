# Shared helpers of the study workflow: the checked plan (studies -> runs), input
# functions and resource estimates. No rules here (snakemake --lint: keep functions apart).
import functools
import math
import re

import numpy as np
from snakemake.exceptions import WorkflowError

import sph
from sph.integrators import INTEGRATORS
from sph.sparse import THREADED_MIN_NNZ

from analysis.claims import case_key
from analysis.config import make_plan

try:
    PLAN = make_plan(config, workflow.basedir)
except ValueError as err:  # StudyError, SpecError, bad catalogue: stop before any job
    raise WorkflowError(f"invalid workflow config: {err}") from None

STUDIES = list(PLAN.runs)
SELECTED = PLAN.selected
PAPER_FIGURES = {
    name: entry for name, entry in config.get("paper_figures", {}).items()
    if entry["study"] in SELECTED
}
CLAIMS = config.get("claims", {})
BENCH_OUTPUTS = ["results/tables/bench.csv", "results/figures/bench_scaling.png",
                 "results/figures/bench_work_precision.png"]
RESOURCES = config.get("resources", {})


def _alternatives(names):
    return "|".join(re.escape(n) for n in names) if names else "(?!x)x"


wildcard_constraints:
    study=_alternatives(STUDIES),
    run_id=r"[^/]+",
    fig=_alternatives(list(config.get("paper_figures", {}))),


def run_spec(wildcards):
    return PLAN.run(wildcards.study, wildcards.run_id).spec


def run_files(wildcards):
    return PLAN.run_paths(wildcards.study)


def study_settings(wildcards):
    study = PLAN.studies[wildcards.study]
    keys = ("reference", "reference_options", "also_against", "also_options", "semidiscrete")
    return {k: study.get(k) for k in keys}


def _size(wildcards):
    """Rough particle and pair counts of a run, for memory and time estimates."""
    spec = PLAN.full[(wildcards.study, wildcards.run_id)]
    dim, nx = int(spec["dim"]), int(spec["nx"])
    lengths = [hi - lo for lo, hi in spec["domain"]]
    n = math.prod(max(1, round(L / lengths[0] * nx)) for L in lengths)
    radius = 3.0 * float(spec["h_factor"])  # widest kernel support in units of dx
    neighbours = {1: 2 * radius, 2: math.pi * radius**2, 3: 4 / 3 * math.pi * radius**3}[dim]
    return n, n * neighbours


def run_mem_mb(wildcards, attempt):
    _n, pairs = _size(wildcards)
    per_pair = RESOURCES.get("mem_mb_per_pair", 0.0003)
    return int(max(RESOURCES.get("mem_mb_min", 1000), 400 + per_pair * pairs) * attempt)


# Cluster sizing (profiles/slurm): the work of a run is its pair count times its matrix
# passes (integrator stages x steps, plus ~300 for the stability estimate); runtime and
# threads follow it, small serial runs share group jobs and large ones are jobs of their own.
PAIR_PASSES_PER_S = 1e8  # one core; 2-3e8 measured on the 2D plate, kept prudent


@functools.lru_cache(maxsize=None)
def _steps(study, run_id):
    """Time steps of a run: steps, t_end / dt, or for dt: auto about 0.4 dx^2 / lambda_max."""
    spec = PLAN.full[(study, run_id)]
    if spec.get("steps"):
        return int(spec["steps"])
    t_end = float(spec["t_end"])
    if isinstance(spec.get("dt"), (int, float)):
        return max(1, math.ceil(t_end / float(spec["dt"])))
    problem = sph.parse_spec(spec).problem
    lam = problem.lam
    if lam is None:  # heterogeneous: the largest k / (rho C) on a 9^dim sample lattice
        axes = [np.linspace(lo, hi, 9) for lo, hi in problem.domain]
        points = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")], axis=1)
        k, rho, c = problem.material(points)
        lam = float(np.max(k / (rho * c)))
    lo, hi = problem.domain[0]
    dx = (hi - lo) / int(spec["nx"])
    return max(1, math.ceil(t_end * lam / (0.4 * float(spec["dt_safety"]) * dx**2)))


def _work(wildcards):
    """Matrix-row passes of a run, in pair products."""
    _n, pairs = _size(wildcards)
    spec = PLAN.full[(wildcards.study, wildcards.run_id)]
    stages = INTEGRATORS[spec["integrator"]].stages
    return pairs * (stages * _steps(wildcards.study, wildcards.run_id) + 300)


def run_threads(wildcards):
    """1 below the solver's threading threshold, then doubling with the pairs, capped."""
    _n, pairs = _size(wildcards)
    if pairs < THREADED_MIN_NNZ:
        return 1
    threads = 2 ** math.ceil(math.log2(pairs / THREADED_MIN_NNZ))
    return int(min(RESOURCES.get("max_threads", 8), max(2, threads)))


def run_runtime(wildcards, attempt, threads):
    minutes = 2 + 2 * _work(wildcards) / (PAIR_PASSES_PER_S * 60 * threads)
    return int(math.ceil(max(RESOURCES.get("runtime_min", 2), minutes) * attempt))


def run_group(wildcards):
    """Small serial runs share a group job (profiles/slurm: group-components); large runs
    get none, so each is one cluster job. Only cluster executions use groups."""
    small = run_threads(wildcards) == 1 and _work(wildcards) <= RESOURCES.get("small_run_work", 1e10)
    return "sph_small" if small else None


def paper_figure_inputs(wildcards):
    entry = config["paper_figures"][wildcards.fig]
    return [f"results/runs/{entry['study']}/{run_id}.npz" for run_id in entry["runs"]]


def _claim_cases():
    for cid in range(1, 7):
        claim = CLAIMS.get(f"claim{cid}") or {}
        for case_name in ("as_printed", "done_right"):
            case = claim.get(case_name)
            if case and case.get("study") in SELECTED:
                yield cid, case


def claim_tables(wildcards):
    studies = sorted({case["study"] for _cid, case in _claim_cases()})
    return [f"results/tables/{s}.csv" for s in studies]


def claim_pairs():
    """Claim 2: the two runs each case compares, found from the specs at DAG time."""
    pairs = {}
    for cid, case in _claim_cases():
        if cid == 2:
            pair = PLAN.pair(case)
            if pair is not None:
                pairs[case_key(case)] = pair
    return pairs


def claim_pair_runs(wildcards):
    return sorted({path for pair in claim_pairs().values() for path, _id in pair})


def report_problems():
    used = {PLAN.studies[s]["problem"] for s in SELECTED}
    return {name: PLAN.problems[name] for name in sorted(used)}


def study_targets(study):
    targets = [f"results/tables/{study}.csv", f"results/tables/{study}_convergence.csv",
               f"results/tables/{study}_convergence.md"]
    if PLAN.studies[study].get("plot", {}).get("kind", "convergence") != "none":
        targets += [f"results/figures/{study}.png", f"results/figures/{study}.svg"]
    return targets


def all_targets():
    targets = [t for s in SELECTED for t in study_targets(s)]
    targets += [f"results/figures/{f}.{ext}" for f in PAPER_FIGURES for ext in ("png", "svg")]
    if any(True for _ in _claim_cases()):
        targets += ["results/tables/claims.csv", "results/tables/claims.md"]
    if config.get("benchmark", "none") != "none":
        targets += BENCH_OUTPUTS
    targets.append("results/report.html")
    return targets
