"""Benchmarks of moving particles: ``python -m analysis.bench.moving [--quick] [--out CSV]``.

Particles carried by the Taylor-Green cells (``velocity: {flow: taylor_green}``, U = 1)
on the periodic unit square, kappa = 0.01, u0 = sin 2 pi x cos 2 pi y + 1, the cubic
spline at h = 1.2 dx, Heun's method, dt = 1e-3 for 200 steps (t = 0.2) at nx = 160
(25,600 particles; ``--quick``: nx = 80, 100 steps of 2e-3). Rows of the bench table
(``analysis.bench.cases.COLUMNS``), each printed as it is measured:

* ``moving_stage``: one stage's rate du/dt = A(x) u + b at the state of t = 0.1, as the
  run assembled it (``sph.discretise.system.assemble`` and the CSR product) and fused
  (``sph.motion.fused``), per operator (laplace, gradient, corrected), best of several,
  with the largest difference of the two rates over the largest rate; the same in the
  sheared box with insulated walls (mirror ghosts), gradient;
* ``moving_loop``: the steps of the whole run in this process (``meta["steps_s"]``: the
  run less its build and its stored time), fused and assembled
  (``sph.motion.lagrangian.run_moving(fused=False)``), with the largest difference of the
  final fields;
* ``moving_tg``: the whole run as a process, ``python -m sph run`` (serial, warm numba
  cache, best of 3), and the same run in PySPH (``analysis.bench.pysph_moving``: serial,
  its own neighbour search and periodic ghosts, the Brookshaw equation; the second of
  two processes, the first compiles), each with its error against the Fourier reference
  (``reference.spectral``, 128^2) at its own particles' final positions, and
  where each one's time goes: ours from one stage timed in parts (the ghosts, the cell
  binning, the pair pass, the velocity) and the time loop's rest (the Runge-Kutta
  arithmetic and the wrap), PySPH's from its own profiler (neighbour binning, periodic
  ghosts, the equations' pair loop, the velocity, the integrator's stages).

The machine's load average is in each row's note; nothing here is asserted.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[2]
SERIAL = {"NUMBA_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
OPERATORS = ("laplace", "gradient", "corrected")


def spec(quick: bool = False) -> dict:
    """The benchmark's run (module docstring)."""
    nx, dt, steps = (80, 2e-3, 100) if quick else (160, 1e-3, 200)
    return {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 0.01,
        "initial": "sin(2*pi*x)*cos(2*pi*y) + 1",
        "boundary": {"default": {"type": "periodic"}},
        "velocity": {"flow": "taylor_green"},
        "t_end": dt * steps,
        "nx": nx,
        "kernel": "cubic_spline",
        "h_factor": 1.2,
        "operator": "gradient",
        "integrator": "heun",
        "dt": dt,
    }


def _load() -> str:
    return f"load {os.getloadavg()[0]:.1f}"


def _best(func, repeats: int) -> float:
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def _state(run: dict, t: float):
    """(problem, method, particles at t, u at t) of a moving run of ``run``."""
    import sph
    from sph.discretise.particles import make_particles
    from sph.method import parse_spec

    result = sph.run({**run, "output_times": [t]})
    parsed = parse_spec(run)
    start = make_particles(parsed.problem, parsed.method.nx)
    here = dataclasses.replace(start, x=result.positions[0], centres=None)
    return parsed.problem, parsed.method, start, here, result.snapshots[0]


def stage_rows(quick: bool) -> list[dict]:
    """One stage assembled against fused, per operator, at the state of t = 0.1."""
    from sph.discretise.system import assemble
    from sph.method import parse_spec
    from sph.motion.fused import FusedRates

    repeats = 3 if quick else 5
    base = spec(quick)
    shear = {
        **base,
        "domain": [[0, 1], [-0.5, 0.5]],
        "initial": "exp(-(x - 0.5)**2 / 0.02 - y**2 / 0.02) + y",
        "boundary": {
            "x-": {"type": "periodic"},
            "x+": {"type": "periodic"},
            "y-": {"type": "neumann", "flux": 0},
            "y+": {"type": "neumann", "flux": 0},
        },
        "velocity": {"flow": "shear", "rate": 1.0},
    }
    cases = [(base, operator, "taylor_green") for operator in OPERATORS]
    cases.append((shear, "gradient", "shear, neumann walls"))
    rows = []
    for run, operator, flow in cases:
        _p, _m, start, here, u = _state(run, 0.1)  # the positions of the gradient run
        parsed = parse_spec({**run, "operator": operator})
        problem, method = parsed.problem, parsed.method
        fused = FusedRates(problem, method, start.dx, start.volume)

        def assembled():
            _ghosts, system, pairs = assemble(problem, method, here)
            return system.A @ u + system.b_at(0.1), pairs

        exact, pairs = assembled()
        rate = fused(here.x, u, 0.1)[0]
        difference = float(np.abs(rate - exact).max() / np.abs(exact).max())
        slow = _best(assembled, repeats)
        fast = _best(lambda: fused(here.x, u, 0.1), repeats * 4)
        for how, cost in (("assembled", slow), ("fused", fast)):
            rows.append(
                dict(
                    case="moving_stage",
                    dim=2,
                    N=len(u),
                    kernel=method.kernel,
                    operator=operator,
                    threads=1,
                    pairs=pairs,
                    step_s=cost,
                    pairs_per_s=pairs / cost,
                    note=f"{how}: one stage at t = 0.1, {flow}; best of "
                    f"{repeats if how == 'assembled' else repeats * 4}; "
                    f"fused {slow / fast:.1f}x faster; rates differ by "
                    f"{difference:.1e} of the largest; {_load()}",
                )
            )
            print(f"moving_stage {flow} {operator} {how}: {cost * 1e3:.2f} ms", flush=True)
    return rows


