"""Phase change by the enthalpy method (sph.nonlinear.phase): the H <-> T map, the total
enthalpy conserved to round-off with insulated walls, the melting front against
Neumann's solution (reference.stefan) and its order, the staircase of the front and the
plateau of the melting particle, the step bound, and the refusals
(docs/nonlinear-conduction.md, "Phase change")."""

import numpy as np
import pytest

import sph
from analysis.studies.stefan import exact, front_errors, fronts, mushy_count, plateaus, stefan_spec
from sph.nonlinear.enthalpy import EnthalpyMap
from sph.problem.errors import SpecError

INSULATED = {"default": {"type": "neumann", "flux": 0}}


def box(**keys) -> dict:
    """An insulated square, liquid (1) on the left half and solid (-1) on the right."""
    return {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": 1.0,
        "initial": "where(x < 0.5, 1, -1)",
        "boundary": INSULATED,
        "latent_heat": 0.5,
        "melting_temperature": 0.2,
        "t_end": 0.05,
        "output_times": [0.01, 0.02],
        "nx": 16,
        **keys,
    }


# -- the map ----------------------------------------------------------------------------


def enthalpy_map(width: float) -> EnthalpyMap:
    n = 4
    return EnthalpyMap.of(
        np.full(n, 2.0), np.full(n, 1.0), np.full(n, 3.0), np.full(n, 0.5), np.full(n, 0.5 + width)
    )


@pytest.mark.parametrize("width", [0.0, 0.4])
def test_T_of_H_inverts_H_of_T_and_is_continuous(width):
    emap = enthalpy_map(width)
    T = np.linspace(-1, 2, 301)[:, None] * np.ones(4)
    assert np.abs(emap.temperature(emap.enthalpy(T)) - T).max() <= 1e-15
    H = np.linspace(-3, 6, 9001)[:, None] * np.ones(4)
    T_of_H = emap.temperature(H)
    assert np.all(np.diff(T_of_H[:, 0]) >= 0)
    assert np.abs(np.diff(T_of_H[:, 0])).max() <= 0.5 * 1e-3 * 1.0001  # slope <= 1 / (rho C)
    top = 2.0 * width + 3.0  # H at the liquidus: rho C w + rho L
    f = emap.fraction(np.array([-1.0, 0.0, top / 4, top, top + 1])[:, None] * np.ones(4))[:, 0]
    assert f.tolist() == [0.0, 0.0, 0.25, 1.0, 1.0]


def test_the_isothermal_plateau_is_exactly_the_melting_temperature():
    emap = enthalpy_map(0.0)
    H = np.linspace(1e-12, 3 - 1e-12, 1001)[:, None] * np.ones(4)
    assert np.all(emap.temperature(H) == 0.5)
    # a particle that starts at its melting temperature starts solid
    assert np.all(emap.enthalpy(np.full(4, 0.5)) == 0.0)


# -- conservation -----------------------------------------------------------------------

CONSERVING = {
    "isothermal, heun": {},
    "euler": {"integrator": "euler"},
    "rk4": {"integrator": "rk4"},
    "mushy range": {"solidus": -0.3, "liquidus": 0.4, "melting_temperature": None},
    "corrected": {"operator": "corrected"},
    "k of T": {"conductivity": "1 + 0.5*T"},
    "k jumps at T_m": {"conductivity": "where(T < 0.2, 2, 1)", "pair_conductivity": "arithmetic"},
    "regions": {
        "materials": [
            {"where": "y < 0.5", "conductivity": 2, "latent_heat": 1, "melting_temperature": 0.1},
            {"conductivity": 1, "density": 2},
        ],
        "conductivity": None,
        "latent_heat": None,
        "melting_temperature": None,
    },
}


@pytest.mark.parametrize("name", sorted(CONSERVING))
def test_the_total_enthalpy_is_conserved_with_insulated_walls(name):
    """Measured: |sum V H(t) - sum V H(0)| at most 4.3e-16 of sum V |H(0)| on each."""
    spec = {k: v for k, v in box(**CONSERVING[name]).items() if v is not None}
    result = sph.run(spec)
    assert result.status == "ok", result.meta["message"]
    total = np.array(result.meta["enthalpy_total"])
    assert result.enthalpy is not None
    scale = np.abs(result.enthalpy[0] * result.volume).sum()  # t = 0.01: all of H moves
    assert np.abs(total - result.meta["enthalpy_initial"]).max() <= 2e-15 * scale
    assert result.meta["heat_imbalance"] <= 1e-13
    f = result.liquid_fraction
    assert f is not None and 0.2 < f[-1].mean() < 0.8  # something melted, something froze
    changed = np.abs(result.enthalpy[-1] - result.enthalpy[0]).max()
    assert changed > 0.1  # heat moved


