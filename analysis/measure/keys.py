"""The keys a table row speaks of: the run-spec keys, the method keys that tell one method
from another, the problem part of a spec, and how a value is written in a run id or label."""

from __future__ import annotations

import hashlib
import json
import re
from typing import Any, Mapping

from sph.problem.spec import METHOD_DEFAULTS, PROBLEM_KEYS

SPEC_KEYS = tuple(PROBLEM_KEYS) + tuple(METHOD_DEFAULTS)
# The keys that tell one method from another in the convergence tables, in this order.
METHOD_KEYS = (
    "operator",
    "kernel",
    "h_factor",
    "ghosts",
    "ghost_layers",
    "jitter",
    "integrator",
    "dt",
    "dt_safety",
    "seed",
)
_UNSAFE = re.compile(r"[^A-Za-z0-9._+-]")


def ghosts_text(ghosts: Any) -> str:
    """A wall treatment in words: 'mirror ghosts', 'phantom ghosts', but 'wall particles'
    (``wall`` puts particles on the wall, not ghosts beyond it)."""
    return "wall particles" if ghosts == "wall" else f"{ghosts} ghosts"


def format_value(value: Any) -> str:
    """A value as it appears in a run id: short, filesystem-safe and deterministic."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "none"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, str):
        return _UNSAFE.sub("-", value) or "empty"
    digest = hashlib.sha1(json.dumps(value, sort_keys=True).encode()).hexdigest()[:8]
    return f"h{digest}"


def problem_part(spec: Mapping) -> dict:
    """The problem keys of a flat run spec (what ``reference.solve`` takes)."""
    return {k: v for k, v in spec.items() if k in PROBLEM_KEYS}
