"""Domains beyond boxes: disks, annuli, polygons, spheres, cylinders and boxes, and their
unions and differences (docs/run-spec.md, "Domains").

A shape answers, for points x (n, dim):

* ``sdf(x)``: the signed distance to its boundary, negative inside (exact for the
  primitives; for a union min_i sdf_i, for a difference max(sdf_a, -sdf_b), exact outside
  a union and a bound elsewhere, enough to tell inside from outside);
* ``project(x)``: the nearest point of its boundary, the outward unit normal there and the
  boundary part it lies on (an index into ``parts``, the names the ``boundary`` keys use);
* ``sample(spacing)``: points on its boundary about ``spacing`` apart, with normals and parts;
* ``measure``: its length, area or volume.

A composite's boundary is the part of its children's boundaries that separates its
inside from its outside: a child's boundary point p with outward normal n (flipped for the
subtracted shape) is kept when sdf(p + eps n) > 0 > sdf(p - eps n). ``project`` on a
composite takes the nearest of the nearest kept sample (a k-d tree over the samples
``prepare(spacing)`` made) and the children's exact nearest points that are kept.
Polygons use shapely (point-in-polygon, area, orientation); curved composites in 2D get
their area from shapely's polygonal approximation at 4096 segments per circle (relative
error below 1e-6); 3D composites by quadrature on a 160^3 lattice of the bounding box,
1D ones on 10^6 points; a composite of boxes only has its exact measure, from the cells
between its faces.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Mapping

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.validate import listing, mapping, number, shown, unknown_key

AXES = "xyz"
EPS = 1e-9  # relative to the bounding box: the step off a boundary that tells its sides apart
ON_WALL = (
    1e-9  # a lattice point this many spacings from the wall lies on it: a ghost, not a particle
)


def norm(v: np.ndarray) -> np.ndarray:
    """|v| per row, the squares summed column by column: the sums of
    np.sqrt((v ** 2).sum(axis=1)) in the same order, 2x to 3x faster than that reduction
    along rows of 2 or 3."""
    return np.sqrt(sum(v[:, a] ** 2 for a in range(v.shape[1])))


def _row_max(q: np.ndarray) -> np.ndarray:
    """max_a q[:, a], column by column (as ``norm``)."""
    return functools.reduce(np.maximum, (q[:, a] for a in range(q.shape[1])))


def _unit(v: np.ndarray, fallback: np.ndarray) -> np.ndarray:
    length = norm(v)
    out = np.where(length[:, None] > 0, v / np.where(length > 0, length, 1)[:, None], fallback)
    return out


class Shape:
    """Base of the shapes (module docstring)."""

    dim: int
    parts: tuple[str, ...]
    bounds: tuple[tuple[float, float], ...]

    def sdf(self, x: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def project(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def sample(self, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        raise NotImplementedError

    def sdf_within(self, x: np.ndarray, width: float) -> np.ndarray:
        """``sdf(x)`` where it is below ``width`` in magnitude, and -width or width (its
        sign) beyond: what a test against a band of the wall needs, at the cost of the
        band (a polygon searches its edges no farther than ``width``)."""
        return np.clip(self.sdf(x), -width, width)

    def contains(self, x: np.ndarray) -> np.ndarray:
        return self.sdf_within(np.asarray(x, dtype=float), EPS * self.scale) < 0

    def inside(self, x: np.ndarray, tol: float) -> np.ndarray:
        """Points strictly inside: farther than ``tol`` from the wall. A point with
        |sdf| <= tol is on the wall only if its nearest wall point is within ``tol`` (a
        union's members meet on faces where sdf is 0 inside the union)."""
        distance = self.sdf_within(x, 2 * tol) if tol > 0 else self.sdf(x)
        out = distance < -tol
        near = np.flatnonzero(np.abs(distance) <= tol)
        if len(near):
            wall = self.project(x[near])[0]
            out[near] = ((wall - x[near]) ** 2).sum(axis=1) > tol**2
        return out

    def prepare(self, spacing: float) -> None:
        """Get ready to ``project`` at resolution ``spacing`` (composites sample their walls)."""

    def samples(self, spacing: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``sample(spacing)``, computed once per spacing (the spec checks each part on them)."""
        cache = self.__dict__.setdefault("_samples_at", {})
        if spacing not in cache:
            cache[spacing] = self.sample(spacing)
        return cache[spacing]

    def part_samples(self, spacing: float, part: str) -> np.ndarray:
        """The points of ``samples(spacing)`` on the wall part ``part``, in their order;
        grouped once per spacing, so that asking for every part costs one pass over the
        samples (a polygon may have thousands of parts)."""
        cache = self.__dict__.setdefault("_parts_at", {})
        if spacing not in cache:
            points, _normals, parts = self.samples(spacing)
            order = np.argsort(parts, kind="stable")
            starts = np.searchsorted(parts[order], np.arange(len(self.parts) + 1))
            cache[spacing] = (points[order], starts, {p: k for k, p in enumerate(self.parts)})
        points, starts, index = cache[spacing]
        k = index[part]
        return points[starts[k] : starts[k + 1]]

    @property
    def scale(self) -> float:
        return max(hi - lo for lo, hi in self.bounds)

    def members(self, key: str):
        """(key, shape) of each piece that must hold particles of its own: the shape itself;
        a union's members, each in turn (``key`` is the key of this shape's spec)."""
        yield key, self


class Box(Shape):
    """[lo_0, hi_0] x ... ; parts x-, x+, y-, ... (its own faces)."""

    def __init__(self, pairs):
        self.lo = np.array([a for a, _ in pairs], dtype=float)
        self.hi = np.array([b for _, b in pairs], dtype=float)
        self.dim = len(pairs)
        self.parts = tuple(AXES[a] + s for a in range(self.dim) for s in "-+")
        self.bounds = tuple((float(a), float(b)) for a, b in zip(self.lo, self.hi))
        with np.errstate(over="ignore"):  # refused when not finite (_sized)
            self.measure = float(np.prod(self.hi - self.lo))

    def _excess(self, x):
        return np.maximum(self.lo - x, x - self.hi)  # > 0 beyond a face, per axis

    def sdf(self, x):
        q = self._excess(x)
        return norm(np.maximum(q, 0)) + np.minimum(_row_max(q), 0)

    def project(self, x):
        """The nearest point of the faces; of faces equally near (within EPS of the scale:
        a point beyond an edge or corner, or on a diagonal inside) the first axis's,
        whatever the rounding of the point's coordinates."""
        q = self._excess(x)
        axis = np.argmax(q >= q.max(axis=1, keepdims=True) - EPS * self.scale, axis=1)
        rows = np.arange(len(x))
        upper = (x[rows, axis] - (self.lo[axis] + self.hi[axis]) / 2) > 0
        inside = q.max(axis=1) <= 0
        point = np.clip(x, self.lo, self.hi)
        point[rows[inside], axis[inside]] = np.where(upper, self.hi[axis], self.lo[axis])[inside]
        face = np.zeros_like(x)
        face[rows, axis] = np.where(upper, 1.0, -1.0)
        normal = np.where(inside[:, None], face, _unit(x - point, face))
        return point, normal, 2 * axis + upper

    def sample(self, spacing):
        points, normals, parts = [], [], []
        for a in range(self.dim):
            others = [b for b in range(self.dim) if b != a]
            axes = [
                np.linspace(
                    self.lo[b],
                    self.hi[b],
                    max(2, math.ceil((self.hi[b] - self.lo[b]) / spacing) + 1),
                )
                for b in others
            ]
            grid = (
                np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(others))
                if others
                else np.zeros((1, 0))
            )
            for s, wall in ((-1.0, self.lo[a]), (1.0, self.hi[a])):
                p = np.zeros((len(grid), self.dim))
                p[:, others] = grid
                p[:, a] = wall
                n = np.zeros_like(p)
                n[:, a] = s
                points.append(p), normals.append(n), parts.append(np.full(len(p), 2 * a + (s > 0)))
        return np.vstack(points), np.vstack(normals), np.concatenate(parts)


