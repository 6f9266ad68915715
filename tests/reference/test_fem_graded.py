"""Graded finite-element meshes (reference.fem's ``resolution``): a box's tensor mesh on the
SPH graded lattice's cell edges, gmsh's size field on a shape, the orders kept under
refinement at a fixed grading, the degrees of freedom counted without a solve, refusals."""

import numpy as np
import pytest
from helpers import DIRICHLET0, gauss, observed_order

import reference
from reference import fem
from reference.meshing import mesh_shape
from sph.discretise.particles import graded_particles
from sph.problem.errors import SpecError
from sph.problem.resolution import parse_resolution
from sph.problem.spec import parse_problem

GRADED = {"near": ["x-"], "points": [[0.3, 0.6]], "finest": 0.25, "band": 0.05, "grading": 1.5}


def steady_mode(dim: int, domain=None) -> dict:
    """-div grad u = dim pi^2 u for u = prod sin(pi x_a), u = 0 on the unit box's walls (on
    a shape: u's values there)."""
    u = "*".join(f"sin(pi*{a})" for a in "xyz"[:dim])
    return {
        "dim": dim,
        "domain": domain or [[0, 1]] * dim,
        "conductivity": 1.0,
        "source": f"{dim}*pi**2*{u}",
        "initial": 0,
        "t_end": "steady",
        "boundary": DIRICHLET0
        if domain is None
        else {"default": {"type": "dirichlet", "value": u}},
    }


def test_graded_box_nodes_are_the_sph_graded_cell_edges():
    """Each graded axis of the tensor mesh is the SPH graded lattice's cell edges at nx = n
    (one size field for both); an axis without a feature keeps the uniform nodes."""
    problem = parse_problem({**steady_mode(2), "domain": [[0, 1], [0, 0.5]]})
    given = GRADED | {"points": [[0.3, 0.4]]}
    resolution = parse_resolution("resolution", given)
    n = 20
    nodes = fem.box_nodes(problem, n, resolution)
    edges = graded_particles(problem, n, resolution).edges
    for axis in range(2):
        np.testing.assert_array_equal(nodes[axis], edges[axis])
    assert len(nodes[0]) - 1 > n  # graded: more cells than the uniform n along x
    mesh = fem._mesh(problem, n, "quad", 1, resolution)
    for axis in range(2):
        np.testing.assert_array_equal(np.unique(mesh.p[axis]), nodes[axis])
    only_x = parse_resolution("resolution", {"near": ["x-"], "finest": 0.25})
    y = fem.box_nodes(problem, n, only_x)[1]
    np.testing.assert_array_equal(y, np.linspace(0, 0.5, 11))  # round(n * 0.5) cells
    uniform = fem.box_nodes(problem, n, None)
    assert fem.graded(problem, {**given, "finest": 1}) is None  # h everywhere: uniform
    np.testing.assert_array_equal(uniform[0], np.linspace(0, 1, n + 1))


@pytest.mark.parametrize(
    "dim, order, cells, sizes, expected",
    [
        (1, 1, "line", [32, 64, 128], 2),
        pytest.param(2, 1, "quad", [32, 64, 128], 2, marks=pytest.mark.slow),  # 12 s: probes
        (2, 2, "quad", [16, 32, 64], 3),
    ],
)
def test_graded_box_keeps_the_elements_order(dim, order, cells, sizes, expected):
    """The steady mode on the graded box (cells 4 times finer by x- and round a point,
    grading 1.5 fixed): the L2 error falls at the element's order, h^2 for P1/Q1, h^3 for
    Q2 (the transition, a fixed number of cells, thins with h, so from n = 8 the orders
    rise to these from below: 1.2, 1.6, 1.9 for Q1), and lies below the uniform mesh's."""
    problem = steady_mode(dim)
    resolution = {**GRADED, "points": [[0.3, 0.6][:dim]]}
    points, weights = gauss(dim, cells=24 if dim == 1 else 12)
    exact = np.prod(np.sin(np.pi * points), axis=1)

    def error(n, graded=True):
        extra = {"resolution": resolution} if graded else {}
        sol = reference.solve(problem, points, None, "fem", n=n, order=order, cells=cells, **extra)
        return np.sqrt(weights @ (sol.u[0] - exact) ** 2)

    errors = [error(n) for n in sizes]
    assert observed_order(sizes, errors) == pytest.approx(expected, abs=0.15), errors
    assert errors[-1] < error(sizes[-1], graded=False)