def test_a_region_without_a_phase_change_never_melts():
    spec = {k: v for k, v in box(**CONSERVING["regions"]).items() if v is not None}
    result = sph.run(spec)
    lower = result.x[:, 1] < 0.5
    assert result.liquid_fraction is not None
    assert np.all(result.liquid_fraction[:, ~lower] == 0)
    assert result.liquid_fraction[-1, lower].max() == 1.0
    # the upper region's H is rho C T: rho = 2, C = 1
    assert np.abs(result.enthalpy[-1, ~lower] - 2 * result.u[~lower]).max() <= 1e-15


def test_with_no_melting_the_run_is_the_linear_one():
    """Temperatures below the melting temperature throughout: H = rho C (T - T_m), the
    same steps as the linear run at a fixed dt, the same field to round-off."""
    linear = {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": 2.0,
        "heat_capacity": 3.0,
        "initial": "sin(pi*x)",
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "t_end": 0.05,
        "nx": 20,
        "dt": 1e-3,
    }
    plain = sph.run(linear)
    phase = sph.run({**linear, "latent_heat": 10.0, "melting_temperature": 5.0})
    assert phase.status == plain.status == "ok"
    assert phase.meta["steps"] == plain.meta["steps"] == 50
    assert np.abs(phase.u - plain.u).max() <= 1e-14
    assert phase.liquid_fraction is not None and phase.liquid_fraction.max() == 0.0


def test_the_phase_fields_survive_save_and_load(tmp_path):
    result = sph.run(box(nx=8))
    back = sph.Result.load(result.save(tmp_path / "phase.npz"))
    assert back.enthalpy is not None and back.liquid_fraction is not None
    assert np.array_equal(back.enthalpy, result.enthalpy)
    assert np.array_equal(back.liquid_fraction, result.liquid_fraction)


# -- the step ---------------------------------------------------------------------------


def test_the_step_keeps_the_maximum_principle_in_a_mushy_slab():
    """Every particle inside the wide range [-1, 1] with L = 100 (C_eff = 51 rho C), the
    wall raised to 3: with the state's C_eff the first step was 51 times as long and the
    first particle reached T = 89; with rho C, T stays between 0.99 and 3."""
    spec = {
        "dim": 1,
        "domain": [[0, 1]],
        "conductivity": 1.0,
        "initial": 0.99,
        "boundary": {"x-": {"type": "dirichlet", "value": 3}, "x+": {"type": "neumann", "flux": 0}},
        "latent_heat": 100.0,
        "solidus": -1.0,
        "liquidus": 1.0,
        "t_end": 0.0642,
        "nx": 20,
        "integrator": "euler",
        "output_times": list(np.linspace(0.002, 0.06, 30)),
    }
    result = sph.run(spec)
    assert result.status == "ok"
    assert result.meta["dt"] <= 0.0014  # 0.9 x 2 / rho(A), rho(A) ~ 4 / dx^2 = 1600
    assert 0.99 <= result.snapshots.min() and result.snapshots.max() <= 3.0
    fixed = sph.run({**spec, "dt": 2e-3})
    assert fixed.status == "dt_above_limit" and fixed.meta["failed_step"] == 1


# -- the Stefan problem -----------------------------------------------------------------


@pytest.mark.parametrize("st", [0.1, 1.0, 10.0])
def test_the_front_converges_to_neumanns(st):
    """One-phase, corrected operator, nx = 20, 40, 80 per unit length, the front read as
    the melted volume. Measured max errors over the run (after its first tenth):
    St = 0.1: 2.1e-3, 6.0e-4, 1.9e-4; St = 1: 3.9e-3, 1.4e-3, 5.7e-4; St = 10: 1.4e-2,
    4.4e-3, 1.5e-3; the staircase estimates (whole particles melted, the T_m isotherm)
    are first order, within about dx and dx / 2."""
    errors = []
    for nx in (20, 40, 80):
        spec = stefan_spec(st, nx, operator="corrected")
        result = sph.run(spec)
        assert result.status == "ok", result.meta["message"]
        measured = front_errors(result, exact(spec, check=True))
        errors.append(measured["volume"])
        dx = 1 / nx
        assert measured["jumps"] <= 1.05 * dx
        assert measured["isotherm"] <= 0.75 * dx
        assert measured["volume"] <= 0.3 * dx
        assert mushy_count(result) == 2  # the next particle, at T_m, melts early (below)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders >= 1.2), orders
    assert errors[-1] <= 2e-3


def test_the_front_at_the_default_resolution():
    """nx = 40 with the default operator (gradient), St = 1: 3.4e-3, which does not fall
    with nx (2.7e-3 at 80): the gradient operator's flux on the lattice is 1.0095 of the
    exact one (eta = 0.1 h), so the front runs ahead by about half of that, +1.6e-3 on
    average; corrected: 1.4e-3, behind by 5e-5 on average."""
    spec = stefan_spec(1.0, 40, stored=100)
    errors = front_errors(sph.run(spec), exact(spec))
    assert 2.5e-3 <= errors["volume"] <= 4.5e-3
    assert errors["volume_bias"] > 1e-3
    corrected = front_errors(sph.run({**spec, "operator": "corrected"}), exact(spec))
    assert corrected["volume"] <= 2e-3
    assert abs(corrected["volume_bias"]) <= 2e-4