class Ball(Shape):
    """A disk (2D, part ``wall``) or a sphere (3D, part ``wall``): |x - c| <= R."""

    def __init__(self, center, radius, dim):
        self.c, self.R, self.dim = np.asarray(center, dtype=float), float(radius), dim
        self.parts = ("wall",)
        self.bounds = tuple((float(c - radius), float(c + radius)) for c in self.c)
        R = self.R  # products, not powers: an overflow is inf, not an OverflowError
        self.measure = math.pi * R * R if dim == 2 else 4 / 3 * math.pi * R * R * R

    def sdf(self, x):
        return norm(x - self.c) - self.R

    def project(self, x):
        fallback = np.eye(self.dim)[0]
        n = _unit(x - self.c, fallback)
        return self.c + self.R * n, n, np.zeros(len(x), dtype=np.int64)

    def sample(self, spacing):
        if self.dim == 2:
            count = max(16, math.ceil(2 * math.pi * self.R / spacing))
            angle = 2 * math.pi * np.arange(count) / count
            n = np.column_stack([np.cos(angle), np.sin(angle)])
        else:  # a Fibonacci lattice on the sphere
            count = max(64, math.ceil(4 * math.pi * self.R**2 / spacing**2))
            k = np.arange(count) + 0.5
            polar = np.arccos(1 - 2 * k / count)
            azimuth = math.pi * (1 + 5**0.5) * k
            n = np.column_stack(
                [np.cos(azimuth) * np.sin(polar), np.sin(azimuth) * np.sin(polar), np.cos(polar)]
            )
        return self.c + self.R * n, n, np.zeros(len(n), dtype=np.int64)


