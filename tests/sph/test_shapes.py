"""Domains beyond boxes (sph.problem.geometry) and the SPH solver on them: the shapes' distances,
nearest wall points and measures; clipped lattices; the generalised mirror ghosts against
closed forms on a disk and an annulus; heat balances on composites; bad input."""

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.special import j0, jn_zeros

import sph
from sph.discretise.particles import make_particles
from sph.method import parse_spec
from sph.problem.geometry import Box, parse_shape
from sph.sizing import estimate

J01 = float(jn_zeros(0, 1)[0])
L_SHAPE = {"union": [[[0, 2], [0, 1]], [[0, 1], [0, 2]]]}
SHAPES = [
    (2, {"disk": {"center": [0.5, -1], "radius": 2}}, np.pi * 4),
    (2, {"annulus": {"center": [0, 0], "inner": 0.5, "outer": 1}}, np.pi * 0.75),
    (2, {"polygon": {"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}}, 3.0),
    (
        2,
        {
            "polygon": {
                "vertices": [[0, 0], [0, 3], [3, 3], [3, 0]],
                "holes": [[[1, 1], [2, 1], [2, 2], [1, 2]]],
            }
        },
        8.0,
    ),
    (2, L_SHAPE, 3.0),
    (
        2,
        {"difference": [[[0, 2], [0, 2]], {"disk": {"center": [1, 1], "radius": 0.5}}]},
        4 - np.pi / 4,
    ),
    (3, {"sphere": {"center": [0, 0, 0], "radius": 1}}, 4 / 3 * np.pi),
    (3, {"cylinder": {"center": [0, 0, 0], "radius": 0.5, "length": 2, "axis": "y"}}, np.pi / 2),
    (3, {"union": [[[0, 1], [0, 1], [0, 1]], [[1, 2], [0, 1], [0, 0.5]]]}, 1.5),
    # a bar through a slab, its faces off any 1/160 grid: boxes only, so exact
    (
        3,
        {"union": [[[0, 1], [0, 1], [0, 0.2]], [[0.453, 0.557], [0.45, 0.55], [0.1, 0.7]]]},
        0.2 + 0.0104 * 0.5,
    ),
    (
        3,
        {"difference": [[[0, 1], [0, 1], [0, 1]], [[0.3, 0.71], [0.2, 0.5], [0.2, 0.3]]]},
        1 - 0.0123,
    ),
]


@pytest.mark.parametrize("dim, spec, measure", SHAPES)
def test_shapes_project_onto_their_walls_and_know_their_measure(dim, spec, measure):
    shape = parse_shape("domain", spec, dim)
    rng = np.random.default_rng(1)
    lo, hi = np.array(shape.bounds).T
    x = rng.uniform(lo - 0.3, hi + 0.3, size=(2000, dim))
    shape.prepare(shape.scale / 200)
    point, normal, part = shape.project(x)
    assert np.abs(shape.sdf(point)).max() < 1e-9 * shape.scale  # on the wall
    assert np.allclose(np.linalg.norm(normal, axis=1), 1)
    distance = np.linalg.norm(x - point, axis=1)
    # the nearest wall point: no boundary sample is nearer (to the sampling error)
    samples = shape.sample(shape.scale / 400)[0]
    nearest = cKDTree(samples).query(x)[0]
    assert np.all(distance <= nearest + shape.scale / 400)
    # |sdf| is that distance for the primitives (and outside a union)
    inside = shape.contains(x)
    assert np.allclose(np.abs(shape.sdf(x))[~inside], distance[~inside], atol=1e-9)
    assert set(np.unique(part)) <= set(range(len(shape.parts)))
    boxes = all(isinstance(leaf, Box) for leaf in getattr(shape, "leaves", lambda: [])())
    relative = 1e-12 if boxes else 2e-3 if dim == 3 else 1e-6  # exact / quadrature / polygons
    assert shape.measure == pytest.approx(measure, rel=relative)


DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "diffusivity": 1.0,
    "initial": 0,
    "t_end": "steady",
    "source": 4,
    "operator": "corrected",
    "boundary": {"wall": {"type": "dirichlet", "value": 0}},
}


def test_clipped_lattice_volumes_sum_to_the_measure_and_stay_inside():
    for jitter in (0.0, 0.3):
        problem = parse_spec({**DISK, "nx": 24}).problem
        particles = make_particles(problem, 24, jitter, seed=2)
        assert particles.volume.sum() == pytest.approx(np.pi, rel=1e-12)
        assert np.all(problem.shape.contains(particles.x))


def test_estimate_counts_the_particles_and_ghosts_that_are_built():
    for spec in (
        DISK,
        {**DISK, "domain": L_SHAPE, "boundary": {"default": {"type": "dirichlet", "value": 0}}},
    ):
        size = estimate({**spec, "nx": 30})
        result = sph.run({**spec, "nx": 30})
        assert (size.n_particles, size.n_ghosts) == (len(result.x), result.meta["n_ghosts"])


def test_steady_disk_converges_at_order_two_and_the_wall_takes_all_the_heat():
    """u = 1 - r^2 with s = 4 on the unit disk, u = 0 on the wall."""
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**DISK, "nx": nx})
        errors.append(np.abs(result.u - (1 - (result.x**2).sum(axis=1))).max())
        assert result.heat_flow["wall"][0] == pytest.approx(4 * np.pi, rel=1e-12)
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.8), (errors, orders)  # measured 1.96, 2.06 (9.5e-3 ... 5.9e-4)


