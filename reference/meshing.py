"""Meshes of the domains beyond boxes (``sph.problem.geometry`` shapes) for ``reference.fem``.

The shape is rebuilt in gmsh's OpenCASCADE kernel (Geuzaine & Remacle 2009) from its own
parameters: a box is ``addRectangle``/``addBox``, a disk ``addDisk``, a sphere
``addSphere``, a cylinder ``addCylinder``, a polygon its lines and curve loops (holes
included), an annulus the ``cut`` of two disks, a union the ``fragment`` of its children (a piece
per member and per overlap, so that each member's faces inside the union are element
faces: materials that follow the members are element-wise) and a difference a ``cut``,
so the CAD walls are the shape's walls exactly. gmsh meshes it
(Frontal-Delaunay in 2D, Delaunay in 3D, one thread, so the same call gives the same mesh)
with the target element size ``h``; for ``order`` 2 it then raises the mesh to second order
(``setOrder(2)``), which puts the edge nodes of the boundary on the CAD curves and
surfaces: the walls are represented by piecewise quadratics, to O(h^3) in position
(isoparametric P2 on skfem's MeshTri2 / MeshTet2). ``order`` 1 keeps straight-sided
elements (walls to O(h^2)). gmsh runs headless; it is started (and finalised) here unless
the caller has started it, in which case a model of its own is added and removed.

Graded (a ``resolution``, ``sph.problem.resolution``): the element size is gmsh's
background field s = min(h, f + alpha max(d - band, 0)), f = finest h, alpha = (g - 1) /
(g + 1) for the grading g, of the Euclidean distance d to the nearest feature: a
``Distance`` field to each point (an OpenCASCADE point of its own, in no entity of the
shape, so the mesh does not pass through it) and a ``MathEval`` field |x_a - wall| to each
named side plane of the bounding box; each goes through a ``Threshold`` field (SizeMin f
below DistMin = band, SizeMax h from DistMax = band + (h - f) / alpha, linear between:
s exactly) and their ``Min`` is the background mesh (the gmsh reference manual,
"Specifying mesh element sizes"). The size is then read from the field alone, not
extended from the boundary; still one thread, so the same call gives the same mesh.
"""

from __future__ import annotations

import numpy as np
import skfem

from sph.problem.errors import SpecError
from sph.problem.geometry import Annulus, Ball, Box, Composite, Cylinder, Polygon, Shape
from sph.problem.resolution import Resolution

# gmsh element types: (dim, order) -> (type number, node permutation to skfem's order)
TYPES = {
    (2, 1): (2, None),
    (2, 2): (9, None),
    (3, 1): (4, None),
    (3, 2): (11, [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]),
}
MESHES = {
    (2, 1): skfem.MeshTri1,
    (2, 2): skfem.MeshTri2,
    (3, 1): skfem.MeshTet1,
    (3, 2): skfem.MeshTet2,
}
EDGES = {2: [(0, 1), (1, 2), (0, 2)], 3: [(0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3)]}


def _build(occ, shape: Shape) -> list[tuple[int, int]]:
    """The OpenCASCADE entities (dim, tag) of ``shape``."""
    dim = shape.dim
    if isinstance(shape, Box):
        lo, width = shape.lo, shape.hi - shape.lo
        if dim == 2:
            return [(2, occ.addRectangle(lo[0], lo[1], 0.0, width[0], width[1]))]
        return [(3, occ.addBox(*lo, *width))]
    if isinstance(shape, Ball):
        if dim == 2:
            return [(2, occ.addDisk(shape.c[0], shape.c[1], 0.0, shape.R, shape.R))]
        return [(3, occ.addSphere(*shape.c, shape.R))]
    if isinstance(shape, Annulus):
        outer = occ.addDisk(shape.c[0], shape.c[1], 0.0, shape.Ro, shape.Ro)
        inner = occ.addDisk(shape.c[0], shape.c[1], 0.0, shape.Ri, shape.Ri)
        return occ.cut([(2, outer)], [(2, inner)])[0]
    if isinstance(shape, Polygon):
        loops = []
        for ring in [shape.polygon.exterior, *shape.polygon.interiors]:
            xy = np.asarray(ring.coords)[:-1]
            points = [occ.addPoint(x, y, 0.0) for x, y in xy]
            lines = [
                occ.addLine(points[i], points[(i + 1) % len(points)]) for i in range(len(points))
            ]
            loops.append(occ.addCurveLoop(lines))
        return [(2, occ.addPlaneSurface(loops))]
    if isinstance(shape, Cylinder):
        up = np.eye(3)[shape.axis]
        base = shape.c - shape.L / 2 * up
        return [(3, occ.addCylinder(*base, *(shape.L * up), shape.R))]
    if isinstance(shape, Composite):
        children = [_build(occ, child) for child in shape.children]
        if shape.kind == "union":  # fragments: each member's faces are element faces
            return occ.fragment(children[0], [e for c in children[1:] for e in c])[0]
        return occ.cut(children[0], children[1])[0]
    raise SpecError("domain", f"method 'fem' cannot mesh a {type(shape).__name__}")