class Annulus(Shape):
    """inner <= |x - c| <= outer in 2D; parts ``inner`` and ``outer``."""

    def __init__(self, center, inner, outer):
        self.c, self.Ri, self.Ro, self.dim = (
            np.asarray(center, dtype=float),
            float(inner),
            float(outer),
            2,
        )
        self.parts = ("inner", "outer")
        self.bounds = tuple((float(c - outer), float(c + outer)) for c in self.c)
        self.measure = math.pi * (self.Ro - self.Ri) * (self.Ro + self.Ri)

    def sdf(self, x):
        r = norm(x - self.c)
        return np.maximum(r - self.Ro, self.Ri - r)

    def project(self, x):
        e = _unit(x - self.c, np.array([1.0, 0.0]))
        outer = norm(x - self.c) > (self.Ri + self.Ro) / 2
        radius = np.where(outer, self.Ro, self.Ri)
        return self.c + radius[:, None] * e, np.where(outer[:, None], e, -e), outer.astype(np.int64)

    def sample(self, spacing):
        points, normals, parts = [], [], []
        for part, radius, sign in ((0, self.Ri, -1.0), (1, self.Ro, 1.0)):
            count = max(16, math.ceil(2 * math.pi * radius / spacing))
            angle = 2 * math.pi * np.arange(count) / count
            e = np.column_stack([np.cos(angle), np.sin(angle)])
            points.append(self.c + radius * e), normals.append(sign * e)
            parts.append(np.full(count, part))
        return np.vstack(points), np.vstack(normals), np.concatenate(parts)


MAX_VERTICES = 100_000  # vertices of a polygon, its holes' included, at most
MAX_PARTS = 10_000  # wall parts of a domain at most (a polygon's edge is one, unless named)
DIRECT_EDGES = 64  # up to this many edges the nearest is found by a loop over them
NEAREST_CHUNK = 100_000  # points per query of the edges' search tree


