"""Reference solutions of the heat problem (docs/run-spec.md, "Python API"): exact series,
finite differences (py-pde) and finite elements (scikit-fem), all reading the problem
layer of ``sph`` (spec, expressions, conditions), never its solver. A method's module
(and py-pde's numba, scikit-fem) is imported on first use.

    sol = reference.solve(problem, points, times, method="analytic", **options)
    sol.u  # (len(times), len(points)); np.asarray(sol) is the same array

    fld = reference.field(problem, times, method="fd", **options)  # solved once
    fld.at(points).u  # the same values as solve, for any number of sets of points
"""

from __future__ import annotations

import importlib

from reference.common import Field, Solution, check_options, check_points, check_times
from sph.problem.spec import Problem, parse_problem
from sph.problem.validate import choice

__version__ = "1"  # raise when a method's answers change (analysis caches by it)

METHODS = ("analytic", "fd", "fem")  # module names of this package

__all__ = ["METHODS", "Field", "Solution", "field", "solve"]


def solve(problem, points, times=None, method: str = "analytic", **options) -> Solution:
    """u of ``problem`` (a mapping of problem keys or a Problem) at ``points`` (n, dim) for each
    of ``times`` (default: the problem's output_times and t_end) by ``method``; ``options`` are
    the method's resolution options, listed with their defaults in ``sol.meta["options"]``."""
    choice("method", method, METHODS)  # the checks in their order: method, problem, points,
    problem: Problem = parse_problem(problem)
    check_points(points, problem)  # then (in field) times and options, before any solve
    return field(problem, times, method, **options).at(points)


def field(problem, times=None, method: str = "analytic", **options) -> Field:
    """The solution of ``problem`` by ``method`` at ``times`` (as for :func:`solve`), to be
    evaluated at points (``Field.at``): fd and fem solve on their grid or mesh here, once for
    every set of points; the series are summed at each set."""
    module = importlib.import_module(f".{choice('method', method, METHODS)}", __name__)
    problem: Problem = parse_problem(problem)
    times = check_times(times, problem)
    options = check_options(method, options, module.defaults(problem))
    return Field(problem, times, options, module)