def _size_field(resolution: Resolution, h: float, box) -> None:
    """The background size field of a graded mesh (module docstring): the minimum over the
    features of a Threshold of each one's distance. ``box`` is the shape's bounding box
    [[lo, hi], ...], the planes of ``resolution.near``."""
    import gmsh

    field = gmsh.model.mesh.field
    finest = resolution.finest * h
    distances = []
    for point in resolution.points:
        xyz = (*point, 0.0) if len(point) == 2 else point
        distance = field.add("Distance")
        field.setNumbers(distance, "PointsList", [gmsh.model.occ.addPoint(*xyz)])
        distances.append(distance)
    for side in resolution.near:
        axis = "xyz".index(side[0])
        wall = float(box[axis][0 if side[1] == "-" else 1])
        plane = field.add("MathEval")
        field.setString(plane, "F", f"Abs({side[0]} - ({wall!r}))")
        distances.append(plane)
    gmsh.model.occ.synchronize()
    thresholds = []
    for distance in distances:
        threshold = field.add("Threshold")
        field.setNumber(threshold, "InField", distance)
        field.setNumber(threshold, "SizeMin", finest)
        field.setNumber(threshold, "SizeMax", h)
        field.setNumber(threshold, "DistMin", resolution.band)
        field.setNumber(threshold, "DistMax", resolution.band + (h - finest) / resolution.slope)
        thresholds.append(threshold)
    smallest = field.add("Min")
    field.setNumbers(smallest, "FieldsList", thresholds)
    field.setAsBackgroundMesh(smallest)


def mesh_shape(
    shape: Shape, h: float, order: int, resolution: Resolution | None = None, box=None
) -> skfem.Mesh:
    """A conforming simplex mesh of ``shape`` with elements of size about ``h``, or graded
    by ``resolution`` from h down to its finest fraction of h near its points and the
    planes of the sides of ``box`` (the bounding box) it names; of second order geometry
    (curved walls to O(h^3)) for ``order`` 2 (module docstring)."""
    import gmsh

    dim = shape.dim
    if dim not in (2, 3):
        raise SpecError(
            "domain",
            "method 'fem' meshes shapes in 2D and 3D; write a 1D domain as a box [[lo, hi]]",
        )
    started = not gmsh.isInitialized()
    if started:
        try:  # no SIGINT handler of its own (gmsh >= 4.11), so the caller's Ctrl-C works
            gmsh.initialize(readConfigFiles=False, interruptible=False)
        except TypeError:
            gmsh.initialize(readConfigFiles=False)
    model = f"reference-fem-{id(shape)}"
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add(model)
        gmsh.model.setCurrent(model)
        _build(gmsh.model.occ, shape)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.0)
        gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
        gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
        gmsh.option.setNumber("Mesh.ElementOrder", 1)
        # a graded size is the field's alone; uniform, gmsh's default (a caller's session
        # may have set it otherwise)
        gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0 if resolution else 1)
        if resolution is not None:
            _size_field(resolution, h, box)
        try:
            gmsh.model.mesh.generate(dim)
            if order == 2:
                gmsh.model.mesh.setOrder(2)
        except Exception as error:  # gmsh raises a bare Exception with its log's last line
            raise RuntimeError(
                f"fem: gmsh could not mesh the domain at h = {h:g}: {error}"
            ) from None
        kind, permutation = TYPES[dim, order]
        _tags, nodes = gmsh.model.mesh.getElementsByType(kind)
        node_tags, coordinates, _ = gmsh.model.mesh.getNodes()
    finally:
        gmsh.model.remove()
        if started:
            gmsh.finalize()
    if len(nodes) == 0:
        raise RuntimeError("fem: gmsh made no elements of the domain")
    per = {1: dim + 1, 2: 6 if dim == 2 else 10}[order]
    t = np.asarray(nodes, dtype=np.int64).reshape(-1, per)
    if permutation is not None:
        t = t[:, permutation]
    xyz = np.asarray(coordinates).reshape(-1, 3)[:, :dim]
    index = np.empty(int(node_tags.max()) + 1, dtype=np.int64)
    index[node_tags] = np.arange(len(node_tags))
    used, t = np.unique(index[t], return_inverse=True)
    t = t.reshape(-1, per)
    points = xyz[used]
    if order == 2:
        _check_edges(points, t, dim, h)
    mesh = MESHES[dim, order](np.ascontiguousarray(points.T), np.ascontiguousarray(t.T))
    return mesh


def _check_edges(points: np.ndarray, t: np.ndarray, dim: int, h: float) -> None:
    """Each edge node of a second-order element lies near the middle of its edge (it is off
    the chord only by the sagitta of a curved wall, O(h^2)): a check of the node order."""
    corners = dim + 1
    for k, (a, b) in enumerate(EDGES[dim]):
        middle = (points[t[:, a]] + points[t[:, b]]) / 2
        length = np.linalg.norm(points[t[:, a]] - points[t[:, b]], axis=1)
        off = np.linalg.norm(points[t[:, corners + k]] - middle, axis=1)
        if np.any(off > 0.25 * length):
            raise RuntimeError(
                "fem: the second-order node order of gmsh's elements is not the one expected"
            )