class Polygon(Shape):
    """A polygon with holes (2D); parts ``edge0``, ``edge1``, ... of the outer ring in the
    order given (edge i from vertex i to vertex i + 1), then ``hole0_edge0``, ..., or
    ``names`` given for the outer ring.

    Its cost is near-linear in the vertex count: the nearest edge of a point is looked up
    in a search tree of the edges (shapely's STRtree) beyond DIRECT_EDGES edges, and the
    parts and samples are built without a loop over the edges."""

    def __init__(self, vertices, holes=(), names=None):
        import shapely

        self.dim = 2
        rings = [np.asarray(vertices, dtype=float)] + [np.asarray(h, dtype=float) for h in holes]
        self.polygon = shapely.Polygon(rings[0], [r for r in rings[1:]])
        shapely.prepare(self.polygon)
        starts, ends, outward, names_out = [], [], [], []
        for index, ring in enumerate(rings):
            area2 = np.sum(
                ring[:, 0] * np.roll(ring[:, 1], -1) - np.roll(ring[:, 0], -1) * ring[:, 1]
            )
            ccw = area2 > 0
            # the domain lies left of a counter-clockwise outer ring and right of a hole's
            sign = 1.0 if ccw == (index == 0) else -1.0
            a, b = ring, np.roll(ring, -1, axis=0)
            d = b - a
            normal = sign * np.column_stack([d[:, 1], -d[:, 0]]) / norm(d)[:, None]
            starts.append(a), ends.append(b), outward.append(normal)
            if index == 0:
                names_out += (
                    list(names) if names is not None else [f"edge{k}" for k in range(len(ring))]
                )
            else:
                names_out += [f"hole{index - 1}_edge{k}" for k in range(len(ring))]
        self.a, self.b = np.vstack(starts), np.vstack(ends)
        self.edge_normal = np.vstack(outward)
        part_of = {n: k for k, n in enumerate(dict.fromkeys(names_out))}
        self.parts = tuple(part_of)
        self.edge_part = np.array([part_of[n] for n in names_out])
        lo, hi = rings[0].min(axis=0), rings[0].max(axis=0)
        self.bounds = tuple((float(a), float(b)) for a, b in zip(lo, hi))
        self.measure = float(self.polygon.area)
        self._tree = self._segments = None

    def _nearest(self, x, within=None):
        """Per point: the nearest edge, the nearest point on it and where along it (0..1);
        of equally near edges the first. Up to DIRECT_EDGES edges by a pass over each
        edge; beyond, only the edges that have a point of ``_pieces`` within the nearest
        distance plus half a piece are measured, by the same arithmetic (``_on_edges``),
        so the answer is the same. With ``within``, a point farther than that from every
        edge is not searched: its distance is inf (and its other values 0)."""
        if len(self.a) <= DIRECT_EDGES:
            best = np.full(len(x), np.inf)
            point = np.zeros_like(x)
            edge, along = np.zeros(len(x), dtype=np.int64), np.zeros(len(x))
            for k in range(len(self.a)):
                dist, p, s = self._on_edges(x, np.full(len(x), k))
                closer = dist < best
                best[closer], point[closer], edge[closer], along[closer] = (
                    dist[closer],
                    p[closer],
                    k,
                    s[closer],
                )
            if within is not None:
                best[best > within] = np.inf
            return best, point, edge, along
        parts = [
            self._nearest_in_tree(x[k : k + NEAREST_CHUNK], within)
            for k in range(0, len(x), NEAREST_CHUNK)
        ]
        if not parts:
            return np.zeros(0), np.zeros((0, 2)), np.zeros(0, dtype=np.int64), np.zeros(0)
        best, point, edge, along = (np.concatenate(column) for column in zip(*parts))
        return best, point, edge, along

    def _pieces(self):
        """A k-d tree of the midpoints of the edges cut into pieces of at most the mean
        edge length (at most twice as many pieces as edges): every point of an edge is
        within ``_half`` of a midpoint of its own pieces (``_piece_edge``)."""
        if self._tree is None:
            from scipy.spatial import cKDTree

            length = norm(self.b - self.a)
            count = np.maximum(1, np.ceil(length / length.mean())).astype(np.int64)
            edge = np.repeat(np.arange(len(self.a)), count)
            k = np.arange(len(edge)) - np.repeat(np.cumsum(count) - count, count)
            s = (k + 0.5) / count[edge]
            self._tree = cKDTree(self.a[edge] + s[:, None] * (self.b - self.a)[edge])
            self._piece_edge = edge
            self._half = float((length / count).max() / 2) + 1e-12 * self.scale
        return self._tree

    def _nearest_in_tree(self, x, within=None):
        """``_nearest`` beyond DIRECT_EDGES edges: the nearest piece (``_pieces``) gives an
        edge and its distance d0, at least the nearest distance d; the edges within d0
        (shapely's STRtree of the edges, with a margin for rounding) hold every edge
        within d, and only those are measured."""
        import shapely

        tree = self._pieces()
        bound = np.inf if within is None else within + self._half
        r0, i0 = tree.query(x, distance_upper_bound=bound * (1 + 1e-9))
        found = np.flatnonzero(np.isfinite(r0))
        d0 = self._on_edges(x[found], self._piece_edge[i0[found]])[0]
        if within is not None:
            d0 = np.minimum(d0, within)
        if self._segments is None:
            self._segments = shapely.STRtree(
                shapely.linestrings(np.stack([self.a, self.b], axis=1))
            )
        which, edges = self._segments.query(
            shapely.points(x[found]),
            predicate="dwithin",
            distance=d0 * (1 + 1e-9) + 1e-12 * self.scale,
        )
        which = found[which]
        dist, p, s = self._on_edges(x[which], edges)
        order = np.lexsort((edges, dist, which))  # per point: the nearest, then the first edge
        first = order[np.r_[True, which[order][1:] != which[order][:-1]]] if len(order) else order
        rows = which[first]
        # each point's nearest edge is among its candidates, or it is farther than within
        assert within is not None or len(rows) == len(found)
        best, point = np.full(len(x), np.inf), np.zeros_like(x)
        edge, along = np.zeros(len(x), dtype=np.int64), np.zeros(len(x))
        best[rows], point[rows], edge[rows], along[rows] = (
            dist[first],
            p[first],
            edges[first],
            s[first],
        )
        if within is not None:
            best[best > within] = np.inf
        return best, point, edge, along

    def _on_edges(self, x, edges):
        """For each point x[i] and edge edges[i]: the distance to the edge, the nearest point
        on it and where along it (0..1)."""
        a, d = self.a[edges], self.b[edges] - self.a[edges]
        rel = x - a
        s = np.clip(
            (rel[:, 0] * d[:, 0] + rel[:, 1] * d[:, 1]) / (d[:, 0] ** 2 + d[:, 1] ** 2), 0, 1
        )
        p = a + s[:, None] * d
        return norm(x - p), p, s

    def sdf(self, x):
        import shapely

        distance = self._nearest(x)[0]
        inside = shapely.contains_xy(self.polygon, x[:, 0], x[:, 1])
        return np.where(inside, -distance, distance)

    def sdf_within(self, x, width):
        import shapely

        distance = np.minimum(self._nearest(x, within=width)[0], width)
        inside = shapely.contains_xy(self.polygon, x[:, 0], x[:, 1])
        return np.where(inside, -distance, distance)

    def project(self, x):
        import shapely

        distance, point, edge, along = self._nearest(x)
        normal = self.edge_normal[edge]
        at_vertex = (along <= 0) | (along >= 1)
        inside = shapely.contains_xy(self.polygon, x[:, 0], x[:, 1])
        outside = np.where(inside, -distance, distance) > 0
        toward = _unit(np.where(outside[:, None], x - point, point - x), normal)
        return point, np.where(at_vertex[:, None], toward, normal), self.edge_part[edge]

    def sample(self, spacing):
        """Points along each edge, ends included, about ``spacing`` apart (each edge's as
        ``np.linspace`` places them)."""
        d = self.b - self.a
        counts = np.maximum(2, np.ceil(norm(d) / spacing).astype(np.int64) + 1)
        edge = np.repeat(np.arange(len(self.a)), counts)
        step = np.arange(len(edge)) - np.repeat(np.cumsum(counts) - counts, counts)
        s = step * (1.0 / (counts - 1))[edge]
        s[np.cumsum(counts) - 1] = 1.0  # the last point of each edge at its end
        points = self.a[edge] + s[:, None] * d[edge]
        return points, self.edge_normal[edge], self.edge_part[edge]


