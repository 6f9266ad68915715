"""Wall data that vary along the wall and in time, time-dependent sources, and sides made
of patches, in the SPH solver: against a manufactured exact solution, the integrators'
orders with b(t), exact linear fields, heat balances and bad input."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import sph
from sph.integrate.integrators import INTEGRATORS
from sph.method import parse_spec
from sph.problem import catalogue
from sph.solver import build_system

# u = exp(-pi^2 t) sin(pi x) + x t solves u_t = u_xx + x with u(0, t) = 0, u(1, t) = t
BAR = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 1.0,
    "initial": "sin(pi*x)",
    "source": "x",
    "t_end": 0.1,
    "output_times": [0.05],
    "boundary": {
        "x-": {"type": "dirichlet", "value": 0},
        "x+": {"type": "dirichlet", "value": "t"},
    },
    "probes": {"wall": [1.0]},
}


def bar_exact(x, t):
    return np.exp(-(np.pi**2) * t) * np.sin(np.pi * x) + x * t


def test_corrected_converges_at_order_two_with_a_wall_value_in_time():
    errors = []
    for nx in (20, 40, 80):
        result = sph.run({**BAR, "nx": nx, "operator": "corrected"})
        assert result.status == "ok"
        errors.append(np.abs(result.u - bar_exact(result.x[:, 0], 0.1)).max())
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all(orders > 1.9), (
        errors,
        orders,
    )  # measured 2.006, 2.002 (errors 1.1e-3 ... 6.9e-5)


def test_the_wall_probe_follows_the_wall_value_and_the_flow_the_exact_flux():
    result = sph.run({**BAR, "nx": 80, "operator": "corrected"})
    assert np.allclose(result.probes["wall"], result.times, rtol=0, atol=1e-13)
    # heat leaving through x+: -du/dx(1, t) = pi exp(-pi^2 t) - t
    exact = np.pi * np.exp(-(np.pi**2) * result.times) - result.times
    assert (
        np.abs(result.heat_flow["x+"] - exact).max() < 2e-3 * np.abs(exact).max()
    )  # measured 1.4e-4
    assert result.meta["heat_imbalance"] < 1e-12  # the source made heat in time, the flows balance


def _ode_solution(system, u0, t_end):
    run = solve_ivp(
        lambda t, u: system.A @ u + system.b_at(t),
        (0, t_end),
        u0,
        method="DOP853",
        rtol=1e-13,
        atol=1e-13,
    )
    return run.y[:, -1]


@pytest.mark.parametrize("name", list(INTEGRATORS))
def test_integrators_keep_their_order_when_b_depends_on_t(name):
    """The semi-discrete system du/dt = A u + b(t) stepped with each integrator against a
    tight ODE solution: b(t) at every stage's time keeps the registered order (a b frozen
    at the step's start would make every scheme first order)."""
    entry = INTEGRATORS[name]
    spec = parse_spec(
        {
            **BAR,
            "source": "x*cos(20*t)",
            "nx": 10,
            "operator": "corrected",
            "boundary": {
                "x-": {"type": "robin", "h": 2, "T_inf": "sin(30*t)"},
                "x+": {"type": "neumann", "flux": "t*t"},
            },
        }
    )
    particles, _ghosts, system, _pairs = build_system(spec)
    u0 = spec.problem.initial_values(particles.x)
    t_end = 0.05
    exact = _ode_solution(system, u0, t_end)
    errors = []
    for steps in (40, 80, 160):
        stepper = entry.stepper(system, t_end / steps)
        u = u0.copy()
        for _ in range(steps):
            u = stepper.step(u)
        errors.append(np.abs(u - exact).max())
    order = np.log2(errors[-2] / errors[-1])
    expected = 1 if name == "as_printed" else entry.order  # eq. (24) as printed is another equation
    if name == "as_printed":
        assert errors[-1] > 1e-3  # it solves u_t = (A u + b) / 2: no convergence to this system
    else:
        assert abs(order - expected) < 0.3, (errors, order)