def loop_rows(quick: bool) -> list[dict]:
    """The whole run's time loop in this process, fused and assembled."""
    from sph.method import parse_spec
    from sph.motion.lagrangian import run_moving

    run = spec(quick)
    parsed = parse_spec(run)
    run_moving(parse_spec({**run, "t_end": 2 * run["dt"]}), time.perf_counter())  # warm
    results = {}
    for fused in (True, False):
        started = time.perf_counter()
        result = run_moving(parsed, started, fused=fused)
        results[fused] = (time.perf_counter() - started, result)
    difference = float(
        np.abs(results[True][1].u - results[False][1].u).max() / np.abs(results[False][1].u).max()
    )
    rows = []
    for fused, (wall, result) in results.items():
        steps = result.meta["steps"]
        loop = result.meta["steps_s"]
        rows.append(
            dict(
                case="moving_loop",
                dim=2,
                N=len(result.u),
                kernel=run["kernel"],
                operator=run["operator"],
                threads=1,
                step_s=loop / steps,
                wall_s=wall,
                note=f"{'fused' if fused else 'assembled'}: {steps} Heun steps in this "
                f"process, {loop:.2f} s (the stages' rates {result.meta['stage_s']:.2f} s), "
                f"build {result.meta['build_s']:.2f} s, run {wall:.2f} s; final fields differ by "
                f"{difference:.1e} of the largest; {_load()}",
            )
        )
        print(f"moving_loop {'fused' if fused else 'assembled'}: {wall:.2f} s", flush=True)
    return rows


def _parts(run: dict) -> dict[str, float]:
    """One fused stage of ``run`` at t = 0.1 timed in parts (seconds)."""
    from sph.motion import fused as F

    problem, method, start, here, u = _state(run, 0.1)
    rates = F.FusedRates(problem, method, start.dx, start.volume)
    x = here.x
    k = rates.material(x)[0]
    ghosts = F.mirror_state(problem, x, k, rates.reach, 0.1)
    points = F._points(x, ghosts.x)
    repeats = 20
    return {
        "ghosts": _best(lambda: F.mirror_state(problem, x, k, rates.reach, 0.1), repeats),
        "binning": _best(lambda: F._bin(points, rates.radius, 2), repeats),
        "stage": _best(lambda: rates(x, u, 0.1), repeats),
        "velocity": _best(lambda: problem.velocity(x, 0.1), repeats),
    }


def _whole_process(args: list[str], python: str = sys.executable) -> float:
    start = time.perf_counter()
    subprocess.run([python, *args], check=True, cwd=ROOT, env={**os.environ, **SERIAL})
    return time.perf_counter() - start


def reference_error(x: np.ndarray, u: np.ndarray, run: dict) -> dict[str, float]:
    """Errors of u at the particles x against the Fourier reference at t_end
    (``reference.spectral``: the run's problem, Eulerian, on a 128^2 grid, ETDRK4, its own
    error estimate about 1e-10)."""
    import reference
    from analysis.measure.norms import error_norms
    from sph.problem.spec import PROBLEM_KEYS

    problem = {key: value for key, value in run.items() if key in PROBLEM_KEYS}
    exact = reference.solve(problem, x, [run["t_end"]], "spectral").u[0]
    return error_norms(u, exact, np.full(len(u), 1.0 / len(u)))


