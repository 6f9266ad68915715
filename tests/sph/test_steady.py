"""Steady states (``t_end: steady``: one sparse solve of A u + b = 0) and probes, against
closed forms and two published standard cases: NAFEMS T4 (a plate with convective
sides, T = 18.25 C at (0.6, 0.2)) and ISO 10211 test reference case 1 (a square conduction
field with the series solution of the standard)."""

import numpy as np
import pytest

import reference
import sph
from analysis.studies.standard import iso1_series
from sph.problem import catalogue

BAR = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 1.0,
    "initial": 0,
    "t_end": "steady",
    "boundary": {
        "x-": {"type": "dirichlet", "value": 1},
        "x+": {"type": "robin", "h": 2.0, "T_inf": 0.0},
    },
    "probes": {"wall": [1.0], "middle": [0.5]},
}
# The standard cases come from the problem catalogue (sph/problem/problems.yaml) and the series of
# ISO 10211 case 1 from analysis.studies.standard, both shared with the workflow's standard cases.
T4 = catalogue.problem("nafems_t4")
ISO1 = catalogue.problem("iso10211_case1")
ISO1_POINTS = ISO1["probes"]


def test_steady_bar_is_the_closed_form_and_the_wall_probe_its_surface_value():
    result = sph.run({**BAR, "nx": 20})
    assert result.status == "ok" and result.meta["residual"] < 1e-14
    assert np.abs(result.u - (1 - 2 / 3 * result.x[:, 0])).max() < 1e-12
    # the probe on the convective wall gives the value its flux balance implies, 1/3,
    # not the nearest particle's (1 - 2/3 * 0.975 = 0.35)
    assert abs(result.probes["wall"][0] - 1 / 3) < 1e-12
    assert abs(result.probes["middle"][0] - 2 / 3) < 1e-12
    assert list(result.times) == [np.inf]


@pytest.mark.parametrize("method", ["fd", "fem"])
def test_references_solve_the_steady_bar(method):
    x = np.linspace(0, 1, 5)[:, None]
    u = reference.solve(BAR, x, None, method).u[0]
    assert np.abs(u - (1 - 2 / 3 * x[:, 0])).max() < 1e-10  # measured 1e-13, 6e-13


def test_analytic_steady_state_is_the_lift():
    problem = {
        **BAR,
        "boundary": {
            "x-": {"type": "dirichlet", "value": 1},
            "x+": {"type": "dirichlet", "value": 3},
        },
    }
    x = np.linspace(0, 1, 5)[:, None]
    assert np.allclose(
        reference.solve(problem, x, None, "analytic").u[0], 1 + 2 * x[:, 0], rtol=0, atol=1e-14
    )


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_nafems_t4_converges_to_the_published_temperature(operator):
    values = [sph.run({**T4, "nx": nx, "operator": operator}).probes["E"][0] for nx in (24, 48, 96)]
    print(f"NAFEMS T4, {operator}: T(E) at nx = 24, 48, 96: {values} (published 18.25)")
    assert abs(values[-1] - 18.25) < 0.02  # measured 18.2587 for both
    steps = np.abs(np.diff(values))
    assert 3.0 < steps[0] / steps[1] < 5.0  # second order: measured 3.95


def test_nafems_t4_finite_elements_agree():
    u = reference.solve(T4, [[0.6, 0.2]], None, "fem", n=30).u[0, 0]
    assert abs(u - 18.25) < 0.01  # measured 18.2538


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_iso_10211_case_1_within_its_tolerance(operator):
    result = sph.run({**ISO1, "nx": 16, "operator": operator})
    errors = {
        name: abs(v[0] - iso1_series(*ISO1_POINTS[name])) for name, v in result.probes.items()
    }
    worst = max(errors, key=errors.get)
    print(f"ISO 10211 case 1, {operator}, nx = 16: worst {worst} off by {errors[worst]:.4f} K")
    assert len(errors) == 28 and errors[worst] < 0.1  # the standard's 0.1 K; measured 0.043


def test_what_a_steady_run_cannot_be_is_refused():
    insulated = {**BAR, "boundary": {"default": {"type": "neumann", "flux": 0}}}
    with pytest.raises(sph.SpecError) as err:
        sph.run({**insulated, "nx": 10})
    assert err.value.key == "t_end" and "not unique" in str(err.value)
    with pytest.raises(sph.SpecError) as err:
        sph.run({**BAR, "nx": 10, "output_times": [0.1]})
    assert err.value.key == "output_times"
    with pytest.raises(sph.SpecError) as err:
        sph.run({**BAR, "nx": 10, "probes": {"out": [1.5]}})
    assert err.value.key == "probes.out" and "outside" in str(err.value)


