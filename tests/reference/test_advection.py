"""The Eulerian references of a moving material, u_t + v . grad u = lambda Laplacian(u):
fd's central advective fluxes and fem's Galerkin convection term, each against the closed
forms (reference.pulse, the Galilean shift) under refinement."""

import math

import numpy as np
import pytest

import reference
from reference.fd import _jacobian
from sph.problem.errors import SpecError

PERIODIC = {"type": "periodic"}
WALL = {"type": "neumann", "flux": 0}
LAM, SIGMA = 2e-3, 0.1
GAUSS = f"exp(-(x**2 + y**2) / (2*{SIGMA}**2))"
# the catalogue's shear_pulse: walls at |y| = 0.75, where the pulse stays below 1e-8
SHEAR = {
    "dim": 2,
    "domain": [[-1, 1], [-0.75, 0.75]],
    "diffusivity": LAM,
    "initial": GAUSS,
    "boundary": {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL},
    "t_end": 1.0,
    "velocity": {"flow": "shear", "rate": 1.5},
}


def _near_pulse(count=300, spread=0.2, seed=0):
    """Points where the pulse is (the error is largest there), inside the shear box."""
    points = np.random.default_rng(seed).normal(0, spread, (count, 2))
    return points[(np.abs(points[:, 0]) < 1) & (np.abs(points[:, 1]) < 0.75)]


def _orders(errors):
    return [math.log2(a / b) for a, b in zip(errors, errors[1:])]


@pytest.mark.slow
def test_fd_converges_at_second_order_on_the_sheared_pulse():
    """Central differences at cell Peclet numbers 27, 14, 7 (a resolved pulse does not
    oscillate), to the closed form: orders 1.9 and 2.1."""
    points = _near_pulse()
    exact = reference.solve(SHEAR, points, [1.0], "pulse", center=[0, 0], width=SIGMA).u
    errors, peclet = [], []
    for nx in (40, 80, 160):
        sol = reference.solve(SHEAR, points, [1.0], "fd", nx=nx, rtol=1e-9, atol=1e-12)
        errors.append(np.abs(sol.u - exact).max())
        peclet.append(sol.meta["cell_peclet"])
    orders = _orders(errors)
    assert all(1.8 < p < 2.3 for p in orders), orders
    assert errors[-1] < 3e-3
    dx = 2 / 40  # max|v_f| dx / lambda: the x-faces' v_x, largest at the cells by the walls
    assert peclet[0] == pytest.approx(1.5 * (0.75 - dx / 2) * dx / LAM)


