"""Particles carried by a flow (sph.motion.lagrangian): the moving machinery against the
solver at rest, the exact pulse, conservation, the time order of the coupled pair, and
what it refuses."""

import math

import numpy as np
import pytest

import reference
import sph

PERIODIC = {"type": "periodic"}
WALL = {"type": "neumann", "flux": 0}
PROBLEM = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 0.01,
    "initial": "sin(2*pi*x)*cos(2*pi*y) + 1",
    "boundary": {"default": PERIODIC},
    "t_end": 0.5,
    "output_times": [0.25],
}
MODE = {**PROBLEM, "nx": 16, "integrator": "rk4", "dt": 0.01}
SIGMA = 0.1
SHEAR_PROBLEM = {
    "dim": 2,
    "domain": [[-1, 1], [-0.7, 0.7]],
    "diffusivity": 2e-3,
    "initial": f"exp(-(x**2 + y**2) / (2*{SIGMA}**2))",
    "boundary": {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL},
    "t_end": 1.0,
    "velocity": {"flow": "shear", "rate": 1.5},
}
SHEAR = {**SHEAR_PROBLEM, "integrator": "heun"}


@pytest.mark.parametrize("operator", ["laplace", "gradient", "corrected"])
def test_a_translated_lattice_has_the_errors_of_the_lattice_at_rest(operator):
    """A uniform translation moves the lattice rigidly: against the exact (shifted) mode the
    moving run's error is the run at rest's, particle for particle, to round-off."""
    speed = [1.0, -0.5]
    rest = sph.run({**MODE, "operator": operator})
    moving = sph.run(
        {**MODE, "operator": operator, "velocity": {"flow": "translation", "speed": speed}}
    )
    assert moving.ok and moving.positions.shape == (2, 256, 2)
    shift = np.array(speed) * MODE["t_end"]
    assert np.abs(np.mod(rest.x + shift, 1.0) - moving.x).max() < 1e-12
    exact_rest = reference.solve(PROBLEM, rest.x, rest.times).u
    carried = {**PROBLEM, "velocity": {"flow": "translation", "speed": speed}}
    exact_moving = np.array(
        [reference.solve(carried, p, [t]).u[0] for p, t in zip(moving.positions, moving.times)]
    )
    error_rest, error_moving = rest.snapshots - exact_rest, moving.snapshots - exact_moving
    assert np.abs(error_rest).max() > 1e-5  # a discretisation error to compare
    assert np.abs(error_moving - error_rest).max() < 1e-12


@pytest.mark.parametrize("operator", ["laplace", "gradient"])
@pytest.mark.parametrize(
    "flow, boundary",
    [
        ({"flow": "taylor_green", "amplitude": 0.5}, {"default": PERIODIC}),
        ({"flow": "shear", "rate": 1.0}, {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL}),
    ],
    ids=["taylor_green", "shear"],
)
def test_conservative_operators_keep_the_heat_on_moving_particles(operator, flow, boundary):
    result = sph.run(
        {**MODE, "operator": operator, "velocity": flow, "boundary": boundary, "jitter": 0.1}
    )
    assert result.ok
    heat = np.array(result.meta["heat"]) / result.meta["heat_initial"] - 1
    assert np.abs(heat).max() < 1e-13
    assert result.meta["heat_imbalance"] < 1e-12


def test_the_sheared_pulse_converges_to_the_closed_form():
    errors = []
    for nx in (20, 40):
        result = sph.run({**SHEAR, "nx": nx, "operator": "corrected"})
        exact = reference.solve(SHEAR_PROBLEM, result.x, [1.0], "pulse", center=[0, 0], width=SIGMA)
        errors.append(np.abs(result.u - exact.u[0]).max())
    order = math.log2(errors[0] / errors[1])
    assert errors[1] < 0.05 and order > 1.4, (errors, order)


