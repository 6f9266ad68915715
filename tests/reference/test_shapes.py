"""The references on domains beyond boxes: scikit-fem on gmsh meshes with curved walls to
second order, the exact series of a disk and a ball and the annulus's logarithmic steady
state (reference.radial), py-pde's polar and spherical grids, and their refusals."""

import numpy as np
import pytest
from scipy.special import j0, j1, jn_zeros

import reference
from sph.problem.errors import SpecError
from sph.problem.spec import parse_problem

J01 = float(jn_zeros(0, 1)[0])
R_BALL = "sqrt(x**2 + y**2 + z**2)"
DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "diffusivity": 1.0,
    "initial": f"j0({J01!r}*sqrt(x**2 + y**2))",
    "t_end": 0.05,
    "boundary": {"wall": {"type": "dirichlet", "value": 0}},
}
ANNULUS = {
    "dim": 2,
    "domain": {"annulus": {"center": [0.3, -0.2], "inner": 0.5, "outer": 1}},
    "conductivity": 2.0,
    "initial": 0,
    "t_end": "steady",
    "boundary": {
        "inner": {"type": "dirichlet", "value": 1},
        "outer": {"type": "dirichlet", "value": 0},
    },
}
BALL = {
    "dim": 3,
    "domain": {"sphere": {"center": [0, 0, 0], "radius": 1}},
    "diffusivity": 1.0,
    "initial": f"where({R_BALL} > 0, sin(pi*{R_BALL})/(pi*{R_BALL}), 1)",
    "t_end": 0.05,
    "boundary": {"wall": {"type": "dirichlet", "value": 0}},
}
L_POLYGON = {"polygon": {"vertices": [[0, 0], [2, 0], [2, 1], [1, 1], [1, 2], [0, 2]]}}
L_UNION = {"union": [[[0, 2], [0, 1]], [[0, 1], [0, 2]]]}


def ring_points(count, inner, outer, centre=(0, 0), seed=0, wall=0):
    """Points uniform in the ring inner <= r <= outer (a disk for inner 0), and ``wall``
    points on each of its circles."""
    rng = np.random.default_rng(seed)
    circles = [outer] + ([inner] if inner else [])
    r = np.concatenate(
        [np.sqrt(rng.uniform(inner**2, outer**2, count))]
        + [np.full(wall, radius) for radius in circles]
    )
    angle = rng.uniform(0, 2 * np.pi, len(r))
    return np.array(centre) + np.column_stack([r * np.cos(angle), r * np.sin(angle)])


def ball_points(count, seed=0):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(count, 3))
    x /= np.linalg.norm(x, axis=1)[:, None]
    return x * rng.uniform(0, 1, count)[:, None] ** (1 / 3)


def orders(errors, factor=2.0):
    errors = np.array(errors)
    return np.log(errors[:-1] / errors[1:]) / np.log(factor)


# -- analytic --------------------------------------------------------------------------


def test_analytic_disk_mode_and_uniform_start_are_the_bessel_series():
    points = ring_points(200, 0, 1.5, centre=(0.2, 0.1), wall=20)
    r = np.linalg.norm(points - [0.2, 0.1], axis=1)
    times = np.array([0.0, 0.05, 0.3])
    mode = {
        **DISK,
        "domain": {"disk": {"center": [0.2, 0.1], "radius": 1.5}},
        "diffusivity": 0.7,
        "initial": f"1 + 2*j0({J01!r}*sqrt((x - 0.2)**2 + (y - 0.1)**2)/1.5)",
        "boundary": {"wall": {"type": "dirichlet", "value": 1}},
    }
    sol = reference.solve(mode, points, times)
    exact = 1 + 2 * np.exp(-0.7 * J01**2 * times / 1.5**2)[:, None] * j0(J01 * r / 1.5)
    assert np.abs(sol.u - exact).max() < 1e-13  # measured 1.3e-15: one mode by orthogonality
    assert sol.meta["n_modes"][1:] == [1, 1]
    # a uniform start u0 = 3, wall 1: 1 + 2 sum 2 / (z J1(z)) J0(z r / R) exp(-lam z^2 t / R^2)
    z = jn_zeros(0, 2000)  # the next term is below exp(-10^4)
    for t in (1e-3, 0.01, 0.1):
        sol = reference.solve({**mode, "initial": 3}, points, [t])
        series = 1 + 2 * (
            j0(np.outer(r / 1.5, z)) @ (2 / (z * j1(z)) * np.exp(-0.7 * z**2 * t / 1.5**2))
        )
        assert np.abs(sol.u[0] - series).max() <= sol.meta["error_bound"][0] <= 1e-10
        # measured 1.8e-12, 7.7e-12, 8.6e-14 against bounds 3.8e-11, 3.5e-11, 1.9e-13 (87, 27
        # and 9 modes)


