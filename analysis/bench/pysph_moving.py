"""Particles carried by the Taylor-Green cells, run in PySPH, for the moving-run benchmark
(``analysis.bench.moving``).

The same discretisation as ``sph`` with ``velocity: {flow: taylor_green}``, ``kernel:
cubic_spline, h_factor: 1.2, operator: gradient, integrator: heun`` on the periodic unit
box:

* nx^2 particles at the cell centres (dx = 1 / nx), rho = C = 1, k = the diffusivity,
  m = dx^2, h = 1.2 dx, PySPH's ``CubicSpline``; T at t = 0 the run's ``initial``;
* periodic on both axes through PySPH's ``DomainManager`` (its ghost copies, rebuilt at
  every stage), the neighbours found by its ``LinkedListNNPS`` at every stage;
* the velocity v = U (sin 2 pi x cos 2 pi y, -cos 2 pi x sin 2 pi y) at each stage's
  positions (an ``Equation``, ``TaylorGreenVelocity``), and the Brookshaw / Cleary &
  Monaghan conduction term of ``analysis.bench.pysph_plate`` (``BrookshawConduction``);
* Heun's method on positions and temperatures together, as ``sph`` advances them
  (``sph.motion.lagrangian``: X* = x + dt v(x), T* = T + dt dT/dt, then x + dt (v(x) +
  v(X*)) / 2, T likewise), an ``Integrator`` and an ``IntegratorStep`` of PySPH's; serial,
  OpenMP off, no output files.

PySPH is imported lazily (``analysis.bench.pysph_plate._pysph``): where it is absent a
run raises ``ImportError`` with the install hint.

As a script it prints JSON: ``python -m analysis.bench.pysph_moving [--nx 160]
[--steps 200] [--dt 1e-3] [--out moving.npz] [--profile]``; ``--profile`` adds PySPH's
own timings of its neighbour search and its equations (compyle's profiler).
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import sys
import time

import numpy as np

from analysis.bench.pysph_plate import _BrookshawConduction, _process_age_s, _pysph, pysph_versions

DIFFUSIVITY = 0.01
AMPLITUDE = 1.0
INITIAL = "sin(2*pi*x)*cos(2*pi*y) + 1"


def initial(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The benchmark's u at t = 0 (``INITIAL``)."""
    return np.sin(2 * math.pi * x) * np.cos(2 * math.pi * y) + 1


# PySPH generates Cython from the source of these methods (class at column 0, body at
# column 8), so they live in plain mixins combined with PySPH's classes in ``_classes``.
class _TaylorGreenVelocity:
    """u, v of the steady Taylor-Green cells at the particles' positions."""

    def __init__(self, dest, sources, amplitude=1.0, wavenumber=6.283185307179586):
        self.amplitude = amplitude
        self.wavenumber = wavenumber
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_x, d_y, d_u, d_v):
        kx = self.wavenumber * d_x[d_idx]
        ky = self.wavenumber * d_y[d_idx]
        d_u[d_idx] = self.amplitude * sin(kx) * cos(ky)  # noqa: F821 (PySPH's generated code)
        d_v[d_idx] = -self.amplitude * cos(kx) * sin(ky)  # noqa: F821


class _HeunStep:
    """Heun's method on x, y and T with the rates u, v and aT of each stage."""

    def initialize(self, d_idx, d_x, d_y, d_T, d_x0, d_y0, d_T0):
        d_x0[d_idx] = d_x[d_idx]
        d_y0[d_idx] = d_y[d_idx]
        d_T0[d_idx] = d_T[d_idx]

    def stage1(self, d_idx, d_x, d_y, d_T, d_x0, d_y0, d_T0, d_u, d_v, d_aT, d_u0, d_v0, d_aT0, dt):
        d_u0[d_idx] = d_u[d_idx]
        d_v0[d_idx] = d_v[d_idx]
        d_aT0[d_idx] = d_aT[d_idx]
        d_x[d_idx] = d_x0[d_idx] + dt * d_u[d_idx]
        d_y[d_idx] = d_y0[d_idx] + dt * d_v[d_idx]
        d_T[d_idx] = d_T0[d_idx] + dt * d_aT[d_idx]

    def stage2(self, d_idx, d_x, d_y, d_T, d_x0, d_y0, d_T0, d_u, d_v, d_aT, d_u0, d_v0, d_aT0, dt):
        d_x[d_idx] = d_x0[d_idx] + dt * (0.5 * d_u0[d_idx] + 0.5 * d_u[d_idx])
        d_y[d_idx] = d_y0[d_idx] + dt * (0.5 * d_v0[d_idx] + 0.5 * d_v[d_idx])
        d_T[d_idx] = d_T0[d_idx] + dt * (0.5 * d_aT0[d_idx] + 0.5 * d_aT[d_idx])


class _HeunIntegrator:
    """Two stages a step, the rates evaluated at x^n and at the predicted X*."""

    def one_timestep(self, t, dt):
        self.initialize()
        self.compute_accelerations()
        self.stage1()
        self.update_domain()
        self.do_post_stage(dt, 1)
        self.compute_accelerations()
        self.stage2()
        self.update_domain()
        self.do_post_stage(dt, 2)