def test_probes_survive_a_save_and_load(tmp_path):
    result = sph.run({**BAR, "t_end": 0.05, "nx": 20, "output_times": [0.0, 0.01]})
    assert result.probes["wall"].shape == (3,) and result.probes["wall"][0] == 0.0
    back = sph.Result.load(result.save(tmp_path / "r.npz"))
    assert back.probes.keys() == result.probes.keys()
    assert all(np.array_equal(back.probes[k], result.probes[k]) for k in result.probes)


@pytest.mark.slow
@pytest.mark.parametrize("operator", ["gradient", "corrected", "laplace"])
def test_heat_flows_balance_the_stored_heat(operator):
    plate = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "nx": 20,
        "initial": "sin(pi*x)*sin(pi*y)",
        "t_end": 0.05,
        "output_times": [0, 0.01],
        "operator": operator,
        "boundary": {
            "default": {"type": "robin", "h": 1, "T_inf": 0.2},
            "x-": {"type": "dirichlet", "value": 1},
        },
    }
    result = sph.run(plate)
    assert set(result.heat_flow) == {"x-", "x+", "y-", "y+"}
    assert all(v.shape == (3,) for v in result.heat_flow.values())
    assert result.meta["heat_imbalance"] < 1e-12  # measured 1e-15 to 6e-15
    assert np.allclose(result.heat_flow["y-"], result.heat_flow["y+"], rtol=1e-12)  # symmetry


def test_steady_bar_heat_flow_is_the_exact_flux_for_the_corrected_operator():
    flows = {
        op: sph.run({**BAR, "nx": 20, "operator": op}).heat_flow
        for op in ("corrected", "gradient", "laplace")
    }
    assert abs(flows["corrected"]["x+"][0] - 2 / 3) < 1e-12  # exact for a linear field
    assert abs(flows["corrected"]["x-"][0] + 2 / 3) < 1e-12  # the same heat enters at x-
    # the lattice diffusivity bias shows in the flux: +1 % for gradient, +6 % for laplace
    assert 1.005 < flows["gradient"]["x+"][0] / (2 / 3) < 1.015  # measured 1.0095
    assert 1.05 < flows["laplace"]["x+"][0] / (2 / 3) < 1.07  # measured 1.061


def test_a_non_conservative_operator_shows_its_imbalance():
    result = sph.run({**BAR, "nx": 20, "operator": "laplace_naive"})
    assert result.meta["heat_imbalance"] > 0.5  # it loses heat: stored heat and flows differ


ISO2 = catalogue.problem("iso10211_case2")  # concrete, wood, aluminium, insulation


def test_iso_10211_case_2_heat_flow_through_the_interior_face():
    """The composite of case 2 at dx = 0.5 mm (the 1.5 mm aluminium is three particles
    thick): 9.5 W/m enter through the interior face (tolerance 0.1 W/m), and all nine
    points are within 0.1 K (measured off by 0.028 to 0.090 K). The probes on an
    interface take the junction fit (sph.discretise.mls.junction_weights); G, where wood,
    aluminium and insulation meet, is off by 0.090 K with it, 0.245 K with the fit of its
    own material (first order: 0.124 K at dx = 0.25 mm)."""
    result = sph.run({**ISO2, "nx": 1000, "operator": "corrected"})
    q_in = -result.heat_flow["y-"][0]
    assert result.status == "ok" and abs(q_in - 9.5) < 0.1  # measured 9.462
    published = {
        **{"A": 7.1, "B": 0.8, "C": 7.9, "D": 6.3, "E": 0.8, "F": 16.4, "G": 16.3},
        **{"H": 16.8, "I": 18.3},
    }
    for point, value in published.items():
        assert abs(result.probes[point][0] - value) < 0.1, (point, result.probes[point][0])
    assert abs(result.heat_flow["y+"][0] - q_in) < 1e-9 * q_in  # what enters leaves


ISO4 = catalogue.problem("iso10211_case4")  # an iron bar through an insulation layer, 3D