def test_graded_shape_keeps_p1_order_two():
    """The steady mode on a disk (gmsh, P1) graded towards a point and the plane x = -1:
    order 2 in L2 at n = 16, 32, 64 (the meshes not nested; the wall straight-sided,
    O(h^2) too; from n = 8 the order rises from 1.1)."""
    problem = steady_mode(2, {"disk": {"center": [0, 0], "radius": 1}})
    resolution = {"near": ["x-"], "points": [[0.3, 0.2]], "finest": 0.25, "grading": 1.5}
    r, theta = np.meshgrid(np.linspace(0.05, 0.9, 12), np.linspace(0, 2 * np.pi, 24, False))
    points = np.stack([(r * np.cos(theta)).ravel(), (r * np.sin(theta)).ravel()], axis=1)
    exact = np.prod(np.sin(np.pi * points), axis=1)
    sizes = [16, 32, 64]
    errors = []
    for n in sizes:
        sol = reference.solve(problem, points, None, "fem", n=n, order=1, resolution=resolution)
        errors.append(np.sqrt(np.mean((sol.u[0] - exact) ** 2)))
    assert observed_order(sizes, errors) == pytest.approx(2, abs=0.15), errors


@pytest.mark.parametrize(
    "domain, cells, order",
    [
        ([[0, 1], [0, 0.5]], "quad", 2),
        ([[0, 1], [0, 0.5]], "tri", 1),
        ({"disk": {"center": [0.5, 0.5], "radius": 0.5}}, "tri", 2),
        (
            {"union": [[[0, 1], [0, 0.2], [0, 1]], [[0.45, 0.55], [0, 0.6], [0.475, 0.525]]]},
            "tet",
            1,
        ),
    ],
)
def test_unknowns_are_the_solved_degrees_of_freedom(domain, cells, order):
    """``unknowns`` (no solve) counts the DOFs the graded solve has, more than the uniform
    mesh's at the same n; on a box the count is the nodes' product (Q2: (2 m + 1) per axis)."""
    dim = 3 if "union" in domain else 2
    problem = steady_mode(dim, None if isinstance(domain, list) else domain)
    problem["domain"] = domain
    point = [0.5, 0.0, 0.5] if dim == 3 else [0.3, 0.4]
    options = {
        "n": 5 if dim == 3 else 10,
        "order": order,
        "cells": cells,
        "resolution": {"points": [point], "finest": 0.25, "band": 0.05, "grading": 1.5},
    }
    parsed = parse_problem(problem)
    counted = fem.unknowns(parsed, {**fem.defaults(parsed), **options})
    sol = reference.solve(problem, [point], None, "fem", **options)
    assert counted == sol.meta["dofs"]
    uniform = fem.unknowns(parsed, {**fem.defaults(parsed), **options, "resolution": None})
    assert counted > 1.5 * uniform
    if isinstance(domain, list) and cells == "quad":
        nodes = fem.box_nodes(parsed, options["n"], parse_resolution("r", options["resolution"]))
        assert counted == np.prod([2 * (len(a) - 1) + 1 for a in nodes])


def _edge_sizes(mesh):
    """Each element's mean edge length and its centroid."""
    p, t = mesh.p, mesh.t[: mesh.dim() + 1]
    pairs = [(a, b) for a in range(len(t)) for b in range(a + 1, len(t))]
    lengths = np.array([np.linalg.norm(p[:, t[a]] - p[:, t[b]], axis=0) for a, b in pairs])
    return lengths.mean(axis=0), p[:, t].mean(axis=1).T