def test_analytic_ball_is_the_sine_series():
    points = ball_points(200) * 2
    r = np.linalg.norm(points, axis=1)
    ball = {**BALL, "domain": {"sphere": {"center": [0, 0, 0], "radius": 2}}, "diffusivity": 0.5}
    n = np.arange(1, 2001)  # the next term is below exp(-4900)
    for t in (1e-3, 0.1):
        sol = reference.solve({**ball, "initial": 1}, points, [t])
        series = np.sinc(np.outer(r, n / 2)) @ (
            2 * (-1.0) ** (n + 1) * np.exp(-0.5 * (n * np.pi / 2) ** 2 * t)
        )
        assert np.abs(sol.u[0] - series).max() <= max(sol.meta["error_bound"][0], 1e-13)
    # the mode sin(pi r / R) / (pi r / R), here R = 1
    sol = reference.solve(BALL, points / 2, [0.0, 0.05, 0.3])
    exact = np.exp(-(np.pi**2) * np.array([0, 0.05, 0.3]))[:, None] * np.sinc(r / 2)
    assert np.abs(sol.u - exact).max() < 1e-13  # measured 1.9e-15


def test_analytic_annulus_steady_state_is_logarithmic():
    points = ring_points(100, 0.5, 1, centre=(0.3, -0.2), wall=10)
    r = np.linalg.norm(points - [0.3, -0.2], axis=1)
    sol = reference.solve(ANNULUS, points)
    assert np.abs(sol.u[0] - np.log(r) / np.log(0.5)).max() < 1e-14
    # a robin inner wall, a flux through the outer one and a source: u = A + B ln r - s r^2 / 4k
    mixed = {
        **ANNULUS,
        "source": 3.0,
        "boundary": {
            "inner": {"type": "robin", "h": 3, "T_inf": 2},
            "outer": {"type": "neumann", "flux": 0.5},
        },
    }
    sol = reference.solve(mixed, points)
    A, B = sol.meta["steady"]["A"], sol.meta["steady"]["B"]
    u, du = A + B * np.log(r) - 3 / 8 * r**2, B / r - 3 / 4 * r
    outer, inner = np.isclose(r, 1), np.isclose(r, 0.5)
    assert np.allclose(-2.0 * du[outer], 0.5, atol=1e-13)  # -k du/dr = q on the outer wall
    assert np.allclose(2.0 * du[inner], 3 * (u[inner] - 2), atol=1e-13)  # -k du/dn = h (u - T)
    assert np.abs(sol.u[0] - u).max() < 1e-14


def test_analytic_steady_disk_and_ball_are_their_lifts():
    points = ring_points(100, 0, 1, wall=10)
    r2 = (points**2).sum(axis=1)
    sol = reference.solve({**DISK, "t_end": "steady", "initial": 0, "source": 4}, points)
    assert np.abs(sol.u[0] - (1 - r2)).max() < 1e-15  # s / (4k) (R^2 - r^2)
    robin = {
        **BALL,
        "t_end": "steady",
        "initial": 0,
        "source": 6,
        "conductivity": 2.0,
        "boundary": {"wall": {"type": "robin", "h": 3, "T_inf": 1}},
    }
    del robin["diffusivity"]
    points = ball_points(100)
    sol = reference.solve(robin, points)  # T + s R / (3 h) + s (R^2 - r^2) / (6 k)
    assert np.abs(sol.u[0] - (1 + 6 / 9 + (1 - (points**2).sum(axis=1)) / 2)).max() < 1e-14


# -- fem -------------------------------------------------------------------------------


