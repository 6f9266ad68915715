"""Material interfaces with ``materials:``: a slab of two layers (different k and rho C)
against its exact eigenfunction series (reference.layered), and the heat capacity of a
cell that an interface cuts (sph.discretise.interfaces.cell_material).

The slab is [0, 1], k = 1 and rho C = 1 below x = a, k = K and rho C = c above, held at 0
and 1, from u0 = x + sin(pi x), to t = 0.05. Before the cut cells took the mean of their
contents, a cell the interface cut carried its particle's region's rho C whole: orders
0.97-1.10 with the interface cutting cells (a = 0.3, 0.7 at nx = 11, 21, 41, 81) and
0.98-1.13 with a particle on it (a = 0.5 at nx = 21, ..., 161), while a contrast in k
alone kept 1.97-2.00 and an interface on the cells' faces 2.00."""

import numpy as np
import pytest
from helpers import observed_order

import reference
import sph
from sph.discretise.interfaces import _fractions
from sph.solver import build_system


def slab(a: float, k: float, c: float, dim: int = 1) -> dict:
    boundary = {"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": 1}}
    if dim == 2:
        boundary["default"] = {"type": "neumann", "flux": 0}
    return {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "initial": "x + sin(pi*x)",
        "t_end": 0.05,
        "materials": [
            {"name": "below", "where": f"x < {a}", "conductivity": 1.0},
            {"name": "above", "conductivity": k, "density": c},
        ],
        "boundary": boundary,
    }


def slab_errors(problem: dict, nxs, exact_problem: dict | None = None) -> list[float]:
    """The volume-weighted L2 error at t_end of corrected (rk4, dt auto) at each nx."""
    errors = []
    for nx in nxs:
        result = sph.run({**problem, "nx": nx, "operator": "corrected", "integrator": "rk4"})
        assert result.status == "ok"
        exact = reference.solve(exact_problem or problem, result.x[:, :1], [0.05]).u[0]
        errors.append(float(np.sqrt(result.volume @ (result.u - exact) ** 2)))
    return errors


# (interface, nx): on the cells' faces (a = 1/2, nx even), cutting each cell 0.2 dx above
# its particle (a = 0.7 = (7 m + 0.7) dx at nx = 10 m + 1: the same cut at every nx), and
# through a particle (a = 1/2, nx odd)
PLACEMENTS = {
    "between particles": (0.5, (20, 40, 80)),
    "cutting cells": (0.7, (21, 41, 81)),
    "on a particle": (0.5, (21, 41, 81)),
}
# the finest error measured, per (placement, k ratio)
MEASURED = {
    ("between particles", 10): 6.4e-5,
    ("between particles", 100): 7.2e-5,
    ("cutting cells", 10): 4.9e-4,
    ("cutting cells", 100): 7.9e-4,
    ("on a particle", 10): 2.9e-5,
    ("on a particle", 100): 4.0e-5,
}


@pytest.mark.parametrize("ratio", [10, 100])
@pytest.mark.parametrize("placement", list(PLACEMENTS))
def test_a_two_layer_slab_converges_at_second_order(placement, ratio):
    """k ratio 10 (rho C 4) and 100 (rho C 10): measured orders 2.00, 2.00 between
    particles, 2.02, 2.04 cutting cells, 1.99, 2.00 on a particle."""
    a, nxs = PLACEMENTS[placement]
    errors = slab_errors(slab(a, ratio, 4.0 if ratio == 10 else 10.0), nxs)
    order = observed_order(nxs, errors)
    print(placement, ratio, errors, order)
    assert order > 1.8
    assert errors[-1] < 2 * MEASURED[placement, ratio]


def test_a_2d_slab_whose_interface_cuts_the_cells_converges_at_second_order():
    """The same slab in the unit square, insulated on y = 0 and 1 (the field is the 1D
    one), the interface cutting the cells' squares (2D volume fractions): measured
    errors 6.9e-3, 1.8e-3, 4.7e-4, order 2.03."""
    nxs = (11, 21, 41)
    errors = slab_errors(slab(0.7, 10, 4.0, dim=2), nxs, exact_problem=slab(0.7, 10, 4.0))
    assert observed_order(nxs, errors) > 1.8
    assert errors[-1] < 1e-3


def capacity(spec: dict) -> tuple[np.ndarray, np.ndarray]:
    """rho C V per particle and the particles' positions, as the solver builds them."""
    particles, _ghosts, system, _pairs = build_system(sph.parse_spec(spec))
    return system.flow.capacity, particles.x


DISK = "(x - 0.5)**2 + (y - 0.5)**2 < 0.1"  # radius sqrt(0.1), inside the unit square
PLATE = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "initial": "1 + x*y",
    "t_end": 0.02,
    "boundary": {"default": {"type": "neumann", "flux": 0}},
    "operator": "gradient",
}


def plate(where: str) -> dict:
    return {
        **PLATE,
        "materials": [
            {"name": "inclusion", "where": where, "density": 3.0, "heat_capacity": 2.0},
            {"name": "matrix", "conductivity": 2.0},
        ],
    }