def test_disk_mode_decays_as_the_bessel_mode():
    spec = {**DISK, "initial": f"j0({J01!r}*sqrt(x**2 + y**2))", "t_end": 0.05, "source": 0}
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**spec, "nx": nx})
        exact = j0(J01 * np.linalg.norm(result.x, axis=1)) * np.exp(-(J01**2) * 0.05)
        errors.append(np.abs(result.u - exact).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.5), (errors, orders)  # measured 1.71, 1.87 (1.8e-3 ... 1.5e-4)


def test_annulus_steady_state_is_logarithmic():
    spec = {
        "dim": 2,
        "domain": {"annulus": {"center": [0, 0], "inner": 0.5, "outer": 1}},
        "conductivity": 1.0,
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {
            "inner": {"type": "dirichlet", "value": 1},
            "outer": {"type": "dirichlet", "value": 0},
        },
    }
    errors, flows = [], []
    for nx in (20, 40, 80):
        result = sph.run({**spec, "nx": nx})
        exact = np.log(np.linalg.norm(result.x, axis=1)) / np.log(0.5)
        errors.append(np.abs(result.u - exact).max())
        flows.append(result.heat_flow["outer"][0])
        assert result.heat_flow["inner"][0] == pytest.approx(-flows[-1], rel=1e-12)
    assert errors[-1] < 1e-3 and errors[-1] < errors[0] / 8  # measured 8.0e-3, 3.4e-3, 8.7e-4
    # the flow 2 pi / ln 2 = 9.0647 from the discrete operator: within 0.5 % (measured
    # 9.090, 9.020, 9.092: the lattice cuts the curved walls irregularly)
    assert np.allclose(flows, 2 * np.pi / np.log(2), rtol=5e-3)


def test_composites_with_patches_and_robin_walls_balance_their_heat():
    spec = {
        "dim": 2,
        "domain": {"difference": [L_SHAPE, {"disk": {"center": [0.5, 0.5], "radius": 0.2}}]},
        "conductivity": 3.0,
        "initial": 1,
        "t_end": 0.02,
        "nx": 40,
        "operator": "gradient",
        "boundary": {
            "default": {"type": "neumann", "flux": 0},
            "wall": {"type": "dirichlet", "value": "10*t"},
            "x-": [
                {"type": "robin", "h": 4, "T_inf": 0, "where": "y < 1", "name": "cooled"},
                {"type": "neumann", "flux": 1},
            ],
        },
        "output_times": [0.01],
        "probes": {"hole": [0.5, 0.3]},
    }
    result = sph.run(spec)
    assert result.status == "ok"
    assert set(result.heat_flow) == {"x+", "y-", "y+", "wall", "cooled", "x-[1]"}
    assert result.meta["heat_imbalance"] < 1e-12  # a conservative operator: round-off
    assert np.allclose(
        result.probes["hole"], 10 * result.times, atol=1e-12
    )  # the hole's wall value