def test_fem_converges_at_order_three_on_the_disk_mode():
    """P2 on a mesh whose wall is quadratic (gmsh's second-order nodes on the circle): order
    3 in the max norm; P1 with straight walls: order 2."""
    points = ring_points(400, 0, 1, wall=50)
    exact = j0(J01 * np.linalg.norm(points, axis=1)) * np.exp(-(J01**2) * 0.05)
    errors = {1: [], 2: []}
    for order in (1, 2):
        for n in (8, 16, 32):
            sol = reference.solve(DISK, points, [0.05], "fem", n=n, order=order, dt=1e-4)
            errors[order].append(np.abs(sol.u[0] - exact).max())
    assert np.all(orders(errors[2]) > 2.6), errors  # measured 8.0e-4, 1.1e-4, 1.3e-5: 2.83, 3.08
    assert np.all(orders(errors[1]) > 1.8), errors  # measured 2.3e-2, 6.4e-3, 1.6e-3: 1.86, 2.02
    assert errors[2][-1] < 2e-5


def test_fem_converges_on_the_annulus_steady_state_and_takes_every_wall_type():
    points = ring_points(400, 0.5, 1, centre=(0.3, -0.2), wall=40)
    exact = np.log(np.linalg.norm(points - [0.3, -0.2], axis=1)) / np.log(0.5)
    errors = []
    for n in (16, 32, 64):
        sol = reference.solve(ANNULUS, points, None, "fem", n=n)
        errors.append(np.abs(sol.u[0] - exact).max())
    assert sol.meta["wall_facets"] == {"inner": 101, "outer": 202}
    # order 3 expected; gmsh's meshes are not nested, so the order between two of them is
    # noisy: measured 3.4e-4, 6.7e-5, 8.0e-6 (2.34, 3.06; 2.70 from n = 16 to 64)
    assert orders([errors[0], errors[-1]], 4.0)[0] > 2.5 and errors[-1] < 2e-5, errors
    mixed = {
        **ANNULUS,
        "source": 3.0,
        "boundary": {
            "inner": {"type": "robin", "h": 3, "T_inf": 2},
            "outer": {"type": "neumann", "flux": 0.5},
        },
    }
    exact = reference.solve(mixed, points)
    errors = [
        np.abs(reference.solve(mixed, points, None, "fem", n=n).u - exact.u).max() for n in (16, 32)
    ]
    assert orders(errors)[0] > 2.0 and errors[-1] < 5e-5, errors  # measured 1.2e-4, 2.2e-5: 2.4


def test_fem_matches_the_series_on_a_uniformly_started_disk():
    """u0 = 1, u = 0 on the wall: the jump at t = 0 is damped (L-stable start)."""
    problem = {**DISK, "initial": 1, "t_end": 0.1, "output_times": [0.02, 0.05]}
    points = ring_points(300, 0, 1, wall=10)
    exact = reference.solve(problem, points)
    fem = reference.solve(problem, points, None, "fem", n=32)
    errors = np.abs(fem.u - exact.u).max(axis=1)
    assert np.all(errors < [5e-4, 1e-4, 4e-5]), errors  # measured 2.0e-4, 5.2e-5, 2.0e-5


def test_fem_converges_on_the_ball_mode():
    points = ball_points(300)
    exact = reference.solve(BALL, points, [0.05])
    errors = [
        np.abs(reference.solve(BALL, points, [0.05], "fem", n=n, dt=1e-3).u - exact.u).max()
        for n in (4, 8)
    ]
    assert orders(errors)[0] > 2.2 and errors[-1] < 4e-3, errors  # measured 1.3e-2, 2.3e-3: 2.5


def test_fem_patches_on_a_curved_wall():
    """u = 1 on the upper half of the unit circle, 0 on the lower: the Poisson integral
    1/2 + arctan(2 r sin(theta) / (1 - r^2)) / pi; the wall data jump, so the interior
    converges slowly, but only if each facet goes to the patch its wall point lies in."""
    problem = {
        **DISK,
        "t_end": "steady",
        "initial": 0,
        "boundary": {
            "wall": [
                {"type": "dirichlet", "value": 1, "where": "y > 0", "name": "upper"},
                {"type": "dirichlet", "value": 0, "name": "lower"},
            ]
        },
    }
    points = ring_points(300, 0, 0.5)
    r, theta = np.linalg.norm(points, axis=1), np.arctan2(points[:, 1], points[:, 0])
    exact = 0.5 + np.arctan(2 * r * np.sin(theta) / (1 - r**2)) / np.pi
    errors = [
        np.abs(reference.solve(problem, points, None, "fem", n=n).u[0] - exact).max()
        for n in (16, 32, 64)
    ]
    assert errors[-1] < 6e-3 and errors[-1] < errors[0] / 3, (
        errors
    )  # measured 1.8e-2, 8.8e-3, 2.6e-3


