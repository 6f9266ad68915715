"""Check a workflow config (docs/workflow-config.md) and expand it into a plan of runs.

The schema (``config/schema.yaml``) is the one place that fixes the config's shape and its
defaults: :func:`with_defaults` applies it (``snakemake.utils.validate``, which fills the
defaults in), and the code reads the filled-in values. :func:`make_plan` then checks what
a schema cannot: every study names a known problem, reference method, claim and run-spec
key, and every run spec parses (``sph.parse_spec``). Any error names the study, the run
and the key, before any job runs.

Problems come from the catalogue (``problem_catalogue``: ``builtin``, the catalogue
shipped with ``sph``; a YAML file of name -> problem keys; or ``""`` for none), updated by
the config's own ``problems:`` section.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping


import reference
import sph
from sph import catalogue
from sph.errors import SpecError
from sph.validate import did_you_mean

from .claims import CLAIMS, config_key
from .studies import Run, StudyError, coerce, expand

SCHEMA = Path(__file__).resolve().parents[1] / "config" / "schema.yaml"
BUILTIN = "builtin"


def with_defaults(config: Mapping) -> dict:
    """A copy of ``config`` checked against the schema, with the schema's defaults filled in."""
    from snakemake.utils import validate

    filled = json.loads(json.dumps(config, default=str))
    validate(filled, str(SCHEMA), set_default=True)
    return filled


@dataclass
class Plan:
    """The checked workflow: problems, study settings (defaults filled), runs per study."""

    problems: dict
    studies: dict
    config: dict = field(default_factory=dict)  # the whole config, schema defaults filled in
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


def load_catalogue(name: str, basedir: str | Path | None) -> dict:
    """name -> problem of the config's ``problem_catalogue`` (a missing file is an error)."""
    if name == BUILTIN:
        problems = catalogue.load()
    elif not name:
        problems = {}
    else:
        path = resolve(name, basedir)
        if not path.exists():
            raise ValueError(f"problem_catalogue: no file {name!r} (nor {path})")
        problems = catalogue.load(path)
    return {k: coerce(v) for k, v in problems.items()}


def check_problems(problems: Mapping[str, Mapping]) -> None:
    for name, problem in problems.items():
        try:
            sph.parse_problem(problem)
        except SpecError as err:
            raise ValueError(f"problem {name!r}: {err}") from None


def make_plan(config: Mapping, basedir: str | Path | None = None) -> Plan:
    """Check ``config`` and expand every study into its runs (schema defaults filled in)."""
    config = with_defaults(config)
    problems = load_catalogue(config["problem_catalogue"], basedir)
    for name, problem in config["problems"].items():
        problems[str(name)] = coerce(dict(problem))
    for name in config["claims"]:
        if name not in {config_key(cid) for cid in CLAIMS}:
            raise ValueError(f"claims.{name}: unknown claim{did_you_mean(name, map(config_key, CLAIMS))}; "
                             f"valid: {', '.join(map(config_key, CLAIMS))}")
    studies = dict(config["studies"])
    used = {s.get("problem") for s in studies.values()}
    check_problems({k: v for k, v in problems.items() if k in used})
    plan = Plan(problems=problems, studies=studies, config=config)
    for name, study in studies.items():
        if not isinstance(study, Mapping):
            raise StudyError(name, "", "must be a mapping")
        for key, method in [("reference", study["reference"])] + [
                ("also_against", extra) for extra in study["also_against"]]:
            if method not in reference.METHODS:
                raise StudyError(name, key, f"unknown reference {method!r}"
                                            f"{did_you_mean(method, reference.METHODS)}; "
                                            f"valid: {', '.join(reference.METHODS)}")
        runs = expand(name, study, problems)
        for run in runs:
            try:
                plan.full[(name, run.run_id)] = sph.parse_spec(run.spec).mapping
            except SpecError as err:
                raise StudyError(name, err.key, f"run {run.run_id!r}: {err}") from None
        plan.runs[name] = runs
    only = config["only"]
    for name in only:
        if name not in studies:
            raise StudyError(name, "only", f"is not a study; studies: {', '.join(studies)}")
    plan.selected = list(only) if only else list(studies)
    for fig, entry in config["paper_figures"].items():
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