@pytest.mark.parametrize(
    "change, key",
    [
        ({"domain": {"disc": {"center": [0, 0], "radius": 1}}}, "domain.disc"),
        ({"domain": {"sphere": {"center": [0, 0, 0], "radius": 1}}}, "domain.sphere"),
        (
            {"domain": {"annulus": {"center": [0, 0], "inner": 1, "outer": 0.5}}},
            "domain.annulus.outer",
        ),
        (
            {"domain": {"polygon": {"vertices": [[0, 0], [1, 1], [1, 0], [0, 1]]}}},
            "domain.polygon.vertices",
        ),
        ({"domain": {"disk": {"center": [0, 0]}}}, "domain.disk.radius"),
        ({"domain": {"difference": [[[0, 1], [0, 1]]]}}, "domain.difference"),
        ({"domain": {"union": []}}, "domain.union"),
        (
            {"domain": {"polygon": {"vertices": [[0, 0], [1, 0], [1, 0], [0, 0]]}}},
            "domain.polygon.vertices",
        ),
        (
            {
                "domain": {
                    "polygon": {
                        "vertices": [[0, 0], [1, 0], [1, 1]],
                        "holes": [[[2, 2], [3, 2], [3, 3]]],
                    }
                }
            },
            "domain.polygon.holes[0]",
        ),
        (
            {
                "domain": {
                    "polygon": {
                        "vertices": [[0, 0], [1, 0], [1, 1], [0, 1]],
                        "holes": [[[0.5, 0.5], [1.5, 0.5], [1.5, 0.7]]],
                    }
                }
            },
            "domain.polygon.holes[0]",
        ),
        (
            {
                "boundary": {
                    "wall": [
                        {"type": "dirichlet", "value": 0, "where": "x > 5"},
                        {"type": "dirichlet", "value": 1},
                    ]
                }
            },
            "boundary.wall[0]",
        ),
        (
            {
                "boundary": {
                    "wall": [
                        {"type": "dirichlet", "value": 0, "where": "x > -2"},
                        {"type": "dirichlet", "value": 1},
                    ]
                }
            },
            "boundary.wall[1]",
        ),
        ({"boundary": {"x-": {"type": "dirichlet", "value": 0}}}, "boundary.x-"),
        ({"boundary": {"wall": {"type": "periodic"}}}, "boundary.wall"),
        ({"ghosts": "phantom"}, "ghosts"),
        ({"probes": {"A": [0.9, 0.9]}}, "probes.A"),
    ],
)
def test_bad_domains_are_refused_naming_the_key(change, key):
    with pytest.raises(sph.SpecError) as error:
        parse_spec({**DISK, **change})
    assert error.value.key == key, str(error.value)


@pytest.mark.parametrize(
    "domain, key",
    [
        ({"union": [[[0, 1], [0, 1]], [[0, 2], [0, 0.01]]]}, "domain.union[1]"),  # a fin 0.01 thin
        (
            {"union": [[[0, 1], [0, 1]], {"union": [[[0, 2], [0, 0.01]], [[0, 1], [0, 2]]]}]},
            "domain.union[1].union[0]",
        ),
        ({"polygon": {"vertices": [[0, 0], [1, 0], [1, 0.01], [0, 0.01]]}}, "domain"),
        (
            {
                "difference": [
                    {"disk": {"center": [0, 0], "radius": 1}},
                    {"disk": {"center": [0, 0], "radius": 2}},
                ]
            },
            "domain",
        ),  # empty
    ],
)
def test_a_domain_or_union_member_thinner_than_the_spacing_is_refused_naming_it(domain, key):
    result = sph.run(
        {**DISK, "domain": domain, "boundary": {"default": {"type": "dirichlet", "value": 0}}}
    )
    assert result.status == "failed" and result.meta["message"].startswith(
        f"{key}: is empty or thinner"
    )