@pytest.mark.parametrize("domain", [L_POLYGON, L_UNION], ids=["polygon", "union"])
def test_fem_on_an_l_shape_balances_its_heat_and_keeps_its_symmetry(domain):
    """Insulated but for a different flux through each wall part, a source and a varying
    material: the heat int rho C u (exact for the mesh function) changes at the rate
    s |L| - sum_i q_i |wall_i| to round-off, which fails if one facet of length 1/8 goes
    to the wrong part; data symmetric about y = x give a field symmetric to the
    discretisation error."""
    lengths = {
        "edge0": 2,
        "edge1": 1,
        "edge2": 1,
        "edge3": 1,
        "edge4": 1,
        "edge5": 2,
        "x-": 2,
        "x+": 2,
        "y-": 2,
        "y+": 2,
    }
    parts = list(lengths)[:6] if "polygon" in domain else list(lengths)[6:]
    flux = {part: 0.1 * (i + 1) for i, part in enumerate(parts)}
    problem = {
        "dim": 2,
        "domain": domain,
        "conductivity": "1 + x*y",
        "density": 3,
        "heat_capacity": 0.5,
        "initial": "x*y",
        "t_end": 0.1,
        "source": 1.5,
        "boundary": {p: {"type": "neumann", "flux": q} for p, q in flux.items()},
    }
    points = np.array([[0.5, 0.5], [1.5, 0.5], [0.5, 1.5]])
    sol = reference.solve(problem, points, [0, 0.05, 0.1], "fem", n=16)
    rate = 1.5 * 3.0 - sum(q * lengths[p] for p, q in flux.items())
    heat = np.array(sol.meta["heat"])
    assert heat[0] == pytest.approx(1.5 * 1.75, rel=1e-13)  # int rho C x y over the L
    # measured 3.5e-15 (polygon), 1.3e-15 (union)
    assert np.abs(heat - heat[0] - rate * np.array([0, 0.05, 0.1])).max() < 1e-12
    if "polygon" in domain:  # edge i and edge 5 - i are mirror images through y = x
        symmetric = {
            **problem,
            "boundary": {
                f"edge{i}": {"type": "neumann", "flux": q} for i, q in enumerate([1, 2, 3, 3, 2, 1])
            },
        }
        sol = reference.solve(symmetric, points, [0.1], "fem", n=16)
        # measured 4.4e-5 (the mesh is not symmetric); 3.6e-3 with the flux of edge5 10 % up
        assert abs(sol.u[0, 1] - sol.u[0, 2]) < 1e-3


QUADRATIC_SHAPES = [  # (dim, domain, straight walls, measured max error at n = 16 / 6)
    (
        2,
        {
            "polygon": {
                "vertices": [[0, 0], [0, 3], [3, 3], [3, 0]],
                "holes": [[[1, 1], [2, 1], [2, 2], [1, 2]]],
            }
        },
        True,
        1.6e-14,
    ),
    (2, L_UNION, True, 5.8e-15),
    (2, {"disk": {"center": [0.5, -1], "radius": 2}}, False, 2.2e-4),
    (2, {"annulus": {"center": [0, 0], "inner": 0.5, "outer": 1}}, False, 1.4e-4),
    (
        2,
        {"difference": [[[0, 2], [0, 2]], {"disk": {"center": [1, 1], "radius": 0.5}}]},
        False,
        1.2e-4,
    ),
    (2, {"union": [[[0, 2], [0, 1]], {"disk": {"center": [1, 1], "radius": 0.5}}]}, False, 1.3e-4),
    (3, {"union": [[[0, 1], [0, 1], [0, 1]], [[1, 2], [0, 1], [0, 0.5]]]}, True, 4.0e-15),
    (3, {"sphere": {"center": [0, 0, 0], "radius": 1}}, False, 2.2e-3),
    (
        3,
        {"cylinder": {"center": [0, 0, 0], "radius": 0.5, "length": 2, "axis": "y"}},
        False,
        6.7e-4,
    ),
    (
        3,
        {"difference": [{"sphere": {"center": [0, 0, 0], "radius": 1}}, [[0, 1], [0, 1], [0, 1]]]},
        False,
        2.2e-3,
    ),
]


