"""The fused stage rates of moving particles (sph.motion.fused) against the assembled
operator (sph.discretise.system.assemble): the ghosts, the rate A u + b and the diagonal
of A at the same positions, and whole runs through either path."""

import dataclasses

import numpy as np
import pytest

import sph
from sph.discretise.ghosts import make_ghosts
from sph.discretise.particles import make_particles
from sph.discretise.system import assemble
from sph.method import parse_spec
from sph.motion.fused import FusedRates, fused_rates, mirror_state, unfused_reason
from sph.motion.lagrangian import run_moving
from sph.motion.shifting import shift

PERIODIC = {"type": "periodic"}
WALL = {"type": "neumann", "flux": 0}
SHEAR_WALLS = {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL}
TAYLOR_GREEN = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 0.01,
    "initial": "sin(2*pi*x)*cos(2*pi*y) + 1",
    "boundary": {"default": PERIODIC},
    "velocity": {"flow": "taylor_green", "amplitude": 0.5},
    "t_end": 0.2,
    "nx": 24,
    "integrator": "heun",
}
SHEAR = {
    **TAYLOR_GREEN,
    "domain": [[-1, 1], [-0.7, 0.7]],
    "initial": "exp(-(x**2 + y**2) / 0.02) + 0.3 * y",
    "boundary": SHEAR_WALLS,
    "velocity": {"flow": "shear", "rate": 1.5},
    "nx": 20,
}
# walls of every kind, data that vary along the wall and in time, a source
MIXED = {
    "dim": 2,
    "domain": [[0, 1], [0, 2]],
    "conductivity": "1 + 0.5 * x * y",
    "density": 2.0,
    "heat_capacity": 0.7,
    "initial": "cos(x) * y",
    "source": "sin(3 * x + t)",
    "boundary": {
        "x-": {"type": "dirichlet", "value": "1 + y * t"},
        "x+": {"type": "robin", "h": 3.0, "T_inf": "y"},
        "y-": [
            {"type": "neumann", "flux": "x", "where": "x < 0.5", "name": "low"},
            {"type": "dirichlet", "value": 0.5},
        ],
        "y+": WALL,
    },
    "velocity": ["0", "0"],
    "t_end": 1.0,
    "nx": 16,
    "jitter": 0.2,
}
OPERATORS = ["laplace_naive", "laplace", "gradient", "brookshaw_tensor", "corrected"]
CONSTANT_K = ["laplace_naive", "laplace"]


def _both(spec: dict, x: np.ndarray, u: np.ndarray, t: float):
    """(fused, assembled) pairs of the rate and the diagonal at positions x, values u."""
    parsed = parse_spec(spec)
    problem, method = parsed.problem, parsed.method
    start = make_particles(problem, method.nx, method.jitter, method.seed, method.particles)
    here = dataclasses.replace(start, x=x, centres=None)
    system = assemble(problem, method, here)[1]
    fused = fused_rates(problem, method, start.dx, start.volume)
    assert fused is not None
    rate, diag = fused(x, u, t)
    exact = system.A @ u + system.b_at(t)
    scale = abs(system.A) @ np.abs(u) + np.abs(system.b_at(t))  # sum_j |w_ij u_j| + |b_i|
    return (rate, exact, scale), (diag, system.A.diagonal())


def _moved_state(spec: dict, t: float):
    """The positions and values of a moving run of ``spec`` at time t."""
    result = sph.run({**spec, "output_times": [t]})
    assert result.ok
    return result.positions[0], result.snapshots[0]


def _check(pairs, tol: float = 1e-12) -> None:
    (rate, exact, scale), (diag, exact_diag) = pairs
    assert np.abs(rate - exact).max() < 1e-14 * scale.max()
    assert np.abs(rate - exact).max() < tol * np.abs(exact).max()
    assert np.abs(diag - exact_diag).max() < 1e-14 * np.abs(exact_diag).max()


@pytest.mark.parametrize("operator", OPERATORS)
def test_the_fused_rate_is_the_assembled_one_on_a_taylor_green_state(operator):
    """Particles stirred by the Taylor-Green cells (periodic copies on every side)."""
    spec = {**TAYLOR_GREEN, "operator": operator}
    x, u = _moved_state({**spec, "operator": "gradient"}, 0.15)
    _check(_both(spec, x, u, 0.15))


@pytest.mark.parametrize("operator", OPERATORS)
def test_the_fused_rate_is_the_assembled_one_in_a_sheared_box_with_neumann_walls(operator):
    """Mirror images of the insulated walls and periodic copies across x, at the sheared
    positions."""
    spec = {**SHEAR, "operator": operator}
    x, u = _moved_state({**spec, "operator": "gradient"}, 0.15)
    _check(_both(spec, x, u, 0.15))


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_fewer_ghost_layers_than_the_support_give_the_assembled_rate(operator):
    """ghost_layers: 1 leaves the ghosts of the second layer out, in both paths alike."""
    spec = {**SHEAR, "operator": operator, "ghost_layers": 1}
    x, u = _moved_state({**spec, "operator": "gradient"}, 0.15)
    _check(_both(spec, x, u, 0.15))