def test_a_closed_ring_is_the_same_polygon_and_shared_patch_names_sum_their_flows():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    cold = {"type": "dirichlet", "value": 0, "where": "y < 0.5", "name": "cold"}
    hot = {"type": "dirichlet", "value": 1, "name": "hot"}
    spec = {
        **DISK,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {"default": [cold, hot]},
    }
    results = [
        sph.run({**spec, "domain": {"polygon": {"vertices": ring}}})
        for ring in (square, square + [[0, 0]])
    ]
    assert np.array_equal(results[0].u, results[1].u)
    box = sph.run({**spec, "domain": [[0, 1], [0, 1]]})  # default covers the four sides
    assert set(box.heat_flow) == {"cold", "hot"}
    # the source 4 on the unit square leaves through the two names, each a sum over sides
    assert box.heat_flow["cold"][0] + box.heat_flow["hot"][0] == pytest.approx(4.0, rel=1e-10)
    assert box.heat_flow["cold"][0] > box.heat_flow["hot"][0] + 1


def test_wall_particles_hold_the_wall_value_and_converge():
    """ghosts: wall, one layer of particles on the wall. corrected is exact for the
    quadratic 1 - r^2 on the disk once the wall particles hold its wall value; gradient
    converges at order about 1 there (measured 0.91, 0.89) and keeps the heat balance."""
    exact = sph.run({**DISK, "nx": 40, "ghosts": "wall"})
    assert np.abs(exact.u - (1 - (exact.x**2).sum(axis=1))).max() < 1e-11  # measured 3e-14
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**DISK, "nx": nx, "ghosts": "wall", "operator": "gradient"})
        errors.append(np.abs(result.u - (1 - (result.x**2).sum(axis=1))).max())
        assert result.heat_flow["wall"][0] == pytest.approx(4 * np.pi, rel=1e-12)
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 0.8), (errors, orders)
    assert estimate({**DISK, "nx": 40, "ghosts": "wall"}).n_ghosts == exact.meta["n_ghosts"]


@pytest.mark.slow
def test_wall_particles_on_a_box_converge_at_order_two_with_corrected():
    spec = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1,
        "t_end": 0.05,
        "initial": "sin(pi*x)*sin(pi*y)",
        "ghosts": "wall",
        "operator": "corrected",
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**spec, "nx": nx})
        exact = (
            np.sin(np.pi * result.x[:, 0])
            * np.sin(np.pi * result.x[:, 1])
            * np.exp(-2 * np.pi**2 * 0.05)
        )
        errors.append(np.abs(result.u - exact).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.9), (errors, orders)  # measured 2.004, 2.002
    with pytest.raises(sph.SpecError) as error:
        parse_spec({**spec, "boundary": {"default": {"type": "periodic"}}})
    assert error.value.key == "ghosts"


@pytest.mark.slow
def test_relaxed_particles_are_uniform_wall_conforming_and_reproducible():
    problem = parse_spec({**DISK, "nx": 40, "particles": "relaxed"}).problem
    lattice = make_particles(problem, 40)
    relaxed = make_particles(problem, 40, distribution="relaxed")
    assert np.array_equal(relaxed.x, make_particles(problem, 40, distribution="relaxed").x)
    assert len(relaxed.x) == len(lattice.x) and np.all(problem.shape.contains(relaxed.x))
    gap = -problem.shape.sdf(relaxed.x) / relaxed.dx
    assert (
        gap.min() > 0.3 > (-problem.shape.sdf(lattice.x)).min() / lattice.dx
    )  # measured 0.34, 0.04
    spacing = cKDTree(relaxed.x).query(relaxed.x, k=2)[0][:, 1] / relaxed.dx
    assert spacing.min() > 0.75 and spacing.std() < 0.05  # measured 0.83, 0.030
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**DISK, "nx": nx, "particles": "relaxed"})
        errors.append(np.abs(result.u - (1 - (result.x**2).sum(axis=1))).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.7), (errors, orders)  # measured 2.00, 1.90


ANGLE = "where(atan2(y, x) < 0, atan2(y, x) + 2*pi, atan2(y, x))"
CORNER = f"(x**2 + y**2)**(1/3) * sin(2/3*{ANGLE})"  # r^(2/3) sin(2 theta / 3), harmonic


