"""Graded resolution: the particle spacing as a field, and the graded lattice that follows it.

The ``resolution`` key (docs/graded-resolution.md) names features, box sides (``near``)
and points (``points``), and the spacing along each axis a is the 1D size field

    s_a(x) = min(dx, f + alpha * max(d_a(x) - band, 0)),   f = finest * dx,

with d_a(x) the distance along axis a to the nearest feature coordinate of that axis (lo
for a side ``x-``, hi for ``x+``, p_a for a point p) and dx = L_0 / nx the coarsest
spacing, as on the uniform lattice. Its slope alpha = (g - 1) / (g + 1) for the grading
g (``grading``) bounds the ratio of neighbouring cells by g (``axis_edges``).

The lattice is the tensor product of the axes' graded cells (as a stretched finite
difference grid; Thompson, Warsi & Mastin 1985, ch. 8): each axis's cell edges
e_0 = lo < e_1 < ... < e_n = hi equidistribute the density 1 / s_a,

    integral_{e_k}^{e_k+1} dx / s_a(x) = Phi / n,   Phi = integral_lo^hi dx / s_a,   n = ceil(Phi),

so that no cell is wider than s_a at its point of the mean value theorem (hence none
wider than dx), a particle sits at each cell centre (half its cell's width from a wall,
as on the uniform lattice) and its volume is the product of its cell's widths: the
volumes add up to the box's measure. An axis with no feature (or ``finest: 1``) keeps
the uniform lattice's coordinates lo + (i + 1/2) dx exactly, where it has no planes.

``planes`` forces cell edges at given coordinates of each axis (the planar material
interfaces, say): the planes b_0 = lo < b_1 < ... < b_m = hi cut the axis into segments,
and each segment is equidistributed on its own, n_k = ceil(Phi_k) cells of equal
integral Phi_k / n_k, Phi_k = integral_{b_k}^{b_k+1} dx / s_a. Every plane is then a cell
face and the particles beside it are half their cells' widths from it, as from a wall.
Inside a segment the ratio bound g holds as above (w = c_k s(xi), c_k = Phi_k / n_k);
across a plane the two cells come from segments of different c, and the same argument
gives

    w_right / w_left <= c_right (1 + alpha c_left) / (c_left (1 - alpha c_right)) <= g c_right / c_left,

so the bound becomes g max(c_left / c_right, c_right / c_left) (tested): near g between
long segments (c -> 1), at most 2 g beside a segment of Phi_k >= 1 (c_k >= 1/2), and up
to g / Phi_k beside a segment thinner than one cell of the field (it gets one cell, of
its own width). An axis with planes is never the uniform lattice's, even where every
plane lies on a uniform cell face (its cells are equal parts of the segments).
On a union or difference of boxes (``wall_planes``) the lattice is that of the bounding
box with a plane at every face coordinate of the member boxes, clipped to the cells whose
centres lie inside: every wall is then a cell face, each particle beside a wall is half
its cell's width from it, and the cells kept tile the shape (their volumes add up to its
measure). Another shape has walls no axis-aligned plane holds, and is refused.
Pure geometry: the particles (``sph.discretise.particles``) and the estimate use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, Mapping

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.geometry import box_faces
from sph.problem.validate import mapping, number, unknown_key

KEYS = ("near", "points", "planes", "finest", "band", "grading")
AXES = "xyz"
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")
GRADING_MAX = 2.0  # neighbouring cells differ by at most this ratio
DEFAULT_GRADING = 1.2
QUADRATURE = 8  # samples of the size field per finest cell (Phi by the trapezoid rule)


@dataclass(frozen=True)
class Resolution:
    """The parsed ``resolution`` key: the features and the size field's parameters."""

    near: tuple[str, ...]
    points: tuple[tuple[float, ...], ...]
    finest: float  # the finest spacing, a fraction of dx
    band: float  # the width beside each feature held at the finest spacing (a length)
    grading: float  # the largest ratio of neighbouring cells
    planes: tuple[tuple[float, ...], ...] = ((), (), ())  # forced cell edges of x, y, z

    @property
    def uniform(self) -> bool:
        """Whether the field is dx everywhere (``finest: 1`` or no feature)."""
        return self.finest == 1.0 or not (self.near or self.points)

    @property
    def slope(self) -> float:
        """alpha = (g - 1) / (g + 1): the size field's slope that bounds the ratio by g."""
        return (self.grading - 1) / (self.grading + 1)