def test_the_melting_particle_plateaus_and_the_front_moves_a_particle_at_a_time():
    """Two phases (solid at -0.5, St = 1, St_2 = 0.5), nx = 20, 2000 stored times: each
    particle melts at exactly T_m and alone; the next starts only once it has warmed to T_m,
    after a pause (measured 12 % to 24 % of its cell's crossing time: 14 % of the run has
    no particle melting), and each ends before the exact front leaves its cell (by 4 % to
    11 % of the crossing time). The whole-particle count moves by one particle at a time."""
    spec = stefan_spec(1.0, 20, T_0=-0.5, operator="corrected", stored=2000)
    result = sph.run(spec)
    solution = exact(spec, check=True)
    rows = plateaus(result, solution)[1:]  # the first starts at the wall
    assert len(rows) >= 8
    assert mushy_count(result) == 1
    for before, row in zip(rows, rows[1:]):
        assert row["T_span"] == 0.0  # T stays at T_m while the particle melts
        crossing = row["leaves"] - row["enters"]
        assert 0.05 * crossing <= row["starts"] - before["ends"] <= 0.3 * crossing
        assert 0.0 < row["leaves"] - row["ends"] <= 0.15 * crossing
    estimates = fronts(result, solution.T_m)
    jumps = np.diff(estimates["jumps"])
    assert set(np.round(jumps / (1 / 20), 9)) <= {0.0, 1.0}


def test_with_the_solid_at_its_melting_temperature_two_particles_melt_at_once():
    """One phase (St = 1), nx = 20: the particle beyond the melting one is already at T_m
    and takes heat straight from the liquid across it (the kernel reaches two spacings),
    so it starts melting early; some particle always melts, and after the first tenth of
    the run the melted volume moves with the exact front (their advances per stored time
    differ by at most 2 % of dx) while the T_m isotherm steps by dx."""
    spec = stefan_spec(1.0, 20, operator="corrected", stored=2000)
    result = sph.run(spec)
    f = result.liquid_fraction
    assert f is not None
    melting = ((f > 0) & (f < 1)).sum(axis=1)
    assert melting.max() == 2 and melting.min() >= 1
    estimates = fronts(result)
    later = result.times[1:] >= 0.1 * result.times[-1]
    exact_steps = np.diff(exact(spec).front(result.times))
    smooth = np.diff(estimates["volume"]) - exact_steps
    assert np.abs(smooth[later]).max() <= 0.02 / 20
    steps = np.diff(estimates["isotherm"])
    assert np.abs(steps[later]).max() >= 0.9 / 20  # the isotherm jumps a spacing at once


# -- refusals ---------------------------------------------------------------------------

REFUSED = [
    ({"latent_heat": 0}, "latent_heat"),
    ({"latent_heat": -1}, "latent_heat"),
    ({"melting_temperature": None}, "melting_temperature"),
    ({"latent_heat": None}, "latent_heat"),
    ({"melting_temperature": None, "solidus": 0.5, "liquidus": 0.1}, "solidus"),
    ({"melting_temperature": None, "solidus": 0.5}, "liquidus"),
    ({"melting_temperature": None, "liquidus": 0.5}, "solidus"),
    ({"solidus": 0.1}, "solidus"),  # beside melting_temperature
    ({"integrator": "crank_nicolson"}, "integrator"),
    ({"integrator": "as_printed"}, "integrator"),
    ({"t_end": "steady", "output_times": None}, "t_end"),
    ({"heat_capacity": "1 + T"}, "heat_capacity"),
    ({"density": "2 - 0.1*T"}, "density"),
    ({"probes": {"mid": [0.5, 0.5]}}, "probes"),
    ({"velocity": ["1", "0"], "boundary": {"default": {"type": "periodic"}}}, "velocity"),
    (
        {"materials": [{"conductivity": 1}], "conductivity": None},
        "latent_heat",  # a top-level phase change beside materials
    ),
    (
        {
            "materials": [{"conductivity": 1, "latent_heat": 1}],
            "conductivity": None,
            "latent_heat": None,
            "melting_temperature": None,
        },
        "materials[0].melting_temperature",
    ),
]


@pytest.mark.parametrize("keys, key", REFUSED)
def test_bad_phase_input_is_refused_naming_its_key(keys, key):
    spec = {k: v for k, v in box(**keys).items() if v is not None}
    with pytest.raises(SpecError) as refused:
        sph.run(spec)
    assert refused.value.key == key
