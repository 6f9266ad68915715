"""Expand a study of the workflow config into runs: a readable, stable run id and a run spec.

A study (docs/workflow-config.md) names a ``problem`` of the catalogue, ``fixed`` keys and a
``sweep`` whose Cartesian product gives one run each; it may also list explicit ``runs``
(mappings applied over ``fixed``, with an optional ``id``). Keys are run-spec keys
(docs/run-spec.md, problem or method); a dotted key such as ``boundary.default.value`` sets a
nested value. The spec of a run is ``problem <- fixed <- swept values (or explicit run)``.

The run id joins the swept keys in sweep order, ``nx=40_operator=gradient``; it is made
from the values only, so it is stable across sessions and machines. A study with neither
sweep nor runs has a single run, ``base``.
"""

from __future__ import annotations

import itertools
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from analysis.measure.keys import SPEC_KEYS, format_value
from sph.problem import catalogue
from sph.problem.spec import set_key
from sph.problem.validate import did_you_mean

BUILTIN = "builtin"  # problem_catalogue: the catalogue shipped with sph
_NUMBER = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?$")


class StudyError(ValueError):
    """A study of the workflow config is invalid; the message names the study and the key."""

    def __init__(self, study: str, key: str, message: str):
        self.study, self.key = study, key
        where = f"study {study!r}" + (f", key {key!r}" if key else "")
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class Run:
    """One job of a study: its id, the flat run spec, and the values that define the id."""

    study: str
    run_id: str
    spec: dict = field(repr=False)
    varied: dict = field(default_factory=dict)


def coerce(value: Any) -> Any:
    """YAML 1.1 reads ``5e-5`` as a string: turn number-like strings into numbers (recursively)."""
    if isinstance(value, str) and _NUMBER.match(value.strip()):
        text = value.strip()
        return float(text) if any(c in text for c in ".eE") else int(text)
    if isinstance(value, Mapping):
        return {k: coerce(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [coerce(v) for v in value]
    return value


def run_id_of(values: Mapping[str, Any]) -> str:
    """``key=value`` pairs joined by ``_``, in the given order (``nx=40_operator=gradient``)."""
    if not values:
        return "base"
    return "_".join(f"{key}={format_value(value)}" for key, value in values.items())


def check_key(study: str, key: str) -> None:
    """A study key must name a run-spec key (its head, for a dotted key)."""
    head = key.partition(".")[0]
    if head not in SPEC_KEYS:
        raise StudyError(
            study,
            key,
            f"unknown run-spec key{did_you_mean(head, SPEC_KEYS)}; "
            f"valid keys: {', '.join(SPEC_KEYS)}",
        )


def apply(spec: Mapping, values: Mapping[str, Any]) -> dict:
    """``spec`` with ``values`` set (dotted keys set nested values)."""
    out = dict(spec)
    for key, value in values.items():
        out = set_key(out, key, coerce(value))
    return out


def expand(name: str, study: Mapping, problems: Mapping[str, Mapping]) -> list[Run]:
    """The runs of study ``name``: the sweep's Cartesian product, then the explicit runs."""
    problem_name = study.get("problem")
    if problem_name not in problems:
        raise StudyError(
            name,
            "problem",
            f"unknown problem {problem_name!r}"
            f"{did_you_mean(problem_name, problems)}; "
            f"known problems: {', '.join(sorted(problems)) or 'none'}",
        )
    fixed = dict(study.get("fixed") or {})
    sweep = dict(study.get("sweep") or {})
    explicit = list(study.get("runs") or [])
    for key in itertools.chain(fixed, sweep, *[[k for k in r if k != "id"] for r in explicit]):
        check_key(name, key)
    for key, values in sweep.items():
        if not isinstance(values, (list, tuple)) or not values:
            raise StudyError(name, f"sweep.{key}", f"must be a non-empty list, got {values!r}")
    # the description is for people: keep it out of the run spec (a reworded description
    # must not invalidate the runs)
    problem = {k: v for k, v in problems[problem_name].items() if k != "description"}
    base = apply(problem, fixed)
    runs: list[Run] = []
    keys = list(sweep)
    if sweep:
        for combo in itertools.product(*(sweep[k] for k in keys)):
            varied = {k: coerce(v) for k, v in zip(keys, combo)}
            runs.append(Run(name, run_id_of(varied), apply(base, varied), varied))
    for index, entry in enumerate(explicit):
        if not isinstance(entry, Mapping):
            raise StudyError(
                name, f"runs[{index}]", f"must be a mapping of run-spec keys, got {entry!r}"
            )
        varied = {k: coerce(v) for k, v in entry.items() if k != "id"}
        run_id = format_value(str(entry["id"])) if "id" in entry else run_id_of(varied)
        runs.append(Run(name, run_id, apply(base, varied), varied))
    if not runs:
        runs.append(Run(name, "base", base, {}))
    seen: dict[str, int] = {}
    for run in runs:
        if run.run_id in seen:
            raise StudyError(
                name,
                "runs",
                f"two runs have the same id {run.run_id!r}; give the "
                "explicit run an 'id' or change its values",
            )
        seen[run.run_id] = 1
    return runs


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


def config_problems(config: Mapping, basedir: str | Path | None) -> dict:
    """name -> problem: the config's catalogue, then its own ``problems`` over it."""
    problems = load_catalogue(config.get("problem_catalogue", BUILTIN), basedir)
    for name, problem in (config.get("problems") or {}).items():
        problems[str(name)] = coerce(dict(problem))
    return problems


def study_specs(config: Mapping, study: str, basedir: str | Path | None) -> dict[str, dict]:
    """run id -> run spec of one study of a checked config (``Run.spec``: what the plan
    expanded), made again by a run job for its own study."""
    runs = expand(study, config["studies"][study], config_problems(config, basedir))
    return {run.run_id: run.spec for run in runs}
