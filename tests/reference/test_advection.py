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
