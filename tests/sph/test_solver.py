"""The solver's invariants: heat conservation, reproducibility, statuses, round trips."""

import logging
import math
import os
import warnings

import numpy as np
import pytest
from helpers import INSULATED, sine_mode

import sph
from sph.result import Result


def insulated_box(dim, **method):
    spec = dict(
        dim=dim,
        domain=[[0, 1]] * dim,
        diffusivity=1.0,
        initial="1 + " + "*".join(f"cos(3*{a})" for a in "xyz"[:dim]) + " + 0.5*x*x",
        boundary=INSULATED,
        t_end=0.01,
        nx={1: 40, 2: 16, 3: 8}[dim],
        jitter=0.1,
        seed=7,
    )
    spec.update(method)
    return spec


@pytest.mark.slow
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("operator", ["laplace", "gradient"])
def test_symmetric_operators_keep_the_total_heat(dim, operator):
    spec = insulated_box(dim, operator=operator, output_times=[0.0])
    if operator == "laplace" and dim > 1:
        spec["kernel"] = "muller"  # the cubic-spline Laplace form is unstable there
        spec["h_factor"] = 2.4
    result = sph.run(spec)
    assert result.status == "ok"
    heat0, heat = (result.volume * result.snapshots[0]).sum(), (result.volume * result.u).sum()
    assert abs(heat - heat0) <= 1e-10 * abs(heat0)
    assert np.abs(result.u - result.snapshots[0]).max() > 1e-2  # and heat did move


def test_same_spec_gives_bitwise_identical_results():
    spec = insulated_box(2, operator="corrected", integrator="rk4")
    a, b = sph.run(spec), sph.run(dict(spec))
    assert np.array_equal(a.x, b.x) and np.array_equal(a.u, b.u)
    assert np.array_equal(a.snapshots, b.snapshots, equal_nan=True)
    c = sph.run({**spec, "seed": 8})
    assert not np.array_equal(a.x, c.x)


def test_save_load_round_trip(tmp_path):
    result = sph.run(sine_mode(2, 8, output_times=[0.01]))
    path = result.save(tmp_path / "run.npz")
    back = Result.load(path)
    for name in ("x", "u", "volume", "times", "snapshots"):
        assert np.array_equal(getattr(back, name), getattr(result, name))
    assert back.status == result.status and back.meta == result.meta
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary left behind
    umask = os.umask(0o022)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # an ordinary file, not mkstemp's 0600


def test_meta_is_complete():
    result = sph.run(sine_mode(2, 8))
    meta = result.meta
    assert meta["spec"]["kernel"] == "cubic_spline"  # defaults filled in
    assert meta["n_particles"] == 64 and meta["n_ghosts"] > 0 and meta["n_pairs"] > 0
    assert meta["steps"] * meta["dt"] == pytest.approx(0.02)
    assert meta["versions"]["numpy"] == np.__version__
    assert list(result.times) == [pytest.approx(0.02)]


def test_dt_above_the_limit_does_not_run():
    result = sph.run(sine_mode(2, 20, dt=2e-3, integrator="euler"))
    assert result.status == "dt_above_limit"
    assert f"{result.meta['dt_limit']:.4g}" in result.meta["message"]
    assert np.all(np.isnan(result.u))


def test_auto_dt_is_inside_the_limit():
    result = sph.run(sine_mode(2, 20, integrator="euler"))
    assert result.status == "ok"
    assert result.meta["dt"] <= 0.9 * result.meta["dt_limit"] * (1 + 1e-12)


def test_divergence_is_reported_with_its_step():
    # eq. (24) as printed has a parasitic root of modulus > 1: it blows up given time
    result = sph.run(sine_mode(1, 50, t_end=2.0, integrator="as_printed", dt=2e-4))
    assert result.status == "diverged"
    step = result.meta["failed_step"]
    assert 0 < step < result.meta["steps"] and f"step {step}" in result.meta["message"]


def test_growing_eigenmodes_are_flagged():
    # the cubic-spline Laplace form has negative weights for q < 1: growing modes in 3D
    with pytest.warns(sph.OperatorUnstableWarning):
        result = sph.run(sine_mode(3, 8, operator="laplace"))
    assert result.status == "operator_unstable"
    assert result.meta["max_real_eigenvalue"] > 0


UNSTABLE = sine_mode(3, 8, operator="laplace", dt=1e-3)  # 20 steps; max Re(lambda) = 14.35


