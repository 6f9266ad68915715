"""Neumann's solution of the Stefan problem (reference.stefan): lambda against published
values and limits, the closed form against its PDE, the front condition and the Stefan
condition by finite differences, and the set-ups it refuses."""

import math

import numpy as np
import pytest

import reference
from reference.stefan import Neumann, neumann_lambda, setup
from sph.problem.errors import SpecError
from sph.problem.spec import parse_problem


def half_line(**keys) -> dict:
    """Melting from a wall at 1 into a solid at 0 (its melting temperature), k = rho = C = 1."""
    return {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": 1.0,
        "initial": 0.0,
        "boundary": {
            "x-": {"type": "dirichlet", "value": 1.0},
            "x+": {"type": "neumann", "flux": 0},
        },
        "latent_heat": 1.0,
        "melting_temperature": 0.0,
        "t_end": 0.1,
        **keys,
    }


# one-phase lambda: lambda exp(lambda^2) erf(lambda) = St / sqrt(pi); the table of
# Alexiades & Solomon (1993), "Mathematical Modeling of Melting and Freezing Processes",
# table 2.1, to four digits
PUBLISHED = {0.01: 0.0706, 0.1: 0.2200, 0.5: 0.4648, 1.0: 0.6201}


@pytest.mark.parametrize("st", sorted(PUBLISHED))
def test_the_one_phase_lambda_is_the_published_one(st):
    lam = neumann_lambda(st)
    assert lam == pytest.approx(PUBLISHED[st], abs=6e-5)
    assert lam * math.exp(lam**2) * math.erf(lam) == pytest.approx(st / math.sqrt(math.pi), 1e-14)


def test_lambda_in_its_limits():
    """Small St: lambda^2 = St / 2 (the quasi-steady front); St_2 -> 0: the one-phase one;
    a subcooled solid (St_2 > 0) slows the front."""
    assert neumann_lambda(1e-6) / math.sqrt(0.5e-6) == pytest.approx(1, abs=1e-6)
    assert neumann_lambda(1.0, 1e-13) == pytest.approx(neumann_lambda(1.0), rel=1e-12)
    assert neumann_lambda(1.0, 0.5) < neumann_lambda(1.0, 0.1) < neumann_lambda(1.0)
    with pytest.raises(ValueError):
        neumann_lambda(0.0)


def derivatives(solution: Neumann, x: float, t: float, h: float, tau: float):
    T = lambda x, t: float(solution.temperature(np.array([x]), t)[0])
    T_t = (T(x, t + tau) - T(x, t - tau)) / (2 * tau)
    T_xx = (T(x + h, t) - 2 * T(x, t) + T(x - h, t)) / h**2
    return T_t, T_xx


TWO_PHASE = [  # (k_1, k_2, St_1, St_2): melting and freezing, equal and unequal phases
    (1.0, 1.0, 1.0, 0.0),
    (1.0, 1.0, 1.0, 0.5),
    (0.5, 2.0, 0.3, 0.8),
    (2.0, 0.25, 4.0, 1.5),
]


@pytest.mark.parametrize("k1, k2, st1, st2", TWO_PHASE)
def test_the_closed_form_solves_the_heat_equation_and_the_stefan_condition(k1, k2, st1, st2):
    """rho = 1, C = 1, T_m = 0, T_w = 1, L = 1 / St_1, T_0 = -St_2 L: the PDE in each
    phase (central differences, h = 1e-3), T = T_m on both sides of the front, and
    rho L X' = -k_1 T_x(X-) + k_2 T_x(X+) (one-sided second-order differences)."""
    L = 1 / st1
    T_0 = -st2 * L
    lam = neumann_lambda(st1, st2, math.sqrt(k1 / k2))
    solution = Neumann(1.0, T_0, 0.0, k1, k2, lam)
    t = 0.3
    X = float(solution.front(t))
    for x, alpha in ((0.3 * X, k1), (0.8 * X, k1), (1.2 * X, k2), (2 * X, k2)):
        T_t, T_xx = derivatives(solution, x, t, 1e-3, 1e-4)
        assert T_t == pytest.approx(alpha * T_xx, rel=2e-5, abs=1e-8)
    T = lambda x: float(solution.temperature(np.array([x]), t)[0])
    assert abs(T(X * (1 - 1e-12))) <= 1e-11 and abs(T(X * (1 + 1e-12))) <= 1e-11
    h = 1e-4
    left = (3 * T(X) - 4 * T(X - h) + T(X - 2 * h)) / (2 * h)
    right = (-3 * T(X) + 4 * T(X + h) - T(X + 2 * h)) / (2 * h)
    tau = 1e-5
    speed = float(solution.front(t + tau) - solution.front(t - tau)) / (2 * tau)
    assert L * speed == pytest.approx(-k1 * left + k2 * right, rel=1e-6)
    assert speed > 0


