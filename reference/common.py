"""What every reference method shares: the :class:`Solution` it returns, the
:class:`Field` that gives it at any points, the checks of the points, times and options
it is given, and how it poses a boundary condition (:func:`pose`).

Each reference keeps a table from condition type (its name in
``sph.problem.conditions.CONDITIONS``, or ``"patches"`` for a side of patches) to its
adapter, a callable ``adapter(condition, side, *context)`` that returns or adds what the
reference makes of the condition, or to a :class:`Refusal` that says why it cannot pose
it: ``reference.fd.PYPDE``, ``reference.fem.FEM_TERMS``, ``reference.analytic.SERIES`` and
``reference.radial.WALLS``. A table has an entry for every type (tests/reference/
test_adapters.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Mapping

import numpy as np
from numpy.typing import ArrayLike, DTypeLike

from sph.problem.conditions import CONDITIONS, Condition
from sph.problem.errors import SpecError
from sph.problem.spec import Problem
from sph.problem.validate import unknown_key


@dataclass
class Solution:
    """u at ``points`` (n, dim) for each of ``times``: ``u[i, j]`` = u(points[j], times[i])."""

    u: np.ndarray
    times: np.ndarray
    points: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

    def __array__(self, dtype: DTypeLike | None = None, copy: bool | None = None) -> np.ndarray:
        return np.asarray(self.u, dtype=dtype)


class Field:
    """A method's solution of ``problem`` at ``times``: ``at(points)`` is its Solution there.
    The method module's ``discretise(problem, times, options)`` solves what does not depend
    on the points once, here (fd's grid, fem's mesh, a tensor's Fourier coefficients); each
    ``at`` evaluates it (interpolates, probes, sums)."""

    def __init__(self, problem: Problem, times: np.ndarray, options: dict[str, Any], module: Any):
        self.problem, self.times, self.options = problem, times, options
        self._at: Callable[[np.ndarray], Solution] = module.discretise(problem, times, options)

    def at(self, points: ArrayLike) -> Solution:
        solution = self._at(check_points(points, self.problem))
        solution.meta["options"] = dict(self.options)
        return solution


def finite_solution(
    method: str, u: np.ndarray, times: np.ndarray, points: np.ndarray, meta: dict[str, Any]
) -> Solution:
    """A Solution of ``u`` (its own copy of ``meta``), or a RuntimeError where a value is
    not finite (a grid or mesh solve that failed must not pass for a reference)."""
    if not np.all(np.isfinite(u)):
        raise RuntimeError(f"{method}: non-finite values")
    return Solution(u=u, times=times, points=points, meta=dict(meta))


def check_points(points: ArrayLike, problem: Problem) -> np.ndarray:
    """Points as a float (n, dim) array inside the closed domain (the box, or a shape: its
    signed distance at most 1e-9 of its extent, as for probes); (n,) is accepted in 1D."""
    points = np.asarray(points, dtype=float)
    if problem.dim == 1 and points.ndim == 1:
        points = points[:, None]
    if points.ndim != 2 or points.shape[1] != problem.dim or len(points) == 0:
        raise SpecError(
            "points", f"expected a non-empty (n, {problem.dim}) array, got shape {points.shape}"
        )
    if not np.all(np.isfinite(points)):
        raise SpecError("points", "must be finite")
    lo, hi = np.array(problem.domain).T
    slack = 1e-12 * (hi - lo)
    outside = np.any((points < lo - slack) | (points > hi + slack), axis=1)
    if outside.any():
        raise SpecError(
            "points",
            f"{outside.sum()} point(s) outside the domain {problem.domain}, "
            f"e.g. {points[outside][0].tolist()}",
        )
    if problem.shape is not None:
        outside = problem.shape.sdf(points) > 1e-9 * problem.shape.scale
        if outside.any():
            raise SpecError(
                "points",
                f"{outside.sum()} point(s) outside the domain (a "
                f"{type(problem.shape).__name__.lower()} in the box "
                f"{problem.domain}), e.g. {points[outside][0].tolist()}",
            )
    return np.clip(points, lo, hi)


def check_times(times: ArrayLike | None, problem: Problem) -> np.ndarray:
    """Times as a 1-d float array of values >= 0; None means output_times and t_end."""
    if times is None:
        if problem.t_end is None:
            raise SpecError("times", "not given and the problem has no t_end")
        times = sorted(set(problem.output_times) | {problem.t_end})
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if times.ndim != 1 or len(times) == 0:
        raise SpecError("times", f"expected a non-empty list of times, got shape {times.shape}")
    if problem.steady and not np.all(times == np.inf):
        raise SpecError("times", "a steady problem has the one time inf (the steady state)")
    if not problem.steady and (not np.all(np.isfinite(times)) or np.any(times < 0)):
        raise SpecError("times", f"must be finite and >= 0, got {times.tolist()}")
    return times


def check_options(
    method: str, given: Mapping[str, Any], defaults: Mapping[str, Any]
) -> dict[str, Any]:
    """``defaults`` updated by ``given``; an option the method does not know is an error."""
    for key in given:
        if key not in defaults:
            raise unknown_key(key, defaults, f"option for method {method!r}")
    return {**defaults, **given}


PATCHES = "patches"  # the type of a side of patches (``Patches.type``), in every table


def condition_types() -> tuple[str, ...]:
    """Every type a side's condition may have: the registered ones and patches."""
    return (*CONDITIONS, PATCHES)


@dataclass(frozen=True)
class Refusal:
    """A table's entry for a condition type its reference cannot pose: ``why`` ends the
    sentence that begins with the method (``pose``'s ``who``)."""

    why: str


def pose(table: Mapping[str, Any], who: str, condition: Condition, side: str, *context: Any) -> Any:
    """``table``'s adapter of the condition's type called as ``adapter(condition, side,
    *context)``; a :class:`Refusal`, or a type the table lacks, is a SpecError on
    ``boundary.<side>`` that begins with ``who`` (e.g. "method 'fem'")."""
    adapter = table.get(condition.type)
    if adapter is None:
        raise SpecError(f"boundary.{side}", f"{who} has no adapter for a {condition.type} side")
    if isinstance(adapter, Refusal):
        raise SpecError(f"boundary.{side}", f"{who} {adapter.why}")
    return adapter(condition, side, *context)