class Cylinder(Shape):
    """A capped circular cylinder (3D) along ``axis``, centre ``center`` (its middle),
    ``radius`` and ``length``; parts ``side``, ``bottom``, ``top``."""

    def __init__(self, center, radius, length, axis):
        self.c, self.R, self.L, self.axis, self.dim = (
            np.asarray(center, dtype=float),
            float(radius),
            float(length),
            AXES.index(axis),
            3,
        )
        self.across = [a for a in range(3) if a != self.axis]
        self.parts = ("side", "bottom", "top")
        half = np.full(3, self.R)
        half[self.axis] = self.L / 2
        self.bounds = tuple((float(c - h), float(c + h)) for c, h in zip(self.c, half))
        self.measure = math.pi * self.R * self.R * self.L

    def _split(self, x):
        rel = x - self.c
        radial = rel.copy()
        radial[:, self.axis] = 0
        return rel, radial, norm(radial), rel[:, self.axis]

    def sdf(self, x):
        _rel, _radial, r, z = self._split(x)
        q = np.column_stack([r - self.R, np.abs(z) - self.L / 2])
        return norm(np.maximum(q, 0)) + np.minimum(_row_max(q), 0)

    def project(self, x):
        _rel, radial, r, z = self._split(x)
        fallback = np.eye(3)[self.across[0]]
        e = _unit(radial, fallback)
        up = np.eye(3)[self.axis]
        dr, dz = r - self.R, np.abs(z) - self.L / 2
        cap = dz > dr  # the cap is nearer (inside) or more violated (outside)
        top = z > 0
        rc = np.minimum(r, self.R)
        zc = np.clip(z, -self.L / 2, self.L / 2)
        zc = np.where(cap, np.where(top, self.L / 2, -self.L / 2), zc)
        rc = np.where(cap, rc, self.R)
        point = self.c + rc[:, None] * e + zc[:, None] * up
        face = np.where(cap[:, None], np.where(top[:, None], up, -up), e)
        outside = (dr > 0) | (dz > 0)
        normal = np.where(outside[:, None], _unit(x - point, face), face)
        part = np.where(cap, np.where(top, 2, 1), 0)
        return point, normal, part

    def sample(self, spacing):
        up, (a1, a2) = np.eye(3)[self.axis], (np.eye(3)[self.across[0]], np.eye(3)[self.across[1]])
        count = max(16, math.ceil(2 * math.pi * self.R / spacing))
        angle = 2 * math.pi * np.arange(count) / count
        ring = np.outer(np.cos(angle), a1) + np.outer(np.sin(angle), a2)
        heights = np.linspace(-self.L / 2, self.L / 2, max(2, math.ceil(self.L / spacing) + 1))
        side = (self.c + self.R * ring[None, :, :] + heights[:, None, None] * up).reshape(-1, 3)
        side_n = np.tile(ring, (len(heights), 1))
        grid = np.arange(-self.R, self.R + spacing / 2, spacing)
        u, v = np.meshgrid(grid, grid, indexing="ij")
        keep = u**2 + v**2 <= self.R**2
        disk = np.outer(u[keep], a1) + np.outer(v[keep], a2)
        bottom = self.c + disk - self.L / 2 * up
        top = self.c + disk + self.L / 2 * up
        points = np.vstack([side, bottom, top])
        normals = np.vstack([side_n, np.tile(-up, (len(disk), 1)), np.tile(up, (len(disk), 1))])
        parts = np.concatenate([np.zeros(len(side)), np.ones(len(disk)), np.full(len(disk), 2)])
        return points, normals, parts.astype(np.int64)


