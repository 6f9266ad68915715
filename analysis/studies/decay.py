"""The decay rate of a problem whose solution is one eigenmode, and the diffusivity bias a
run's heat content gives.

On a box with homogeneous walls (u = 0 or -k du/dn = 0 on every side), a constant
diffusivity lambda and no source, an initial field that is one eigenmode phi of the walls'
Laplacian decays as u = exp(-lambda |k|^2 t) phi (Carslaw & Jaeger 1959, ch. VI).
:func:`single_mode` finds that mode from the problem's data, not from the text of its
``initial`` expression: it evaluates u0 at the cell centres of a grid and expands it in
the eigenmodes of ``reference.analytic`` (the study's exact reference: ``Axis``, whose
midpoint-rule DST/DCT is exact to rounding for modes below the grid), and takes the
problem for a single mode when one coefficient holds the field. Any way of writing the
same field (``sin(pi*x)``, ``sin(x*pi)``, ``sin(3.141592653589793 * x)``) gives the same
mode, any other field none; parsing the text instead would accept only the spellings its
pattern foresaw. :func:`rate_bias` inverts the heat content of such a run for
lambda_eff / lambda - 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping

import numpy as np

GRID = {1: 256, 2: 64, 3: 32}  # cells per axis of the expansion
PURE = 1e-9  # every other coefficient below this share of the largest: one mode


@dataclass(frozen=True)
class Mode:
    """The eigenmode u0 is: its |k|^2 (k per axis, e.g. pi / L) and the diffusivity."""

    k2: float
    diffusivity: float

    @property
    def rate(self) -> float:
        """lambda |k|^2: u = exp(-rate t) u0."""
        return self.diffusivity * self.k2


def single_mode(problem: Mapping | None) -> Mode | None:
    """The one eigenmode the problem's u0 is (module docstring); None for any other
    problem: a shape, a varying or anisotropic material, a source, wall data that are not
    homogeneous, or a u0 of several modes or of none that decays."""
    from reference.analytic import Axis, box_sides
    from sph.problem.errors import SpecError
    from sph.problem.lattice import cell_centres
    from sph.problem.spec import PROBLEM_KEYS, parse_problem

    if not isinstance(problem, Mapping):
        return None
    try:
        p = parse_problem({k: v for k, v in problem.items() if k in PROBLEM_KEYS})
    except (SpecError, TypeError, ValueError):
        return None
    if p.shape is not None or p.tensor is not None or p.source is not None or p.lam is None:
        return None
    for condition in p.boundary.values():  # u = 0 or zero flux, the same on the whole side
        if condition.type not in ("dirichlet", "neumann") or condition.varies:
            return None
        if condition.datum is None or condition.datum.constant != 0:
            return None
    sides = box_sides(p)
    axes = [Axis.of(p.lengths[a], sides[a]) for a in range(p.dim)]
    cells = GRID[p.dim]
    points, _volume = cell_centres(p.domain, (cells,) * p.dim)
    try:
        values = p.initial_values(points).reshape((cells,) * p.dim)
    except SpecError:
        return None
    for a, axis in enumerate(axes):
        values = axis.transform(values, a)
    size = np.abs(values).ravel()
    largest = int(np.argmax(size))
    if not size[largest] > 0 or np.delete(size, largest).max(initial=0.0) > PURE * size[largest]:
        return None
    top = np.unravel_index(largest, values.shape)
    k2 = sum(float(axis.omega(axis.first + int(i))) ** 2 for axis, i in zip(axes, top))
    return Mode(k2, float(p.lam)) if k2 > 0 else None


def rate_bias(heat_error: float, mode: Mode | None, t_end: float) -> float | None:
    """lambda_eff / lambda - 1 of a single-mode run from its heat_error = Q / Q_ref - 1:
    its amplitude, and so its heat content, is exp(-lambda_eff |k|^2 t) against
    exp(-lambda |k|^2 t), so the bias is -ln(1 + heat_error) / (lambda |k|^2 t)."""
    if mode is None or not (heat_error > -1) or not t_end:
        return None
    return -math.log1p(heat_error) / (mode.rate * float(t_end))
