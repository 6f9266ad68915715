"""Benchmarks of the SPH solver: ``python -m analysis.bench.cases [--quick]``.

Writes ``results/tables/bench.csv`` (one row per measurement: case, dim, N, kernel,
operator, threads, neighbour_build_s, step_s, pairs, pairs_per_s, bytes_per_pair,
bound_pairs_per_s, wall_s, error, note) and the figures ``bench_scaling`` (time per step
against N), ``bench_roofline`` (pair updates/s against the bytes each moves, under the
measured bandwidth) and ``bench_work_precision`` (error against wall time). Every speed
is a wall-clock figure of this machine, taken in the same run as its baseline, with the
load average of the machine in its note where others may share it; nothing here is
asserted.

The cases come in two parts (``--part``): the threaded ones, which time two threads and
need both cores free, and the serial ones, one process at a time, which the workflow runs
beside its other jobs (rules ``bench_part`` and ``bench``: a core held idle for them cost
the build as much again); ``--merge`` joins the two tables and draws the figures.

Cases:
* ``bandwidth``: a STREAM triad a = b + s c on arrays of 256 MB each (beyond the caches),
  1 and 2 threads, 24 bytes per element counted (STREAM's convention); the bound of each
  stage below is this bandwidth over its bytes per pair update;
* ``scaling``: neighbour build and one explicit stage (one CSR product, ``pairs``
  neighbour-pair updates) against N in 2D and 3D, serial and threaded, on the lattice
  (in the layout ``sph.integrate.sparse.kernel_matrix`` picks); ``scaling_jitter``: the largest 2D
  size on jittered particles (the plain layout); ``layouts``: the largest 2D and 3D
  lattice matrices in the four layouts (plain, lattice, stencil, translation), serial and threaded,
  in alternating trials, a pair update being one stored entry of A (diagonal included),
  each beside its bandwidth bound: bytes per pair = (the layout's arrays + 32 bytes per
  row for b, v read and acc, nxt written) / nnz;
* ``thread_start``: the cost of entering a threaded kernel, from a near-empty system;
* ``fixed_cost``: a whole ``python -m sph run`` of the paper's plate at nx = 40, with a cold
  and a warm numba cache, and the floor of every run (imports and numba's start-up);
* ``run_job``: small runs packed into one workflow job (``analysis.workflow.chunks``) against
  one process per run, whole processes;
* ``plate160``, ``plate320`` (full only): the paper's plate at nx = 160, 1000
  forward-Euler steps of 5e-5, and at nx = 320, 4000 steps of 1.25e-5, whole process,
  serial (NUMBA_NUM_THREADS=1), warm, and the same case in PySPH (serial) where it is
  installed (``pip install -e ".[peers]"``), with both errors; and where our time goes:
  the time loop timed in this process, the start-up (the rest of the whole process) and
  its parts (the floor of any run, the assembly, the spectrum estimate);
* ``work_precision``: L2 error against the exact series and in-process wall time for SPH
  operators, py-pde FD and scikit-fem FEM on the smooth mode and the plate;
* ``implicit``: Crank-Nicolson with few large steps against explicit Heun at dt auto;
* ``large_solve`` (full only): a 2D steady solve and a 3D Crank-Nicolson step at N = 1e6,
  each on a problem with a closed-form solution, and both at smaller N as panels of the
  work-precision figure (error against the time from the assembly to the solution);
* ``slurm_planning`` (full only): Snakemake's dry run of a sweep of 10,000 small runs
  through ``profiles/slurm``, whole process, with the submissions it plans;
* ``moving_stage``, ``moving_loop``, ``moving_tg`` (full only): particles carried by the
  Taylor-Green cells at nx = 160, a stage and the time loop assembled against fused, and
  the whole run against PySPH's (``analysis.bench.moving``, which also runs them alone).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from numba import njit, prange

from analysis.figures import style
from analysis.measure.norms import l2
from sph.discretise.neighbours import neighbour_lists
from sph.integrate import sparse
from sph.integrate.integrators import INTEGRATORS
from sph.method import parse_spec
from sph.problem import catalogue
from sph.problem.lattice import cell_centres
from sph.problem.spec import PROBLEM_KEYS
from sph.solver import build_system

ROOT = Path(__file__).resolve().parents[2]
PLATE = ROOT / "examples" / "paper_2d.yaml"
COLUMNS = [
    "case",
    "dim",
    "N",
    "kernel",
    "operator",
    "threads",
    "neighbour_build_s",
    "step_s",
    "pairs",
    "pairs_per_s",
    "bytes_per_pair",
    "bound_pairs_per_s",
    "wall_s",
    "error",
    "note",
]
VECTOR_BYTES = 32  # per row of a stage pass: b and v read, acc and nxt written (8 B each)
TRIAD_N = 1 << 25  # elements of each triad array: 256 MB, three of them beyond the caches


def _best_of(func, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def _load() -> str:
    """The machine's load average (1 min): others' work beside a timing."""
    return f"load {os.getloadavg()[0]:.1f}"


@njit(cache=True)
def _triad_serial(a, b, c, s):
    for i in range(len(a)):
        a[i] = b[i] + s * c[i]


@njit(cache=True, parallel=True)
def _triad_threaded(a, b, c, s):
    for i in prange(len(a)):
        a[i] = b[i] + s * c[i]


def bandwidth_rows(n: int = TRIAD_N, repeats: int = 5) -> list[dict]:
    """STREAM triad, 1 and 2 threads: bytes/s in ``wall_s``'s place would mislead, so the
    bandwidth is the note's number and ``bound_pairs_per_s`` is left empty here."""
    a, b, c = np.zeros(n), np.ones(n), np.ones(n)
    rows = []
    for threads, triad in ((1, _triad_serial), (2, _triad_threaded)):
        triad(a, b, c, 0.5)
        per = _best_of(lambda: triad(a, b, c, 0.5), repeats)  # noqa: B023
        rows.append(
            dict(
                case="bandwidth",
                dim=0,
                N=n,
                threads=threads,
                step_s=per,
                bytes_per_pair=24.0,
                note=f"triad {24 * n / per / 1e9:.1f} GB/s; {_load()}",
            )
        )
    return rows


