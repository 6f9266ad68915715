"""Bad specs are refused before any work, with the key (and the valid names) in the message."""

import pytest
from helpers import sine_mode

import sph
from sph.method import parse_spec
from sph.problem.spec import set_key

GOOD = sine_mode(2, 8)


@pytest.mark.parametrize(
    "change,key,fragment",
    [
        ({"kernal": "cubic_spline"}, "kernal", "did you mean 'kernel'"),
        ({"kernel": "cubic"}, "kernel", "cubic_spline, quintic_spline"),
        ({"operator": "brookshaw"}, "operator", "laplace_naive, laplace, gradient, corrected"),
        ({"integrator": "verlet"}, "integrator", "euler, heun"),
        ({"ghosts": "ghost"}, "ghosts", "mirror, phantom"),
        ({"nx": 8.5}, "nx", "integer"),
        ({"nx": 1}, "nx", ">= 2"),
        ({"domain": [[0, 1], [0, 1.1]]}, "nx", "must divide"),
        ({"dt": -1e-3}, "dt", "> 0"),
        ({"dt": "fast"}, "dt", "number"),
        ({"diffusivity": float("nan")}, "diffusivity", "finite"),
        ({"diffusivity": -1.0}, "diffusivity", "> 0"),
        ({"t_end": float("inf")}, "t_end", "finite"),
        ({"jitter": 0.7}, "jitter", "< 0.5"),
        ({"dim": 4}, "dim", "1, 2 or 3"),
        ({"dim": 3}, "domain", "3 pairs"),
        ({"domain": [[1, 0], [0, 1]]}, "domain.x", "lo < hi"),
        ({"domain": [[0, 0], [0, 1]]}, "domain.x", "lo < hi"),
        ({"initial": "sin(pi*z)"}, "initial", "z"),
        ({"initial": "sin(pi*x"}, "initial", ""),
        ({"boundary": {"x-": {"type": "dirichlet", "value": 0}}}, "boundary", "x+"),
        (
            {"boundary": {"default": {"type": "convective"}}},
            "boundary.default.type",
            "dirichlet, neumann, robin",
        ),
        (
            {"boundary": {"default": {"type": "robin", "T_inf": 0}}},
            "boundary.default.h",
            "exactly one",
        ),
        (
            {"boundary": {"default": {"type": "robin", "h": 1, "resistance": 1, "T_inf": 0}}},
            "boundary.default.h",
            "exactly one",
        ),
        (
            {"boundary": {"default": {"type": "robin", "h": 0, "T_inf": 0}}},
            "boundary.default.h",
            "> 0",
        ),
        (
            {"boundary": {"default": {"type": "robin", "resistance": -1, "T_inf": 0}}},
            "boundary.default.resistance",
            "> 0",
        ),
        (
            {"boundary": {"default": {"type": "robin", "h": 1}}},
            "boundary.default.T_inf",
            "needs T_inf",
        ),
        (
            {"boundary": {"default": {"type": "robin", "h": 1, "T_inf": 0, "flux": 1}}},
            "boundary.default.flux",
            "unknown key",
        ),
        ({"boundary": {"w-": {"type": "dirichlet", "value": 0}}}, "boundary.w-", "x-, x+, y-, y+"),
        (
            {"boundary": {"default": {"type": "dirichlet"}}},
            "boundary.default.value",
            "needs a value",
        ),
        (
            {"boundary": {"default": {"type": "neumann", "flux": 0, "value": 1}}},
            "boundary.default.value",
            "unknown key",
        ),
        ({"conductivity": 1.0}, "conductivity", "not both"),
        ({"output_times": [0.03]}, "output_times", "after t_end"),
        ({"steps": 10}, "steps", "not both"),
    ],
)
def test_bad_spec_is_refused_with_the_key(change, key, fragment):
    with pytest.raises(sph.SpecError) as err:
        parse_spec({**GOOD, **change})
    assert err.value.key == key
    assert fragment in str(err.value)


def test_missing_diffusivity_and_laplace_with_variable_k():
    spec = {k: v for k, v in GOOD.items() if k != "diffusivity"}
    with pytest.raises(sph.SpecError, match="diffusivity"):
        parse_spec(spec)
    with pytest.raises(sph.SpecError, match="constant conductivity"):
        parse_spec({**spec, "conductivity": "1 + x", "operator": "laplace"})


def test_non_positive_material_is_refused_at_the_particles():
    # valid as a spec, refused for its particles: status failed, as in the workflow
    spec = {k: v for k, v in GOOD.items() if k != "diffusivity"}
    result = sph.run({**spec, "conductivity": "x - 0.5"})
    assert result.status == "failed" and result.meta["message"].startswith("conductivity:")
    assert result.u.size == 0


def test_injection_is_refused_and_runs_nothing(tmp_path):
    marker = tmp_path / "pwned"
    with pytest.raises(sph.SpecError, match="initial"):
        sph.run({**GOOD, "initial": f"__import__('os').system('touch {marker}')"})
    assert not marker.exists()


def test_phantom_needs_dirichlet_sides():
    with pytest.raises(sph.SpecError, match="neumann"):
        parse_spec({**GOOD, "ghosts": "phantom", "boundary": {"default": {"type": "neumann"}}})


def test_defaults_are_filled_and_steps_with_dt_work():
    spec = parse_spec({**{k: v for k, v in GOOD.items() if k != "t_end"}, "steps": 10, "dt": 1e-4})
    assert spec.t_end == pytest.approx(1e-3)
    assert spec.mapping["h_factor"] == 1.2 and spec.method.dt == 1e-4


def test_set_key_is_dotted_and_copies():
    spec = set_key(GOOD, "boundary.default.value", 2)
    assert spec["boundary"]["default"]["value"] == 2 and GOOD["boundary"]["default"]["value"] == 0


def test_the_runs_of_a_sweep_share_their_parsed_problem_and_no_other_does():
    """shared_problem: one Problem per distinct problem part, told apart by value and type
    (1 is not 1.0, a list is not a tuple); anything but plain data is parsed anew."""
    import numpy as np

    from sph.problem.spec import shared_problem

    problem = parse_spec(GOOD).problem
    assert parse_spec({**GOOD, "nx": 16, "operator": "corrected"}).problem is problem
    assert shared_problem({**GOOD, "t_end": 0.05}) is not problem
    assert shared_problem({**GOOD, "t_end": 1}) is not shared_problem({**GOOD, "t_end": 1.0})
    domain = [list(side) for side in GOOD["domain"]]
    assert shared_problem({**GOOD, "domain": domain}) is not shared_problem(
        {**GOOD, "domain": [tuple(side) for side in domain]}
    )
    as_array = {**GOOD, "t_end": np.float64(0.05)}
    assert shared_problem(as_array) is not shared_problem(as_array)
    assert shared_problem(as_array).t_end == float(as_array["t_end"])


def test_a_domain_with_a_shape_is_parsed_for_each_spec():
    """A shape keeps state from its use (a Composite's search tree at the finest spacing
    it saw): two runs of the L-shaped corner must not share one."""
    from sph.problem.catalogue import problem
    from sph.problem.spec import shared_problem

    corner = problem("l_corner")
    assert (
        shared_problem({**corner, "nx": 40}).shape is not shared_problem({**corner, "nx": 10}).shape
    )
    zero, minus_zero = {**GOOD, "probes": {"p": [0.0, 0.5]}}, {**GOOD, "probes": {"p": [-0.0, 0.5]}}
    assert shared_problem(zero) is not shared_problem(minus_zero)  # -0.0 is not 0.0