def test_the_re_entrant_corner_limits_the_order_as_the_theory_says():
    """The L-shape (-1, 1)^2 minus the fourth quadrant with u = r^(2/3) sin(2 theta / 3) on
    its wall: the solution's gradient is singular at the corner (r^(-1/3)), so no
    discretisation converges faster than h^(2/3) pointwise and h^(4/3) in L2 (e.g.
    Strang & Fix 1973, ch. 8); measured 0.64, 0.66 and 1.30, 1.32 for corrected."""
    spec = {
        "dim": 2,
        "domain": {"difference": [[[-1, 1], [-1, 1]], [[0, 1], [-1, 0]]]},
        "conductivity": 1,
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {"default": {"type": "dirichlet", "value": CORNER}},
    }
    worst, mean = [], []
    for nx in (20, 40, 80):
        result = sph.run({**spec, "nx": nx})
        x, y = result.x.T
        angle = np.mod(np.arctan2(y, x), 2 * np.pi)
        error = np.abs(result.u - (x**2 + y**2) ** (1 / 3) * np.sin(2 / 3 * angle))
        worst.append(error.max())
        mean.append(np.sqrt((error**2 * result.volume).sum()))
    pointwise, l2 = (np.log2(np.array(e[:-1]) / e[1:]) for e in (worst, mean))
    assert np.all((pointwise > 0.55) & (pointwise < 0.8)), pointwise
    assert np.all((l2 > 1.15) & (l2 < 1.5)), l2


def test_a_thin_slanted_strip_converges_with_walls_inside_every_support():
    """A strip 0.08 wide at 30 degrees, 3.5 then 7 spacings across (the support is 4.8
    spacings wide, so each reaches both long walls), insulated along its sides and held
    at the linear field u = 3 s at its ends: corrected holds that linear field to
    round-off (5e-13 at nx = 40 and 80). The ghosts beyond a corner, whose nearest wall
    point is the corner, take the held end's antisymmetric image there, exact for a
    linear field; named after the insulated side, their symmetric image left errors of
    1.8e-2 and 5.7e-3. The flow through it is near k 3 W = 0.48 (measured 0.473 in and
    0.495 out at nx = 80, the sides' flows, from corner ghosts, 0.003 and 0.024)."""
    c, s = float(np.cos(np.pi / 6)), float(np.sin(np.pi / 6))
    vertices = np.array([[0, 0], [1, 0], [1, 0.08], [0, 0.08]]) @ np.array([[c, s], [-s, c]])
    wall = f"3*({c!r}*x + {s!r}*y)"
    spec = {
        "dim": 2,
        "domain": {
            "polygon": {"vertices": vertices.tolist(), "names": ["side1", "end", "side2", "start"]}
        },
        "conductivity": 2,
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {
            "default": {"type": "neumann", "flux": 0},
            "start": {"type": "dirichlet", "value": wall},
            "end": {"type": "dirichlet", "value": wall},
        },
    }
    errors = []
    for nx in (40, 80):
        result = sph.run({**spec, "nx": nx})
        errors.append(np.abs(result.u - 3 * (c * result.x[:, 0] + s * result.x[:, 1])).max())
    assert max(errors) < 1e-10, errors
    flows = result.heat_flow
    assert abs(flows["end"][0] + 0.48) < 0.03 and abs(flows["start"][0] - 0.48) < 0.03
    assert abs(flows["side1"][0]) < 0.05 and abs(flows["side2"][0]) < 0.05


def test_ghosts_beyond_the_corners_of_a_box_union_take_the_held_wall_s_image():
    """A 2D fin, [0, 1] x [0, 0.5] and [0.25, 0.75] x [0, 1], its bottom and tops held at
    u = 1 + 2 y and its upright faces insulated: a ghost beyond a corner where a held face
    meets an insulated one has the corner as its nearest wall point, which the box names
    after the insulated face (the axis of the larger excess, x on the diagonal); with the
    held face's antisymmetric image through the corner, exact for a linear field,
    corrected holds u to round-off, where the insulated face's symmetric image left
    errors of 1.1e-2 and 5.5e-3 at nx = 16 and 32."""
    spec = {
        "dim": 2,
        "domain": {"union": [[[0, 1], [0, 0.5]], [[0.25, 0.75], [0, 1]]]},
        "conductivity": 1,
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {
            "default": {"type": "neumann", "flux": 0},
            "y-": {"type": "dirichlet", "value": "1 + 2*y"},
            "y+": {"type": "dirichlet", "value": "1 + 2*y"},
        },
    }
    for nx in (16, 32):
        result = sph.run({**spec, "nx": nx})
        assert np.abs(result.u - 1 - 2 * result.x[:, 1]).max() < 1e-10, nx