@pytest.mark.parametrize("integrator, order", [("heun", 2), ("rk4", 4)])
def test_positions_and_temperatures_advance_at_the_integrators_order(integrator, order):
    """The Taylor-Green cells with the quintic spline (whose pair weights are smooth where
    a pair leaves the support): positions and field against a run at a step 16 times
    smaller, at dt and dt / 2."""
    spec = {
        **MODE,
        "velocity": {"flow": "taylor_green", "amplitude": 0.5},
        "operator": "gradient",
        "kernel": "quintic_spline",
        "integrator": integrator,
        "output_times": [],
    }
    runs = {dt: sph.run({**spec, "dt": dt}) for dt in (0.05, 0.025, 0.0015625)}
    fine = runs[0.0015625]
    position = [np.abs(runs[dt].x - fine.x).max() for dt in (0.05, 0.025)]
    field = [np.abs(runs[dt].u - fine.u).max() for dt in (0.05, 0.025)]
    assert math.log2(position[0] / position[1]) > order - 0.3, position
    assert math.log2(field[0] / field[1]) > order - 0.3, field


def test_disorder_grows_where_the_flow_packs_particles_and_not_under_translation():
    times = {"output_times": [0.0, 0.25]}
    translated = sph.run({**MODE, **times, "velocity": {"flow": "translation", "speed": [1, 0]}})
    cells = sph.run({**MODE, **times, "velocity": {"flow": "taylor_green", "amplitude": 1.0}})
    moment = translated.meta["disorder"]["moment_max"]
    assert len(moment) == 3 and max(moment) < 1e-12  # a lattice: the first moment vanishes
    packed = cells.meta["disorder"]
    assert packed["moment_max"][0] < 1e-12 and packed["moment_max"][-1] > 1e-2
    assert packed["sum_max"][-1] > 100 * packed["sum_max"][0]


def test_a_moving_result_keeps_its_positions_through_a_file(tmp_path):
    result = sph.run({**MODE, "velocity": {"flow": "taylor_green"}, "output_times": []})
    back = sph.Result.load(result.save(tmp_path / "moving.npz"))
    assert np.array_equal(back.positions, result.positions)
    assert back.meta["disorder"] == result.meta["disorder"]


@pytest.mark.parametrize(
    "change, key",
    [
        ({"integrator": "crank_nicolson"}, "integrator"),
        ({"ghosts": "wall", "boundary": {"default": WALL}, "velocity": ["0", "0"]}, "ghosts"),
        ({"resolution": {"near": ["x-"], "finest": 0.5}}, "resolution"),
        (
            {
                "materials": [{"where": "x < 0.5", "conductivity": 2}, {"conductivity": 1}],
                "diffusivity": None,
            },
            "materials",
        ),
    ],
)
def test_what_moving_particles_do_not_support_is_refused(change, key):
    spec = {**MODE, "velocity": {"flow": "taylor_green"}, **change}
    spec = {k: v for k, v in spec.items() if v is not None}
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec(spec)
    assert err.value.key == key


def test_shifting_keeps_flow_packed_particles_spread_and_makes_corrected_usable():
    """The Taylor-Green cells pile particles up along the separatrices: the kernel sum
    drifts far from 1 and corrected diverges there; Fickian shifting keeps the spread."""
    spec = {
        **MODE,
        "diffusivity": 2e-4,
        "initial": "exp(-((x - 0.5)**2 + (y - 0.3)**2) / 0.02)",
        "velocity": {"flow": "taylor_green", "amplitude": 1.0},
        "nx": 24,
        "dt": None,
        "output_times": [],
        "operator": "corrected",
    }
    spec = {k: v for k, v in spec.items() if v is not None}
    plain = sph.run({**spec, "operator": "gradient"})
    shifted = sph.run({**spec, "shifting": "lind"})
    assert shifted.ok and sph.run(spec).status == "diverged"
    assert shifted.meta["disorder"]["sum_max"][-1] < 0.1 * plain.meta["disorder"]["sum_max"][-1]


