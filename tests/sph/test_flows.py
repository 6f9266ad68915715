"""The ``velocity`` key (sph.problem.flows): named flows, and the flows it refuses."""

import math

import numpy as np
import pytest

import sph
from sph.problem.spec import parse_problem

PERIODIC = {"type": "periodic"}
WALL = {"type": "neumann", "flux": 0}
BOX = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 0.01,
    "initial": "sin(2*pi*x)",
    "boundary": {"default": PERIODIC},
    "t_end": 0.1,
}
POINTS = np.random.default_rng(0).random((20, 2))


@pytest.mark.parametrize(
    "value, expected",
    [
        ({"flow": "translation", "speed": [1.5, -0.5]}, lambda x, y: (1.5 + 0 * x, -0.5 + 0 * y)),
        ({"flow": "shear", "rate": 2.0}, lambda x, y: (2 * y, 0 * x)),
        (
            {"flow": "taylor_green", "amplitude": 0.5},
            lambda x, y: (
                0.5 * np.sin(2 * math.pi * x) * np.cos(2 * math.pi * y),
                -0.5 * np.cos(2 * math.pi * x) * np.sin(2 * math.pi * y),
            ),
        ),
        (["-y + 0.5", "x - 0.5"], lambda x, y: (0.5 - y, x - 0.5)),
    ],
)
def test_a_named_flow_is_its_formula(value, expected):
    box = BOX if "shear" not in str(value) else {**BOX, "boundary": SHEAR_WALLS}
    flow = parse_problem({**box, "velocity": value}).velocity
    assert np.abs(flow(POINTS) - np.column_stack(expected(*POINTS.T))).max() < 1e-15


SHEAR_WALLS = {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL}
DISK = {
    "dim": 2,
    "domain": {"disk": {"center": [0, 0], "radius": 1}},
    "diffusivity": 0.01,
    "initial": 0,
    "boundary": {"default": WALL},
    "t_end": 0.1,
}


def test_rotation_about_the_disk_centre_is_tangential_and_about_another_point_is_refused():
    flow = parse_problem({**DISK, "velocity": {"flow": "rotation", "rate": 2.0}}).velocity
    x, y = POINTS.T
    assert np.abs(flow(POINTS) - np.column_stack([-2 * y, 2 * x])).max() < 1e-15
    with pytest.raises(sph.SpecError, match="crosses the wall") as err:
        parse_problem({**DISK, "velocity": {"flow": "rotation", "center": [0.1, 0]}})
    assert err.value.key == "velocity"


@pytest.mark.parametrize(
    "problem, value, key, words",
    [
        (BOX, ["x", "-0.5*y"], "velocity", "div v = 0.5"),
        (BOX, ["x*y", "0"], "velocity", "div v"),
        ({**BOX, "boundary": {"default": WALL}}, ["1", "0"], "velocity", "crosses the wall x-"),
        ({**BOX, "boundary": SHEAR_WALLS}, ["0", "x"], "velocity", "crosses the wall y"),
        ({**BOX, "t_end": "steady"}, ["1", "0"], "velocity", "no steady state"),
        (BOX, ["1"], "velocity", "list of 2 expressions"),
        (BOX, {"flow": "swirl"}, "velocity.flow", "unknown flow"),
        (BOX, {"flow": "shear", "rat": 1}, "velocity.rat", "did you mean 'rate'"),
        (BOX, {"flow": "translation", "speed": [1]}, "velocity.speed", "list of 2 numbers"),
        (BOX, ["1", "q"], "velocity[1]", "q"),
    ],
)
def test_bad_flows_are_refused_naming_the_key(problem, value, key, words):
    with pytest.raises(sph.SpecError) as err:
        parse_problem({**problem, "velocity": value})
    assert err.value.key == key and words in str(err.value)


def test_an_affine_flow_is_read_and_another_is_refused():
    flow = parse_problem({**BOX, "velocity": ["0.3*y + 1", "-0.3*x"]}).velocity
    A, b = flow.linear(POINTS, 0.0, 1e-4)
    assert np.abs(A - [[0, 0.3], [-0.3, 0]]).max() < 1e-10 and np.abs(b - [1, 0]).max() < 1e-10
    curved = parse_problem({**BOX, "velocity": {"flow": "taylor_green"}}).velocity
    with pytest.raises(sph.SpecError, match="not an affine flow"):
        curved.linear(POINTS, 0.0, 1e-4)