def test_ball_mode_decays_as_the_spherical_bessel_mode():
    """sin(pi r) / (pi r) exp(-pi^2 t) on the unit ball, u = 0 on its wall."""
    spec = {
        "dim": 3,
        "domain": {"sphere": {"center": [0, 0, 0], "radius": 1}},
        "diffusivity": 1,
        "t_end": 0.02,
        "operator": "corrected",
        "boundary": {"wall": {"type": "dirichlet", "value": 0}},
        "initial": "where(x**2 + y**2 + z**2 > 0, sin(pi*sqrt(x**2 + y**2 + z**2))"
        " / (pi*sqrt(x**2 + y**2 + z**2)), 1)",
    }
    errors = []
    for nx in (10, 20):
        result = sph.run({**spec, "nx": nx})
        exact = np.sinc(np.linalg.norm(result.x, axis=1)) * np.exp(-(np.pi**2) * 0.02)
        errors.append(np.abs(result.u - exact).max())
    assert np.log2(errors[0] / errors[1]) > 1.5, errors  # measured 1.78 (8.9e-3, 2.6e-3)


def test_flux_and_robin_walls_of_an_annulus_converge_at_order_two():
    """Heat injected through the inner wall (flux -2), convected away at the outer one
    (h = 3 to 1): the exact log profile (reference.analytic). The images of flux-wall ghosts
    take the quadratic MLS fit: with the linear one the orders were 0.92, 0.71 and the
    inner wall's flow 2 % short at nx = 80; now 1.57, 2.02 (2.1e-2 ... 1.7e-3) and within
    0.06 % of -2 pi."""
    import reference

    spec = {
        "dim": 2,
        "domain": {"annulus": {"center": [0, 0], "inner": 0.5, "outer": 1}},
        "conductivity": 1.5,
        "initial": 0,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {
            "inner": {"type": "neumann", "flux": -2.0},
            "outer": {"type": "robin", "h": 3, "T_inf": 1},
        },
    }
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**spec, "nx": nx})
        problem = {k: v for k, v in spec.items() if k != "operator"}
        errors.append(
            np.abs(result.u - reference.solve(problem, result.x, None, "analytic").u[0]).max()
        )
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.4), (errors, orders)
    assert result.heat_flow["inner"][0] == pytest.approx(-2 * np.pi, rel=5e-3)


def test_lattice_points_on_the_wall_are_ghosts_and_on_a_union_seam_particles():
    """At nx = 21 the L-shape's cell centres lie on y = 1: on its wall for x > 1, on the seam
    between its two boxes (inside) for x < 1. The first are ghosts at d = 0, the second
    particles, so the stencil has no hole: corrected reproduces the linear steady field
    (a hole there put gradient 0.24 off on the 3D fin at nx = 18)."""
    spec = {
        "dim": 2,
        "domain": L_SHAPE,
        "conductivity": 1,
        "initial": 0,
        "t_end": "steady",
        "nx": 21,
        "operator": "corrected",
        "boundary": {"default": {"type": "dirichlet", "value": "x + 2*y"}},
    }
    result = sph.run(spec)
    on_seam = np.isclose(result.x[:, 1], 1) & (result.x[:, 0] < 1)
    assert on_seam.sum() == 10 and not np.any(np.isclose(result.x[:, 1], 1) & (result.x[:, 0] > 1))
    assert np.abs(result.u - result.x[:, 0] - 2 * result.x[:, 1]).max() < 1e-10
    assert estimate(spec).n_ghosts == result.meta["n_ghosts"]