@functools.cache
def _classes() -> dict:
    """PySPH's names and the classes written for it; ImportError with the install hint."""
    p = _pysph()
    from pysph.base.nnps import DomainManager
    from pysph.sph.equation import Equation
    from pysph.sph.integrator import Integrator
    from pysph.sph.integrator_step import IntegratorStep

    def make(name, mixin, base):
        return type(name, (mixin, base), {"__doc__": mixin.__doc__, "__module__": __name__})

    return dict(
        p,
        DomainManager=DomainManager,
        TaylorGreenVelocity=make("TaylorGreenVelocity", _TaylorGreenVelocity, Equation),
        Conduction=make("BrookshawConduction", _BrookshawConduction, Equation),
        HeunStep=make("HeunStep", _HeunStep, IntegratorStep),
        HeunIntegrator=make("HeunIntegrator", _HeunIntegrator, Integrator),
    )


def run_moving(
    nx: int = 160,
    steps: int = 200,
    dt: float = 1e-3,
    *,
    diffusivity: float = DIFFUSIVITY,
    amplitude: float = AMPLITUDE,
    h_factor: float = 1.2,
    eta_factor: float = 0.1,
    profile: bool = False,
) -> dict:
    """Run the moving benchmark in PySPH, serial. Returns ``x`` (N, 2) and ``u`` (N,) of
    the particles after ``steps`` Heun steps of ``dt``, ``wall_s`` (the time loop,
    ``Solver.solve``), ``setup_s`` (arrays, neighbour search, compiling or loading the
    generated extension), ``t``, ``steps``, ``dx``, the particle count and, with
    ``profile``, PySPH's own timings (``profile``: name -> seconds)."""
    p = _classes()
    t0 = time.perf_counter()
    config = p["get_config"]()
    config.use_openmp = False
    config.profile = profile
    dx = 1.0 / nx
    centres = (np.arange(nx) + 0.5) * dx
    X, Y = np.meshgrid(centres, centres, indexing="ij")
    x, y = X.ravel(), Y.ravel()
    n = len(x)
    zeros = np.zeros(n)
    fluid = p["get_particle_array"](
        name="fluid",
        x=x,
        y=y,
        h=np.full(n, h_factor * dx),
        m=np.full(n, dx * dx),
        rho=np.ones(n),
        k=np.full(n, diffusivity),
        cp=np.ones(n),
        T=initial(x, y),
        **{name: zeros.copy() for name in ("aT", "x0", "y0", "T0", "u0", "v0", "aT0")},
    )
    kernel = p["CubicSpline"](dim=2)
    integrator = p["HeunIntegrator"](fluid=p["HeunStep"]())
    solver = p["Solver"](dim=2, integrator=integrator, kernel=kernel, dt=dt, tf=steps * dt)
    solver.set_parallel_manager(None)
    solver.set_max_steps(steps)
    solver.set_disable_output(True)
    solver.set_print_freq(10**9)
    equations = [
        p["Group"](
            equations=[
                p["TaylorGreenVelocity"](dest="fluid", sources=None, amplitude=amplitude),
                p["Conduction"](dest="fluid", sources=["fluid"], eta_factor=eta_factor),
            ]
        )
    ]
    domain = p["DomainManager"](
        xmin=0.0, xmax=1.0, ymin=0.0, ymax=1.0, periodic_in_x=True, periodic_in_y=True
    )
    nnps = p["LinkedListNNPS"](
        dim=2, particles=[fluid], radius_scale=kernel.radius_scale, domain=domain
    )
    solver.setup(particles=[fluid], equations=equations, nnps=nnps, kernel=kernel)
    t1 = time.perf_counter()
    solver.solve(show_progress=False)
    t2 = time.perf_counter()
    if solver.count != steps:
        raise RuntimeError(f"PySPH took {solver.count} steps, expected {steps}")
    real = fluid.get_number_of_particles(real=True)
    out = dict(
        x=np.column_stack([fluid.x[:real], fluid.y[:real]]).astype(float),
        u=np.array(fluid.T[:real], dtype=float),
        wall_s=t2 - t1,
        setup_s=t1 - t0,
        t=float(solver.t),
        steps=int(solver.count),
        dt=dt,
        dx=dx,
        nx=nx,
        n_particles=int(real),
    )
    if profile:
        from compyle.profile import get_profile_info

        out["profile"] = {
            name: float(row["time"])
            for rows in get_profile_info().values()
            for name, row in rows.items()
        }
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m analysis.bench.pysph_moving", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--nx", type=int, default=160)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--profile", action="store_true", help="PySPH's own timings of its parts")
    ap.add_argument("--out", help="save x, u and the timings to this .npz")
    args = ap.parse_args(argv)
    try:
        res = run_moving(args.nx, args.steps, args.dt, profile=args.profile)
    except ImportError as exc:
        print(f"skipped: {exc}", file=sys.stderr)
        return 2
    report = {k: v for k, v in res.items() if k not in ("x", "u")}
    report["versions"] = pysph_versions()
    if args.out:
        np.savez(args.out, x=res["x"], u=res["u"], meta=json.dumps(report))
    report["process_s"] = _process_age_s()
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