@pytest.mark.parametrize(
    "dim, domain, straight, measured",
    QUADRATIC_SHAPES,
    ids=[f"{d}d-{next(iter(s))}" for d, s, _, _ in QUADRATIC_SHAPES],
)
def test_fem_reproduces_a_harmonic_quadratic_on_every_shape(dim, domain, straight, measured):
    """u = x^2 - y^2 (x^2 + y^2 - 2 z^2 in 3D) as the wall value of every part: P2 holds it
    exactly on straight walls, so the error is round-off there (and any facet's part or DOF
    gone wrong would show); on curved walls the geometry's O(h^3)."""
    exact = (
        (lambda x: x[:, 0] ** 2 - x[:, 1] ** 2)
        if dim == 2
        else (lambda x: x[:, 0] ** 2 + x[:, 1] ** 2 - 2 * x[:, 2] ** 2)
    )
    text = "x**2 - y**2" if dim == 2 else "x**2 + y**2 - 2*z**2"
    problem = {
        "dim": dim,
        "domain": domain,
        "conductivity": 1.0,
        "initial": 0,
        "t_end": "steady",
        "boundary": {"default": {"type": "dirichlet", "value": text}},
    }
    parsed = parse_problem(problem)
    lo, hi = np.array(parsed.domain).T
    x = np.random.default_rng(0).uniform(lo, hi, (3000, dim))
    x = x[parsed.shape.sdf(x) < 0][:300]
    sol = reference.solve(problem, x, None, "fem", n=16 if dim == 2 else 6)
    error = np.abs(sol.u[0] - exact(x)).max()
    assert error < (1e-12 if straight else (1e-3 if dim == 2 else 5e-3)), (error, measured)


def test_fem_on_a_union_of_boxes_in_3d_balances_its_heat():
    """A different flux through each of the six parts x-, ..., z+ of a composite (their
    areas 1, 1, 1.5, 1.5, 2, 2): the heat changes at s |V| - sum_i q_i |wall_i| to round-off."""
    areas = {"x-": 1, "x+": 1, "y-": 1.5, "y+": 1.5, "z-": 2, "z+": 2}
    flux = {p: 0.1 * (i + 1) for i, p in enumerate(areas)}
    problem = {
        "dim": 3,
        "domain": {"union": [[[0, 1], [0, 1], [0, 1]], [[1, 2], [0, 1], [0, 0.5]]]},
        "conductivity": 2.0,
        "initial": "x + z",
        "t_end": 0.1,
        "source": 1.0,
        "boundary": {p: {"type": "neumann", "flux": q} for p, q in flux.items()},
    }
    sol = reference.solve(
        problem, np.array([[0.5, 0.5, 0.5], [1.5, 0.5, 0.25]]), [0, 0.1], "fem", n=6
    )
    heat = np.array(sol.meta["heat"])
    assert heat[0] == pytest.approx(1.875, rel=1e-13)
    rate = 1.0 * 1.5 - sum(q * areas[p] for p, q in flux.items())
    assert abs(heat[1] - heat[0] - 0.1 * rate) < 1e-12  # measured 1.2e-14


