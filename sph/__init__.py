"""SPH heat conduction: ``sph.run(spec) -> sph.Result``; ``sph.estimate(spec)`` before it.

The package has two layers. The problem layer (``errors``, ``validate``, ``expressions``,
``conditions``, ``spec``, ``lattice``, ``catalogue``) describes heat problems and loads
neither numba nor the solver, so the reference solvers build on it alone. The numerics
(kernels, particles, ghosts, neighbours, operators, assembly, integrators, stability,
``method``, ``solver``) load on first use of ``run``, ``Result``, ``estimate`` or
``parse_spec``.
The run spec is documented in docs/run-spec.md.
"""

from .errors import SpecError
from .spec import parse_problem

__all__ = ["run", "estimate", "Result", "SpecError", "parse_spec", "parse_problem"]

_LAZY = {"run": "solver", "estimate": "sizing", "Result": "result", "parse_spec": "method"}


def __getattr__(name):
    """Load the numerical layer only when one of its names is used (PEP 562); a submodule
    (``sph.kernels``, ...) loads on first use as well."""
    import importlib

    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
        globals()[name] = value
        return value
    try:
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as err:
        if err.name != f"{__name__}.{name}":
            raise  # the submodule exists but needs something missing
        raise AttributeError(f"module 'sph' has no attribute {name!r}") from None


def __dir__():
    return sorted(set(globals()) | set(__all__))
