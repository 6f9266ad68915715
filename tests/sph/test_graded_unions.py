"""Graded resolution on unions and differences of axis-aligned boxes: the bounding box's
graded lattice with a cell face on every wall, clipped to the shape, and the generalised
mirror's ghosts as cells of that lattice continued beyond the wall
(docs/graded-resolution.md, "Unions and differences of boxes")."""

import numpy as np
import pytest
from helpers import observed_order

import sph
from sph.discretise.particles import graded_particles, make_particles
from sph.method import parse_spec
from sph.problem.errors import SpecError
from sph.problem.geometry import box_faces

L_SHAPE = {"union": [[[0, 1], [0, 0.5]], [[0, 0.5], [0, 1]]]}
# a box with a notch cut from one corner and a hole, then a box added across the notch
NOTCHED = {
    "union": [
        {"difference": [[[0, 1], [0, 1]], [[0.3, 0.55], [0.35, 0.6]]]},
        [[0.7, 1.3], [0.8, 1.1]],
    ]
}
BAR = {"union": [[[0, 1], [0, 0.2], [0, 1]], [[0.45, 0.55], [0, 0.6], [0.475, 0.525]]]}
HARMONIC = "exp(x)*sin(y)"  # Laplacian 0, in 2D and 3D
CORNER = {"points": [[0.5, 0.5]], "finest": 0.25, "grading": 1.5}


def _steady(domain, nx, resolution, boundary=None, dim=2, **method):
    return dict(
        dim=dim,
        domain=domain,
        conductivity=1.0,
        initial=0,
        t_end="steady",
        boundary=boundary or {"default": {"type": "dirichlet", "value": HARMONIC}},
        nx=nx,
        operator="corrected",
        resolution=resolution,
        **method,
    )


def _particles(spec):
    spec = parse_spec(spec)
    return spec.problem, graded_particles(spec.problem, spec.method.nx, spec.method.resolution)


def _wall_faces(problem, particles):
    """The faces of the particles' cells that are walls: (particle, axis, sign) of each
    face whose centre, moved off it outwards by 1e-9, is outside the shape."""
    centres, widths = particles.cells
    out = []
    for axis in range(problem.dim):
        for sign in (-1.0, 1.0):
            face = centres.copy()
            face[:, axis] += sign * widths[:, axis] / 2
            beyond = face.copy()
            beyond[:, axis] += sign * 1e-9
            for i in np.flatnonzero(~problem.shape.contains(beyond)):
                out.append((i, axis, sign, face[i, axis]))
    return out


@pytest.mark.parametrize(
    "domain,dim,resolution,nx,wall",
    [
        (L_SHAPE, 2, CORNER, 10, 4.0),
        (L_SHAPE, 2, {"near": ["y-"], "points": [[0.2, 0.9]], "finest": 0.3, "grading": 2}, 7, 4.0),
        # the wall of the holed square, 4 + the hole's 1.0, and of the added box, 1.3 of
        # its 1.8 outside the square, less the square's 0.3 + 0.2 that the box covers
        (NOTCHED, 2, {"points": [[1.0, 1.0]], "finest": 0.25, "grading": 1.5}, 13, 5.8),
        (BAR, 3, {"points": [[0.5, 0, 0.5]], "finest": 0.25, "grading": 1.5}, 20, 2.92),
    ],
)
def test_the_clipped_graded_lattice_tiles_the_shape_with_a_cell_face_on_every_wall(
    domain, dim, resolution, nx, wall
):
    spec = _steady(
        domain, nx, resolution, dim=dim, boundary={"default": {"type": "dirichlet", "value": 0}}
    )
    problem, p = _particles(spec)
    measure = problem.shape.measure
    # the cells kept add up to the measure (each cell is inside or outside whole)
    assert abs(p.volume.sum() - measure) < 1e-13 * measure
    assert np.array_equal(p.volume, np.prod(p.cell_widths, axis=1))
    centres, widths = p.cells
    assert np.all(problem.shape.contains(centres))
    faces = box_faces(problem.shape)
    area = 0.0
    for i, axis, sign, at in _wall_faces(problem, p):
        # the wall is a cell face: a face coordinate of the member boxes, exactly, so the
        # particle beside it is half its cell's width from it
        assert np.min(np.abs(np.array(faces[axis]) - at)) <= 1e-15 * problem.shape.scale
        assert abs(at - p.x[i, axis]) == pytest.approx(widths[i, axis] / 2, rel=1e-12)
        area += np.prod(np.delete(widths[i], axis)) if dim > 1 else 1.0
    # and the wall faces of the cells cover the whole wall, once
    assert area == pytest.approx(wall, rel=1e-12)
    # the lattice is graded: finer than the uniform clipped lattice, no cell wider than dx
    assert len(p.x) > len(make_particles(problem, nx).x)
    assert widths.max() <= problem.lattice(nx)[0] * (1 + 1e-12)


