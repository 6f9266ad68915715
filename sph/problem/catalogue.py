"""The built-in problem catalogue (``sph/problem/problems.yaml``): named heat problems.

Each entry is a mapping of problem keys (docs/run-spec.md) with a one-line
``description``. ``python -m sph run <name>`` runs one with the default method, the
workflow's studies name them, and the benchmarks and tests take their problems from here.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Mapping

import yaml

from sph.problem.errors import SpecError
from sph.problem.validate import did_you_mean, listing, shown

PATH = Path(__file__).with_name("problems.yaml")


def load(path=None) -> dict[str, dict]:
    """name -> problem mapping of a catalogue file (the built-in one by default); the
    mapping may sit under a top-level ``problems:``."""
    if path is None:
        return {name: dict(p) for name, p in _builtin().items()}
    return _read(Path(path))


@functools.cache
def _builtin() -> dict[str, dict]:
    return _read(PATH)


def _read(path: Path) -> dict[str, dict]:
    data = yaml.safe_load(path.read_text()) or {}
    if isinstance(data, Mapping) and isinstance(data.get("problems"), Mapping):
        data = data["problems"]
    if not isinstance(data, Mapping) or not all(isinstance(v, Mapping) for v in data.values()):
        raise SpecError("problem_catalogue", f"{path}: must be a mapping name -> problem")
    return {str(k): dict(v) for k, v in data.items()}


def problem(name: str) -> dict:
    """The problem keys of catalogue entry ``name`` (its description left out)."""
    problems = _builtin()
    if name not in problems:
        raise SpecError(
            "problem",
            f"unknown problem {shown(name)}{did_you_mean(name, problems)}; known: {listing(problems)}",
        )
    return {k: v for k, v in problems[name].items() if k != "description"}
