"""Bounds on the exact solution that a run's values are checked against.

A run is ``diverged`` when |u| exceeds a multiple of the bound that the maximum principle
(Evans 2010, sec. 7.1.4) and the data give the exact solution (``max_principle_bound``).
"""

from __future__ import annotations

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.spec import Problem

WALL_TIMES = 65  # times in [0, t_end] at which time-dependent wall data are sampled for the bound


def _data_bound(problem: Problem, t_end: float, key: str) -> float:
    """max |datum| over the parts whose datum is ``key`` (value and T_inf, or flux), sampled
    on each side and, for data that depend on t, at WALL_TIMES times up to t_end; a datum
    not finite there is refused before any step."""
    bound = 0.0
    for _name, side, condition in problem.parts():
        if condition.datum is None or (condition.datum_key == "flux") != (key == "flux"):
            continue
        points = problem.wall_points(side)
        patches = problem.boundary[side].patches
        mine = problem.boundary[side].select(points) == next(
            i for i, p in enumerate(patches) if p is condition
        )
        times = np.linspace(0, t_end, WALL_TIMES) if condition.datum.uses_time else [0.0]
        for t in times:
            values = condition.data(points[mine], t)
            if not np.all(np.isfinite(values)):
                raise SpecError(
                    f"boundary.{side}.{condition.datum_key}",
                    f"{condition.datum.text!r} is not finite on the side at t = {t:g}",
                )
            bound = max(bound, float(np.abs(values).max(initial=0.0)))
    return bound


def max_principle_bound(problem: Problem, x: np.ndarray, u0: np.ndarray, t_end: float) -> float:
    """A bound on |u| for the exact solution: max(|u0|, |wall values|) by the maximum
    principle, plus for flux sides q L / k (steady offset) times (1 + lambda t / L^2) and
    for a source max |s| t_end / (rho C) (s sampled at the particles x at WALL_TIMES times)."""
    bound = max(np.abs(u0).max(), _data_bound(problem, t_end, "value"))
    flux = _data_bound(problem, t_end, "flux")
    if flux or problem.source is not None:
        if problem.lam is None:
            return np.inf  # heterogeneous material: only non-finite values count
        length = problem.lengths.max()
        k = problem.conductivity.constant
        bound += flux * length / k * (1 + problem.lam * t_end / length**2)
    if problem.source is not None:
        times = np.linspace(0, t_end, WALL_TIMES) if problem.source.uses_time else [0.0]
        s_max = max(np.abs(problem.source_values(x, t)).max() for t in times)
        bound += s_max * t_end * problem.lam / problem.conductivity.constant
    return max(bound, 1e-300)