def test_iso_10211_case_4_balances_its_heat_and_nears_the_published_values():
    """Case 4 at nx = 40 (dx = 25 mm; the bar's section is 4 x 2 spacings): what enters
    through the interior faces leaves through the exterior face (the cut faces carry
    2e-4 of it: the generalised mirror's images are fitted, not exact), and the two
    tabulated values are near: measured 0.8217 C against 0.805 (tolerance 0.005 K) and
    0.5214 W against 0.540 (1 %), 0.8132 C and 0.5356 W at nx = 120; the bounds here, set
    after measuring, catch a set-up or a wall treatment gone wrong (a wall fit across the
    bar's interface gave 0.749 C and 0.577 W). No run of the workflow passes the case: a
    finding, in docs/results.md."""
    result = sph.run({**ISO4, "nx": 40, "operator": "corrected"})
    flows = {name: values[0] for name, values in result.heat_flow.items()}
    assert result.status == "ok" and set(flows) == {"y-", "interior", "cut"}
    assert abs(sum(flows.values())) < 1e-10 * flows["y-"]
    assert abs(flows["cut"]) < 1e-3 * flows["y-"]
    assert abs(result.probes["warmest"][0] - 0.805) < 0.03
    assert abs(flows["y-"] - 0.540) < 0.05 * 0.540


def test_the_steady_example_of_the_run_spec_reference_runs():
    from pathlib import Path

    import yaml

    text = (Path(__file__).parents[2] / "docs" / "run-spec.md").read_text()
    block = text.split("### A steady composite")[1].split("```yaml")[1].split("```")[0]
    result = sph.run(yaml.safe_load(block))
    assert result.status == "ok" and set(result.probes) == {"corner", "wall"}
    assert (
        result.meta["heat_imbalance"] < 1e-10
    )  # flows, stored heat and the source balance (measured 1.5e-12)
    assert 0 < result.probes["corner"][0] < result.probes["wall"][0] < 100


@pytest.mark.parametrize("operator", ["gradient", "corrected"])
def test_algebraic_multigrid_gives_the_direct_steady_state(operator):
    """steady_solver: amg (pyamg, what auto takes for large systems) against SuperLU."""
    direct = sph.run({**T4, "nx": 48, "operator": operator})
    amg = sph.run({**T4, "nx": 48, "operator": operator, "steady_solver": "amg"})
    assert direct.meta["steady_solver"] == "direct" and amg.meta["steady_solver"] == "amg"
    assert amg.status == "ok" and amg.meta["residual"] < 1e-10 and 0 < amg.meta["iterations"] < 50
    assert (
        np.abs(amg.u - direct.u).max() < 1e-8 * np.abs(direct.u).max()
    )  # measured 2.2e-13 (5 iterations)


def test_auto_takes_the_multigrid_above_the_3d_limit_and_the_direct_solve_below():
    """ISO 10211 case 4 (3D) at nx = 24 (2916 particles): auto takes the multigrid beyond
    DIRECT_LIMIT[3] = 2000 particles, and it gives the direct steady state."""
    from sph import solver

    spec = {**catalogue.problem("iso10211_case4"), "nx": 24, "operator": "corrected"}
    auto, direct = sph.run(spec), sph.run({**spec, "steady_solver": "direct"})
    assert len(auto.u) > solver.DIRECT_LIMIT[3] and auto.meta["steady_solver"] == "amg"
    assert auto.status == direct.status == "ok" and direct.meta["steady_solver"] == "direct"
    assert np.abs(auto.u - direct.u).max() < 1e-10 * np.abs(direct.u).max()  # measured 1.0e-14
    small = sph.run({**T4, "nx": 24})
    assert len(small.u) <= solver.DIRECT_LIMIT[2] and small.meta["steady_solver"] == "direct"


def test_auto_solves_directly_where_the_multigrid_stops_short(monkeypatch):
    """With one multigrid iteration allowed the residual stays far above STEADY_TOL: auto
    then solves directly (ok), while steady_solver: amg reports the failure."""
    from sph import solver

    monkeypatch.setattr(solver, "AMG_MAXITER", 1)
    monkeypatch.setitem(solver.DIRECT_LIMIT, 2, 0)
    auto = sph.run({**T4, "nx": 24})
    assert (
        auto.status == "ok"
        and auto.meta["steady_solver"] == "direct"
        and auto.meta["residual"] < 1e-10
    )
    amg = sph.run({**T4, "nx": 24, "steady_solver": "amg"})
    assert amg.status == "failed" and amg.meta["residual"] > solver.STEADY_TOL
    assert "steady_solver: direct" in amg.meta["message"]
