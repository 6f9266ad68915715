"""The heat flow booked to each boundary part (``sph.discretise.assembly._booking``): an
insulated wall reports none, a corner's flow goes to the walls whose conditions carry it,
and the flows balance the stored heat."""

import numpy as np
import pytest
from helpers import INSULATED

import sph

TIMES = [0.0, 0.002, 0.01, 0.03]


def heated_box(dim, heated="x-", **method):
    """A box at 0, one side held at 1 + x y z / 2 (a datum that varies), the others
    insulated; the flows are stored at TIMES and at t_end = 0.05."""
    value = "1 + 0.5*" + "*".join("xyz"[:dim])
    return {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "diffusivity": 1.0,
        "initial": 0,
        "boundary": {**INSULATED, heated: {"type": "dirichlet", "value": value}},
        "t_end": 0.05,
        "output_times": TIMES,
        "nx": {2: 20, 3: 8}[dim],
        **method,
    }


def insulated_flows(result, heated):
    """max over times of |flow| of each insulated part, relative to the heated side's."""
    scale = np.abs(result.heat_flow[heated]).max()
    return {k: np.abs(v).max() / scale for k, v in result.heat_flow.items() if k != heated}


@pytest.mark.parametrize(
    "dim, heated, method",
    [
        (2, "x-", {}),
        (2, "y+", {}),
        (2, "x-", {"operator": "corrected"}),  # on a lattice its pair weights are symmetric
        (2, "x-", {"jitter": 0.2, "nx": 40}),
        (3, "x-", {}),
        (3, "y+", {"integrator": "crank_nicolson"}),
    ],
)
def test_an_insulated_side_reports_no_flow_at_any_time(dim, heated, method):
    """The corner ghosts of a heated side and an insulated one (images of images) carry
    the heated side's jump 2 v - 2 u: booked to the side of their last reflection, the
    insulated y- of a plate heated on x- reported -0.0132 at nx = 40, -0.0066 at nx = 80
    (against 2.47 on x-). Each reflection's jump now goes to its own side."""
    result = sph.run(heated_box(dim, heated, **method))
    assert result.ok and result.times.tolist() == [*TIMES, 0.05]
    flows = insulated_flows(result, heated)
    assert max(flows.values()) < 1e-12, flows
    assert result.meta["heat_imbalance"] < 1e-12


def test_a_corner_phantom_is_shared_by_the_walls_it_touches():
    """The paper's plate (u = 0 on every side, phantoms): a corner phantom holds the mean
    of its two walls, and half its flow is each wall's, so the four sides of the square
    report the same flow (booked to the first wall, x- and x+ showed 3.86628 and y- and
    y+ 3.85918 at nx = 40)."""
    spec = {
        "dim": 2,
        "domain": [[0, 2], [0, 2]],
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "t_end": 0.01,
        "nx": 20,
        "ghosts": "phantom",
        "output_times": [0.002],
    }
    result = sph.run(spec)
    flows = np.array([result.heat_flow[s] for s in ("x-", "x+", "y-", "y+")])  # (sides, times)
    assert np.abs(flows - flows[0]).max() < 1e-12 * np.abs(flows).max()
    assert result.meta["heat_imbalance"] < 1e-12


def test_periodic_sides_pass_the_heat_that_crosses_the_seam():
    """x periodic, y- held at 1 + x, y+ insulated: y+ reports nothing, and what leaves
    through x+ enters through x- (the corner ghosts of y- beyond the seam carry y-'s
    jump to y-)."""
    spec = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "initial": "sin(2*pi*x)",
        "boundary": {
            "x-": {"type": "periodic"},
            "x+": {"type": "periodic"},
            "y-": {"type": "dirichlet", "value": "1 + x"},
            "y+": {"type": "neumann", "flux": 0},
        },
        "t_end": 0.02,
        "nx": 20,
        "output_times": [0.005],
    }
    result = sph.run(spec)
    flow = result.heat_flow
    scale = np.abs(flow["y-"]).max()
    assert np.abs(flow["y+"]).max() < 1e-12 * scale
    assert np.abs(flow["x-"] + flow["x+"]).max() < 1e-12 * scale
    assert np.abs(flow["x-"]).min() > 0.1 * scale  # the seam passes heat
    assert result.meta["heat_imbalance"] < 1e-12


def test_wall_particles_leak_heat_through_an_insulated_side_at_first_order():
    """Wall particles hold the value the condition implies, but the truncated support lets
    heat through an insulated wall: not a booking of the report (the flows balance the
    stored heat to round-off) but the scheme's own error, halving with dx (0.0254,
    0.0123, 0.0061 of the 2.5 entering through x- at nx = 20, 40, 80)."""
    leaks = []
    for nx in (20, 40, 80):
        spec = {**heated_box(2, "x-", ghosts="wall", nx=nx), "output_times": []}
        spec["boundary"] = {**INSULATED, "x-": {"type": "dirichlet", "value": 1}}
        result = sph.run(spec)
        assert result.ok and result.meta["heat_imbalance"] < 1e-12
        leaks.append(result.heat_flow["y-"][-1])
    leaks = np.array(leaks)
    orders = np.log2(leaks[:-1] / leaks[1:])
    assert np.all(leaks > 0) and np.all(np.abs(orders - 1) < 0.15), (leaks, orders)


def test_the_imbalance_is_round_off_where_no_heat_crosses_the_walls():
    # insulated walls: every flow is zero and the stored heat constant, so the largest
    # term is round-off itself; the imbalance is measured against the heat moving inside
    spec = dict(
        dim=1,
        domain=[[0, 1]],
        materials=[
            {"name": "a", "where": "x < 0.37", "conductivity": 1},
            {"name": "b", "conductivity": 10, "density": 4},
        ],
        initial="sin(pi*x)",
        boundary={"default": {"type": "neumann", "flux": 0}},
        t_end=0.01,
        nx=20,
        operator="gradient",
    )
    result = sph.run(spec)
    assert result.ok and all(abs(f).max() == 0 for f in result.heat_flow.values())
    assert result.meta["heat_imbalance"] < 1e-12