def test_fem_material_interfaces_off_the_mesh_lines_converge_at_first_order():
    """Two layers of an annulus (k = 1 inside r = 3/4, 5 outside) given by ``materials``:
    k is taken at the quadrature points, the circle r = 3/4 cuts elements, and the steady
    state (piecewise logarithmic, continuous flux) converges at order 1, not 3."""
    problem = {
        **ANNULUS,
        "domain": {"annulus": {"center": [0, 0], "inner": 0.5, "outer": 1}},
        "materials": [
            {"name": "inside", "where": "x**2 + y**2 < 0.5625", "conductivity": 1},
            {"name": "outside", "conductivity": 5},
        ],
    }
    del problem["conductivity"]
    b2 = 1 / (np.log(0.75) - 5 * np.log(1.5))
    points = ring_points(400, 0.5, 1, wall=20)
    r = np.linalg.norm(points, axis=1)
    exact = np.where(r < 0.75, 1 + 5 * b2 * np.log(r / 0.5), b2 * np.log(r))
    errors = [
        np.abs(reference.solve(problem, points, None, "fem", n=n).u[0] - exact).max()
        for n in (16, 32, 64)
    ]
    assert np.all(orders(errors) > 0.7) and errors[-1] < 2e-2, (
        errors
    )  # measured 4.8e-2, 2.0e-2, 1.1e-2: 1.2, 0.9


def test_fem_meshes_a_union_conforming_to_its_members_so_their_materials_are_element_wise():
    """A slab of two members (k = 2 for x < 0.4, 0.5 beyond), held at 100 on x = 0 and
    cooled through h = 10 to 20 on x = 1: the union is meshed as the fragments of its
    members, so x = 0.4 is a line of element faces, k is constant on every element, and
    the piecewise linear steady state is exact (P2 and P1: the field is in both spaces).
    Meshed as one fused domain, elements straddle x = 0.4: an O(h) error."""
    q = 80 / (0.4 / 2 + 0.6 / 0.5 + 1 / 10)
    problem = {
        "dim": 2,
        "domain": {"union": [[[0, 0.4], [0, 0.3]], [[0.4, 1], [0, 0.3]]]},
        "materials": [
            {"name": "a", "where": "x < 0.4", "conductivity": 2},
            {"name": "b", "conductivity": 0.5},
        ],
        "initial": 0,
        "t_end": "steady",
        "boundary": {
            "default": {"type": "neumann", "flux": 0},
            "x-": {"type": "dirichlet", "value": 100},
            "x+": {"type": "robin", "h": 10, "T_inf": 20},
        },
    }
    x = np.column_stack([np.linspace(0, 1, 41), np.full(41, 0.13)])
    exact = np.where(
        x[:, 0] < 0.4, 100 - q * x[:, 0] / 2, 100 - 0.2 * q - q * (x[:, 0] - 0.4) / 0.5
    )
    for order in (1, 2):
        u = reference.solve(problem, x, None, "fem", n=7, order=order).u[0]
        assert np.abs(u - exact).max() < 1e-9, order  # measured 1e-13


# -- fd on polar and spherical grids ----------------------------------------------------


@pytest.mark.slow
def test_fd_polar_and_spherical_grids_converge_to_the_series():
    """Robin and neumann walls with a source and a radial start: fd at order 2 against the
    eigenfunction series (whose robin roots and neumann lift it checks in turn)."""
    disk = {
        **DISK,
        "domain": {"disk": {"center": [0.2, 0.1], "radius": 1.5}},
        "diffusivity": 0.7,
        "initial": 3,
        "source": 2.0,
        "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": 1}},
    }
    ball = {
        **BALL,
        "domain": {"sphere": {"center": [0, 0, 0], "radius": 2}},
        "diffusivity": 0.5,
        "initial": "x**2 + y**2 + z**2",
        "source": 1.0,
        "boundary": {"wall": {"type": "neumann", "flux": 0.3}},
    }
    for problem, points in (
        (disk, ring_points(50, 0, 1.5, centre=(0.2, 0.1), wall=5)),
        (ball, ball_points(50) * 2),
    ):
        exact = reference.solve(problem, points, [0.01, 0.05])
        errors = [
            np.abs(reference.solve(problem, points, [0.01, 0.05], "fd", nx=nx).u - exact.u).max()
            for nx in (50, 100, 200)
        ]
        # measured: disk 9.5e-3, 2.2e-3, 6.1e-4 (orders 2.09, 1.86); ball 2.9e-2, 6.9e-3,
        # 1.7e-3 (2.08, 2.04); the series' bounds are below 5e-11
        assert np.all(orders(errors) > 1.8), errors
    errors = [
        np.abs(
            reference.solve(
                ANNULUS, ring_points(50, 0.5, 1, centre=(0.3, -0.2)), None, "fd", nx=nx
            ).u
            - reference.solve(ANNULUS, ring_points(50, 0.5, 1, centre=(0.3, -0.2))).u
        ).max()
        for nx in (50, 100)
    ]
    assert orders(errors)[0] > 1.8, errors  # measured 1.2e-3, 2.6e-4: 2.19


