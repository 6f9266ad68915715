"""Lines the command line adds to a run's summary from the layers above the solver.

Registered in ``pyproject.toml`` under the entry-point group ``sph.summary``, which
``python -m sph run`` reads (``sph.cli``): the solver package itself never imports the
references or the analysis.
"""

from __future__ import annotations

import warnings

import reference
from analysis.measure.norms import error_norms
from sph.problem.errors import SpecError
from sph.problem.spec import PROBLEM_KEYS


def exact_error(result) -> list[str]:
    """The relative L2 error against the exact series, when the problem has one; flagged
    when the series did not reach its tolerance (its error bound is then given)."""
    if not result.ok:
        return []
    problem = {k: v for k, v in result.meta["spec"].items() if k in PROBLEM_KEYS}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # judged from meta below
            solution = reference.solve(problem, result.x, [result.meta["t_end"]], "analytic")
    except SpecError:
        return []
    err = error_norms(result.u, solution.u[0], result.volume)["l2_rel"]
    line = f"l2_rel err  {err:.3e}  against the analytic solution"
    bound, tol = solution.meta["error_bound"][-1], solution.meta["tol"]
    if bound > tol:
        line += (
            f"  (not converged: the series is only good to {bound:.1e}, above its "
            f"tolerance {tol:g})"
        )
    return [line]