def bandwidth(rows: list[dict]) -> dict:
    """Bytes/s of the triad by thread count, from ``bandwidth_rows``."""
    return {r["threads"]: 24 * r["N"] / r["step_s"] for r in rows if r["case"] == "bandwidth"}


def matrix_bytes(matrix, n: int, per: int | None = None) -> float:
    """Bytes a stage pass moves in ``matrix``'s layout per stored entry of A (or per
    ``per`` updates: the neighbour pairs of a scaling row)."""
    return (matrix.nbytes + VECTOR_BYTES * n) / max(matrix.nnz if per is None else per, 1)


def mode_spec(dim: int, nx: int, **method) -> dict:
    spec = dict(
        dim=dim,
        domain=[[0, 1]] * dim,
        diffusivity=1.0,
        initial="*".join(f"sin(pi*{a})" for a in "xyz"[:dim]),
        boundary={"default": {"type": "dirichlet", "value": 0}},
        t_end=1e-3,
        nx=nx,
    )
    spec.update(method)
    return spec


def scaling_rows(
    dim: int, nxs, repeats: int = 5, jitter: float = 0.0, bw: dict | None = None
) -> list[dict]:
    """Neighbour build and per-stage time against N, serial and threaded (case
    ``scaling`` on the lattice, ``scaling_jitter`` on jittered particles)."""
    rows = []
    for nx in nxs:
        spec = parse_spec(mode_spec(dim, nx, jitter=jitter))
        particles, ghosts, system, n_pairs = build_system(spec)
        sources = np.vstack([particles.x, ghosts.x])
        radius = 2.0 * spec.method.h_factor * particles.dx
        build = _best_of(lambda: neighbour_lists(particles.x, sources, radius), 2)
        stepper = INTEGRATORS["euler"].stepper(system, 1e-12)
        per_pair = matrix_bytes(sparse.kernel_matrix(system.A), system.n, n_pairs)
        u = np.prod(np.sin(np.pi * particles.x), axis=1)
        state = {"u": u}

        def advance(steps):
            for _ in range(steps):
                state["u"] = stepper.step(state["u"])

        for threads in (1, 2):
            stepper.use_threads(threads > 1)
            advance(1)  # warm
            steps = max(1, int(2e8 // max(system.A.nnz, 1)))
            per_step = _best_of(lambda: advance(steps), repeats) / steps
            rows.append(
                dict(
                    case="scaling_jitter" if jitter else "scaling",
                    dim=dim,
                    N=len(u),
                    kernel="cubic_spline",
                    operator="gradient",
                    threads=threads,
                    neighbour_build_s=build,
                    step_s=per_step,
                    pairs=n_pairs,
                    pairs_per_s=n_pairs / per_step,
                    bytes_per_pair=per_pair,
                    bound_pairs_per_s=(bw or {}).get(threads, np.nan) / per_pair,
                    note=f"{stepper.layout} layout"
                    + (f", jitter {jitter}" if jitter else "")
                    + f"; {_load()}",
                )
            )
        system = stepper = None  # free the largest arrays before the next size
    return rows


def layout_rows(dim: int, nx: int, bw: dict, trials: int = 3, repeats: int = 3) -> list[dict]:
    """The same stage on one lattice matrix in the four layouts of ``sph.integrate.sparse`` (plain:
    the baseline), serial and threaded, in alternating trials: the ratio holds even
    where the machine's memory bandwidth drifts between runs; each beside its bound
    (``bw``: the triad's bytes/s by thread count)."""
    spec = parse_spec(mode_spec(dim, nx))
    _particles, _ghosts, system, n_pairs = build_system(spec)
    A = system.A
    lattice = sparse.lattice_matrix(A)
    stencil = sparse.stencil_matrix(lattice)
    matrices = {
        "plain": sparse.plain_matrix(A),
        "lattice": lattice,
        "stencil": stencil,
        "translation": sparse.translation_matrix(A),
    }
    matrices = {k: m for k, m in matrices.items() if m is not None}
    v = np.random.default_rng(0).standard_normal(system.n)
    acc, nxt = np.empty(system.n), np.empty(system.n)
    passes = max(3, int(3e8 // A.nnz))
    rows = []
    for trial in range(1, trials + 1):
        for layout, matrix in matrices.items():
            per_pair = matrix_bytes(matrix, system.n)
            for threads in (1, 2):
                kernel = sparse.STAGE[layout, threads > 1]
                args = (*matrix.arrays, system.b, v, v, acc, nxt, 0.1, 0.1, True, True)
                kernel(*args)
                per = _best_of(lambda: [kernel(*args) for _ in range(passes)], repeats) / passes  # noqa: B023
                bound = bw.get(threads, np.nan) / per_pair
                rows.append(
                    dict(
                        case="layouts",
                        dim=dim,
                        N=system.n,
                        kernel="cubic_spline",
                        operator="gradient",
                        threads=threads,
                        step_s=per,
                        pairs=A.nnz,
                        pairs_per_s=A.nnz / per,
                        bytes_per_pair=per_pair,
                        bound_pairs_per_s=bound,
                        note=f"{layout} layout, trial {trial}; {_load()}",
                    )
                )
                print(
                    f"layouts {dim}D N={system.n} {layout:8s} {threads} thread(s): "
                    f"{A.nnz / per:.3g} pair updates/s, bound {bound:.3g} "
                    f"({per_pair:.2f} B/pair); {_load()}",
                    flush=True,
                )
    return rows


def thread_start_rows(repeats: int = 2000) -> list[dict]:
    """Entering a threaded kernel on a 1-row system: the fixed cost threads add per stage."""
    n = 16
    indptr = np.arange(n + 1, dtype=np.int32)
    arrays = (indptr, np.arange(n, dtype=np.uint32), np.ones(n), np.empty(0))
    b, v, acc = np.zeros(n), np.ones(n), np.zeros(n)
    rows = []
    for threads in (1, 2):
        kernel = sparse.STAGE["plain", threads > 1]
        kernel(*arrays, b, v, v, acc, acc, 0.0, 1.0, False, False)
        cost = (
            _best_of(
                lambda: [
                    kernel(*arrays, b, v, v, acc, acc, 0.0, 1.0, False, False)
                    for _ in range(repeats)
                ],
                5,
            )
            / repeats
        )
        rows.append(
            dict(
                case="thread_start",
                dim=0,
                N=n,
                threads=threads,
                step_s=cost,
                note="per call of the stage kernel on 16 rows",
            )
        )
    return rows


def _whole_process(args: list[str], env: dict | None = None) -> float:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "sph", "run", *args, "-q"],
        check=False,
        env={**os.environ, **(env or {})},
        cwd=ROOT,
    )
    return time.perf_counter() - start


FLOOR = "import numpy as np, sph, sph.integrate.sparse as s; s.max_abs(np.zeros(1))"


def fixed_cost_rows(repeats: int = 3) -> list[dict]:
    """Whole-process wall time of the paper's plate (nx = 40): cold and warm numba cache
    (best of ``repeats``); and the floor of any run, a process that imports sph and calls
    one cached kernel (numba initialises its compiler on the first call, cached or not)."""
    with tempfile.TemporaryDirectory() as cache:
        cold = _whole_process([str(PLATE)], {"NUMBA_CACHE_DIR": cache})
        warm = min(_whole_process([str(PLATE)], {"NUMBA_CACHE_DIR": cache}) for _ in range(repeats))
    floors = repeats + 2
    floor = _best_of(
        lambda: subprocess.run([sys.executable, "-c", FLOOR], check=True, cwd=ROOT), floors
    )
    return [
        dict(
            case="fixed_cost",
            dim=0,
            N=0,
            threads=0,
            wall_s=floor,
            note=f"floor: python -c 'import sph' and one cached numba call (best of {floors})",
        ),
        dict(
            case="fixed_cost",
            dim=2,
            N=1600,
            kernel="cubic_spline",
            operator="gradient",
            threads=0,
            wall_s=cold,
            note="python -m sph run examples/paper_2d.yaml, cold cache",
        ),
        dict(
            case="fixed_cost",
            dim=2,
            N=1600,
            kernel="cubic_spline",
            operator="gradient",
            threads=0,
            wall_s=warm,
            note=f"the same, warm cache (best of {repeats})",
        ),
    ]


CHUNK_RUNS = 8  # runs of the run_job case


def run_job_rows(runs: int = CHUNK_RUNS) -> list[dict]:
    """What packing small runs into one job buys: ``runs`` runs of the paper's plate at
    nx = 20 as one chunk job's process (``analysis.workflow.chunks.run_job``, no run
    cache) against one whole ``python -m sph run`` process each, warm numba cache."""
    spec = {**yaml.safe_load(PLATE.read_text()), "nx": 20}
    full = parse_spec(spec).mapping
    code = (
        "import json, sys; from analysis.workflow.chunks import run_job; "
        "raise SystemExit(run_job(json.loads(sys.argv[1]), None))"
    )
    with tempfile.TemporaryDirectory() as base:
        _whole_process([str(PLATE), "--set", "nx=20"])  # warm the cache
        jobs = [
            {
                "study": "bench",
                "run_id": f"r{i}",
                "spec": full,
                "output": f"{base}/r{i}.npz",
                "log": f"{base}/r{i}.log",
            }
            for i in range(runs)
        ]
        started = time.perf_counter()
        subprocess.run([sys.executable, "-c", code, json.dumps(jobs)], check=True, cwd=ROOT)
        chunk = time.perf_counter() - started
        own = sum(_whole_process([str(PLATE), "--set", "nx=20"]) for _ in range(runs))
    row = dict(case="run_job", dim=2, N=400, kernel="cubic_spline", operator="gradient", threads=1)
    return [
        {**row, "wall_s": chunk / runs, "note": f"a run in a chunk job of {runs} (per run)"},
        {
            **row,
            "wall_s": own / runs,
            "note": f"a run in its own process (mean of {runs}); {own / chunk:.1f}x the chunk's",
        },
    ]


LARGE_SIZES = {2: (250, 500, 1000), 3: (25, 50, 100)}  # nx of the large solves: N to 1e6


def steady_spec(nx: int) -> dict:
    """The 2D steady solve: -div grad u = 2 pi^2 sin(pi x) sin(pi y) on the unit square,
    u = 0 on the walls, whose solution is u = sin(pi x) sin(pi y)."""
    return {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": 1.0,
        "initial": 0,
        "t_end": "steady",
        "source": "2*pi**2*sin(pi*x)*sin(pi*y)",
        "nx": nx,
        "operator": "gradient",
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }


def transient_spec(nx: int) -> dict:
    """The 3D Crank-Nicolson run: the sine mode to t = 0.01 in 10 steps of 1e-3, whose
    solution is exp(-3 pi^2 t) sin(pi x) sin(pi y) sin(pi z)."""
    return {
        "dim": 3,
        "domain": [[0, 1]] * 3,
        "diffusivity": 1.0,
        "t_end": 0.01,
        "nx": nx,
        "initial": "sin(pi*x)*sin(pi*y)*sin(pi*z)",
        "operator": "gradient",
        "integrator": "crank_nicolson",
        "dt": 1e-3,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
    }


def large_solve_rows() -> list[dict]:
    """The solves at N up to 1e6 (full only), each on a problem with a closed-form
    solution: a 2D steady state (``steady_spec``) by algebraic multigrid, and a 3D
    Crank-Nicolson run (``transient_spec``) by the iterative path of ``sph.integrate.integrators``.
    Each size gives a ``work_precision`` row (error against wall time from the assembly to
    the solution); the largest also a ``large_solve`` row, timed after the assembly (the
    step: after its solver's set-up, the mean of the steps past the Rannacher start)."""
    from sph.solver import _amg

    rows = []
    for nx in LARGE_SIZES[2]:
        spec = parse_spec(steady_spec(nx))
        (particles, _g, system, pairs), build = _timed(lambda: build_system(spec))  # noqa: B023
        (u, iterations), wall = _timed(lambda: _amg(system.A, system.b))  # noqa: B023
        exact = np.sin(np.pi * particles.x[:, 0]) * np.sin(np.pi * particles.x[:, 1])
        error = l2(u - exact, particles.volume)
        common = dict(
            dim=2,
            N=len(u),
            operator="gradient",
            kernel="cubic_spline",
            threads=1,
            pairs=pairs,
            error=error,
        )
        rows.append(
            dict(
                case="work_precision", **common, wall_s=build + wall, note=f"steady_2d sph nx={nx}"
            )
        )
        if nx == max(LARGE_SIZES[2]):
            rows.append(
                dict(
                    case="large_solve",
                    **common,
                    wall_s=wall,
                    note=f"steady solve, pyamg Ruge-Stuben BiCGStab, {iterations} iterations; "
                    f"assembly {build:.1f} s",
                )
            )
        system = None  # free the largest arrays before the next size
    for nx in LARGE_SIZES[3]:
        spec = parse_spec(transient_spec(nx))
        (particles, _g, system, pairs), build = _timed(lambda: build_system(spec))  # noqa: B023
        dt = spec.method.dt
        stepper, setup = _timed(lambda: INTEGRATORS["crank_nicolson"].stepper(system, dt))  # noqa: B023
        u = spec.problem.initial_values(particles.x)
        steps = round(spec.t_end / dt)
        walls = []
        for _ in range(steps):
            u, wall = _timed(lambda: stepper.step(u))  # noqa: B023
            walls.append(wall)
        exact = np.exp(-3 * np.pi**2 * spec.t_end) * np.prod(np.sin(np.pi * particles.x), axis=1)
        common = dict(
            dim=3,
            N=len(u),
            operator="gradient",
            kernel="cubic_spline",
            threads=1 + sparse.threaded(pairs),
            pairs=pairs,
            error=l2(u - exact, particles.volume),
        )
        rows.append(
            dict(
                case="work_precision",
                **common,
                wall_s=build + setup + sum(walls),
                note=f"crank_nicolson_3d sph nx={nx}",
            )
        )
        if nx == max(LARGE_SIZES[3]):
            per_step = float(np.mean(walls[stepper.STARTUP_STEPS :]))
            rows.append(
                dict(
                    case="large_solve",
                    **common,
                    step_s=per_step,
                    wall_s=per_step,
                    note=f"Crank-Nicolson step, {type(stepper.lu).__name__.strip('_')}, "
                    f"{stepper.lu.iterations[-1]} iterations; assembly {build:.1f} s, "
                    f"solver set-up {setup:.1f} s",
                )
            )
        system = stepper = None
    return rows


PLANNED_RUNS = {
    "nx": list(range(10, 50, 2)),
    "jitter": [round(0.01 * i, 2) for i in range(10)],
    "seed": list(range(50)),
}  # 20 x 10 x 50 = 10,000 small runs


def planning_rows() -> list[dict]:
    """Snakemake's planning of a sweep of 10,000 small runs through ``profiles/slurm``
    (a dry run: the DAG, every run's size estimate, the grouping), whole process, and the
    SLURM submissions it plans: group jobs plus ungrouped jobs. Needs the SLURM executor
    plugin (``pip install -e ".[slurm]"``); without it, no row."""
    import importlib.util
    import re

    if importlib.util.find_spec("snakemake_executor_plugin_slurm") is None:
        return []
    config = yaml.safe_load((ROOT / "tests" / "workflow" / "slurm_config.yaml").read_text())
    config.pop("resources")  # the defaults: chunks of 25 runs
    config["studies"] = {
        "sweep10k": {
            "problem": "slurm_bar",
            "fixed": {"dt": "auto"},
            "sweep": PLANNED_RUNS,
            "plot": {"kind": "none"},
        }
    }
    runs = int(np.prod([len(v) for v in PLANNED_RUNS.values()]))
    with tempfile.TemporaryDirectory() as work:
        (Path(work) / "config").mkdir()
        (Path(work) / "config" / "config.yaml").write_text(yaml.safe_dump(config))
        start = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "snakemake",
                "results/tables/sweep10k.csv",
                "--dry-run",
                "--workflow-profile",
                str(ROOT / "profiles" / "slurm"),
                "--snakefile",
                str(ROOT / "Snakefile"),
                "--directory",
                work,
            ],
            cwd=work,
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
    log = proc.stdout + proc.stderr
    groups = len(re.findall(r"^\[[^\]]*\] Group job ", log, flags=re.M))
    single = len(re.findall(r"^rule (?!all:)\w+:", log, flags=re.M))
    return [
        dict(
            case="slurm_planning",
            dim=1,
            N=runs,
            threads=1,
            wall_s=wall,
            note=f"snakemake --dry-run --workflow-profile profiles/slurm: {groups} group jobs "
            f"+ {single} other jobs = {groups + single} submissions for {runs} runs"
            + ("" if proc.returncode == 0 else f" (exit {proc.returncode})"),
        )
    ]


PLATES = {160: (5e-5, 1000), 320: (1.25e-5, 4000)}  # nx: (dt, steps), t_end = 0.05


def plate_spec(nx: int) -> dict:
    """The PySPH comparison case (``analysis.bench.pysph_plate``): the paper's plate."""
    dt, steps = PLATES[nx]
    return dict(
        yaml.safe_load(PLATE.read_text()),
        nx=nx,
        ghost_layers=3,
        integrator="euler",
        dt=dt,
        t_end=dt * steps,
    )


SERIAL = {"NUMBA_NUM_THREADS": "1"}


def _where_time_goes(spec: dict) -> dict:
    """In this process, serial: the assembly, the spectrum estimate (``sph.integrate.stability``)
    and the time loop of ``spec`` (Euler steps through the stepper the solver uses)."""
    from sph.integrate.stability import spectrum_bounds

    parsed = parse_spec(spec)
    (particles, _g, system, _pairs), build = _timed(lambda: build_system(parsed))
    _, spectrum = _timed(lambda: spectrum_bounds(system.A))
    stepper, setup = _timed(lambda: INTEGRATORS["euler"].stepper(system, spec["dt"]))
    stepper.use_threads(False)
    u = parsed.problem.initial_values(particles.x)
    stepper.step(u.copy())  # warm
    steps = round(spec["t_end"] / spec["dt"])

    def loop():
        w = u.copy()
        for _ in range(steps):
            w = stepper.step(w)
            sparse.max_abs(w)  # as the solver checks each step

    return dict(
        build=build,
        spectrum=spectrum,
        setup=setup,
        loop=_best_of(loop, 2),
        layout=stepper.layout,
        nnz=system.A.nnz,
    )


def plate_rows(nx: int, floor: float | None = None) -> list[dict]:
    """The PySPH comparison at ``nx``: ours as a whole process, serial and warm, then
    PySPH's (serial) where installed, both errors against the exact series; the note of
    ours says where its time goes (``_where_time_goes``; ``floor``: the fixed_cost floor)."""
    from sph.result import Result

    spec = plate_spec(nx)
    case = f"plate{nx}"
    with tempfile.TemporaryDirectory() as tmp:
        spec_path, out = Path(tmp) / f"{case}.yaml", Path(tmp) / "out.npz"
        spec_path.write_text(yaml.safe_dump(spec))
        _whole_process([str(spec_path), "-o", str(out)], SERIAL)  # warm the cache
        wall = min(_whole_process([str(spec_path), "-o", str(out)], SERIAL) for _ in range(3))
        result = Result.load(out)
    from reference import solve

    problem = {k: v for k, v in spec.items() if k in PROBLEM_KEYS}
    exact = solve(problem, result.x, [problem["t_end"]], "analytic").u[0]
    error = l2(result.u - exact, result.volume)
    parts = _where_time_goes(spec)
    start_up = wall - parts["loop"]
    note = (
        f"sph whole process, serial, warm, best of 3; time loop {parts['loop']:.2f} s "
        f"({result.meta['steps']} steps, {parts['layout']} layout, "
        f"{parts['nnz'] * result.meta['steps'] / parts['loop']:.3g} pair updates/s); "
        f"start-up {start_up:.2f} s = {100 * start_up / wall:.0f}% of the process: "
        + (f"floor {floor:.2f} s, " if floor is not None else "")
        + f"assembly {parts['build']:.2f} s, spectrum estimate {parts['spectrum']:.2f} s, "
        f"stepper set-up {parts['setup']:.3f} s; {_load()}"
    )
    rows = [
        dict(
            case=case,
            dim=2,
            N=len(result.u),
            kernel="cubic_spline",
            operator="gradient",
            threads=1,
            pairs=result.meta["n_pairs"],
            step_s=parts["loop"] / result.meta["steps"],
            wall_s=wall,
            error=error,
            note=note,
        )
    ]
    print(f"{case}: sph {wall:.2f} s (error {error:.4g}); {note}", flush=True)
    try:
        import pysph  # noqa: F401
    except ImportError:
        print(f"{case}: PySPH is not installed (pip install -e '.[peers]'); peer row skipped")
        return rows
    dt, steps = PLATES[nx]
    walls, peer = [], None
    for _ in range(2 if nx == min(PLATES) else 1):  # the first run compiles PySPH's kernels
        start = time.perf_counter()
        proc = subprocess.run(
            [
                sys.executable,
                "-m",
                "analysis.bench.pysph_plate",
                "--nx",
                str(nx),
                "--steps",
                str(steps),
                "--dt",
                str(dt),
            ],
            cwd=ROOT,
            capture_output=True,
            text=True,
            check=True,
        )
        walls.append(time.perf_counter() - start)
        peer = json.loads(proc.stdout.strip().splitlines()[-1])
    ratio = walls[-1] / wall
    rows.append(
        dict(
            case=case,
            dim=2,
            N=len(result.u),
            kernel="cubic_spline",
            operator="gradient",
            threads=1,
            wall_s=walls[-1],
            error=peer["l2"],
            step_s=peer["wall_s"] / steps,
            note=f"pysph whole process, serial, warm; time loop {peer['wall_s']:.2f} s, "
            f"set-up {peer['setup_s']:.2f} s; ratio to sph {ratio:.1f}x "
            f"(errors {peer['l2']:.4g} and {error:.4g}); {_load()}",
        )
    )
    print(
        f"{case}: pysph {walls[-1]:.2f} s (error {peer['l2']:.4g}), ratio {ratio:.1f}x", flush=True
    )
    return rows


def _timed(func):
    start = time.perf_counter()
    value = func()
    return value, time.perf_counter() - start


def work_precision_rows(quick: bool) -> list[dict]:
    """Error against wall time: SPH variants at its particles, FD and FEM on a 64^2 lattice."""
    import sph
    from reference import solve

    sizes = (10, 20, 40) if quick else (10, 20, 40, 80, 160)
    rows = []
    for name in ("mode_2d", "paper_2d"):
        problem = catalogue.problem(name)
        t_end = problem["t_end"]
        for operator in ("gradient", "corrected"):
            for nx in sizes:
                spec = {**problem, "nx": nx, "operator": operator, "integrator": "heun"}
                sph.run({**spec, "t_end": t_end / 10})  # compile and warm caches
                result, wall = _timed(lambda: sph.run(spec))
                exact = solve(problem, result.x, [t_end], "analytic").u[0]
                rows.append(
                    dict(
                        case="work_precision",
                        dim=2,
                        N=len(result.u),
                        operator=operator,
                        kernel="cubic_spline",
                        threads=1 + sparse.threaded(result.meta["n_pairs"]),
                        wall_s=wall,
                        error=l2(result.u - exact, result.volume),
                        note=f"{name} sph nx={nx}",
                    )
                )
        points, weight = cell_centres(problem["domain"], (64, 64))
        volume = np.full(len(points), weight)
        exact = solve(problem, points, [t_end], "analytic").u[0]
        for method, option, values in (
            ("fd", "nx", sizes),
            ("fem", "n", tuple(v // 2 for v in sizes)),
        ):
            for value in values:
                sol, wall = _timed(
                    lambda: solve(problem, points, [t_end], method, **{option: value})
                )
                rows.append(
                    dict(
                        case="work_precision",
                        dim=2,
                        N=value**2,
                        operator=method,
                        wall_s=wall,
                        error=l2(sol.u[0] - exact, volume),
                        note=f"{name} {method} {option}={value}",
                    )
                )
    return rows


def implicit_rows(quick: bool) -> list[dict]:
    """Time to solution at equal error: Crank-Nicolson (one factorisation, then a solve and
    a product per step) against Heun at its stable dt, on the smooth mode (corrected)."""
    import sph
    from reference import solve

    problem = catalogue.problem("mode_2d")
    rows = []
    for nx in (40,) if quick else (80, 160):
        base = {**problem, "nx": nx, "operator": "corrected"}
        for label, extra in [("heun, dt auto", {"integrator": "heun"})] + [
            (
                f"crank_nicolson, {n} steps",
                {"integrator": "crank_nicolson", "dt": problem["t_end"] / n},
            )
            for n in (5, 10, 20, 40, 80)
        ]:
            sph.run({**base, **extra, "t_end": problem["t_end"] / 10})
            result, wall = _timed(lambda: sph.run({**base, **extra}))  # noqa: B023 (called at once)
            exact = solve(problem, result.x, [problem["t_end"]], "analytic").u[0]
            rows.append(
                dict(
                    case="implicit",
                    dim=2,
                    N=len(result.u),
                    operator="corrected",
                    kernel="cubic_spline",
                    wall_s=wall,
                    error=l2(result.u - exact, result.volume),
                    note=f"{label}; steps {result.meta['steps']}",
                )
            )
    return rows


def write(rows: list[dict], out: Path) -> pd.DataFrame:
    frame = pd.DataFrame(rows).reindex(columns=COLUMNS)
    out.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(out, index=False)
    return frame


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> None:
    fig.tight_layout()
    for suffix in (".png", ".svg"):  # tight: the legends beside the axes are kept
        fig.savefig(path.with_suffix(suffix), bbox_inches="tight")
    _pyplot().close(fig)


def scaling_figure(frame: pd.DataFrame, path: Path) -> None:
    _save(scaling_plot(frame), path)


def scaling_plot(frame: pd.DataFrame):
    """Time per explicit stage against N, a line per dimension and thread count."""
    fig, ax = _pyplot().subplots(figsize=(6, 4))
    scaling = frame[frame.case == "scaling"]
    # colour: the operator, marker: the kernel (as in every figure); linestyle: the
    # threads; open markers: 3D
    for (dim, threads, operator, kernel), group in scaling.groupby(
        ["dim", "threads", "operator", "kernel"], dropna=False
    ):
        slope = np.polyfit(np.log(group.N), np.log(group.step_s), 1)[0]
        ax.loglog(
            group.N,
            group.step_s,
            color=style.operator_colour(operator),
            marker=style.kernel_marker(kernel),
            linestyle=style.linestyle(int(threads) - 1),
            fillstyle="full" if dim == 2 else "none",
            label=f"{int(dim)}D, {style.threads_label(threads)}, slope {slope:.2f}",
        )
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per explicit stage [s]")
    ax.set_title("SPH step cost (gradient, cubic spline, h = 1.2 dx)")
    ax.legend()
    return fig


LAYOUT_COLOURS = {
    "plain": "tab:grey",
    "lattice": "tab:blue",
    "stencil": "tab:red",
    "translation": "tab:purple",
}


def roofline_plot(frame: pd.DataFrame):
    """Pair updates/s against bytes moved per pair update (a roofline in bytes: the
    bandwidth ceiling is the line bandwidth / bytes), the triad's ceilings of 1 and 2
    threads (the first and the last triad of the run: the spread is the drift) and each
    layout's best trial (2D filled, 3D open; serial circles, threaded squares), with the
    jittered lattice's stage (plain layout)."""
    fig, ax = _pyplot().subplots(figsize=(6.5, 4.5))
    triads = frame[frame.case == "bandwidth"]
    x = np.geomspace(0.5, 30, 50)
    for threads, group in triads.groupby("threads"):
        rates = 24 * group.N / group.step_s
        ax.fill_between(
            x,
            rates.min() / x,
            rates.max() / x,
            color="k",
            alpha=0.12 if threads == 1 else 0.25,
            lw=0,
        )
        ax.plot(
            x,
            rates.max() / x,
            color="k",
            linestyle=style.linestyle(int(threads) - 1),
            lw=1,
            label=f"triad bound, {style.threads_label(threads)}: {rates.max() / 1e9:.1f} GB/s",
        )
    layouts = frame[frame.case == "layouts"].assign(layout=lambda f: f.note.str.split().str[0])
    best = layouts.loc[layouts.groupby(["dim", "layout", "threads"]).pairs_per_s.idxmax()]
    for _, row in best.iterrows():
        ax.loglog(
            row.bytes_per_pair,
            row.pairs_per_s,
            marker="o" if row.threads == 1 else "s",
            color=LAYOUT_COLOURS.get(row.layout, "k"),
            fillstyle="full" if row.dim == 2 else "none",
            linestyle="none",
            label=f"{row.layout}, {int(row.dim)}D, {style.threads_label(row.threads)}",
        )
    for _, row in frame[frame.case == "scaling_jitter"].iterrows():
        ax.loglog(
            row.bytes_per_pair,
            row.pairs_per_s,
            marker="^" if row.threads == 1 else "v",
            color="tab:green",
            linestyle="none",
            label=f"jittered, plain, {style.threads_label(row.threads)}",
        )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("bytes moved per pair update (matrix + vectors)")
    ax.set_ylabel("pair updates / s")
    ax.set_title("Stage kernels against the measured bandwidth")
    ax.grid(True, which="both", alpha=0.25)
    ax.legend(fontsize=style.SMALL, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    return fig


def _resolution(note: str) -> str:
    """The resolution of a work-precision row from its note ('mode_2d sph nx=40' -> 'nx=40')."""
    last = str(note).split()[-1] if isinstance(note, str) and note.split() else ""
    return last if "=" in last else ""


def work_precision_label(method: str, kernel, threads) -> str:
    """'sph gradient, cubic_spline, 1 thread'; a reference method by its name."""
    if method in style.reference_names():
        return method
    parts = [f"sph {method}", str(kernel)] + (
        [style.threads_label(threads)] if style.threads_label(threads) else []
    )
    return ", ".join(parts)


def work_precision_figure(frame: pd.DataFrame, path: Path) -> None:
    fig = work_precision_plot(frame)
    for suffix in (".png", ".svg"):  # tight: the legend beside the panels is kept
        fig.savefig(path.with_suffix(suffix), bbox_inches="tight")
    _pyplot().close(fig)


def work_precision_plot(frame: pd.DataFrame):
    """Error against wall time per method, each point labelled with its resolution (nx for
    SPH and FD, n for FEM): a line joins a method's points in the order of resolution, so
    where a larger run was not slower (fixed costs dominate the small runs) it turns back,
    and the labels show which way it goes."""
    data = frame[frame.case == "work_precision"]
    problems = sorted({note.split()[0] for note in data.note})
    fig, axes = _pyplot().subplots(
        1, len(problems), figsize=(4.2 * len(problems), 3.6), squeeze=False
    )
    handles = {}
    for ax, problem in zip(axes[0], problems):
        rows = data[data.note.str.startswith(problem + " ")]
        methods = sorted(rows.operator.unique(), key=style.colour_rank)
        for method in methods:
            group = rows[rows.operator == method]
            kernel = group.kernel.iloc[0]
            colour = style.operator_colour(method)
            label = work_precision_label(method, kernel, group.threads.iloc[0])
            (line,) = ax.loglog(
                group.wall_s,
                group.error,
                "-",
                color=colour,
                marker=style.kernel_marker(kernel),
                label=label,
            )
            handles.setdefault(label, line)
            for wall, error, note in zip(group.wall_s, group.error, group.note):
                ax.annotate(
                    _resolution(note),
                    (wall, error),
                    xytext=(4, 3),
                    textcoords="offset points",
                    fontsize=style.SMALL,
                    color=colour,
                )
        ax.set_title(problem)
        ax.set_xlabel("wall time [s]")
        ax.set_ylabel("L2 error against the exact solution at t_end")
        ax.grid(True, which="both", alpha=0.25)
        ax.margins(0.08)
    fig.tight_layout()
    for ax in axes[0]:
        style.readable_log(ax.xaxis, ax.get_xlim())
        style.readable_log(ax.yaxis, ax.get_ylim())
    fig.legend(
        list(handles.values()),
        list(handles),
        loc="upper left",
        bbox_to_anchor=(1.0, 0.95),
        fontsize=style.SMALL,
        title="method (points: resolution)",
        title_fontsize=style.SMALL,
    )
    return fig


def threaded_rows(quick: bool) -> list[dict]:
    """The cases that time two threads (and one beside them): the bandwidth, the stage
    kernels and the large solves. Nothing else may run beside them."""
    sizes2 = (32, 100, 316) if quick else (32, 100, 316, 1000)
    sizes3 = (10, 22) if quick else (10, 22, 46, 100)
    trials = 1 if quick else 3  # quick: one trial of the layouts (the workflow's default)
    rows = bandwidth_rows()
    bw = bandwidth(rows)
    rows += thread_start_rows() + scaling_rows(2, sizes2, bw=bw) + scaling_rows(3, sizes3, bw=bw)
    rows += scaling_rows(2, sizes2[-1:], jitter=0.1, bw=bw)
    rows += layout_rows(2, sizes2[-1], bw, trials) + layout_rows(3, sizes3[-1], bw, trials)
    rows += bandwidth_rows()
    return rows + ([] if quick else large_solve_rows())


def serial_rows(quick: bool) -> list[dict]:
    """The cases of one process at a time, each serial: start-up, the run jobs, the
    work-precision and implicit comparisons, the nonlinear steady solve beside the linear
    one (``analysis.bench.nonlinear``), and (full) PySPH and the SLURM planning."""
    jobs, warm_repeats = (3, 1) if quick else (CHUNK_RUNS, 3)
    fixed = fixed_cost_rows(warm_repeats)
    rows = fixed + run_job_rows(jobs) + work_precision_rows(quick) + implicit_rows(quick)
    from analysis.bench.nonlinear import nonlinear_rows

    rows += nonlinear_rows(quick)
    if not quick:
        rows += plate_rows(160, fixed[0]["wall_s"]) + plate_rows(320, fixed[0]["wall_s"])
        rows += planning_rows()
        from analysis.bench.moving import moving_rows

        rows += moving_rows(quick=False)
    return rows


def draw(frame: pd.DataFrame, figures: Path) -> None:
    """The three bench figures of a bench table."""
    figures.mkdir(parents=True, exist_ok=True)
    scaling_figure(frame, figures / "bench_scaling")
    _save(roofline_plot(frame), figures / "bench_roofline")
    work_precision_figure(frame, figures / "bench_work_precision")


PARTS = {"threaded": threaded_rows, "serial": serial_rows}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m analysis.bench.cases",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="small sizes only (about a minute)")
    parser.add_argument(
        "--part",
        choices=["all", *PARTS],
        default="all",
        help="only the threaded cases (two cores free) or only the serial "
        "ones, a table without figures; `--merge` joins them",
    )
    parser.add_argument(
        "--merge",
        nargs="+",
        metavar="CSV",
        help="join these parts' tables into --out and draw the figures",
    )
    parser.add_argument("--out", default=str(ROOT / "results" / "tables" / "bench.csv"))
    parser.add_argument("--figures", default=str(ROOT / "results" / "figures"))
    args = parser.parse_args(argv)
    if args.merge:
        rows = pd.concat([pd.read_csv(part) for part in args.merge]).to_dict("records")
    else:
        rows = [
            row
            for name, part in PARTS.items()
            if args.part in ("all", name)
            for row in part(args.quick)
        ]
    frame = write(rows, Path(args.out))
    if args.part == "all":
        draw(frame, Path(args.figures))
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(
            frame.drop(columns=["kernel"]).to_string(index=False, float_format=lambda v: f"{v:.4g}")
        )
    return 0
