"""Wall particles (``ghosts: wall``) on flux and robin walls: the constrained quadratic fit
that sets their value (sph.discretise.mls.constrained_weights) is exact for a quadratic
field that satisfies the condition; with it `corrected` converges at order 2 on a plate
with insulated and convective walls against the exact product mode; dirichlet wall
particles still hold the datum alone. The heat flows that the pairs of a one-sided
fitted Hessian book to such a wall, and the imbalance of `corrected` with mirror ghosts
on relaxed particles, are pinned where they stand (docs/run-spec.md, "Boundary
conditions" and "Domains")."""

import numpy as np
import pytest
from scipy.optimize import brentq

import sph
from sph.discretise.ghosts import make_ghosts
from sph.discretise.kernels import KERNELS
from sph.discretise.mls import constrained_weights
from sph.discretise.particles import make_particles
from sph.method import parse_spec

H = 2.0  # the convective walls' heat transfer coefficient
T_END = 0.05
MU = brentq(lambda m: m * np.tan(m) - H, 1e-6, np.pi / 2 - 1e-9)  # mu tan mu = h


def quadratic(x):
    return 1 + 2 * x[:, 0] - 3 * x[:, 1] + x[:, 0] ** 2 - 0.5 * x[:, 0] * x[:, 1] + 2 * x[:, 1] ** 2


def gradient(x):
    return np.column_stack([2 + 2 * x[:, 0] - 0.5 * x[:, 1], -3 - 0.5 * x[:, 0] + 4 * x[:, 1]])


@pytest.mark.parametrize("alpha,beta", [(0.0, -1.5), (2.0, 1.5), (1.0, 0.0)])
def test_the_constrained_fit_is_exact_for_a_quadratic_that_satisfies_the_condition(alpha, beta):
    """alpha p + beta n . grad p = r at wall points of a slanted line, the sources on one
    side of it (a wall's): p(x_w) = u(x_w) to round-off (neumann, robin, dirichlet forms)."""
    dx = 0.05
    grid = np.stack(np.meshgrid(*[np.arange(-1, 1, dx) + dx / 2] * 2), -1).reshape(-1, 2)
    normal = np.array([0.6, 0.8])
    sources = grid[grid @ normal < -0.1 * dx]
    along = np.linspace(-0.5, 0.5, 7)[:, None] * np.array([[0.8, -0.6]])
    points = along
    normals = np.broadcast_to(normal, points.shape).copy()
    a, b = np.full(len(points), alpha), np.full(len(points), beta)
    r = alpha * quadratic(points) + beta * (gradient(points) @ normal)
    kernel = KERNELS["wendland_c2"]
    W, gamma, bad = constrained_weights(points, normals, a, b, sources, kernel, 3.4 * dx / 2)
    assert not bad.any()
    fitted = W @ quadratic(sources) + gamma * r
    assert np.abs(fitted - quadratic(points)).max() < 1e-11  # measured 1e-14


def plate(wall: dict, nx: int) -> sph.Result:
    """x-, y- insulated, x+, y+ ``wall``: from cos(mu x) cos(mu y)."""
    mu = MU if wall["type"] == "robin" else np.pi / 2
    return sph.run(
        {
            "dim": 2,
            "domain": [[0, 1], [0, 1]],
            "diffusivity": 1.0,
            "initial": f"cos({mu!r}*x)*cos({mu!r}*y)",
            "t_end": T_END,
            "nx": nx,
            "ghosts": "wall",
            "operator": "corrected",
            "boundary": {
                "x-": {"type": "neumann", "flux": 0},
                "y-": {"type": "neumann", "flux": 0},
                "x+": wall,
                "y+": wall,
            },
        }
    )


@pytest.mark.parametrize(
    "wall,mu,lowest",
    [
        ({"type": "robin", "h": H, "T_inf": 0}, MU, 1.8),  # measured 1.88, 1.93
        ({"type": "dirichlet", "value": 0}, np.pi / 2, 1.8),  # measured 1.94, 1.91
    ],
)
def test_wall_particles_on_insulated_and_convective_walls_converge_at_order_two(wall, mu, lowest):
    """The exact mode cos(mu x) cos(mu y) exp(-2 mu^2 t) (mu tan mu = h on the convective
    walls, mu = pi / 2 on the held ones). With the wall particles' value the mean of a
    half-spacing ghost and its image the orders were 0.52, 0.69 and 0.42, 0.67 (errors
    5.9e-3 to 2.5e-3 at nx = 10 to 40 on the convective plate)."""
    errors = []
    for nx in (20, 40, 80):
        result = plate(wall, nx)
        exact = np.cos(mu * result.x[:, 0]) * np.cos(mu * result.x[:, 1])
        errors.append(np.abs(result.u - exact * np.exp(-2 * mu**2 * T_END)).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > lowest), (errors, orders)
    assert errors[-1] < 2e-5, errors  # measured 8.1e-6, 1.5e-5