def test_the_cells_hold_the_heat_capacity_of_their_contents():
    """sum_i <rho C>_i V_i is int rho C: to round-off for a planar interface (the polygon of
    each cut square is exact), at second order for a disk (measured errors 1.7e-3, 3.8e-4,
    9.8e-5, 2.6e-5 at nx = 10, 20, 40, 80; with the particle's region for the whole cell
    they were 2.9e-2, -7.1e-2, -8.3e-3, -8.3e-3, not converging)."""
    line = plate("y < 0.3 + 0.37*x")
    for nx in (10, 40):
        total = capacity({**line, "nx": nx})[0].sum()
        assert total == pytest.approx(6 * 0.485 + 0.515, abs=1e-11)
    nxs = (10, 20, 40, 80)
    exact = 6 * np.pi * 0.1 + (1 - np.pi * 0.1)
    errors = [abs(capacity({**plate(DISK), "nx": nx})[0].sum() - exact) for nx in nxs]
    assert observed_order(nxs, errors) > 1.8
    assert errors[-1] < 5e-5


def test_cell_fractions_of_a_tilted_line_are_exact():
    """The part of each cell below y = 0.3 + 0.37 x, against the area of the cell's polygon
    under the line (the line crosses each column's cells once: the exact area of a cell
    [x0, x1] x [y0, y1] under it is the integral of clip(0.3 + 0.37 x - y0, 0, dy))."""
    regions = sph.parse_spec({**plate("y < 0.3 + 0.37*x"), "nx": 10}).problem.conductivity
    dx = 0.1
    centres = (np.arange(10) + 0.5) * dx
    cells = np.stack(np.meshgrid(centres, centres, indexing="ij"), -1).reshape(-1, 2)
    f = _fractions(regions, cells, dx, 2)
    s = np.linspace(-0.5, 0.5, 20001)[None, :] * dx  # a fine trapezoid rule along x
    height = np.clip(0.3 + 0.37 * (cells[:, :1] + s) - (cells[:, 1:] - dx / 2), 0, dx)
    exact = np.trapezoid(height, dx=dx / 20000, axis=1) / dx**2  # piecewise linear: ~exact
    assert np.abs(f[:, 0] - exact).max() < 1e-8
    assert np.abs(f.sum(axis=1) - 1).max() < 1e-14


def test_3d_cells_hold_the_volume_of_a_tilted_plane_and_of_a_ball():
    """The cells' fractions below z = 0.3 + 0.37 x + 0.11 y sum to its volume to 1e-11
    (the slices across the axis along which the plane turns least); those of a ball of
    radius sqrt(0.1) at second order (measured errors 2.0e-4, 5.0e-5, 9.9e-6 at nx = 8,
    16, 32)."""

    def volume(where: str, distance, nx: int) -> float:
        """The fractions of the cells within a diagonal of the surface (signed
        ``distance``), and the cells beyond whole."""
        spec = {**PLATE, "dim": 3, "domain": [[0, 1]] * 3, "materials": plate(where)["materials"]}
        regions = sph.parse_spec({**spec, "nx": nx}).problem.conductivity
        centres = (np.arange(nx) + 0.5) / nx
        cells = np.stack(np.meshgrid(*[centres] * 3, indexing="ij"), -1).reshape(-1, 3)
        d = distance(cells)
        near = np.abs(d) < 0.9 / nx
        f = _fractions(regions, cells[near], 1 / nx, 3)[:, 0]
        return float((f.sum() + np.sum(~near & (d < 0))) / nx**3)

    normal = np.array([-0.37, -0.11, 1.0])
    tilted = lambda x: (x @ normal - 0.3) / np.linalg.norm(normal)
    ball = lambda x: np.linalg.norm(x - 0.5, axis=1) - np.sqrt(0.1)
    for nx in (10, 20):
        plane = volume("z < 0.3 + 0.37*x + 0.11*y", tilted, nx)
        assert plane == pytest.approx(0.54, abs=1e-11)
    nxs = (8, 16, 32)
    inside = "(x - 0.5)**2 + (y - 0.5)**2 + (z - 0.5)**2 < 0.1"
    errors = [abs(volume(inside, ball, nx) - 4 / 3 * np.pi * 0.1**1.5) for nx in nxs]
    assert observed_order(nxs, errors) > 1.8
    assert errors[-1] < 2e-5


def test_a_conservative_operator_conserves_the_heat_of_the_cut_cells(tmp_path):
    """gradient on the insulated square with a disk of rho C 6 in rho C 1: the heat
    sum_i <rho C>_i V_i u_i stays to round-off (measured 1.6e-15 at nx = 20), and
    Result.rho_c is the capacity the solver took."""
    spec = {**plate(DISK), "nx": 20}
    result = sph.run(spec)
    cap, _x = capacity(spec)
    assert np.array_equal(result.rho_c * result.volume, cap)
    u0 = sph.parse_spec(spec).problem.initial_values(result.x)
    assert abs(cap @ (result.u - u0)) / (cap @ u0) < 1e-13
    loaded = sph.Result.load(result.save(tmp_path / "run.npz"))
    assert np.array_equal(loaded.rho_c, result.rho_c)


@pytest.mark.parametrize("nx", [10, 40])
def test_no_heat_passes_an_insulated_wall_where_an_interface_meets_it_at_an_angle(nx):
    """The interface y = 0.3 + 0.37 x meets the insulated walls x = 0 and x = 1 at an
    angle; a ghost pair's regions are read along the path folded back into the box
    (sph.discretise.interfaces.box_fold), so the pairs (i, image of j) and (j, image of i)
    take the same conductance and gradient conserves the heat to round-off (measured
    2.8e-16, 2.4e-15; read beyond the wall they drifted by 1.4e-5 and 1.2e-6)."""
    spec = {**plate("y < 0.3 + 0.37*x"), "nx": nx}
    result = sph.run(spec)
    cap = result.rho_c * result.volume
    u0 = sph.parse_spec(spec).problem.initial_values(result.x)
    assert abs(cap @ (result.u - u0)) / (cap @ u0) < 1e-13