@pytest.mark.parametrize("operator", [o for o in OPERATORS if o not in CONSTANT_K])
def test_the_fused_rate_holds_the_wall_data_the_source_and_a_varying_conductivity(operator):
    """Dirichlet data in y and t, a robin wall, a side of patches (a flux along x), a
    source in t, k(x) and rho C != 1, jittered particles, at t = 0.7."""
    spec = {**MIXED, "operator": operator}
    parsed = parse_spec(spec)
    x = make_particles(parsed.problem, 16, 0.2, 0).x
    _check(_both(spec, x, np.cos(3 * x[:, 0]) + x[:, 1] ** 2, 0.7))


@pytest.mark.parametrize("operator", CONSTANT_K)
def test_the_constant_conductivity_operators_hold_every_kind_of_wall(operator):
    spec = {**MIXED, "operator": operator, "conductivity": 1.5}
    parsed = parse_spec(spec)
    x = make_particles(parsed.problem, 16, 0.2, 0).x
    _check(_both(spec, x, np.cos(3 * x[:, 0]) + x[:, 1] ** 2, 0.7))


@pytest.mark.parametrize("operator", ["brookshaw_tensor", "corrected"])
def test_the_fused_rate_takes_a_conductivity_tensor(operator):
    spec = {
        **MIXED,
        "operator": operator,
        "conductivity": [[2.0, 0.5], [0.5, 1.0]],
        "boundary": {"x-": {"type": "dirichlet", "value": "y"}, "default": PERIODIC},
    }
    spec.pop("density"), spec.pop("heat_capacity")
    boundary = {"x-": spec["boundary"]["x-"], "x+": {"type": "dirichlet", "value": 0}}
    spec["boundary"] = {**boundary, "y-": PERIODIC, "y+": PERIODIC}
    x = make_particles(parse_spec(spec).problem, 16, 0.2, 0).x
    _check(_both(spec, x, np.cos(3 * x[:, 0]) + x[:, 1] ** 2, 0.7))


@pytest.mark.parametrize(
    "kernel", ["cubic_spline", "quintic_spline", "wendland_c2", "wendland_c4", "gaussian", "muller"]
)
def test_every_compiled_kernel_profile_gives_the_assembled_rate(kernel):
    spec = {**SHEAR, "operator": "laplace_naive", "kernel": kernel}
    parsed = parse_spec(spec)
    x = make_particles(parsed.problem, 20, 0.2, 0).x
    for operator in ("laplace_naive", "gradient"):
        _check(_both({**spec, "operator": operator}, x, np.sin(3 * x[:, 0]) * x[:, 1], 0.0))


@pytest.mark.parametrize("dim", [1, 3])
@pytest.mark.parametrize("operator", ["laplace", "gradient", "corrected"])
def test_the_fused_rate_in_one_and_three_dimensions(dim, operator):
    box = [[0, 1]] * dim
    sides = {"x-": {"type": "dirichlet", "value": "1 + x"}, "x+": WALL}
    if dim == 3:
        sides.update(
            {
                "y-": PERIODIC,
                "y+": PERIODIC,
                "z-": WALL,
                "z+": {"type": "robin", "h": 2, "T_inf": 1},
            }
        )
    spec = {
        "dim": dim,
        "domain": box,
        "diffusivity": 0.3,
        "initial": 0,
        "boundary": sides,
        "velocity": ["0"] * dim,
        "t_end": 1.0,
        "nx": 40 if dim == 1 else 8,
        "jitter": 0.2,
        "operator": operator,
        "h_factor": 1.3,
    }
    x = make_particles(parse_spec(spec).problem, spec["nx"], 0.2, 0).x
    _check(_both(spec, x, np.cos(3 * x[:, 0]) + x[:, -1] ** 2, 0.5))


def test_the_ghosts_follow_the_assembled_ghosts():
    """The same images in the same order, their rule and offsets at t, on every kind of
    wall and at the corners (repeated reflection)."""
    problem = parse_spec(MIXED).problem
    particles = make_particles(problem, 16, 0.2, 0)
    k = problem.material(particles.x)[0]
    reach = 2.4 * particles.dx
    ghosts = make_ghosts(problem, particles, "mirror", reach, None, k)
    state = mirror_state(problem, particles.x, k, reach, 0.7)
    assert np.array_equal(state.x, ghosts.x) and np.array_equal(state.source, ghosts.source)
    assert np.array_equal(state.scale, ghosts.scale)
    offsets = ghosts.offsets(0.7)
    assert np.abs(state.offset - offsets).max() < 1e-14 * np.abs(offsets).max()


def test_the_corrected_operator_refuses_too_few_neighbours_as_the_assembled_one_does():
    spec = {**SHEAR, "operator": "corrected", "h_factor": 0.6}
    parsed = parse_spec(spec)
    problem, method = parsed.problem, parsed.method
    start = make_particles(problem, method.nx)
    with pytest.raises(sph.SpecError) as assembled:
        assemble(problem, method, start)
    fused = FusedRates(problem, method, start.dx, start.volume)
    with pytest.raises(sph.SpecError) as refused:
        fused(start.x, np.zeros(len(start.x)), 0.0)
    assert refused.value.key == assembled.value.key == "h_factor"
    assert str(refused.value) == str(assembled.value)