# -- points and refusals ----------------------------------------------------------------


def test_points_must_lie_in_the_shape_not_only_its_box():
    with pytest.raises(SpecError) as error:
        reference.solve(DISK, np.array([[0.0, 0.0], [0.9, 0.9]]), [0.05])
    assert error.value.key == "points" and "outside the domain" in str(error.value)
    hole = np.array([[0.3, -0.2]])  # the annulus's centre, in its hole
    with pytest.raises(SpecError) as error:
        reference.solve(ANNULUS, hole, None, "fem")
    assert error.value.key == "points"


@pytest.mark.parametrize(
    "method, change, key",
    [
        (
            "analytic",
            {"domain": L_POLYGON, "boundary": {"default": {"type": "dirichlet", "value": 0}}},
            "domain",
        ),
        (
            "fd",
            {"domain": L_UNION, "boundary": {"default": {"type": "dirichlet", "value": 0}}},
            "domain",
        ),
        (
            "analytic",
            {"domain": ANNULUS["domain"], "boundary": ANNULUS["boundary"], "initial": 0},
            "domain",
        ),
        ("analytic", {"initial": "x"}, "initial"),
        ("fd", {"initial": "exp(y)"}, "initial"),
        ("analytic", {"boundary": {"wall": {"type": "dirichlet", "value": "y"}}}, "boundary.wall"),
        ("analytic", {"boundary": {"wall": {"type": "dirichlet", "value": "t"}}}, "boundary.wall"),
        (
            "fd",
            {
                "boundary": {
                    "wall": [
                        {"type": "dirichlet", "value": 1, "where": "y > 0"},
                        {"type": "neumann"},
                    ]
                }
            },
            "boundary.wall",
        ),
        ("analytic", {"conductivity": "1 + x**2", "diffusivity": None}, "conductivity"),
        ("analytic", {"source": "x"}, "source"),
        (
            "analytic",
            {"t_end": "steady", "boundary": {"wall": {"type": "neumann", "flux": 0}}},
            "t_end",
        ),
        ("fem", {"cells": "quad"}, "cells"),
    ],
)
def test_shapes_are_refused_where_a_method_has_nothing(method, change, key):
    problem = {**DISK, **{k: v for k, v in change.items() if k != "cells"}}
    problem = {k: v for k, v in problem.items() if v is not None}
    options = {"cells": change["cells"]} if "cells" in change else {}
    points = np.array([[0.6, 0.5]])  # in the disk, the annulus and both L shapes
    with pytest.raises(SpecError) as error:
        reference.solve(
            problem, points, None if problem.get("t_end") == "steady" else [0.05], method, **options
        )
    assert error.value.key == key, str(error.value)


def test_the_iso10211_case3_mesh_follows_its_layers():
    """ISO 10211 case 3's domain lists its external leaves and insulation as members of its
    union, so that the mesh (gmsh's fragment of the members) has element faces on the
    planes x, y = 0 and 0.05 where the conductivity jumps 1 -> 0.04 -> 0.7: with elements
    that cut them the field was several C off inside the walls (docs/results.md, case 3).
    Every element lies in one material (the slab and the floor are members too): points
    just inside it by each vertex have its centroid's conductivity."""
    import reference.meshing as meshing
    from sph.method import parse_spec
    from sph.problem.catalogue import problem

    case = parse_spec({**problem("iso10211_case3"), "nx": 52}).problem
    mesh = meshing.mesh_shape(case.shape, 0.1, 1)
    centroids = mesh.p[:, mesh.t].mean(axis=1).T
    k_centre = case.material(centroids)[0]
    for vertex in range(mesh.t.shape[0]):  # a vertex of an element is on its closure
        inward = 0.999 * mesh.p[:, mesh.t[vertex]].T + 0.001 * centroids
        assert np.array_equal(case.material(inward)[0], k_centre), vertex