def test_a_shift_carries_a_linear_field_exactly_and_leaves_a_lattice_alone():
    from sph.discretise.ghosts import make_ghosts
    from sph.discretise.kernels import KERNELS
    from sph.discretise.particles import make_particles
    from sph.motion.shifting import shift
    from sph.problem.spec import parse_problem

    problem = parse_problem({**PROBLEM, "velocity": {"flow": "taylor_green"}})
    kernel, h = KERNELS["cubic_spline"], 1.2 / 20
    for jitter in (0.0, 0.2):
        particles = make_particles(problem, 20, jitter, seed=1)
        ghosts = make_ghosts(problem, particles, "mirror", kernel.support * h, None, np.ones(400))
        u = 2.0 + 3.0 * particles.x[:, 0] - 1.0 * particles.x[:, 1]  # linear inside
        ghost_x = ghosts.x
        ghost_u = 2.0 + 3.0 * ghost_x[:, 0] - 1.0 * ghost_x[:, 1]  # the same plane beyond
        x, v = shift(particles.x, u, ghost_u, particles.volume, ghosts, kernel, h, 0.05, 0.01)
        moved = np.abs(x - particles.x).max()
        if jitter == 0.0:
            assert moved < 1e-14
        else:
            assert moved > 1e-4
            assert np.abs(v - (2.0 + 3.0 * x[:, 0] - 1.0 * x[:, 1])).max() < 1e-12


def test_shifting_without_a_flow_is_refused():
    with pytest.raises(sph.SpecError) as err:
        sph.parse_spec({**MODE, "shifting": "lind"})
    assert err.value.key == "shifting"


def test_a_diverged_moving_run_keeps_its_shape_through_a_file(tmp_path):
    """corrected diverges on the packed Taylor-Green particles: the times it did not reach
    hold NaN, in the field and in the heat flows, and the file round trip keeps them."""
    spec = {
        **MODE,
        "diffusivity": 2e-4,
        "initial": "exp(-((x - 0.5)**2 + (y - 0.3)**2) / 0.02)",
        "velocity": {"flow": "taylor_green", "amplitude": 1.0},
        "boundary": {"x-": PERIODIC, "x+": PERIODIC, "y-": WALL, "y+": WALL},
        "nx": 24,
        "output_times": [0.1, 0.25],
        "operator": "corrected",
    }
    del spec["dt"]
    result = sph.run(spec)
    assert result.status == "diverged"
    back = sph.Result.load(result.save(tmp_path / "diverged.npz"))
    assert back.snapshots.shape == (3, 576) and np.isnan(back.snapshots[-1]).all()
    assert all(len(v) == 3 for v in back.heat_flow.values())


def test_an_automatic_step_follows_the_operator_as_the_flow_stiffens_it():
    """The Taylor-Green cells at Pe = 1 / 2 (diffusivity 2) pile the particles up and
    stiffen the operator (its largest diagonal entry 2.3 times that at t = 0): with dt: auto
    the steps are cut as it stiffens and the run stays bounded, its heat kept by gradient;
    at the initial automatic step throughout it diverges."""
    spec = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 2.0,
        "initial": "exp(-4*(cos(2*pi*x) + cos(2*pi*y) + 2))",
        "boundary": {"default": PERIODIC},
        "t_end": 1.0,
        "velocity": {"flow": "taylor_green", "amplitude": 1.0},
        "nx": 16,
        "operator": "gradient",
        "integrator": "heun",
    }
    adaptive = sph.run(spec)
    assert adaptive.status == "ok"
    assert adaptive.meta["stiffening"] > 2 and adaptive.meta["dt_reduced"] > 0
    assert adaptive.meta["dt_min"] < adaptive.meta["dt"] / adaptive.meta["stiffening"]
    heat = adaptive.meta["heat"]
    assert abs(heat[-1] - adaptive.meta["heat_initial"]) < 1e-12 * adaptive.meta["heat_scale"]
    assert np.abs(adaptive.u).max() <= 1.0 + 1e-12  # the maximum principle of the pulse
    fixed = sph.run({**spec, "dt": adaptive.meta["dt"]})
    assert fixed.status == "diverged"
