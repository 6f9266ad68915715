"""Particles, ghosts and neighbour lists."""

import numpy as np
import pytest
from helpers import sine_mode

from sph.discretise.ghosts import GHOSTS, make_ghosts
from sph.discretise.neighbours import neighbour_lists
from sph.discretise.particles import make_particles
from sph.method import parse_spec
from sph.solver import build_system


@pytest.mark.parametrize("dim", [1, 2, 3])
def test_neighbour_lists_equal_brute_force(dim):
    rng = np.random.default_rng(dim)
    sources = rng.uniform(0, 1, size=(400, dim))
    targets = sources[:150]
    indptr, indices = neighbour_lists(targets, sources, 0.17)
    dist = np.linalg.norm(targets[:, None, :] - sources[None, :, :], axis=2)
    for i in range(len(targets)):
        expected = set(np.flatnonzero(dist[i] < 0.17)) - {i}
        assert set(indices[indptr[i] : indptr[i + 1]]) == expected


def test_neighbour_lists_of_other_targets_equal_brute_force():
    rng = np.random.default_rng(5)
    sources, targets = rng.uniform(0, 1, size=(400, 2)), rng.uniform(0, 1, size=(50, 2))
    indptr, indices = neighbour_lists(targets, sources, 0.2, exclude_self=False)
    dist = np.linalg.norm(targets[:, None, :] - sources[None, :, :], axis=2)
    for i in range(len(targets)):
        assert set(indices[indptr[i] : indptr[i + 1]]) == set(np.flatnonzero(dist[i] < 0.2))


@pytest.mark.parametrize("case", ["zero radius", "nan source", "targets not first sources"])
def test_neighbour_lists_refuse_bad_input(case):
    sources = np.random.default_rng(6).uniform(0, 1, size=(100, 2))
    targets, radius = sources[:10], 0.1
    if case == "zero radius":
        radius = 0.0
    elif case == "nan source":
        sources[3, 1] = np.nan
    else:
        targets = sources[1:11]
    with pytest.raises(ValueError):
        neighbour_lists(targets, sources, radius)


def test_lattice_and_jitter():
    problem = parse_spec(sine_mode(2, 4)).problem
    p = make_particles(problem, 4)
    assert p.shape == (4, 4) and p.dx == 0.25
    assert np.allclose(sorted(set(p.x[:, 0])), [0.125, 0.375, 0.625, 0.875])
    assert np.allclose(p.volume, 0.0625)
    q = make_particles(problem, 4, jitter=0.2, seed=3)
    assert 0 < np.abs(q.x - p.x).max() <= 0.2 * 0.25


@pytest.mark.parametrize("ghosts", list(GHOSTS))
def test_ghosts_cover_the_support(ghosts):
    problem = parse_spec(sine_mode(2, 10)).problem
    p = make_particles(problem, 10)
    g = make_ghosts(problem, p, ghosts, support_radius=0.24, layers=None, conductivity=np.ones(100))
    # every point within the support of a real particle but outside the box has a ghost
    layers = 3
    assert len(g) == (10 + 2 * layers) ** 2 - 100 if ghosts == "phantom" else len(g) > 0
    d_out = np.maximum(0, np.maximum(-g.x, g.x - 1)).max(axis=1)
    if not GHOSTS[ghosts].covers_support:  # particles on the wall itself
        assert np.all(d_out == 0) and np.all(np.abs(g.x - 0.5).max(axis=1) == 0.5)
        return
    reach = 0.24 if ghosts == "mirror" else layers * 0.1 - 0.05  # phantoms sit at cell centres
    assert d_out.max() <= reach + 1e-12 and d_out.max() > reach - 0.1


def test_paper_small_case_has_one_phantom_layer():
    system = parse_spec({**sine_mode(2, 10), "ghosts": "phantom", "ghost_layers": 1})
    _, ghosts, _, _ = build_system(system)
    assert len(ghosts) == 44  # the paper's 40 side phantoms plus the 4 corners


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
@pytest.mark.parametrize(
    "side,condition,u",
    [
        ("x-", {"type": "dirichlet", "value": 0.3}, "0.3 + 2*x"),
        ("x-", {"type": "neumann", "flux": 0.5}, "0.5*x"),  # -k du/dn = k du/dx at x-
        ("x+", {"type": "neumann", "flux": 0.5}, "-0.5*x"),
    ],
)
def test_mirror_ghosts_are_exact_for_linear_fields(operator, side, condition, u):
    """A linear u that satisfies the wall condition is steady: A u + b = 0 to round-off
    (gradient on the lattice, where it is exact for linear fields; corrected on jitter)."""
    other = {"x-": "x+", "x+": "x-"}[side]
    value = {"0.3 + 2*x": 2.3, "0.5*x": 0.5, "-0.5*x": -0.5}[u]
    boundary = {
        side: condition,
        other: {"type": "dirichlet", "value": value if other == "x+" else 0.0},
    }
    spec = dict(
        dim=1,
        domain=[[0, 1]],
        diffusivity=1.0,
        initial=u,
        boundary=boundary,
        t_end=0.01,
        nx=20,
        operator=operator,
        jitter=0.1 if operator == "corrected" else 0.0,
    )
    particles, _, system, _ = build_system(parse_spec(spec))
    x = particles.x[:, 0]
    field = {"0.3 + 2*x": 0.3 + 2 * x, "0.5*x": 0.5 * x, "-0.5*x": -0.5 * x}[u]
    rate = system.A @ field + system.b
    near = np.abs(x - (0 if side == "x-" else 1)) < 0.2
    assert np.abs(rate[near]).max() < 1e-8 * np.abs(system.A).max()


def test_a_wall_point_equally_near_two_faces_goes_to_one_face_whatever_the_rounding():
    """Beyond a concave edge of an L (on the bisector of its faces) a union names the later
    member's face, and beyond a box's corner the first axis's, for the exact point and for
    the same point moved by a few ulps either way: the face picks a ghost's rule and
    material, and it was the rounding's choice."""
    from sph.problem.geometry import parse_shape

    shape = parse_shape("domain", {"union": [[[0, 1], [0, 0.5]], [[0, 0.5], [0, 1]]]}, 2)
    shape.prepare(0.01)
    notch = np.array([[0.55, 0.55]])  # 0.05 from x = 0.5 (member 1) and from y = 0.5 (member 0)
    for shift in (0.0, 3e-16, -3e-16):
        for axis in (0, 1):
            point = notch.copy()
            point[0, axis] += shift
            wall, normal, part = shape.project(point)
            assert shape.parts[part[0]] == "x+"  # member 1's face x = 0.5
            assert wall[0] == pytest.approx([0.5, 0.55], abs=1e-15)
            assert normal[0] == pytest.approx([1.0, 0.0])
    box = parse_shape("domain", {"box": [[0, 1], [0, 1], [0, 1]]}, 3)
    corner = np.array([[1.25, 1.25, 1.25]])
    for shift in (0.0, 4e-16, -4e-16):
        for axis in range(3):
            point = corner.copy()
            point[0, axis] += shift
            assert box.parts[box.project(point)[2][0]] == "x+"
