"""The paper's 2D plate (docs/paper-notes.md) run in PySPH, for the "against PySPH" benchmark.

The same discretisation as ``sph`` with ``kernel: cubic_spline, h_factor: 1.2,
operator: gradient, ghosts: phantom, ghost_layers: 3, integrator: euler``:

* square [0, 2]^2, nx = ny particles at the cell centres (dx = 2 / nx), u = 1 at t = 0;
* 3 rows of fixed phantom particles at the lattice continuation beyond every side,
  corners included, holding u = 0 (a second, unintegrated particle array ``wall``);
* rho = k = C = 1, m = rho dx^2, h = 1.2 dx, PySPH's ``CubicSpline`` (M4, support 2h,
  sigma_2 = 10 / (7 pi h^2));
* the Brookshaw (1985) / Cleary & Monaghan (1999) conduction term
  du_i/dt = 1/C_i sum_j 4 m_j / (rho_i rho_j) k_i k_j / (k_i + k_j) (u_i - u_j)
            x_ij . grad_i W_ij / (r_ij^2 + eta^2),  eta = 0.1 h,
  written as a PySPH ``Equation`` into the property ``aT`` (the temperature is the
  property ``T``: PySPH's ``u`` is the x velocity);
* forward Euler through PySPH's own ``Solver`` and ``EulerIntegrator`` with an
  ``IntegratorStep`` that advances ``T`` only; serial, OpenMP off, no output files.

PySPH is imported lazily: ``run_plate`` raises ``ImportError("PySPH is not installed:
pip install -e '.[peers]'")`` where it is absent, so callers can skip with that message.

By default the run is configured as PySPH's ``Application`` configures one with its
defaults (``LinkedListNNPS``, no neighbour cache, the neighbour lists rebuilt every step
although the particles never move). ``static=True`` uses an integrator that evaluates
without rebuilding them (the particles are fixed), ``cache_nnps=True`` caches the
neighbour lists; both are PySPH options a tuned user could pick, kept for the record.

As a script it prints JSON: ``python -m analysis.bench.pysph_plate [--nx 160]
[--steps 1000] [--dt 5e-5] [--static] [--cache-nnps] [--full] [--out plate.npz]``.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import sys
import time

import numpy as np

PYSPH_MISSING = "PySPH is not installed: pip install -e '.[peers]'"

LENGTH = 2.0


def _process_age_s() -> float | None:
    """Seconds since this process started (Linux /proc), or None where unknown."""
    try:
        with open("/proc/self/stat") as f:
            start_ticks = float(f.read().rsplit(")", 1)[1].split()[19])
        with open("/proc/uptime") as f:
            uptime = float(f.read().split()[0])
        return uptime - start_ticks / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None


def plate_lattice(nx: int, layers: int = 3, length: float = LENGTH):
    """(real, phantom, dx): positions (n, 2) of the real particles at the cell centres,
    row-major with x the first index, and of the ``layers`` phantom rows beyond every side
    (``sph.problem.lattice``: the same lattice as ``sph``'s particles and ghosts)."""
    from sph.problem.lattice import lattice_points

    dx = length / nx
    pos = lattice_points((0.0, 0.0), dx, [(-layers, nx + layers)] * 2)
    inside = np.all((pos > 0) & (pos < length), axis=1)  # centres sit half a cell off the sides
    return pos[inside], pos[~inside], dx


def l2_error(x: np.ndarray, u: np.ndarray, t: float, dx: float) -> dict:
    """Volume-weighted errors against the project's exact series (``reference``, analytic),
    by ``analysis.measure.norms.error_norms`` with V = dx^2: l2 = sqrt(sum dx^2 (u - exact)^2),
    linf and l2_rel."""
    from analysis.measure.norms import error_norms
    from reference import solve

    problem = {
        "dim": 2,
        "domain": [[0, LENGTH], [0, LENGTH]],
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }
    exact = solve(problem, x, [t], "analytic").u[0]
    norms = error_norms(u, exact, np.full(len(u), dx**2))
    return {k: norms[k] for k in ("l2", "linf", "l2_rel")}


# PySPH generates Cython from the source of these methods and expects them at the module's
# top level (class at column 0, body at column 8), so they live in plain mixins here and are
# combined with PySPH's base classes in ``_pysph()``, keeping the import of PySPH lazy.
class _BrookshawConduction:
    """du_i/dt = 1/C_i sum_j 4 m_j/(rho_i rho_j) k_i k_j/(k_i + k_j) (T_i - T_j)
    x_ij . grad_i W_ij / (r_ij^2 + eta^2), eta = eta_factor * h_ij, into aT."""

    def __init__(self, dest, sources, eta_factor=0.1):
        self.eta_factor = eta_factor
        super().__init__(dest, sources)

    def initialize(self, d_idx, d_aT):
        d_aT[d_idx] = 0.0

    def loop(
        self, d_idx, s_idx, d_T, s_T, d_k, s_k, d_rho, s_rho, s_m, d_cp, d_aT, XIJ, DWIJ, R2IJ, HIJ
    ):
        eta = self.eta_factor * HIJ
        xdw = XIJ[0] * DWIJ[0] + XIJ[1] * DWIJ[1] + XIJ[2] * DWIJ[2]
        kij = d_k[d_idx] * s_k[s_idx] / (d_k[d_idx] + s_k[s_idx])
        d_aT[d_idx] += (
            4.0
            * s_m[s_idx]
            / (d_rho[d_idx] * s_rho[s_idx] * d_cp[d_idx])
            * kij
            * (d_T[d_idx] - s_T[s_idx])
            * xdw
            / (R2IJ + eta * eta)
        )


class _TemperatureEulerStep:
    """Forward Euler on T only (the particles are fixed)."""

    def stage1(self, d_idx, d_T, d_aT, dt):
        d_T[d_idx] += dt * d_aT[d_idx]


class _StaticEulerIntegrator:
    """EulerIntegrator without the neighbour rebuild: the particles never move."""

    def one_timestep(self, t, dt):
        self.compute_accelerations(0, False)
        self.stage1()
        self.do_post_stage(dt, 1)


@functools.cache
def _pysph():
    """PySPH's names and the two classes written for it; ImportError with the install hint."""
    try:
        from compyle.config import get_config
        from pysph.base.kernels import CubicSpline
        from pysph.base.nnps import LinkedListNNPS
        from pysph.base.utils import get_particle_array
        from pysph.solver.solver import Solver
        from pysph.sph.equation import Equation, Group
        from pysph.sph.integrator import EulerIntegrator, Integrator
        from pysph.sph.integrator_step import IntegratorStep
    except ImportError as exc:
        raise ImportError(PYSPH_MISSING) from exc

    def make(name, mixin, base):
        return type(name, (mixin, base), {"__doc__": mixin.__doc__, "__module__": __name__})

    BrookshawConduction = make("BrookshawConduction", _BrookshawConduction, Equation)
    TemperatureEulerStep = make("TemperatureEulerStep", _TemperatureEulerStep, IntegratorStep)
    StaticEulerIntegrator = make("StaticEulerIntegrator", _StaticEulerIntegrator, Integrator)

    return dict(
        get_config=get_config,
        CubicSpline=CubicSpline,
        LinkedListNNPS=LinkedListNNPS,
        get_particle_array=get_particle_array,
        Solver=Solver,
        Group=Group,
        EulerIntegrator=EulerIntegrator,
        StaticEulerIntegrator=StaticEulerIntegrator,
        BrookshawConduction=BrookshawConduction,
        TemperatureEulerStep=TemperatureEulerStep,
    )


def pysph_versions() -> dict:
    """Versions of PySPH and the packages it compiles with (ImportError where absent)."""
    _pysph()
    import compyle
    import cyarray
    import Cython
    import pysph

    return {
        "pysph": pysph.__version__,
        "compyle": compyle.__version__,
        "cyarray": getattr(cyarray, "__version__", "?"),
        "cython": Cython.__version__,
        "numpy": np.__version__,
        "python": sys.version.split()[0],
    }


def run_plate(
    nx: int = 160,
    steps: int = 1000,
    dt: float = 5e-5,
    *,
    h_factor: float = 1.2,
    layers: int = 3,
    eta_factor: float = 0.1,
    static: bool = False,
    cache_nnps: bool = False,
) -> dict:
    """Run the plate in PySPH, serial. Returns ``x`` (N, 2) and ``u`` (N,) at the real
    particles after ``steps`` Euler steps of ``dt``, ``wall_s`` (the time loop,
    ``Solver.solve``), ``setup_s`` (arrays, neighbour search, compiling or loading the
    generated extension), ``t``, ``steps``, ``dx`` and the particle counts."""
    p = _pysph()
    t0 = time.perf_counter()
    p["get_config"]().use_openmp = False
    real, phantom, dx = plate_lattice(nx, layers)
    h = h_factor * dx

    def array(name, pos, value):
        n = len(pos)
        return p["get_particle_array"](
            name=name,
            x=pos[:, 0],
            y=pos[:, 1],
            h=np.full(n, h),
            m=np.full(n, dx * dx),
            rho=np.ones(n),
            k=np.ones(n),
            cp=np.ones(n),
            T=np.full(n, value),
            aT=np.zeros(n),
        )

    plate, wall = array("plate", real, 1.0), array("wall", phantom, 0.0)
    kernel = p["CubicSpline"](dim=2)
    integ = (p["StaticEulerIntegrator"] if static else p["EulerIntegrator"])(
        plate=p["TemperatureEulerStep"]()
    )
    solver = p["Solver"](dim=2, integrator=integ, kernel=kernel, dt=dt, tf=steps * dt)
    solver.set_parallel_manager(None)  # serial (as Application does without MPI)
    solver.set_max_steps(steps)
    solver.set_disable_output(True)
    solver.set_print_freq(10**9)
    equations = [
        p["Group"](
            equations=[
                p["BrookshawConduction"](
                    dest="plate", sources=["plate", "wall"], eta_factor=eta_factor
                )
            ]
        )
    ]
    nnps = p["LinkedListNNPS"](
        dim=2, particles=[plate, wall], radius_scale=kernel.radius_scale, cache=cache_nnps
    )
    solver.setup(particles=[plate, wall], equations=equations, nnps=nnps, kernel=kernel)
    t1 = time.perf_counter()
    solver.solve(show_progress=False)
    t2 = time.perf_counter()
    if solver.count != steps:
        raise RuntimeError(f"PySPH took {solver.count} steps, expected {steps}")
    x = np.column_stack([plate.x, plate.y]).astype(float)
    # a copy: plate.T is a view of memory PySPH frees with the particle array
    return dict(
        x=x,
        u=np.array(plate.T, dtype=float),
        wall_s=t2 - t1,
        setup_s=t1 - t0,
        t=float(solver.t),
        steps=int(solver.count),
        dt=dt,
        dx=dx,
        nx=nx,
        n_particles=len(real),
        n_phantoms=len(phantom),
        static=static,
        cache_nnps=cache_nnps,
    )


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m analysis.bench.pysph_plate", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--nx", type=int, default=160)
    ap.add_argument("--steps", type=int, default=1000)
    ap.add_argument("--dt", type=float, default=5e-5)
    ap.add_argument(
        "--static",
        action="store_true",
        help="do not rebuild the neighbour lists each step (fixed particles)",
    )
    ap.add_argument("--cache-nnps", action="store_true", help="PySPH's cached neighbour lists")
    ap.add_argument("--full", action="store_true", help="include x and u in the JSON")
    ap.add_argument("--out", help="save x, u and the timings to this .npz")
    args = ap.parse_args(argv)
    try:
        res = run_plate(
            args.nx, args.steps, args.dt, static=args.static, cache_nnps=args.cache_nnps
        )
    except ImportError as exc:
        print(f"skipped: {exc}", file=sys.stderr)
        return 2
    report = {k: v for k, v in res.items() if k not in ("x", "u")}
    report.update(l2_error(res["x"], res["u"], args.steps * args.dt, res["dx"]))
    report["versions"] = pysph_versions()
    if args.out:
        np.savez(
            args.out, x=res["x"], u=res["u"], meta=json.dumps({k: v for k, v in report.items()})
        )
    if args.full:
        report["x"], report["u"] = res["x"].tolist(), res["u"].tolist()
    report["process_s"] = _process_age_s()
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