def _errors(nxs, resolution, boundary=None):
    errors = []
    for nx in nxs:
        r = sph.run(_steady(L_SHAPE, nx, resolution, boundary))
        assert r.status == "ok", r.meta["message"]
        exact = np.exp(r.x[:, 0]) * np.sin(r.x[:, 1])
        errors.append(np.sqrt(r.volume @ (r.u - exact) ** 2 / (r.volume @ exact**2)))
    return errors


def test_corrected_is_second_order_on_a_graded_l_shaped_union():
    """The harmonic exp(x) sin(y) held on the L's walls but its outer and re-entrant x+
    faces, where its flux is given (the quadratic fit of the flux ghosts): graded towards
    the re-entrant corner, the error falls as dx^2."""
    boundary = {
        "x+": {"type": "neumann", "flux": "-exp(x)*sin(y)"},
        "default": {"type": "dirichlet", "value": HARMONIC},
    }
    nxs = (10, 20, 40)
    errors = _errors(nxs, CORNER, boundary)
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    print(f"graded L-shape: errors {errors}, orders {orders}")
    assert 1.8 < observed_order(nxs, errors) < 2.4
    assert np.all(orders > 1.8)
    assert errors[-1] < 3e-5


def test_a_union_graded_to_finest_one_is_the_uniform_clipped_run():
    """finest: 1 puts the faces of the L (already on the uniform lattice) as planes: the
    same particles to round-off, the same ghosts, and the same steady field."""
    spec = _steady(L_SHAPE, 12, None)
    uniform = sph.run(spec)
    graded = sph.run({**spec, "resolution": {"points": [[0.5, 0.5]], "finest": 1}})
    order = np.lexsort(uniform.x.T), np.lexsort(graded.x.T)
    assert np.abs(uniform.x[order[0]] - graded.x[order[1]]).max() < 1e-15
    assert np.abs(uniform.volume[order[0]] - graded.volume[order[1]]).max() < 1e-15
    assert graded.meta["n_pairs"] == uniform.meta["n_pairs"]
    assert np.abs(uniform.u[order[0]] - graded.u[order[1]]).max() < 1e-12


def test_the_estimate_counts_a_graded_union_as_the_run_builds_it():
    spec = _steady(BAR, 16, {"points": [[0.5, 0, 0.5]], "finest": 0.5, "grading": 1.5}, dim=3)
    spec.update(t_end=1e-3, initial=HARMONIC)
    size, result = sph.estimate(spec), sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    assert size.n_particles == result.meta["n_particles"]
    assert size.n_ghosts == result.meta["n_ghosts"]
    assert abs(size.n_pairs / result.meta["n_pairs"] - 1) < 0.15  # an estimate
    assert size.dt_limit <= result.meta["dt_limit"]  # a lower bound, at the finest spacing