def test_a_linear_wall_value_gives_the_linear_steady_field_exactly():
    """u = x + 2 y: the antisymmetric ghosts through the wall value at the mirror midpoint
    (beyond the side's end for corner ghosts) continue a linear field exactly, and the
    corrected operator is exact for it."""
    spec = {
        "dim": 2,
        "domain": [[0, 1], [0, 2]],
        "conductivity": 1.0,
        "initial": 0,
        "t_end": "steady",
        "nx": 12,
        "operator": "corrected",
        "boundary": {"default": {"type": "dirichlet", "value": "x + 2*y"}},
        "probes": {"corner": [1, 2], "edge": [0.5, 0]},
    }
    result = sph.run(spec)
    exact = result.x[:, 0] + 2 * result.x[:, 1]
    assert np.abs(result.u - exact).max() < 1e-11
    assert (
        abs(result.probes["corner"][0] - 5) < 1e-11 and abs(result.probes["edge"][0] - 0.5) < 1e-11
    )


PATCHED = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "conductivity": 2.0,
    "initial": 0,
    "t_end": "steady",
    "operator": "corrected",
    "boundary": {
        "default": {"type": "neumann", "flux": 0},
        "x-": [
            {"type": "dirichlet", "value": 1, "where": "y < 0.5", "name": "hot"},
            {"type": "neumann", "flux": 0, "name": "insulated"},
        ],
        "x+": [
            {"type": "robin", "h": 5, "T_inf": 0, "where": "y > 0.25", "name": "cooled"},
            {"type": "dirichlet", "value": "y"},
        ],
    },
    "probes": {"hot": [0, 0.25]},
}


def test_patches_report_their_own_flows_which_balance():
    result = sph.run({**PATCHED, "nx": 20})
    assert result.status == "ok"
    assert set(result.heat_flow) == {"hot", "insulated", "cooled", "x+[1]", "y-", "y+"}
    assert sum(v[0] for v in result.heat_flow.values()) == pytest.approx(0, abs=1e-12)
    assert result.heat_flow["hot"][0] < -1.0 and result.heat_flow["cooled"][0] > 0.5
    assert abs(result.probes["hot"][0] - 1) < 1e-12  # on the dirichlet patch: its value


def test_a_single_patch_without_where_is_the_plain_condition():
    plain = sph.run(
        {
            **PATCHED,
            "nx": 16,
            "boundary": {
                "default": {"type": "dirichlet", "value": "y"},
                "x-": {"type": "robin", "h": 3, "T_inf": 1},
            },
        }
    )
    patched = sph.run(
        {
            **PATCHED,
            "nx": 16,
            "boundary": {
                "default": {"type": "dirichlet", "value": "y"},
                "x-": [{"type": "robin", "h": 3, "T_inf": 1, "name": "only"}],
            },
        }
    )
    assert np.array_equal(plain.u, patched.u)
    assert np.array_equal(plain.heat_flow["x-"], patched.heat_flow["only"])


@pytest.mark.parametrize(
    "change, key",
    [
        ({"initial": "sin(t)"}, "initial"),
        ({"conductivity": "1 + t"}, "conductivity"),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},
                    "x-": [
                        {"type": "dirichlet", "value": 1, "where": "t > 0"},
                        {"type": "neumann"},
                    ],
                }
            },
            "boundary.x-[0].where",
        ),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},
                    "x-": [{"type": "dirichlet", "value": 1, "where": "y < 0.5"}],
                }
            },
            "boundary.x-",
        ),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},
                    "x-": [
                        {"type": "neumann"},
                        {"type": "dirichlet", "value": 1, "where": "y < 0.5"},
                    ],
                }
            },
            "boundary.x-[0].where",
        ),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},  # an entry that selects nothing
                    "x-": [{"type": "neumann", "where": "y < 2"}, {"type": "neumann", "name": "a"}],
                }
            },
            "boundary.x-[1]",
        ),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},
                    "x-": [
                        {"type": "neumann", "where": "y < 0.5", "name": "y+"},
                        {"type": "neumann"},
                    ],
                }
            },
            "boundary",
        ),
        (
            {
                "boundary": {
                    "default": {"type": "dirichlet", "value": 0},
                    "x-": [{"type": "periodic", "where": "y < 0.5"}, {"type": "neumann"}],
                }
            },
            "boundary.x-[0].type",
        ),
        ({"boundary": {"default": {"type": "dirichlet", "value": 0}, "x-": []}}, "boundary.x-"),
        ({"boundary": {"default": {"type": "dirichlet", "value": "sin(t)"}}}, "t_end"),
        ({"source": "t"}, "t_end"),
    ],
)
def test_bad_wall_data_and_patches_are_refused_naming_the_key(change, key):
    with pytest.raises(sph.SpecError) as error:
        parse_spec({**PATCHED, **change})
    assert error.value.key == key, str(error.value)