@pytest.mark.parametrize(
    "dim, domain, point, n",
    [
        (2, {"disk": {"center": [0, 0], "radius": 1}}, [0.3, 0.2], 8),
        (
            3,
            {"union": [[[0, 1], [0, 0.2], [0, 1]], [[0.45, 0.55], [0, 0.6], [0.475, 0.525]]]},
            [0.5, 0.0, 0.5],
            10,
        ),
    ],
)
def test_graded_gmsh_mesh_follows_the_size_field(dim, domain, point, n):
    """gmsh's elements: about finest h within the band of the point, about h beyond the
    field's reach (DistMax), each within a factor 2 of the field s(d) at its centroid;
    the same mesh on a second call (one thread)."""
    problem = parse_problem({**steady_mode(dim), "domain": domain})
    h = float(problem.lengths[0] / n)
    resolution = parse_resolution(
        "resolution", {"points": [point], "finest": 0.25, "band": 0.4 * h, "grading": 1.5}
    )
    mesh = mesh_shape(problem.shape, h, 1, resolution, problem.domain)
    size, centroid = _edge_sizes(mesh)
    d = np.linalg.norm(centroid - np.array(point), axis=1)
    finest = 0.25 * h
    reach = resolution.band + (h - finest) / resolution.slope
    near, far = d < resolution.band, d > reach
    assert near.sum() > 10 and far.sum() > 10
    assert 0.8 * finest < size[near].mean() < 1.3 * finest
    assert 0.8 * h < size[far].mean() < 1.3 * h
    field = np.minimum(h, finest + resolution.slope * np.maximum(d - resolution.band, 0))
    ratio = size / field
    assert 0.45 < ratio.min() and ratio.max() < 2.0, (ratio.min(), ratio.max())
    again = mesh_shape(problem.shape, h, 1, resolution, problem.domain)
    np.testing.assert_array_equal(again.p, mesh.p)
    np.testing.assert_array_equal(again.t, mesh.t)


def test_graded_gmsh_mesh_refines_towards_a_named_side_plane():
    """``near: [x-]`` on a disk: the bounding box's plane x = -1, |x + 1| the distance."""
    problem = parse_problem({**steady_mode(2), "domain": {"disk": {"center": [0, 0], "radius": 1}}})
    h = 0.25
    resolution = parse_resolution("resolution", {"near": ["x-"], "finest": 0.25, "grading": 1.5})
    size, centroid = _edge_sizes(mesh_shape(problem.shape, h, 1, resolution, problem.domain))
    left, right = centroid[:, 0] < -0.85, centroid[:, 0] > 0.5
    assert size[left].mean() < 0.5 * h < 0.8 * h < size[right].mean()


@pytest.mark.parametrize(
    "resolution, key",
    [
        ("fine", "resolution"),
        ({"points": [[0.5, 0.5]], "finst": 0.2}, "resolution.finst"),
        ({"points": [[0.5, 0.5]], "finest": 1.5}, "resolution.finest"),
        ({"points": [[0.5, 0.5]], "grading": 3}, "resolution.grading"),
        ({"points": [[0.5, 0.5]], "band": -0.1}, "resolution.band"),
        ({"finest": 0.5}, "resolution"),
        ({"points": [[1.5, 0.5]]}, "resolution.points[0]"),
        ({"points": [[0.5, 0.5, 0.5]]}, "resolution.points[0]"),
        ({"near": ["z-"]}, "resolution.near"),
    ],
)
@pytest.mark.parametrize("domain", [None, {"disk": {"center": [0.5, 0.5], "radius": 0.5}}])
def test_bad_resolution_is_refused_naming_its_key(resolution, key, domain):
    problem = steady_mode(2, domain)
    with pytest.raises(SpecError) as err:
        reference.solve(problem, [[0.5, 0.5]], None, "fem", n=4, resolution=resolution)
    assert err.value.key == key, str(err.value)
    parsed = parse_problem(problem)
    with pytest.raises(SpecError) as err:  # refused by the count as well, before any mesh
        fem.unknowns(parsed, {**fem.defaults(parsed), "resolution": resolution})
    assert err.value.key == key
