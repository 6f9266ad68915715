"""Prescribed flows: the ``velocity`` key, v(x, t), that carries the particles.

The material moves with a given velocity field and the heat equation holds in its frame
(the Lagrangian form of rho C (u_t + v . grad u) = div(k grad u)):

    dx_i/dt = v(x_i, t),   du_i/dt = (1 / rho C) div(k grad u) at the current x_i.

``velocity`` is a list of ``dim`` expressions in x, y, z and t (``["-y", "x"]``), or a
named flow of ``FLOWS`` (a mapping ``{flow: name, ...parameters}``) that stands for such a
list. Each particle keeps its volume, which is exact only for an incompressible flow
(div v = 0: the Jacobian of the flow map is 1, Liouville's formula), so a flow with a
divergence is refused, as is one that crosses a wall (v . n != 0 on a side that is not
periodic): the material would leave the domain, or the walls would have to move apart.
Both are checked by central differences and at sample points over the domain and the
run's times (``check_flow``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.expressions import Expression, parse_expression
from sph.problem.validate import mapping, number, shown, unknown_key

DIVERGENCE_TOL = 1e-6  # |div v| over the velocity gradient's scale, by central differences
WALL_TOL = 1e-9  # |v . n| over max |v| on a wall
SAMPLES = 9  # sample points per axis (and times) for the checks


@dataclass(frozen=True)
class Flow:
    """A velocity field: one expression per axis; ``text`` the spec's value for messages."""

    components: tuple[Expression, ...]
    text: str

    @property
    def dim(self) -> int:
        return len(self.components)

    @property
    def uses_time(self) -> bool:
        return any(c.uses_time for c in self.components)

    def __call__(self, points: np.ndarray, t: float = 0.0) -> np.ndarray:
        """v at ``points`` (n, dim) and time t: (n, dim)."""
        return np.column_stack([c(points, t) for c in self.components])

    def gradient(self, points: np.ndarray, t: float, step: float) -> np.ndarray:
        """(n, dim, dim), G[p, a, b] = d v_a / d x_b by central differences of ``step``."""
        out = np.empty((len(points), self.dim, self.dim))
        for b in range(self.dim):
            shift = np.zeros(self.dim)
            shift[b] = step
            out[:, :, b] = (self(points + shift, t) - self(points - shift, t)) / (2 * step)
        return out

    def linear(self, points: np.ndarray, t: float, step: float) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) with v = A x + b, read at the first point, and checked at every point to
        1e-9 of the flow's scale: a SpecError on ``velocity`` where v is not affine."""
        A = self.gradient(points[:1], t, step)[0]
        b = self(points[:1], t)[0] - A @ points[0]
        v = self(points, t)
        scale = max(np.abs(v).max(), np.abs(A).max() * np.abs(points).max(), 1e-300)
        if np.abs(v - (points @ A.T + b)).max() > 1e-9 * scale:
            raise SpecError("velocity", f"{self.text} is not an affine flow v = A x + b")
        return A, b


def _translation(params: Mapping, dim: int) -> list[str]:
    """v = U (a constant vector): ``speed: [U_x, U_y, ...]``."""
    speed = params.get("speed")
    if not isinstance(speed, (list, tuple)) or len(speed) != dim:
        raise SpecError("velocity.speed", f"must be a list of {dim} numbers, got {shown(speed)}")
    return [repr(number("velocity.speed", s)) for s in speed]


def _rotation(params: Mapping, dim: int) -> list[str]:
    """Solid-body rotation at angular rate omega about ``center`` (2D):
    v = omega (-(y - c_y), x - c_x)."""
    if dim != 2:
        raise SpecError("velocity.flow", "rotation is a 2D flow")
    omega = number("velocity.rate", params.get("rate", 1.0))
    cx, cy = _point("velocity.center", params.get("center", [0.0, 0.0]), 2)
    return [f"-{omega!r}*(y - {cy!r})", f"{omega!r}*(x - {cx!r})"]


def _shear(params: Mapping, dim: int) -> list[str]:
    """Linear shear at rate gamma: v = (gamma y, 0, ...)."""
    if dim < 2:
        raise SpecError("velocity.flow", "shear needs at least two dimensions")
    gamma = number("velocity.rate", params.get("rate", 1.0))
    return [f"{gamma!r}*y"] + ["0"] * (dim - 1)