def peer_rows(quick: bool, python: str | None = None) -> list[dict]:
    """Ours and PySPH's whole processes on the benchmark, errors and where time goes."""
    from sph.result import Result

    run = spec(quick)
    steps = round(run["t_end"] / run["dt"])
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "moving.yaml", Path(tmp) / "out.npz"
        path.write_text(yaml.safe_dump(run))
        args = ["-m", "sph", "run", str(path), "-q", "-o", str(out)]
        _whole_process(args)  # warm the numba cache
        walls, loops = [], []
        for _ in range(3):
            walls.append(_whole_process(args))
            result = Result.load(out)
            loops.append(result.meta["steps_s"])  # the steps, as PySPH's Solver.solve
    wall, loop = min(walls), min(loops)
    errors = reference_error(result.x, result.u, run)
    parts = _parts(run)
    stages = 2 * steps
    pair_pass = parts["stage"] - parts["ghosts"] - parts["binning"]
    rest = loop - stages * (parts["stage"] + parts["velocity"])
    note = (
        f"sph whole process, serial, warm, best of 3; time loop {loop:.2f} s (the best of 3) "
        f"({loop / steps * 1e3:.1f} ms a step); a stage {parts['stage'] * 1e3:.2f} ms: ghosts "
        f"{parts['ghosts'] * 1e3:.2f}, cell binning {parts['binning'] * 1e3:.2f}, pair pass "
        f"{pair_pass * 1e3:.2f}, velocity {parts['velocity'] * 1e3:.2f} ms; the loop's rest "
        f"(Runge-Kutta arithmetic, wrap) {rest:.2f} s; start-up, build and the stored time "
        f"(its ghosts, operator, heat flows, disorder) {wall - loop:.2f} s; {_load()}"
    )
    rows = [
        dict(
            case="moving_tg",
            dim=2,
            N=len(result.u),
            kernel=run["kernel"],
            operator=run["operator"],
            threads=1,
            pairs=result.meta["n_pairs"],
            step_s=loop / steps,
            wall_s=wall,
            error=errors["l2"],
            note=note,
        )
    ]
    print(f"moving_tg: sph {wall:.2f} s (error {errors['l2']:.4g}); {note}", flush=True)
    python = python or sys.executable
    probe = subprocess.run([python, "-c", "import pysph"], capture_output=True, cwd=ROOT)
    if probe.returncode != 0:
        print("moving_tg: PySPH is not installed (pip install -e '.[peers]'); peer row skipped")
        return rows
    walls, peer_loops, peer = [], [], {}
    with tempfile.TemporaryDirectory() as tmp:
        for profile in (False, False, True):  # the first compiles; the third profiles
            command = ["-m", "analysis.bench.pysph_moving", "--nx", str(run["nx"])]
            command += ["--steps", str(steps), "--dt", str(run["dt"]), "--out", f"{tmp}/p.npz"]
            start = time.perf_counter()
            proc = subprocess.run(
                [python, *command] + (["--profile"] if profile else []),
                cwd=ROOT,
                capture_output=True,
                text=True,
                check=True,
                env={**os.environ, **SERIAL},
            )
            report = json.loads(proc.stdout.strip().splitlines()[-1])
            if profile:
                peer["profile"] = report["profile"]
            else:
                walls.append(time.perf_counter() - start)
                peer_loops.append(report["wall_s"])  # Solver.solve: compiled before it
                peer.update(report)
        saved = np.load(f"{tmp}/p.npz")
        peer_errors = reference_error(saved["x"], saved["u"], run)
    prof = peer["profile"]
    pair_loop = sum(v for k, v in prof.items() if k.endswith("_s_fluid.loop"))
    velocity = sum(v for k, v in prof.items() if k.endswith("d_fluid.initialize"))
    stepping = sum(prof.get(k, 0.0) for k in ("Integrator.stage1", "Integrator.stage2"))
    stepping += prof.get("Integrator.initialize", 0.0)
    peer_step = min(peer_loops) / steps
    note = (
        f"pysph whole process, serial, warm (the second of two; the first compiles); time loop "
        f"{min(peer_loops):.2f} s (the better of the two) "
        f"({peer_step * 1e3:.1f} ms a step), set-up {peer['setup_s']:.2f} s; its profiler "
        f"(a third process): neighbour binning (nnps.update) {prof.get('nnps.update', 0):.2f} s, "
        f"periodic ghosts (update_domain) {prof.get('Integrator.update_domain', 0):.2f} s, "
        f"the equations' pair loop {pair_loop:.2f} s, velocity {velocity:.2f} s, integrator "
        f"stages {stepping:.2f} s; ratio to sph: whole process {walls[-1] / wall:.1f}x, a step "
        f"{peer_step / (loop / steps):.1f}x (errors {peer_errors['l2']:.4g} and "
        f"{errors['l2']:.4g}); {_load()}"
    )
    rows.append(
        dict(
            case="moving_tg",
            dim=2,
            N=int(peer["n_particles"]),
            kernel=run["kernel"],
            operator=run["operator"],
            threads=1,
            step_s=peer_step,
            wall_s=walls[-1],
            error=peer_errors["l2"],
            note=note,
        )
    )
    print(f"moving_tg: pysph {walls[-1]:.2f} s (error {peer_errors['l2']:.4g}); {note}")
    return rows


def moving_rows(quick: bool, python: str | None = None) -> list[dict]:
    """Every moving-run case (module docstring)."""
    return stage_rows(quick) + loop_rows(quick) + peer_rows(quick, python)


def main(argv=None) -> int:
    from analysis.bench.cases import write

    parser = argparse.ArgumentParser(
        prog="python -m analysis.bench.moving",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="nx = 80, 100 steps")
    parser.add_argument("--out", default=str(ROOT / "results" / "tables" / "bench_moving.csv"))
    parser.add_argument(
        "--python",
        help="the interpreter of the PySPH runs (default: this one); one with PySPH installed",
    )
    args = parser.parse_args(argv)
    frame = write(moving_rows(args.quick, args.python), Path(args.out))
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        table = frame.drop(columns=["kernel", "note"]).dropna(axis=1, how="all")
        print(table.to_string(index=False, float_format="{:.4g}".format))
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
