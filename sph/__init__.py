"""SPH heat conduction: ``sph.run(spec) -> sph.Result``; ``sph.estimate(spec)`` before it.

Packages by concept, importing downwards only (contracts in ``pyproject.toml``):

* ``sph.problem``     what a run spec says: keys, conditions, expressions, domains, the
  catalogue, the registries' base; loads neither numba nor scipy, so the reference
  solvers build on it alone
* ``sph.discretise``  particles, ghosts, neighbours, kernels and operators: the fixed
  semi-discrete system du/dt = A u + b
* ``sph.integrate``   time integrators, Krylov and multigrid solves, the spectrum estimate
* ``sph.method``, ``sph.sizing``, ``sph.solver``, ``sph.result``, ``sph.cli``: a run from
  its spec to its result

``run``, ``estimate``, ``Result``, ``parse_spec`` and ``OperatorUnstableWarning`` (a
growing mode of a run's operator, before its first step) load the numerics on first use
(so that ``import sph`` stays light). The run spec is documented in docs/run-spec.md.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

from sph.problem.errors import SpecError
from sph.problem.spec import parse_problem

if TYPE_CHECKING:  # the names a type checker sees; at run time __getattr__ loads them
    from sph.method import parse_spec
    from sph.result import Result
    from sph.sizing import estimate
    from sph.solver import OperatorUnstableWarning, run

__all__ = [
    "run",
    "estimate",
    "Result",
    "SpecError",
    "OperatorUnstableWarning",
    "parse_spec",
    "parse_problem",
]

_LAZY = {
    "run": "sph.solver",
    "OperatorUnstableWarning": "sph.solver",
    "estimate": "sph.sizing",
    "Result": "sph.result",
    "parse_spec": "sph.method",
}


def __getattr__(name: str) -> object:
    """Load the numerical layer only when one of its names is used (PEP 562)."""
    if name not in _LAZY:
        raise AttributeError(f"module 'sph' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