def test_a_growing_mode_is_said_before_the_first_step(monkeypatch, caplog):
    """One line, logged on sph.solver at WARNING and issued as OperatorUnstableWarning,
    naming the operator, max Re(lambda) and the time a mode takes to grow 10x, before any
    step: as an error it stops the run with no step taken."""
    import sph.integrate.integrators as integrators

    steps = []
    step = integrators.RK4.step
    monkeypatch.setattr(integrators.RK4, "step", lambda self, u: steps.append(1) or step(self, u))
    with caplog.at_level(logging.WARNING, logger="sph.solver"), warnings.catch_warnings():
        warnings.simplefilter("error", sph.OperatorUnstableWarning)
        with pytest.raises(sph.OperatorUnstableWarning) as raised:
            sph.run(UNSTABLE)
    assert steps == []  # refused before the first step
    text = str(raised.value)
    assert text.startswith("operator laplace has a growing eigenmode: max Re(lambda) = 1.435e+01")
    assert f"10x in t = {math.log(10) / 14.35:.3g}" in text and "\n" not in text
    assert [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING] == [text]
    with pytest.warns(sph.OperatorUnstableWarning, match="growing eigenmode"):
        result = sph.run(UNSTABLE)  # a warning, not an error: the run goes on
    assert result.status == "operator_unstable" and len(steps) == result.meta["steps"] == 20


def test_a_growing_mode_found_before_stepping_is_named_when_the_run_diverges():
    """The 3D Laplace form from u = 1 to t = 1: its growing mode (max Re 14.35) carries the
    field beyond 10 times the maximum-principle bound at step 20 of 40, and the message
    says both, the growth said before the first step."""
    spec = {**UNSTABLE, "initial": 1, "t_end": 1.0, "dt": "auto"}
    with pytest.warns(sph.OperatorUnstableWarning, match="operator laplace has a growing"):
        result = sph.run(spec)
    assert result.status == "diverged" and result.meta["max_real_eigenvalue"] > 14
    assert result.meta["failed_step"] < result.meta["steps"]
    assert "growing eigenmode" in result.meta["message"]


def test_a_stable_run_warns_of_nothing(caplog):
    with caplog.at_level(logging.WARNING, logger="sph.solver"), warnings.catch_warnings():
        warnings.simplefilter("error")
        result = sph.run(sine_mode(3, 8, operator="gradient", dt=1e-3))
    assert result.ok and not [r for r in caplog.records if r.levelno >= logging.WARNING]


@pytest.mark.parametrize("integrator", ["euler", "heun", "rk4", "crank_nicolson"])
@pytest.mark.parametrize("dt", ["auto", 3e-4])
def test_stored_times_are_the_requested_times_exactly(integrator, dt):
    """Each interval between stored times is cut into equal steps of at most dt that land
    on its end: the stored times are the requested ones to the bit (they fell on the step
    nearest to them before: 0.0102273 for 0.01 with dt auto, 0.00988 with dt = 3e-4)."""
    wanted = [0.0, 0.01, 0.0137, 0.025]
    spec = sine_mode(2, 8, t_end=0.05, integrator=integrator, dt=dt, output_times=wanted)
    result = sph.run(spec)
    assert result.ok and result.times.tolist() == [*wanted, 0.05]
    meta = result.meta
    asked = (
        3e-4 if dt != "auto" else 0.9 * meta["dt_limit"] if integrator != "crank_nicolson" else 5e-4
    )
    assert meta["dt_min"] <= meta["dt"] <= asked * (1 + 1e-12)
    # one step more than 0.05 / dt for each interval that the steps of dt do not divide
    assert math.ceil(0.05 / asked - 1e-9) <= meta["steps"] <= math.ceil(0.05 / asked) + 4
    # the field stored at 0.01 is the one a run to t_end = 0.01 ends with (the same steps,
    # but for crank_nicolson's auto, 100 steps over the run)
    alone = sph.run({**spec, "t_end": 0.01, "output_times": [0.0]})
    if integrator == "crank_nicolson" and dt == "auto":
        assert np.abs(result.snapshots[1] - alone.u).max() <= 1e-3 * np.abs(alone.u).max()
    else:
        assert np.array_equal(result.snapshots[1], alone.u)


def test_a_workflow_run_log_has_the_growing_mode(tmp_path):
    """A workflow run (``analysis.workflow.runner.run_one`` logging to its run's log, as a
    run job does) logs the line once, at WARNING on sph.solver, before the run's status
    (the log also captures Python warnings: the warning itself would repeat it)."""
    import json
    import subprocess
    import sys

    log, spec = tmp_path / "run.log", tmp_path / "spec.json"
    spec.write_text(json.dumps(UNSTABLE))
    script = (
        "import json, sys; from analysis.workflow.jobs import log_to; "
        "from analysis.workflow.runner import run_one; log_to(sys.argv[1]); "
        "run_one(json.load(open(sys.argv[2])), sys.argv[3], 'study', 'run')"
    )
    proc = subprocess.run(
        [sys.executable, "-c", script, str(log), str(spec), str(tmp_path / "run.npz")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr
    lines = log.read_text().splitlines()
    said = [x for x in lines if "has a growing eigenmode:" in x]  # once (not again as py.warnings)
    assert len(said) == 1, lines
    assert (
        " WARNING sph.solver: operator laplace has a growing eigenmode: max Re(lambda) = "
        in said[0]
    )
    status = next(k for k, x in enumerate(lines) if "status operator_unstable" in x)
    assert lines.index(said[0]) < status