def test_wall_particles_keep_the_real_particles_clear_of_the_wall():
    """With ``ghosts: wall`` no real particle is nearer the wall than WALL_CLEARANCE dx:
    the clipped lattice's nearest (0.047 dx at nx = 32) is moved there along its normal,
    the particle count and volumes kept; the mirror keeps the clipped lattice as it is.
    A box's lattice (dx / 2 from its faces) is left as it is."""
    from sph.discretise.ghosts import WALL_CLEARANCE

    problem = parse_spec({**DISK, "nx": 32}).problem
    lattice = make_particles(problem, 32)
    cleared = make_particles(problem, 32, clearance=WALL_CLEARANCE)
    distance = lambda p: -problem.shape.sdf(p.x) / lattice.dx
    assert distance(lattice).min() == pytest.approx(0.0469, abs=1e-4)
    assert distance(cleared).min() == pytest.approx(WALL_CLEARANCE, rel=1e-9)
    moved = np.flatnonzero(np.any(lattice.x != cleared.x, axis=1))
    assert len(moved) == 24 and np.all(distance(lattice)[moved] < WALL_CLEARANCE)
    assert np.array_equal(lattice.volume, cleared.volume)
    result = sph.run({**DISK, "nx": 32, "ghosts": "wall"})
    assert (
        len(result.x)
        == len(lattice.x)
        == estimate({**DISK, "nx": 32, "ghosts": "wall"}).n_particles
    )
    assert distance(result).min() == pytest.approx(WALL_CLEARANCE, rel=1e-9)
    square = {
        "domain": [[0, 1], [0, 1]],
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }
    box = parse_spec({**DISK, **square}).problem
    assert np.array_equal(make_particles(box, 16).x, make_particles(box, 16, clearance=0.25).x)


@pytest.mark.parametrize("wall", ["dirichlet", "robin"])
def test_corrected_with_wall_particles_on_the_clipped_lattice_is_stable_at_order_two(wall):
    """corrected with wall particles on the disk's clipped lattice: a particle 0.047 dx from
    the wall (nx = 32) had a positive diagonal and carried a growing mode (six at nx = 32,
    max Re 1.2e4; at nx = 16, 20, 32, 40, 64 on the Bessel mode and the robin disk, at 23
    of the 30 nx from 16 to 128). Kept 0.25 dx from the wall, no eigenvalue has a positive
    real part (dense spectra to nx = 40; at 64 the solver's check) and the error against
    the exact solution falls at order 2: measured l2_rel 2.90e-3, 1.84e-3, 7.23e-4,
    4.63e-4, 1.81e-4 (order 2.00 from 16 to 64) on the Bessel mode; 1.88e-3 ... 1.34e-4
    (1.90) on the robin disk."""
    import reference
    from sph.solver import build_system

    spec = (
        {**DISK, "initial": f"j0({J01}*sqrt(x**2 + y**2))", "source": 0, "t_end": 0.05}
        if wall == "dirichlet"
        else {
            **DISK,
            "initial": "1 - 0.3*(x**2 + y**2)",
            "source": 0,
            "t_end": 0.05,
            "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": 0}},
        }
    )
    spec = {**spec, "ghosts": "wall", "dt": "auto"}
    errors = []
    for nx in (16, 20, 32, 40, 64):
        system = build_system(parse_spec({**spec, "nx": nx}))[2]
        if nx <= 40:
            assert np.linalg.eigvals(system.A.toarray()).real.max() < 0, nx
        result = sph.run({**spec, "nx": nx})
        assert (
            result.status == "ok"
            and result.meta["max_real_eigenvalue"] <= 1e-6 * (result.meta["spectral_radius"])
        ), nx
        problem = {k: v for k, v in spec.items() if k not in ("ghosts", "dt", "operator")}
        exact = reference.solve(problem, result.x, [0.05], "analytic").u[0]
        errors.append(
            np.sqrt(
                np.sum(result.volume * (result.u - exact) ** 2) / np.sum(result.volume * exact**2)
            )
        )
    order = np.log(errors[0] / errors[-1]) / np.log(4)
    assert order > 1.8, errors  # measured 2.00 (dirichlet), 1.90 (robin)
    assert errors[-1] < 3e-4, errors  # measured 1.81e-4, 1.34e-4