def _taylor_green(params: Mapping, dim: int) -> list[str]:
    """The steady Taylor-Green cells (2D): v = U (sin(k x) cos(k y), -cos(k x) sin(k y)),
    ``amplitude`` U and ``wavenumber`` k (2 pi: one period on the unit box)."""
    if dim != 2:
        raise SpecError("velocity.flow", "taylor_green is a 2D flow")
    U = number("velocity.amplitude", params.get("amplitude", 1.0))
    k = number("velocity.wavenumber", params.get("wavenumber", 2 * math.pi), positive=True)
    return [f"{U!r}*sin({k!r}*x)*cos({k!r}*y)", f"-{U!r}*cos({k!r}*x)*sin({k!r}*y)"]


FLOWS: dict[str, tuple[Callable[[Mapping, int], list[str]], tuple[str, ...]]] = {
    "translation": (_translation, ("speed",)),
    "rotation": (_rotation, ("rate", "center")),
    "shear": (_shear, ("rate",)),
    "taylor_green": (_taylor_green, ("amplitude", "wavenumber")),
}


def _point(key: str, value: Any, dim: int) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError(key, f"must be a list of {dim} numbers, got {shown(value)}")
    return tuple(number(key, v) for v in value)


def parse_velocity(value: Any, dim: int) -> Flow:
    """The ``velocity`` key: a list of ``dim`` expressions (x, y, z, t) or a named flow."""
    text = shown(value)
    if isinstance(value, Mapping):
        value = mapping("velocity", value)
        name = value.get("flow")
        if name not in FLOWS:
            raise unknown_key("velocity.flow", tuple(FLOWS), what=f"flow {name!r}")
        build, parameters = FLOWS[name]
        for key in value:
            if key != "flow" and key not in parameters:
                raise unknown_key(f"velocity.{key}", ("flow", *parameters))
        value = build(value, dim)
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError(
            "velocity",
            f"must be a list of {dim} expressions (one per axis) or a named flow "
            f"{{flow: {' | '.join(FLOWS)}, ...}}, got {text}",
        )
    components = tuple(
        parse_expression(c, f"velocity[{a}]", dim, time=True) for a, c in enumerate(value)
    )
    return Flow(components, text)


def check_flow(
    flow: Flow,
    domain: tuple[tuple[float, float], ...],
    walls: list[tuple[str, np.ndarray, np.ndarray]],
    inside: Callable[[np.ndarray], np.ndarray] | None,
    t_end: float | None,
) -> None:
    """Refuse a flow that has a divergence in the domain or crosses a wall: ``walls`` are
    (name, points, outward normals) of the sides that are not periodic, ``inside`` keeps
    the sample points in a shape (None: the box), over SAMPLES times up to t_end."""
    lo = np.array([a for a, _b in domain])
    hi = np.array([b for _a, b in domain])
    axes = [np.linspace(a, b, SAMPLES) for a, b in zip(lo, hi)]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo))
    if inside is not None:
        points = points[inside(points)]
    step = 1e-4 * float((hi - lo).max())
    times = np.linspace(0.0, t_end, SAMPLES) if flow.uses_time and t_end else [0.0]
    for t in times:
        v = flow(points, t)
        if not np.all(np.isfinite(v)):
            raise SpecError("velocity", f"{flow.text} is not finite in the domain at t = {t:g}")
        grad = flow.gradient(points, t, step)
        divergence = np.trace(grad, axis1=1, axis2=2)
        scale = max(np.abs(grad).max(), 1e-300)
        worst = int(np.argmax(np.abs(divergence)))
        if abs(divergence[worst]) > DIVERGENCE_TOL * scale:
            raise SpecError(
                "velocity",
                f"{flow.text} has div v = {divergence[worst]:.3g} at "
                f"{np.round(points[worst], 6).tolist()} (t = {t:g}): particles keep their "
                "volumes, which holds only for an incompressible flow (div v = 0)",
            )
        speed = max(np.abs(v).max(), 1e-300)
        for name, wall, normal in walls:
            across = np.abs(np.sum(flow(wall, t) * normal, axis=1))
            if len(across) and across.max() > WALL_TOL * speed:
                k = int(np.argmax(across))
                raise SpecError(
                    "velocity",
                    f"{flow.text} crosses the wall {name} (|v . n| = {across[k]:.3g} at "
                    f"{np.round(wall[k], 6).tolist()}, t = {t:g}): the flow must be "
                    "tangential to every side that is not periodic",
                )