def test_a_wall_datum_that_is_not_finite_is_refused_naming_it():
    with pytest.raises(sph.SpecError) as error:
        sph.run(
            {
                **BAR,
                "t_end": 0.2,
                "nx": 10,
                "boundary": {
                    "x-": {"type": "dirichlet", "value": 0},
                    "x+": {"type": "dirichlet", "value": "log(0.1 - t)"},
                },
            }
        )
    assert error.value.key == "boundary.x+.value"


# NAFEMS T3: a steel bar 0.1 m long at 0 C, one end held at 0 C, the other at
# 100 sin(pi t / 40) C; the target is 36.60 C at x = 0.08 m, t = 32 s
T3 = catalogue.problem("nafems_t3")


def test_nafems_t3_the_references_and_the_corrected_operator_meet_the_target():
    import reference

    for method in ("fd", "fem"):
        value = reference.solve(T3, np.array([[0.08]]), [32.0], method).u[0, 0]
        assert abs(value - 36.60) < 0.01, (method, value)  # measured 36.6026, 36.6033
    values = [
        sph.run({**T3, "nx": nx, "operator": "corrected"}).probes["P"][0] for nx in (20, 40, 80)
    ]
    errors = np.abs(np.array(values) - 36.6026)
    assert errors[-1] < 0.05 and np.all(np.diff(errors) < 0)  # measured 0.23, 0.053, 0.013


def test_an_insulated_patch_beside_a_heater_reports_no_flow():
    """Near the junction of two patches, a pair across it exchanges heat with the ghost of
    the other patch; the part of that exchange that is not a jump of a condition cancels
    against the mirrored pair, which lies across the junction the other way. Booked half
    to each patch, it cancels in each: the insulated patch (and the insulated y- and y+,
    beside corner ghosts of both patches) report nothing. Booked to the ghost's patch, the
    insulated patch showed 0.0304, 0.0220, 0.0157 at nx = 20, 40, 80."""
    for nx in (20, 40):
        result = sph.run({**PATCHED, "nx": nx})
        flows = {k: abs(v[0]) for k, v in result.heat_flow.items()}
        scale = flows["hot"]
        assert max(flows["insulated"], flows["y-"], flows["y+"]) < 1e-12 * scale, flows
        assert result.meta["heat_imbalance"] < 1e-11


BOX = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1,
    "initial": 0,
    "t_end": 0.1,
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
}
WALLS = {"type": "dirichlet", "value": 0}


@pytest.mark.parametrize(
    "change, key",
    [
        (
            {"boundary": {"default": WALLS, "x-": {"type": "robin", "h": 0, "T_inf": 0}}},
            "boundary.x-.h",
        ),
        (
            {"boundary": {"default": WALLS, "x-": {"type": "robin", "resistance": -1, "T_inf": 0}}},
            "boundary.x-.resistance",
        ),
        (
            {
                "boundary": {
                    "default": WALLS,
                    "x-": {"type": "robin", "h": 1, "resistance": 1, "T_inf": 0},
                }
            },
            "boundary.x-.h",
        ),
        ({"boundary": {"default": WALLS, "x-": {"type": "periodic"}}}, "boundary.x+"),
        (
            {"boundary": {"default": WALLS, "y-": {"type": "periodic"}, "y+": {"type": "neumann"}}},
            "boundary.y+",
        ),
        ({"probes": {"A": [1.5, 0.5]}}, "probes.A"),
        ({"t_end": "steady", "boundary": {"default": {"type": "neumann", "flux": 0}}}, "t_end"),
        (
            {
                "t_end": "steady",
                "boundary": {
                    "default": {"type": "neumann"},
                    "x-": {"type": "periodic"},
                    "x+": {"type": "periodic"},
                },
            },
            "t_end",
        ),
    ],
)
def test_the_issues_bad_input_is_refused_before_any_work_naming_the_key(change, key):
    with pytest.raises(sph.SpecError) as error:
        parse_spec({**BOX, **change})
    assert error.value.key == key, str(error.value)
