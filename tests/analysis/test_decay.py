"""The single-mode decay rate (analysis.studies.decay) from the problem's data: the mode
whatever the spelling of u0, none for a field of several modes or walls that are not
homogeneous, and the bias lambda_eff / lambda - 1 a heat_error gives."""

import math

import pytest

from analysis.studies.decay import Mode, rate_bias, single_mode

ZERO = {"type": "dirichlet", "value": 0}


def problem(initial, dim=2, boundary=None, domain=None, **material):
    return {
        "dim": dim,
        "domain": domain or [[0, 1]] * dim,
        "initial": initial,
        "t_end": 1.0,
        "boundary": boundary or {"default": ZERO},
        **(material or {"diffusivity": 0.1}),
    }


@pytest.mark.parametrize(
    "initial, dim, k2",
    [
        ("sin(pi*x)", 1, 1),
        ("sin(pi*x)*sin(pi*y)", 2, 2),
        ("sin(x*pi) * sin(pi * y)", 2, 2),  # a spelling a pattern on the text would miss
        ("sin(3.141592653589793*x)*sin(pi*y)", 2, 2),
        ("2.5*sin(2*pi*x)*sin(pi*y)", 2, 5),  # any amplitude, a higher mode
        ("sin(pi*x)*sin(pi*y)*sin(pi*z)", 3, 3),
    ],
)
def test_a_single_mode_is_found_from_the_field_not_its_text(initial, dim, k2):
    mode = single_mode(problem(initial, dim))
    assert mode == Mode(pytest.approx(k2 * math.pi**2, rel=1e-12), 0.1)
    assert mode.rate == pytest.approx(0.1 * k2 * math.pi**2, rel=1e-12)


def test_the_box_and_the_material_set_the_rate():
    # sin(pi x / 2) on [0, 2]: k = pi / 2; k / (rho C) = 0.3 / (2 * 3)
    mode = single_mode(
        problem(
            "sin(pi*x/2)",
            1,
            domain=[[0, 2]],
            conductivity=0.3,
            density=2.0,
            heat_capacity=3.0,
        )
    )
    assert mode.k2 == pytest.approx(math.pi**2 / 4, rel=1e-12)
    assert mode.diffusivity == pytest.approx(0.05, rel=1e-12)
    # insulated sides: a cosine mode is one too
    insulated = {"default": ZERO, "y-": {"type": "neumann", "flux": 0}}
    insulated["y+"] = insulated["y-"]
    cosine = single_mode(problem("sin(pi*x)*cos(2*pi*y)", 2, insulated))
    assert cosine.k2 == pytest.approx(5 * math.pi**2, rel=1e-12)


@pytest.mark.parametrize(
    "spec",
    [
        problem("sin(pi*x) + 0.1*sin(3*pi*x)", 1),  # two modes
        problem("x*(1 - x)", 1),  # a series of modes
        problem("1", 2),  # the plate: every odd mode
        problem("sin(pi*x)", 1, {"default": {"type": "dirichlet", "value": 1}}),  # lifted
        problem("sin(pi*x)*sin(pi*y)", 2, {"default": ZERO, "y-": {"type": "neumann", "flux": 0}}),
        problem("sin(pi*x)", 1, conductivity="1 + x", density=1, heat_capacity=1),
        {"dim": 2, "domain": {"disk": {"center": [0, 0], "radius": 1}}, "initial": "1"},
        None,
    ],
)
def test_no_mode_for_any_other_problem(spec):
    assert single_mode(spec) is None


def test_the_bias_inverts_the_heat_content():
    mode = Mode(math.pi**2, 0.1)
    # the heat content decays as exp(-lambda_eff k^2 t): 2 % faster gives this heat_error
    heat_error = math.exp(-0.02 * 0.1 * math.pi**2 * 0.5) - 1
    assert rate_bias(heat_error, mode, 0.5) == pytest.approx(0.02, rel=1e-12)
    assert rate_bias(-0.057356, mode, 1.0) == pytest.approx(0.059847, abs=1e-6)  # +6.0 %
    assert rate_bias(0.1, None, 1.0) is None
    assert rate_bias(-1.0, mode, 1.0) is None and rate_bias(0.1, mode, 0) is None