def test_wall_particles_on_an_insulated_box_converge_at_order_two():
    """1 + cos(pi x) cos(pi y) exp(-2 pi^2 t), every side insulated: the largest error
    1.6e-3, 4.2e-4, 1.1e-4 at nx = 20, 40, 80; with the mean of a ghost and its image
    1.5e-2, 1.0e-2, 5.8e-3 (orders 0.56, 0.78). The heat content stays (round-off)."""
    errors = []
    for nx in (20, 40, 80):
        result = sph.run(
            {
                "dim": 2,
                "domain": [[0, 1], [0, 1]],
                "diffusivity": 1.0,
                "initial": "cos(pi*x)*cos(pi*y) + 1",
                "t_end": T_END,
                "nx": nx,
                "ghosts": "wall",
                "operator": "corrected",
                "boundary": {"default": {"type": "neumann", "flux": 0}},
            }
        )
        x = result.x
        mode = np.cos(np.pi * x[:, 0]) * np.cos(np.pi * x[:, 1])
        errors.append(np.abs(result.u - 1 - mode * np.exp(-2 * np.pi**2 * T_END)).max())
        start = result.volume @ (1 + mode)
        assert abs(result.volume @ result.u / start - 1) < 1e-12  # measured 7e-14
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.8), (errors, orders)  # measured 1.96, 1.90


def test_the_heat_flow_that_corrected_books_to_wall_particles_does_not_converge():
    """The pair weights of `corrected`'s one-sided fitted Hessian next to wall particles
    are Laplacian stencil coefficients, not two-point fluxes: the flow they book through
    the convective side is about 1.55 times the exact sin(mu)^2 exp(-2 mu^2 t) at every
    nx, and the heat imbalance says so (0.48 to 0.53). Pinned: a band that fails if it
    changes."""
    exact = np.sin(MU) ** 2 * np.exp(-2 * MU**2 * T_END)
    for nx in (20, 40):
        result = plate({"type": "robin", "h": H, "T_inf": 0}, nx)
        ratio = result.heat_flow["x+"][-1] / exact
        assert 1.5 < ratio < 1.6, ratio  # measured 1.558, 1.550
        assert 0.4 < result.meta["heat_imbalance"] < 0.6  # measured 0.48, 0.51


def test_dirichlet_wall_particles_hold_the_datum_alone():
    """A dirichlet wall particle takes no fit: its rule row is empty and its datum's
    coefficient exactly 1, as before the flux walls took the constrained fit."""
    spec = parse_spec(
        {
            "dim": 2,
            "domain": {"disk": {"center": [0, 0], "radius": 1}},
            "diffusivity": 1.0,
            "initial": 0,
            "t_end": 0.01,
            "nx": 20,
            "ghosts": "wall",
            "boundary": {"wall": {"type": "dirichlet", "value": 0}},
        }
    )
    particles = make_particles(spec.problem, 20)
    k = np.ones(len(particles.x))
    ghosts = make_ghosts(spec.problem, particles, "wall", 2.4 * particles.dx, None, k)
    assert ghosts.rule.nnz == 0
    assert np.array_equal(ghosts.G.toarray(), np.eye(len(ghosts)))


def test_corrected_s_imbalance_with_mirror_ghosts_on_relaxed_particles_does_not_shrink():
    """The robin disk (h = 2, from u = 1) with `corrected` and the generalised mirror: on
    the clipped lattice its heat balances to round-off (the pair weights are symmetric
    there); on relaxed particles the pairs' weights differ from their partners' by a
    fraction that the relaxation leaves the same at every nx, so the defect of each
    particle near the wall, sum_i (c_i w_ij - c_j w_ji), does not shrink, and neither does
    the imbalance (measured 1.2e-3, 1.6e-2, 1.7e-2 at nx = 20, 40, 80)."""
    spec = {
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "diffusivity": 1.0,
        "initial": 1,
        "t_end": T_END,
        "operator": "corrected",
        "ghosts": "mirror",
        "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": 0}},
    }
    lattice = sph.run({**spec, "nx": 40})
    assert lattice.meta["heat_imbalance"] < 1e-12  # measured 6e-14
    imbalance = [
        sph.run({**spec, "nx": nx, "particles": "relaxed"}).meta["heat_imbalance"]
        for nx in (40, 80)
    ]
    assert 5e-3 < imbalance[0] < 5e-2 and 5e-3 < imbalance[1] < 5e-2, imbalance
    assert imbalance[1] > 0.5 * imbalance[0], imbalance  # not the 1/4 of order 2


def test_wall_particles_on_a_curved_convective_wall_converge_at_order_two():
    """The robin disk (h = 2) from 1 - 0.3 r^2 on relaxed particles against its Bessel
    series (reference.analytic): order 1.91 at nx = 20, 40 (1.97 to 80); the mean of a
    half-spacing ghost and its image gave 1.01 (8.9e-3, 4.4e-3)."""
    import reference

    spec = {
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "diffusivity": 1.0,
        "initial": "1 - 0.3*(x**2 + y**2)",
        "t_end": T_END,
        "boundary": {"wall": {"type": "robin", "h": 2, "T_inf": 0}},
    }
    errors = []
    for nx in (20, 40):
        result = sph.run(
            {**spec, "nx": nx, "operator": "corrected", "ghosts": "wall", "particles": "relaxed"}
        )
        exact = reference.solve(spec, result.x, [T_END], "analytic").u[0]
        errors.append(np.abs(result.u - exact).max())
    assert np.log2(errors[0] / errors[1]) > 1.8, errors  # measured 1.91
    assert errors[1] < 5e-4, errors  # measured 2.8e-4
