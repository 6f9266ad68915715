# Shared helpers of the study workflow: the checked plan (studies -> runs), input
# functions and resource estimates. No rules here (snakemake --lint: keep functions apart).
import math
import re

from snakemake.exceptions import WorkflowError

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
    per_pair = RESOURCES.get("mem_mb_per_pair", 0.002)
    return int(max(RESOURCES.get("mem_mb_min", 1000), 400 + per_pair * pairs) * attempt)


def run_runtime(wildcards, attempt):
    _n, pairs = _size(wildcards)
    return int(max(RESOURCES.get("runtime_min", 10), pairs / 2e5) * attempt)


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
    targets.append("results/report.html")
    return targets