class Composite(Shape):
    """A union of shapes, or a difference of two (``kind``)."""

    def __init__(self, kind: str, children: list[Shape]):
        self.kind, self.children, self.dim = kind, children, children[0].dim
        self.parts = tuple(dict.fromkeys(p for c in children for p in c.parts))
        index = {p: k for k, p in enumerate(self.parts)}
        self.maps = [np.array([index[p] for p in c.parts]) for c in children]
        first = children[0].bounds
        if kind == "union":
            self.bounds = tuple(
                (min(c.bounds[a][0] for c in children), max(c.bounds[a][1] for c in children))
                for a in range(self.dim)
            )
        else:
            self.bounds = first
        self._spacing, self._tree = None, None

    def sdf(self, x):
        return self._combine([c.sdf(x) for c in self.children])

    def sdf_within(self, x, width):
        # clipping commutes with the min and max that combine the members
        return self._combine([c.sdf_within(x, width) for c in self.children])

    def _combine(self, values):
        if self.kind == "union":
            return np.min(values, axis=0)
        return np.maximum(values[0], -values[1])

    def _flip(self, index: int) -> float:
        return -1.0 if self.kind == "difference" and index == 1 else 1.0

    def _kept(self, points, normals) -> np.ndarray:
        eps = EPS * self.scale * 1e3
        outer = self.sdf_within(points + eps * normals, eps)
        return (outer > 0) & (self.sdf_within(points - eps * normals, eps) < 0)

    def sample(self, spacing):
        points, normals, parts = [], [], []
        for index, child in enumerate(self.children):
            p, n, part = child.sample(spacing)
            n = self._flip(index) * n
            keep = self._kept(p, n)
            (
                points.append(p[keep]),
                normals.append(n[keep]),
                parts.append(self.maps[index][part[keep]]),
            )
        return np.vstack(points), np.vstack(normals), np.concatenate(parts)

    def prepare(self, spacing):
        from scipy.spatial import cKDTree

        if self._spacing is not None and self._spacing <= spacing:
            return
        self._samples = self.sample(spacing)
        self._tree, self._spacing = cKDTree(self._samples[0]), spacing
        for child in self.children:
            child.prepare(spacing)

    def project(self, x):
        """The nearest of: the nearest kept sample, and each child's nearest point where
        that point is kept; of two children's points equally near (within EPS of the
        scale: a point beyond a concave edge, on the bisector of its faces) the later
        child's, whatever the rounding of the point's coordinates."""
        if self._tree is None:
            self.prepare(self.scale / 400)
        samples, normals, parts = self._samples
        best, nearest = self._tree.query(x)
        point, normal, part = (
            samples[nearest].copy(),
            normals[nearest].copy(),
            parts[nearest].copy(),
        )
        for index, child in enumerate(self.children):
            p, n, k = child.project(x)
            n = self._flip(index) * n
            distance = norm(p - x)
            better = self._kept(p, n) & (distance <= best + EPS * self.scale)
            point[better], normal[better] = p[better], n[better]
            part[better], best[better] = self.maps[index][k[better]], distance[better]
        return point, normal, part

    def members(self, key):
        if self.kind == "difference":
            yield from super().members(key)
            return
        for index, child in enumerate(self.children):
            yield from child.members(f"{key}.union[{index}]")

    def leaves(self):
        for child in self.children:
            yield from child.leaves() if isinstance(child, Composite) else (child,)

    @property
    def measure(self) -> float:
        if all(isinstance(leaf, Box) for leaf in self.leaves()):
            return _box_measure(self)
        if self.dim == 2:
            return float(_shapely(self).area)
        return _quadrature_measure(self, 160 if self.dim == 3 else 10**6)


def box_faces(shape: Shape) -> tuple[tuple[float, ...], ...] | None:
    """The coordinates of the faces of a box, or of the member boxes of a union or
    difference of boxes, along each axis (sorted, each once); None for a shape with any
    other member (a curved or slanted wall, which no axis-aligned plane holds)."""
    leaves = list(shape.leaves()) if isinstance(shape, Composite) else [shape]
    if not all(isinstance(leaf, Box) for leaf in leaves):
        return None
    return tuple(
        tuple(sorted({float(v) for leaf in leaves for v in (leaf.lo[a], leaf.hi[a])}))
        for a in range(shape.dim)
    )


def _box_measure(shape: Composite) -> float:
    """The exact measure of a union or difference of boxes: the sum of the cells, between
    consecutive coordinates of the boxes' faces, whose centres lie inside."""
    edges = [
        np.unique([v for leaf in shape.leaves() for v in (leaf.lo[a], leaf.hi[a])])
        for a in range(shape.dim)
    ]
    centres = np.meshgrid(*[(e[1:] + e[:-1]) / 2 for e in edges], indexing="ij")
    sizes = np.meshgrid(*[np.diff(e) for e in edges], indexing="ij")
    inside = shape.contains(np.stack([c.ravel() for c in centres], axis=1))
    return float(np.prod([s.ravel() for s in sizes], axis=0)[inside].sum())