def test_freezing_is_melting_turned_over():
    """A liquid at 0.5 above T_m = 0 frozen from a wall at -1: the mirror image of melting
    a solid at -0.5 from a wall at 1 (T -> -T)."""
    melting = half_line(initial=-0.5, domain=[[0, 4]])
    freezing = half_line(
        initial=0.5,
        domain=[[0, 4]],
        boundary={**melting["boundary"], "x-": {"type": "dirichlet", "value": -1.0}},
    )
    x = np.linspace(0, 4, 81)[:, None]
    one = reference.solve(melting, x, method="stefan")
    other = reference.solve(freezing, x, method="stefan")
    assert np.abs(one.u + other.u).max() <= 1e-15
    assert one.meta["front"] == other.meta["front"]
    assert one.meta["melting"] and not other.meta["melting"]


def test_the_reference_reads_each_phases_conductivity_from_the_expression():
    """k = where(T < 0, 2, 1): the liquid (phase 1) 1, the solid 2; nu = sqrt(1 / 2)."""
    spec = half_line(conductivity="where(T < 0, 2, 1)", initial=-0.5, domain=[[0, 6]])
    solution, _b, meta = setup(parse_problem(spec))
    assert (solution.alpha1, solution.alpha2) == (1.0, 2.0)
    assert meta["lambda"] == neumann_lambda(1.0, 0.5, math.sqrt(0.5))
    sol = reference.solve(spec, np.array([[0.0], [0.1]]), times=[0.0, 0.1], method="stefan")
    assert sol.u[0].tolist() == [1.0, -0.5]  # the wall, and the solid at t = 0
    assert sol.meta["front"][1] == pytest.approx(2 * meta["lambda"] * math.sqrt(0.1), 1e-15)


REFUSED = [
    ({"solidus": -0.1, "liquidus": 0.1, "melting_temperature": None}, "solidus"),
    ({"latent_heat": None, "melting_temperature": None}, "latent_heat"),
    ({"initial": "x"}, "initial"),
    ({"initial": 0.5}, "boundary.x-"),  # the wall and the material on the same side
    ({"source": 1.0}, "source"),
    ({"conductivity": "1 + T"}, "conductivity"),
    ({"heat_capacity": "1 + x"}, "heat_capacity"),
    (
        {
            "boundary": {
                "x-": {"type": "dirichlet", "value": 1},
                "x+": {"type": "dirichlet", "value": 1},
            }
        },
        "boundary.x+",
    ),
    (
        {"boundary": {"x-": {"type": "neumann", "flux": -1}, "x+": {"type": "neumann", "flux": 0}}},
        "boundary.x-",
    ),
    ({"t_end": 2.0}, "t_end"),  # the front passes x = 1 (X = 1.75)
    ({"initial": -0.5}, "domain"),  # two phases: the solid's tail reaches x = 1
]


@pytest.mark.parametrize("keys, key", REFUSED)
def test_what_is_not_the_half_line_is_refused(keys, key):
    spec = {k: v for k, v in half_line(**keys).items() if v is not None}
    with pytest.raises(SpecError) as refused:
        reference.solve(spec, np.array([[0.5]]), method="stefan")
    assert refused.value.key == key


def test_the_far_tail_is_reported_and_bounded():
    """Two phases on [0, 6] to t = 0.1: the solid's departure from T_0 at x = 6 is
    erfc(6 / (2 sqrt(0.1))) / erfc(lambda) x 0.5 / 1.5, far below 1e-6."""
    spec = half_line(initial=-0.5, domain=[[0, 6]])
    sol = reference.solve(spec, np.array([[6.0]]), method="stefan")
    lam = sol.meta["lambda"]
    expected = math.erfc(6 / (2 * math.sqrt(0.1))) / math.erfc(lam) * 0.5 / 1.5
    assert sol.meta["far_tail"] == pytest.approx(expected, rel=1e-12)
    assert sol.u[0, 0] == pytest.approx(-0.5, abs=1e-30)


@pytest.mark.parametrize("method", ["analytic", "fd", "fem"])
def test_the_other_references_refuse_a_phase_change(method):
    with pytest.raises(SpecError) as refused:
        reference.solve(half_line(), np.array([[0.5]]), method=method)
    assert refused.value.key == "latent_heat"
    assert "stefan" in str(refused.value)