@pytest.mark.parametrize(
    "spec",
    [
        {**TAYLOR_GREEN, "operator": "gradient"},
        {**TAYLOR_GREEN, "operator": "laplace"},
        {**TAYLOR_GREEN, "operator": "corrected", "t_end": 0.1},
        {**SHEAR, "operator": "gradient", "integrator": "rk4"},
        {**SHEAR, "operator": "laplace"},
        {**SHEAR, "operator": "corrected"},
    ],
    ids=[
        "tg-gradient",
        "tg-laplace",
        "tg-corrected",
        "shear-gradient",
        "shear-laplace",
        "shear-corrected",
    ],
)
def test_a_fused_moving_run_is_the_assembled_run(spec):
    parsed = parse_spec({**spec, "output_times": [0.05]})
    fused = run_moving(parsed, 0.0)
    assembled = run_moving(parsed, 0.0, fused=False)
    assert fused.ok and assembled.ok
    assert fused.meta["stage_rates"] == "fused"
    assert assembled.meta["stage_rates"] == "assembled (asked for)"
    assert np.array_equal(fused.positions, assembled.positions)
    scale = np.abs(assembled.snapshots).max()
    assert np.abs(fused.snapshots - assembled.snapshots).max() < 1e-10 * scale
    assert fused.meta["steps"] == assembled.meta["steps"]
    assert abs(fused.meta["stiffening"] - assembled.meta["stiffening"]) < 1e-12
    heat = abs(assembled.meta["heat_initial"])  # flows of round-off on periodic sides
    for side, flow in assembled.heat_flow.items():
        assert np.abs(fused.heat_flow[side] - flow).max() < 1e-10 * max(np.abs(flow).max(), heat)


def test_what_the_fused_rates_do_not_cover_is_assembled_and_says_why():
    disk = {
        "dim": 2,
        "domain": {"disk": {"center": [0, 0], "radius": 1}},
        "diffusivity": 0.01,
        "initial": "x",
        "boundary": {"default": WALL},
        "velocity": {"flow": "rotation", "rate": 1.0},
        "t_end": 0.02,
        "nx": 12,
    }
    result = sph.run(disk)
    assert result.ok
    assert result.meta["stage_rates"].startswith("assembled (a shape's ghosts")
    parsed = parse_spec({**TAYLOR_GREEN, "operator": "two_derivatives"})
    assert "two_derivatives" in unfused_reason(parsed.problem, parsed.method)


@pytest.mark.parametrize("case", ["taylor_green", "shear"])
def test_the_fused_shift_is_the_assembled_shift(case):
    """Fickian shifting's positions and carried field from the compiled pass against
    sph.motion.shifting.shift over make_ghosts' ghosts, at a stirred or sheared state."""
    spec = {**(TAYLOR_GREEN if case == "taylor_green" else SHEAR), "operator": "gradient"}
    x, u = _moved_state(spec, 0.15)
    parsed = parse_spec(spec)
    problem, method = parsed.problem, parsed.method
    start = make_particles(problem, method.nx)
    here = dataclasses.replace(start, x=x, centres=None)
    kernel, h = sph.discretise.kernels.KERNELS[method.kernel], method.h_factor * start.dx
    k = problem.material(x)[0]
    ghosts = make_ghosts(problem, here, "mirror", kernel.support * h, None, k)
    distance = 0.01
    expected = shift(
        x, u, ghosts.rule @ u + ghosts.offsets(0.15), start.volume, ghosts, kernel, h,
        start.dx, distance,
    )  # fmt: skip
    fused = FusedRates(problem, method, start.dx, start.volume).shift(x, u, 0.15, distance)
    moved = np.abs(expected[0] - x).max()
    assert moved > 1e-4 * start.dx  # a shift to compare
    assert np.abs(fused[0] - expected[0]).max() < 1e-12 * moved
    carried = np.abs(expected[1] - u).max()  # the field's change, to round-off of u
    assert carried > 0 and np.abs(fused[1] - expected[1]).max() < 1e-14 * np.abs(u).max()


@pytest.mark.parametrize("spec", [TAYLOR_GREEN, SHEAR], ids=["taylor_green", "shear"])
def test_a_fused_shifting_run_is_the_assembled_run(spec):
    parsed = parse_spec({**spec, "operator": "gradient", "shifting": "lind", "t_end": 0.1})
    fused = run_moving(parsed, 0.0)
    assembled = run_moving(parsed, 0.0, fused=False)
    assert fused.ok and assembled.ok and fused.meta["stage_rates"] == "fused"
    assert np.abs(fused.x - assembled.x).max() < 1e-10 * parsed.method.nx**-1
    assert np.abs(fused.u - assembled.u).max() < 1e-10 * np.abs(assembled.u).max()