def _shapely(shape: Shape):
    """A shapely geometry of a 2D shape (circles as 4096-gons)."""
    import shapely

    if isinstance(shape, Box):
        return shapely.box(*shape.lo, *shape.hi)
    if isinstance(shape, Ball):
        return shapely.Point(*shape.c).buffer(shape.R, quad_segs=1024)
    if isinstance(shape, Annulus):
        return (
            shapely.Point(*shape.c)
            .buffer(shape.Ro, quad_segs=1024)
            .difference(shapely.Point(*shape.c).buffer(shape.Ri, quad_segs=1024))
        )
    if isinstance(shape, Polygon):
        return shape.polygon
    parts = [_shapely(c) for c in shape.children]
    return shapely.union_all(parts) if shape.kind == "union" else parts[0].difference(parts[1])


def _quadrature_measure(shape: Shape, count: int) -> float:
    """The length (1D) or volume (3D) of a shape by the midpoint rule on a count^dim
    lattice of its bounds, a plane of it at a time."""
    lo = np.array([a for a, _ in shape.bounds])
    widths = np.array([b - a for a, b in shape.bounds]) / count
    axes = [lo[a] + (np.arange(count) + 0.5) * widths[a] for a in range(shape.dim)]
    if shape.dim == 1:
        return float(shape.contains(axes[0][:, None]).sum() * widths[0])
    inside = 0
    for x0 in axes[0]:
        y, z = np.meshgrid(axes[1], axes[2], indexing="ij")
        points = np.column_stack([np.full(y.size, x0), y.ravel(), z.ravel()])
        inside += int(shape.contains(points).sum())
    return float(inside * np.prod(widths))


# -- parsing --------------------------------------------------------------------------------

SHAPES = {
    "box": (1, 2, 3),
    "disk": (2,),
    "annulus": (2,),
    "polygon": (2,),
    "sphere": (3,),
    "cylinder": (3,),
    "union": (1, 2, 3),
    "difference": (1, 2, 3),
}


def _point(key, value, dim):
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError(key, f"must be a point of {dim} coordinates, got {shown(value)}")
    return [number(key, v) for v in value]


def _box(key, value, dim) -> Box:
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError(key, f"must be {dim} pairs [lo, hi] (one per axis), got {shown(value)}")
    pairs = []
    for axis, pair in zip(AXES, value):
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise SpecError(f"{key}.{axis}", f"must be a pair [lo, hi], got {shown(pair)}")
        lo, hi = (number(f"{key}.{axis}", v) for v in pair)
        if not hi > lo:
            raise SpecError(f"{key}.{axis}", f"needs lo < hi, got [{lo:g}, {hi:g}]")
        pairs.append((lo, hi))
    return Box(pairs)


def _keys(key, spec, allowed, required):
    spec = mapping(key, spec)
    for k in spec:
        if k not in allowed:
            raise unknown_key(f"{key}.{k}", allowed)
    for k in required:
        if k not in spec:
            raise SpecError(f"{key}.{k}", "missing")
    return spec


def _ring(key, value, minimum=3):
    """The points of a closed ring; a point repeated next to itself (the closing point of
    a ring written closed, as shapely and GeoJSON write them) is taken once."""
    if not isinstance(value, (list, tuple)):
        raise SpecError(
            key, f"must be a list of at least {minimum} points [x, y], got {shown(value)}"
        )
    points = [_point(f"{key}[{i}]", v, 2) for i, v in enumerate(value)]
    points = [p for i, p in enumerate(points) if p != points[i - 1]] if len(points) > 1 else points
    if len(points) < minimum:
        raise SpecError(
            key, f"must be a list of at least {minimum} distinct points [x, y], got {shown(value)}"
        )
    return points


def parse_shape(key: str, value, dim: int) -> Shape:
    """The shape of ``domain`` (module docstring; a list of pairs is a box), whose bounding
    box and measure floating point holds (``_sized``)."""
    shape = _parse_shape(key, value, dim)
    if isinstance(value, Mapping) and len(value) == 1:
        key = f"{key}.{next(iter(value))}"
    return _sized(key, shape)


def _sized(key: str, shape: Shape) -> Shape:
    """``shape``, if its bounding box is finite with every side of positive width in
    floating point, and a primitive's length, area or volume is finite and positive (a
    composite's members are checked each)."""
    for axis, (lo, hi) in zip(AXES, shape.bounds):
        if not (math.isfinite(lo) and math.isfinite(hi) and math.isfinite(hi - lo)):
            raise SpecError(key, f"reaches beyond floating point on axis {axis} ([{lo:g}, {hi:g}])")
        if not hi - lo > 0:
            raise SpecError(
                key,
                f"has no width on axis {axis} in floating point ([{lo:.17g}, {hi:.17g}]): "
                "it is smaller than the rounding of its position",
            )
    if len(shape.parts) > MAX_PARTS:
        raise SpecError(
            key,
            f"has {len(shape.parts)} wall parts, more than {MAX_PARTS} (each is a boundary "
            "key and a heat flow); name a polygon's edges to group them (names)",
        )
    if not isinstance(shape, Composite):
        what = ("length", "area", "volume")[shape.dim - 1]
        measure = float(shape.measure)
        if not (math.isfinite(measure) and measure > 0):
            flow = "underflows to 0" if measure == 0 else f"is {measure:g}"
            raise SpecError(key, f"its {what} {flow} in floating point")
    return shape