def test_a_graded_union_conserves_heat_and_its_ghosts_are_its_own_cells():
    """gradient is conservative: the heat balance closes to round-off with the ghosts'
    own volumes and smoothing lengths; each ghost lies outside, within the support of a
    real particle, and beyond the bounding box its cell mirrors the one inside."""
    spec = {
        **_steady(L_SHAPE, 10, CORNER),
        "t_end": 0.01,
        "initial": "x*y",
        "operator": "gradient",
        "boundary": {
            "x-": {"type": "dirichlet", "value": 1},
            "default": {"type": "neumann", "flux": 0.3},
        },
    }
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    assert result.meta["heat_imbalance"] < 1e-12
    from sph.solver import build_system

    particles, ghosts, _system, _pairs = build_system(parse_spec(spec))
    problem = parse_spec(spec).problem
    assert ghosts.volume is not None and ghosts.spacing is not None
    assert not np.any(problem.shape.contains(ghosts.x))
    below = ghosts.x[:, 0] < 0  # beyond x = 0: the mirror of the first column of cells
    first = np.diff(particles.edges[0])[0]
    x0 = ghosts.x[below, 0]
    assert np.any(np.isclose(x0, -first / 2, rtol=0, atol=1e-15))
    widths = np.diff(particles.edges[1])
    assert set(
        np.round(ghosts.volume[below & np.isclose(ghosts.x[:, 0], -first / 2)] / first, 12)
    ) <= set(np.round(widths, 12))


SLAB = {"union": [[[0, 0.5], [0, 0.2], [0, 1]], [[0.5, 1], [0, 0.2], [0, 1]]]}
SLAB_SIDES = {
    "y-": {"type": "robin", "resistance": 0.1, "T_inf": 0},
    "default": [
        {
            "where": "(x < 1e-9) | (x > 1 - 1e-9) | (z < 1e-9) | (z > 1 - 1e-9)",
            "type": "neumann",
            "flux": 0,
            "name": "cut",
        },
        {"type": "robin", "resistance": 0.1, "T_inf": 1, "name": "interior"},
    ],
}


@pytest.mark.parametrize(
    "nx,resolution", [(20, None), (10, {"planes": {"x": [0.33], "z": [0.61]}})]
)
def test_a_slab_of_boxes_between_two_convective_faces_is_exact(nx, resolution):
    """ISO 10211 case 4's insulation alone, as a union of two boxes: the 1D field between
    its convective faces, u = q (R_se + y / k), q = 1 / (R_se + 0.2 / k + R_si), linear
    across the slab, is reproduced to round-off, and so is its heat flow, none of it
    through the insulated cut faces. The ghosts beyond the edges where a cut face meets
    a convective one are reflected across each face in turn; by the one rule of the face
    nearest them they were off by twice their distance times the field's slope (the
    heat flow 1.1 % low at nx = 20)."""
    spec = {
        **_steady(SLAB, nx, resolution, boundary=SLAB_SIDES, dim=3),
        "conductivity": 0.1,
    }
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    q = 1 / (0.1 + 0.2 / 0.1 + 0.1)
    exact = q * (0.1 + result.x[:, 1] / 0.1)
    assert np.abs(result.u - exact).max() < 1e-9
    flows = {side: float(v[-1]) for side, v in result.heat_flow.items()}
    assert flows["y-"] == pytest.approx(q, rel=1e-9)
    assert flows["interior"] == pytest.approx(-q, rel=1e-9)
    assert abs(flows["cut"]) < 1e-9


@pytest.mark.parametrize(
    "domain,change,key,fragment",
    [
        ({"disk": {"center": [0, 0], "radius": 1}}, {}, "resolution", "curved or slanted"),
        (
            {"polygon": {"vertices": [[0, 0], [1, 0], [1, 1], [0, 1]]}},
            {},
            "resolution",
            "curved or slanted",
        ),
        (
            {"union": [[[0, 1], [0, 1]], {"disk": {"center": [1, 0.5], "radius": 0.3}}]},
            {},
            "resolution",
            "curved or slanted",
        ),
        (L_SHAPE, {"particles": "relaxed"}, "resolution", "particles: lattice"),
        (
            L_SHAPE,
            {"resolution": {"points": [[0.8, 0.8]]}},
            "resolution.points[0]",
            "outside the domain's shape",
        ),
        (L_SHAPE, {"ghosts": "wall"}, "resolution", "mirror ghosts only"),
    ],
)
def test_what_a_graded_shape_does_not_support_is_refused(domain, change, key, fragment):
    spec = {**_steady(domain, 10, CORNER), **change}
    spec["boundary"] = {"default": {"type": "dirichlet", "value": 0}}
    with pytest.raises(SpecError) as err:
        parse_spec(spec)
    assert err.value.key == key and fragment in str(err.value), err.value
    assert "\n" not in str(err.value)