def test_fd_follows_a_flow_that_changes_in_time():
    """v = (cos(pi t), 0.5) carries the mode to x - sin(pi t) / pi, y - t / 2: the Jacobian
    is probed again at the times BDF asks for; order 2 under refinement."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 0.01,
        "initial": "sin(2*pi*x)*cos(2*pi*y)",
        "boundary": {"default": PERIODIC},
        "t_end": 0.5,
        "velocity": ["cos(pi*t)", "0.5"],
    }
    points = np.random.default_rng(1).random((100, 2))
    t = 0.5
    x, y = points.T
    exact = (
        math.exp(-8 * math.pi**2 * 0.01 * t)
        * np.sin(2 * math.pi * (x - math.sin(math.pi * t) / math.pi))
        * np.cos(2 * math.pi * (y - 0.5 * t))
    )
    errors = [
        np.abs(reference.solve(problem, points, [t], "fd", nx=nx).u[0] - exact).max()
        for nx in (40, 80)
    ]
    assert errors[1] < 2.5e-3 and 1.8 < _orders(errors)[0] < 2.2


@pytest.mark.parametrize("shape", [(4, 5), (6, 7), (2, 3)])
def test_the_probed_jacobian_of_a_periodic_grid_is_every_column(shape):
    """The colouring by axes (i mod 3, the last cells of a count that is no multiple of 3
    their own colours) gives the matrix that probing each column gives, advection and
    wrap-round included (two cells along an axis: both neighbours are one cell)."""
    import pde

    from reference.fd import FaceVelocity, HeatPDE
    from sph.problem.flows import parse_velocity

    grid = pde.CartesianGrid([[0, 1], [0, 1]], list(shape), periodic=[True, True])
    flow = parse_velocity({"flow": "taylor_green", "amplitude": 0.7}, 2)
    k = np.random.default_rng(2).uniform(1, 2, shape)
    equation = HeatPDE(grid, k, np.ones(shape), "periodic", None, FaceVelocity(flow, grid, [1, 1]))
    rhs = equation.make_pde_rhs(pde.ScalarField(grid, np.zeros(shape)), backend="numpy")
    n = int(np.prod(shape))
    offset = rhs(np.zeros(shape), 0.0).ravel()
    columns = np.array([rhs(np.eye(n)[j].reshape(shape), 0.0).ravel() - offset for j in range(n)])
    assert np.abs(columns).max() > 1  # the test has entries to get wrong
    assert np.abs(_jacobian(rhs, shape, [True, True]).toarray() - columns.T).max() < 1e-12


def test_fd_refuses_a_moving_material_on_a_disk():
    disk = {
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1.5}},
        "diffusivity": LAM,
        "initial": "exp(-(x**2 + y**2))",
        "boundary": {"default": WALL},
        "t_end": 1.0,
        "velocity": {"flow": "rotation", "rate": 1.0},
    }
    with pytest.raises(SpecError, match="on a box only") as err:
        reference.solve(disk, [[0.0, 0.0]], [0.5], "fd")
    assert err.value.key == "velocity"


# the catalogue's rotating_pulse: a solid-body turn in a disk, the pulse 0.5 from the centre
ROTATION = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1.5}},
    "diffusivity": LAM,
    "initial": f"exp(-((x - 0.5)**2 + y**2) / (2*{SIGMA}**2))",
    "boundary": {"default": WALL},
    "t_end": 1.0,
    "velocity": {"flow": "rotation", "rate": 1.0},
}


def _turned_pulse(count=300):
    """Points about where the pulse is at t = 1 (turned by one radian)."""
    centre = 0.5 * np.array([math.cos(1.0), math.sin(1.0)])
    return centre + np.random.default_rng(0).normal(0, 0.12, (count, 2))


@pytest.mark.parametrize(
    "order, sizes, band, last",
    [(1, (20, 40, 80), (1.6, 2.3), 0.02), (2, (20, 40), (2.5, 3.5), 4e-3)],
    ids=["P1", "P2"],
)
def test_fem_converges_at_its_order_on_the_rotating_pulse(order, sizes, band, last):
    """Galerkin (no SUPG) at mesh Peclet numbers 56 to 14 (at the wall; 19 to 5 where the
    pulse is): P1 at order 2 (1.8, 2.0), P2 at order 3 (2.8), against the closed form; the
    heat 2 pi sigma^2 kept to 1e-9 (the skew convection form makes none)."""
    points = _turned_pulse()
    exact = reference.solve(ROTATION, points, [1.0], "pulse", center=[0.5, 0], width=SIGMA).u
    errors = []
    for n in sizes:
        sol = reference.solve(ROTATION, points, [1.0], "fem", n=n, order=order)
        errors.append(np.abs(sol.u - exact).max())
        assert sol.meta["mesh_peclet"] == pytest.approx(1.5 * (3 / n) / (2 * LAM), rel=0.02)
    assert all(band[0] < p < band[1] for p in _orders(errors)), _orders(errors)
    assert errors[-1] < last
    assert abs(sol.meta["heat"][-1] / (2 * math.pi * SIGMA**2) - 1) < 1e-9


def test_fd_and_fem_agree_on_a_walled_taylor_green_cell():
    """One Taylor-Green cell between insulated walls (the flow runs along them), no closed
    form: fd at nx 40 and 80 approaches the Q2 solution at order 2."""
    cell = {
        "dim": 2,
        "domain": [[0, 0.5], [0, 0.5]],
        "diffusivity": 0.01,
        "initial": "cos(2*pi*x)",
        "boundary": {"default": WALL},
        "t_end": 0.5,
        "velocity": {"flow": "taylor_green"},
    }
    points = 0.5 * np.random.default_rng(3).random((200, 2))
    fem = reference.solve(cell, points, [0.5], "fem", n=40).u
    gaps = [
        np.abs(reference.solve(cell, points, [0.5], "fd", nx=nx).u - fem).max() for nx in (40, 80)
    ]
    assert gaps[1] < 1.5e-3 and 1.7 < _orders(gaps)[0] < 2.3


@pytest.mark.parametrize(
    "change, match",
    [
        ({"velocity": ["-y*(1 + t)", "x*(1 + t)"]}, "steady in time"),
        (
            {
                "domain": [[-1, 1], [-1, 1]],
                "boundary": {"default": PERIODIC},
                "velocity": ["1", "0"],
            },
            "periodic",
        ),
    ],
    ids=["unsteady-flow", "periodic"],
)
def test_what_fem_does_not_pose_is_refused(change, match):
    with pytest.raises(SpecError, match=match):
        reference.solve({**ROTATION, **change}, [[0.0, 0.0]], [0.5], "fem")
