"""Reference solutions of the heat problem (docs/run-spec.md, "Python API"): exact series,
finite differences (py-pde) and finite elements (scikit-fem), all reading the problem
layer of ``sph`` (spec, expressions, conditions), never its solver. A method's module
(and py-pde's numba, scikit-fem) is imported on first use.

    sol = reference.solve(problem, points, times, method="analytic", **options)
    sol.u  # (len(times), len(points)); np.asarray(sol) is the same array

    fld = reference.field(problem, times, method="fd", **options)  # solved once
    fld.at(points).u  # the same values as solve, for any number of sets of points

The methods are the registry ``METHODS``, filled like the solver's registries
(``sph.problem.registry``): ``@METHODS.register(name)`` on a function that returns the
method's module (or any object) with ``defaults(problem) -> dict`` of its resolution
options and ``discretise(problem, times, options) -> at(points) -> Solution``; an
installed distribution adds methods through the entry-point group ``reference.methods``
(docs/extending.md).
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from types import ModuleType
from typing import Any, Callable, Mapping

from numpy.typing import ArrayLike

from reference.common import Field, Solution, check_options, check_points, check_times
from sph.problem.errors import SpecError
from sph.problem.registry import Entry, Registry
from sph.problem.spec import Problem, parse_problem

__version__ = "1"  # raise when a method's answers change (analysis caches by it)

__all__ = ["METHODS", "Field", "Method", "Solution", "field", "solve"]


@dataclass(frozen=True)
class Method(Entry):
    """A registered reference method: ``load()`` gives its module (imported on first use)."""

    name: str
    description: str
    load: Callable[[], Any]  # a module, or any object with defaults and discretise


METHODS: Registry[Method] = Registry("reference", Method, "load", group="reference.methods")


@METHODS.register("analytic")
def _analytic() -> ModuleType:
    """Exact series: Fourier on a box, radial on a disk, ball or annulus, a 1D slab's layers."""
    return importlib.import_module("reference.analytic")


@METHODS.register("fd")
def _fd() -> ModuleType:
    """Finite differences (py-pde): cell-centred grid, ghost-cell walls, BDF in time."""
    return importlib.import_module("reference.fd")


@METHODS.register("fem")
def _fem() -> ModuleType:
    """Finite elements (scikit-fem): P1/Q1 or P2/Q2 on a box or gmsh mesh, BDF2 in time."""
    return importlib.import_module("reference.fem")


@METHODS.register("pulse")
def _pulse() -> ModuleType:
    """A Gaussian pulse carried by an affine flow (translation, rotation, shear): closed form."""
    return importlib.import_module("reference.pulse")


@METHODS.register("kirchhoff")
def _kirchhoff() -> ModuleType:
    """The steady slab of a conductivity of T between two fixed temperatures: closed form."""
    return importlib.import_module("reference.kirchhoff")


@METHODS.register("spectral")
def _spectral() -> ModuleType:
    """Fourier pseudo-spectral on a periodic box (2/3 rule), ETDRK4 in time, moving or at rest."""
    return importlib.import_module("reference.spectral")


@METHODS.register("stefan")
def _stefan() -> ModuleType:
    """Melting or freezing of a half-line from a held wall (Neumann's solution): closed form."""
    return importlib.import_module("reference.stefan")


def moving_methods() -> list[str]:
    """The methods that pose a problem with a ``velocity`` (their module says ``MOVING``)."""
    return [m.name for m in METHODS.entries() if getattr(m.load(), "MOVING", False)]


def phase_methods() -> list[str]:
    """The methods that pose a phase change (their module says ``PHASE``)."""
    return [m.name for m in METHODS.entries() if getattr(m.load(), "PHASE", False)]


def solve(
    problem: Mapping[str, Any] | Problem,
    points: ArrayLike,
    times: ArrayLike | None = None,
    method: str = "analytic",
    **options: Any,
) -> Solution:
    """u of ``problem`` (a mapping of problem keys or a Problem) at ``points`` (n, dim) for each
    of ``times`` (default: the problem's output_times and t_end) by ``method``; ``options`` are
    the method's resolution options, listed with their defaults in ``sol.meta["options"]``."""
    METHODS.choose("method", method)  # the checks in their order: method, problem, points,
    problem = parse_problem(problem)
    check_points(points, problem)  # then (in field) times and options, before any solve
    return field(problem, times, method, **options).at(points)


def field(
    problem: Mapping[str, Any] | Problem,
    times: ArrayLike | None = None,
    method: str = "analytic",
    **options: Any,
) -> Field:
    """The solution of ``problem`` by ``method`` at ``times`` (as for :func:`solve`), to be
    evaluated at points (``Field.at``): fd and fem solve on their grid or mesh here, once for
    every set of points; the series are summed at each set."""
    module = METHODS[METHODS.choose("method", method)].load()
    problem = parse_problem(problem)
    if problem.velocity is not None and not getattr(module, "MOVING", False):
        raise SpecError(
            "velocity",
            f"method {method!r} solves the heat equation in a material at rest; for a "
            f"moving one use {' or '.join(moving_methods())}",
        )
    if problem.phase is not None and not getattr(module, "PHASE", False):
        raise SpecError(
            "latent_heat",
            f"method {method!r} solves the heat equation without a phase change; for "
            f"melting and freezing use {' or '.join(phase_methods())}",
        )
    times = check_times(times, problem)
    options = check_options(method, options, module.defaults(problem))
    return Field(problem, times, options, module)
