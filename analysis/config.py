"""Load the problem catalogue and check a workflow config after its JSON schema.

The schema (``config/schema.yaml``, applied with ``snakemake.utils.validate``) fixes the
shape and fills defaults; :func:`make_plan` then checks what a schema cannot: every study
names a known problem and known run-spec keys, and every run spec parses
(``sph.parse_spec``). Any error names the study, the run and the key, before any job runs.

Problems come from the catalogue file (``problem_catalogue``, default
``config/problems.yaml``: a mapping name -> SPEC problem keys, optionally under a
top-level ``problems:``) updated by the config's own ``problems:`` section.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import yaml

import sph
from sph.errors import SpecError

from .studies import Run, StudyError, coerce, expand

REFERENCES = ("analytic", "fd", "fem")


@dataclass
class Plan:
    """The checked workflow: problems, study settings (defaults filled), runs per study."""

    problems: dict
    studies: dict
    runs: dict = field(default_factory=dict)   # study -> list[Run]
    selected: list = field(default_factory=list)
    full: dict = field(default_factory=dict)   # (study, run_id) -> spec with defaults filled

    def run(self, study: str, run_id: str) -> Run:
        for run in self.runs[study]:
            if run.run_id == run_id:
                return run
        raise KeyError(f"study {study!r} has no run {run_id!r}")

    def find(self, study: str, match: Mapping | None = None) -> list[Run]:
        """The runs of ``study`` whose spec has every value of ``match`` (dotted keys allowed)."""
        return [r for r in self.runs.get(study, [])
                if _spec_matches(self.full.get((study, r.run_id), r.spec), match or {})]

    def pair(self, case: Mapping) -> tuple | None:
        """Claim 2: the two runs of ``case`` (match + compare {key: [a, b]}), as (path, id)."""
        compare = dict(case.get("compare") or {"operator": ["laplace", "gradient"]})
        (key, values), = compare.items()
        found = []
        for value in values[:2]:
            runs = self.find(case["study"], {**(case.get("match") or {}), key: value})
            if len(runs) != 1:
                return None
            found.append((f"results/runs/{case['study']}/{runs[0].run_id}.npz", runs[0].run_id))
        return tuple(found)

    def run_ids(self, study: str) -> list[str]:
        return [r.run_id for r in self.runs[study]]

    def run_paths(self, study: str, root: str = "results/runs") -> list[str]:
        return [f"{root}/{study}/{r.run_id}.npz" for r in self.runs[study]]


def _spec_matches(spec: Mapping, match: Mapping) -> bool:
    for key, want in match.items():
        value = spec
        for part in key.split("."):
            if not isinstance(value, Mapping) or part not in value:
                value = None
                break
            value = value[part]
        want = coerce(want)
        if isinstance(want, (int, float)) and not isinstance(want, bool) \
                and isinstance(value, (int, float)) and not isinstance(value, bool):
            if abs(float(value) - float(want)) > 1e-12 * max(1.0, abs(float(want))):
                return False
        elif value != want:
            return False
    return True


def resolve(path: str | None, basedir: str | Path | None) -> Path | None:
    """A relative path: in the working directory if there, else beside the Snakefile."""
    if not path:
        return None
    p = Path(path)
    if p.is_absolute() or p.exists() or basedir is None:
        return p
    return Path(basedir) / p


def load_catalogue(path: Path | None) -> dict:
    """name -> problem mapping from a YAML catalogue (missing file: empty catalogue)."""
    if path is None or not path.exists():
        return {}
    data = yaml.safe_load(path.read_text()) or {}
    if isinstance(data, Mapping) and isinstance(data.get("problems"), Mapping):
        data = data["problems"]
    if not isinstance(data, Mapping):
        raise ValueError(f"{path}: the problem catalogue must be a mapping name -> problem")
    return {str(k): coerce(dict(v)) for k, v in data.items()}


def check_problems(problems: Mapping[str, Mapping]) -> None:
    for name, problem in problems.items():
        try:
            sph.parse_problem(problem)
        except SpecError as err:
            raise ValueError(f"problem {name!r}: {err}") from None


def make_plan(config: Mapping, basedir: str | Path | None = None) -> Plan:
    """Check ``config`` (already schema-validated) and expand every study into its runs."""
    catalogue = load_catalogue(resolve(config.get("problem_catalogue"), basedir))
    problems = dict(catalogue)
    for name, problem in (config.get("problems") or {}).items():
        problems[str(name)] = coerce(dict(problem))
    studies = dict(config.get("studies") or {})
    used = {s.get("problem") for s in studies.values()}
    check_problems({k: v for k, v in problems.items() if k in used})
    plan = Plan(problems=problems, studies=studies)
    for name, study in studies.items():
        if not isinstance(study, Mapping):
            raise StudyError(name, "", "must be a mapping")
        if study.get("reference", "analytic") not in REFERENCES:
            raise StudyError(name, "reference", f"unknown reference {study.get('reference')!r}; "
                                                f"valid: {', '.join(REFERENCES)}")
        for extra in study.get("also_against") or []:
            if extra not in REFERENCES:
                raise StudyError(name, "also_against", f"unknown reference {extra!r}; "
                                                       f"valid: {', '.join(REFERENCES)}")
        runs = expand(name, study, problems)
        for run in runs:
            try:
                plan.full[(name, run.run_id)] = sph.parse_spec(run.spec).mapping
            except SpecError as err:
                raise StudyError(name, err.key, f"run {run.run_id!r}: {err}") from None
        plan.runs[name] = runs
    only = config.get("only") or []
    for name in only:
        if name not in studies:
            raise StudyError(name, "only", f"is not a study; studies: {', '.join(studies)}")
    plan.selected = list(only) if only else list(studies)
    for fig, entry in (config.get("paper_figures") or {}).items():
        _check_reference_to_run(plan, f"paper_figures.{fig}", entry)
    return plan


def _check_reference_to_run(plan: Plan, where: str, entry: Mapping) -> None:
    study = entry.get("study")
    if study not in plan.runs:
        raise ValueError(f"{where}: unknown study {study!r}; studies: {', '.join(plan.runs)}")
    run_id = entry.get("run")
    if run_id is not None and run_id not in plan.run_ids(study):
        raise ValueError(f"{where}: study {study!r} has no run {run_id!r}; "
                         f"runs: {', '.join(plan.run_ids(study))}")
