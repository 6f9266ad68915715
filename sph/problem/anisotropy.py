"""A conductivity tensor of a run spec: rho C u_t = div(K grad u) with K constant, symmetric
and positive definite (docs/run-spec.md, "Anisotropic conduction").

``conductivity`` (or ``diffusivity``, which sets rho = C = 1) may be

* a matrix, ``[[k_xx, k_xy], [k_xy, k_yy]]`` (3 x 3 in 3D), or
* its principal values and the angle of the first principal axis from x, in degrees,
  ``{principal: [k1, k2], angle: 30}``: K = R(angle) diag(k1, k2) R(angle)^T; in 3D,
  ``{principal: [k1, k2, k3], angle: a}`` turns the x-y plane about z (k3 along z).

A tensor that is not square of the problem's dimension, not symmetric (to 1e-12 of its
largest entry) or not positive definite is refused, with the key and the offending number.
Pure problem layer: no numerics of the solver.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.validate import shown

SYMMETRY_TOL = 1e-12


def rotation(angle_deg: float, dim: int) -> np.ndarray:
    """R(angle): the x-y plane turned by ``angle_deg`` about z (identity on z in 3D)."""
    c, s = math.cos(math.radians(angle_deg)), math.sin(math.radians(angle_deg))
    R = np.eye(dim)
    R[:2, :2] = [[c, -s], [s, c]]
    return R


def is_tensor(value) -> bool:
    """Whether a ``conductivity`` value is written as a tensor (a matrix or principal values)."""
    return isinstance(value, (list, tuple)) or (isinstance(value, Mapping) and "principal" in value)


def parse_tensor(value, dim: int, key: str = "conductivity") -> np.ndarray:
    """K (dim x dim) from a matrix or ``{principal, angle}``; refused unless symmetric
    positive definite."""
    if dim == 1:
        raise SpecError(key, "a conductivity tensor needs dim 2 or 3; in 1D give a number")
    if isinstance(value, Mapping):
        extra = sorted(set(value) - {"principal", "angle"})
        if extra:
            raise SpecError(
                f"{key}.{extra[0]}",
                "unknown key; a tensor by its principal values takes 'principal' and 'angle'",
            )
        principal = _numbers(value["principal"], f"{key}.principal")
        if len(principal) != dim:
            raise SpecError(
                f"{key}.principal", f"needs {dim} values in {dim}D, got {len(principal)}"
            )
        angle = _numbers([value.get("angle", 0.0)], f"{key}.angle")[0]
        R = rotation(angle, dim)
        K = R @ np.diag(principal) @ R.T
    else:
        rows = [_numbers(row, f"{key}[{i}]") for i, row in enumerate(value)]
        if len(rows) != dim or any(len(r) != dim for r in rows):
            raise SpecError(
                key,
                f"must be a {dim} x {dim} matrix in {dim}D, got "
                f"{[len(r) for r in rows]} entries per row",
            )
        K = np.array(rows, dtype=float)
        scale = np.abs(K).max()
        if np.abs(K - K.T).max() > SYMMETRY_TOL * scale:
            i, j = np.unravel_index(np.argmax(np.abs(K - K.T)), K.shape)
            raise SpecError(
                key, f"must be symmetric: K[{i}][{j}] = {K[i, j]:g} but K[{j}][{i}] = {K[j, i]:g}"
            )
        K = (K + K.T) / 2
    smallest = float(np.linalg.eigvalsh(K).min())
    if not smallest > 0:
        raise SpecError(
            key, f"must be positive definite, but its smallest eigenvalue is {smallest:g}"
        )
    return K


def _numbers(values, key: str) -> list[float]:
    if not isinstance(values, (list, tuple)):
        raise SpecError(key, f"must be a list of numbers, got {shown(values)}")
    out = []
    for v in values:
        try:
            finite = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
        except OverflowError:  # an integer beyond floating point
            finite = False
        if not finite:
            raise SpecError(key, f"must hold finite numbers, got {shown(v)}")
        out.append(float(v))
    return out