def _parse_shape(key: str, value, dim: int) -> Shape:
    if isinstance(value, (list, tuple)):
        return _box(key, value, dim)
    value = mapping(key, value)
    if len(value) != 1:
        names = listing(sorted(map(str, value)))
        raise SpecError(key, f"must name one shape ({', '.join(SHAPES)}), got {names}")
    ((name, spec),) = value.items()
    if name not in SHAPES:
        raise unknown_key(f"{key}.{name}", tuple(SHAPES))
    if dim not in SHAPES[name]:
        raise SpecError(
            f"{key}.{name}",
            f"is a shape of dimension {' or '.join(map(str, SHAPES[name]))}, not {dim}",
        )
    here = f"{key}.{name}"
    if name == "box":
        return _box(here, spec, dim)
    if name in ("disk", "sphere"):
        spec = _keys(here, spec, ("center", "radius"), ("center", "radius"))
        return Ball(
            _point(f"{here}.center", spec["center"], dim),
            number(f"{here}.radius", spec["radius"], positive=True),
            dim,
        )
    if name == "annulus":
        spec = _keys(here, spec, ("center", "inner", "outer"), ("center", "inner", "outer"))
        inner = number(f"{here}.inner", spec["inner"], positive=True)
        outer = number(f"{here}.outer", spec["outer"], positive=True)
        if not outer > inner:
            raise SpecError(f"{here}.outer", f"must exceed inner ({inner:g}), got {outer:g}")
        return Annulus(_point(f"{here}.center", spec["center"], 2), inner, outer)
    if name == "cylinder":
        spec = _keys(
            here, spec, ("center", "radius", "length", "axis"), ("center", "radius", "length")
        )
        axis = spec.get("axis", "z")
        if not isinstance(axis, str) or axis not in tuple(AXES):
            raise SpecError(f"{here}.axis", f"must be x, y or z, got {shown(axis)}")
        return Cylinder(
            _point(f"{here}.center", spec["center"], 3),
            number(f"{here}.radius", spec["radius"], positive=True),
            number(f"{here}.length", spec["length"], positive=True),
            axis,
        )
    if name == "polygon":
        return _polygon(here, spec)
    if (
        not isinstance(spec, (list, tuple))
        or len(spec) < 2
        or (name == "difference" and len(spec) != 2)
    ):
        count = "two" if name == "difference" else "at least two"
        raise SpecError(here, f"must be a list of {count} domains, got {shown(spec)}")
    children = [parse_shape(f"{here}[{i}]", v, dim) for i, v in enumerate(spec)]
    return Composite(name, children)


def _polygon(key, spec) -> Polygon:
    import shapely

    spec = _keys(key, spec, ("vertices", "holes", "names"), ("vertices",))
    if isinstance(spec["vertices"], (list, tuple)) and len(spec["vertices"]) > MAX_VERTICES:
        raise SpecError(
            f"{key}.vertices",
            f"has {len(spec['vertices'])} vertices, more than the {MAX_VERTICES} a polygon may have",
        )
    vertices = _ring(f"{key}.vertices", spec["vertices"])
    holes = spec.get("holes", [])
    if not isinstance(holes, (list, tuple)):
        raise SpecError(f"{key}.holes", f"must be a list of rings, got {shown(holes)}")
    count = len(spec["vertices"]) + sum(
        len(h) if isinstance(h, (list, tuple)) else 0 for h in holes
    )
    if count > MAX_VERTICES:
        raise SpecError(
            f"{key}.vertices",
            f"has {count} vertices with its holes', more than the {MAX_VERTICES} a polygon may have",
        )
    holes = [_ring(f"{key}.holes[{i}]", h) for i, h in enumerate(holes)]
    names = spec.get("names")
    if names is not None:
        if (
            not isinstance(names, (list, tuple))
            or len(names) != len(vertices)
            or not all(isinstance(n, str) and n for n in names)
        ):
            raise SpecError(
                f"{key}.names",
                f"must be {len(vertices)} names, one per edge of the outer ring, got {shown(names)}",
            )
    outer = shapely.Polygon(vertices)
    for i, hole in enumerate(holes):
        if outer.is_valid and not outer.contains(shapely.Polygon(hole)):
            raise SpecError(
                f"{key}.holes[{i}]",
                "must lie inside the polygon's vertices (it reaches outside or crosses an edge)",
            )
    polygon = shapely.Polygon(vertices, holes)
    if not polygon.is_valid or polygon.area <= 0:
        raise SpecError(
            f"{key}.vertices",
            f"is not a simple polygon of positive area ({shapely.is_valid_reason(polygon)})",
        )
    return Polygon(vertices, holes, names)