def parse_resolution(key: str, value: Any) -> Resolution:
    """The ``resolution`` mapping, each entry checked on its own (the problem-dependent
    checks, sides of the box and points inside it, are ``check_resolution``'s)."""
    value = mapping(key, value)
    for name in value:
        if name not in KEYS:
            raise unknown_key(f"{key}.{name}", KEYS)
    near = value.get("near", [])
    if isinstance(near, str):
        near = [near]
    if not isinstance(near, (list, tuple)) or not all(isinstance(s, str) for s in near):
        raise SpecError(f"{key}.near", f"must be a list of box sides (x-, x+, ...), got {near!r}")
    for side in near:
        if side not in SIDES:
            raise unknown_key(f"{key}.near", SIDES, what=f"side {side!r}")
    if len(set(near)) != len(near):
        raise SpecError(f"{key}.near", f"names a side twice: {list(near)}")
    points = value.get("points", [])
    if not isinstance(points, (list, tuple)):
        raise SpecError(f"{key}.points", f"must be a list of points [x, y, ...], got {points!r}")
    parsed = []
    for index, point in enumerate(points):
        where = f"{key}.points[{index}]"
        if not isinstance(point, (list, tuple)) or not point:
            raise SpecError(where, f"must be a point [x, y, ...], got {point!r}")
        parsed.append(tuple(number(where, c) for c in point))
    planes = _parse_planes(f"{key}.planes", value.get("planes", {}))
    if not near and not parsed and not any(planes):
        raise SpecError(key, "names no feature: give near (box sides), points or planes")
    finest = number(f"{key}.finest", value.get("finest", 0.5), positive=True)
    if finest > 1:
        raise SpecError(
            f"{key}.finest", f"must be <= 1 (a fraction of the coarsest spacing dx), got {finest:g}"
        )
    band = number(f"{key}.band", value.get("band", 0.0), nonnegative=True)
    grading = number(f"{key}.grading", value.get("grading", DEFAULT_GRADING))
    if not 1 < grading <= GRADING_MAX:
        raise SpecError(
            f"{key}.grading",
            f"must be > 1 and <= {GRADING_MAX:g} (the largest ratio of neighbouring "
            f"spacings), got {grading:g}",
        )
    return Resolution(tuple(near), tuple(parsed), finest, band, grading, planes)


def _parse_planes(key: str, value: Any) -> tuple[tuple[float, ...], ...]:
    """``planes: {x: [...], y: [...], z: [...]}``: the forced cell edges of each axis,
    sorted, without repeats."""
    value = mapping(key, value)
    out: list[tuple[float, ...]] = [(), (), ()]
    for name, coordinates in value.items():
        if name not in AXES:
            raise unknown_key(f"{key}.{name}", tuple(AXES), what=f"axis {name!r}")
        if not isinstance(coordinates, (list, tuple)):
            coordinates = [coordinates]
        parsed = [number(f"{key}.{name}[{i}]", c) for i, c in enumerate(coordinates)]
        out[AXES.index(name)] = tuple(sorted(set(parsed)))
    return tuple(out)


def wall_planes(resolution: Resolution, shape, domain) -> Resolution:
    """``resolution`` with a plane at every face coordinate of ``shape``'s member boxes
    that lies strictly inside the bounding box ``domain`` (the user's planes kept): the
    lattice whose cells, clipped to the shape, have every wall as a face. A SpecError on
    ``resolution`` for a shape with a member that is not a box."""
    faces = box_faces(shape)
    if faces is None:
        raise SpecError(
            "resolution",
            "graded particles are built on a box or on unions and differences of "
            "axis-aligned boxes only, whose every wall a cell face of the graded lattice "
            "holds; this domain has a curved or slanted wall (a disk, sphere, annulus, "
            "cylinder or polygon): use a box domain, or no resolution",
        )
    planes = tuple(
        tuple(sorted({*own, *(c for c in axis if lo < c < hi)}))
        for own, axis, (lo, hi) in zip(resolution.planes, faces, domain)
    )
    planes += ((),) * (3 - len(planes))
    return replace(resolution, planes=planes)


