"""Reference solutions of the heat problem (docs/run-spec.md, "Python API"): exact series,
finite differences (py-pde) and finite elements (scikit-fem), all reading the problem
layer of ``sph`` (spec, expressions, conditions), never its solver. A method's module
(and py-pde's numba, scikit-fem) is imported on first use.

    sol = reference.solve(problem, points, times, method="analytic", **options)
    sol.u  # (len(times), len(points)); np.asarray(sol) is the same array
"""

from __future__ import annotations

import importlib

from sph.spec import Problem, parse_problem
from sph.validate import choice

from .common import Solution, check_options, check_points, check_times

__version__ = "1"  # raise when a method's answers change (analysis caches by it)

METHODS = ("analytic", "fd", "fem")  # module names of this package

__all__ = ["METHODS", "Solution", "solve"]


def solve(problem, points, times=None, method: str = "analytic", **options) -> Solution:
    """u of ``problem`` (a mapping of problem keys or a Problem) at ``points`` (n, dim) for each
    of ``times`` (default: the problem's output_times and t_end) by ``method``; ``options`` are
    the method's resolution options, listed with their defaults in ``sol.meta["options"]``."""
    module = importlib.import_module(f".{choice('method', method, METHODS)}", __name__)
    problem: Problem = parse_problem(problem)
    points = check_points(points, problem)
    times = check_times(times, problem)
    options = check_options(method, options, module.defaults(problem))
    solution = module.solve(problem, points, times, options)
    solution.meta["options"] = options
    return solution