def check_resolution(
    resolution: Resolution, dim: int, domain, periodic: Mapping[str, bool], shape=None
) -> None:
    """Refuse features that the box does not have: a side beyond ``dim``, a periodic side
    (no wall to refine towards), a point of the wrong dimension or outside the box (with
    a ``shape``, outside the shape: ``domain`` is then its bounding box, whose sides
    ``near`` names; a shape that is not made of boxes, ``wall_planes``)."""
    if shape is not None:
        wall_planes(resolution, shape, domain)
    for side in resolution.near:
        if SIDES.index(side) >= 2 * dim:
            raise SpecError("resolution.near", f"{side} is not a side of a {dim}D box")
        if periodic.get(side):
            raise SpecError(
                "resolution.near", f"{side} is periodic: it has no wall to refine towards"
            )
    for index, point in enumerate(resolution.points):
        where = f"resolution.points[{index}]"
        if len(point) != dim:
            raise SpecError(where, f"has {len(point)} coordinates in a {dim}D domain")
        if any(not lo <= c <= hi for c, (lo, hi) in zip(point, domain)):
            raise SpecError(where, f"{list(point)} is outside the domain {domain}")
        if shape is not None and shape.sdf(np.array([point]))[0] > 1e-9 * shape.scale:
            raise SpecError(where, f"{list(point)} is outside the domain's shape")
    for axis, planes in enumerate(resolution.planes):
        if not planes:
            continue
        where = f"resolution.planes.{AXES[axis]}"
        if axis >= dim:
            raise SpecError(where, f"{AXES[axis]} is not an axis of a {dim}D box")
        lo, hi = domain[axis]
        if any(not lo < c < hi for c in planes):
            raise SpecError(where, f"{list(planes)} must lie strictly inside [{lo:g}, {hi:g}]")
        if periodic.get(f"{AXES[axis]}-") or periodic.get(f"{AXES[axis]}+"):
            raise SpecError(
                where,
                "a periodic axis cannot have planes (its period would join cells of "
                "different widths)",
            )
    if resolution.points and any(periodic.values()):
        raise SpecError(
            "resolution.points",
            "a periodic axis cannot be graded round a point (its period would join cells "
            "of different widths); refine towards non-periodic sides only",
        )


def features(resolution: Resolution, axis: int, lo: float, hi: float) -> np.ndarray:
    """The coordinates along ``axis`` that the size field refines towards."""
    out = [lo if side[1] == "-" else hi for side in resolution.near if "xyz".index(side[0]) == axis]
    out += [p[axis] for p in resolution.points]
    return np.array(sorted(set(out)), dtype=float)


def size_field(x: np.ndarray, at: np.ndarray, dx: float, resolution: Resolution) -> np.ndarray:
    """s(x) = min(dx, f + alpha max(d(x) - band, 0)) (module docstring), d the distance to
    the nearest of the coordinates ``at``."""
    if not len(at):
        return np.full(len(x), dx)
    d = np.abs(x[:, None] - at[None, :]).min(axis=1)
    f = resolution.finest * dx
    return np.minimum(dx, f + resolution.slope * np.maximum(d - resolution.band, 0.0))


def axis_edges(
    lo: float, hi: float, dx: float, n_uniform: int, resolution: Resolution, axis: int
) -> np.ndarray:
    """The cell edges of one axis equidistributing 1 / s on each segment between its
    forced edges (module docstring); the uniform lattice's edges lo + i dx (n_uniform
    cells) where the field is dx on the whole axis and it has no planes."""
    if axis_uniform(resolution, axis, lo, hi):
        return lo + np.arange(n_uniform + 1) * dx
    at = features(resolution, axis, lo, hi)
    bounds = np.array([lo, *resolution.planes[axis], hi])
    samples = int(math.ceil(QUADRATURE * (hi - lo) / (resolution.finest * dx))) + 1
    x = np.unique(
        np.concatenate(
            [np.linspace(lo, hi, samples), at, at - resolution.band, at + resolution.band, bounds]
        )
    )
    x = x[(x >= lo) & (x <= hi)]
    density = 1.0 / size_field(x, at, dx, resolution)
    phi = np.concatenate([[0.0], np.cumsum(np.diff(x) * (density[1:] + density[:-1]) / 2)])
    at_bounds = phi[np.searchsorted(x, bounds)]  # each bound is a sample
    edges = [np.array([lo])]
    for k in range(len(bounds) - 1):
        segment = at_bounds[k + 1] - at_bounds[k]
        n = max(1, int(math.ceil(segment * (1 - 1e-12))))
        inner = np.interp(at_bounds[k] + np.arange(1, n) * (segment / n), phi, x)
        edges += [inner, bounds[k + 1 : k + 2]]
    return np.concatenate(edges)


def graded_axes(domain, dx: float, counts, resolution: Resolution) -> list[np.ndarray]:
    """The cell edges of every axis of the box ``domain`` (``counts`` uniform cells each)."""
    return [
        axis_edges(lo, hi, dx, n, resolution, axis)
        for axis, ((lo, hi), n) in enumerate(zip(domain, counts))
    ]


def axis_centres(edges: np.ndarray, lo: float, dx: float, uniform: bool) -> np.ndarray:
    """The cell centres of an axis: lo + (i + 1/2) dx on a uniform axis (the lattice's own
    coordinates, bit for bit), else the edges' midpoints."""
    if uniform:
        return lo + (np.arange(len(edges) - 1) + 0.5) * dx
    return (edges[1:] + edges[:-1]) / 2


def axis_uniform(resolution: Resolution, axis: int, lo: float, hi: float) -> bool:
    """Whether the axis is the uniform lattice's: no planes, and the field dx on it."""
    return not resolution.planes[axis] and (
        resolution.uniform or not len(features(resolution, axis, lo, hi))
    )
