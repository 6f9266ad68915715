"""Benchmarks of the SPH solver: ``python -m analysis.bench [--quick]``.

Writes ``results/tables/bench.csv`` (one row per measurement: case, dim, N, kernel,
operator, threads, neighbour_build_s, step_s, pairs, pairs_per_s, wall_s, error, note)
and the figure ``bench_scaling`` (time per step against N). Every speed is a wall-clock figure of this machine, taken in
the same run as its baseline; nothing here is asserted.

Cases:
* ``scaling``: neighbour build and one explicit stage (one CSR product, ``pairs``
  neighbour-pair updates) against N in 2D and 3D, serial and threaded;
* ``thread_start``: the cost of entering a threaded kernel, from a near-empty system;
* ``fixed_cost``: a whole ``python -m sph run`` of the paper's plate at nx = 40, with a cold
  and a warm numba cache;
* ``plate160``: the paper's plate at nx = 160, 1000 forward-Euler steps, whole process,
  and the same case in PySPH where it is installed (``pip install -e ".[peers]"``).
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

from sph import sparse
from sph.integrators import INTEGRATORS
from sph.neighbours import neighbour_lists
from sph.solver import build_system
from sph.spec import parse_spec

ROOT = Path(__file__).resolve().parent.parent
PLATE = ROOT / "examples" / "paper_2d.yaml"
COLUMNS = ["case", "dim", "N", "kernel", "operator", "threads", "neighbour_build_s", "step_s",
           "pairs", "pairs_per_s", "wall_s", "error", "note"]


def _best_of(func, repeats: int) -> float:
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        func()
        best = min(best, time.perf_counter() - start)
    return best


def mode_spec(dim: int, nx: int, **method) -> dict:
    spec = dict(dim=dim, domain=[[0, 1]] * dim, diffusivity=1.0,
                initial="*".join(f"sin(pi*{a})" for a in "xyz"[:dim]),
                boundary={"default": {"type": "dirichlet", "value": 0}}, t_end=1e-3, nx=nx)
    spec.update(method)
    return spec


def scaling_rows(dim: int, nxs, repeats: int = 5) -> list[dict]:
    """Neighbour build and per-stage time against N, serial and threaded."""
    rows = []
    for nx in nxs:
        spec = parse_spec(mode_spec(dim, nx))
        particles, ghosts, system, n_pairs = build_system(spec)
        sources = np.vstack([particles.x, ghosts.x])
        radius = 2.0 * spec.method.h_factor * particles.dx
        build = _best_of(lambda: neighbour_lists(particles.x, sources, radius), 2)
        stepper = INTEGRATORS["euler"].stepper(system, 1e-12)
        u = np.prod(np.sin(np.pi * particles.x), axis=1)
        for threads in (1, 2):
            stepper._stage = sparse.STAGE[threads > 1]
            stepper.step(u)  # warm
            steps = max(1, int(2e8 // max(system.A.nnz, 1)))
            per_step = _best_of(lambda: [stepper.step(u) for _ in range(steps)], repeats) / steps
            rows.append(dict(case="scaling", dim=dim, N=len(u), kernel="cubic_spline",
                             operator="gradient", threads=threads, neighbour_build_s=build,
                             step_s=per_step, pairs=n_pairs, pairs_per_s=n_pairs / per_step))
        del system, stepper
    return rows


def thread_start_rows(repeats: int = 2000) -> list[dict]:
    """Entering a threaded kernel on a 1-row system: the fixed cost threads add per stage."""
    n = 16
    indptr = np.arange(n + 1, dtype=np.int32)
    indices, data = np.arange(n, dtype=np.uint32), np.ones(n)
    b, v, acc = np.zeros(n), np.ones(n), np.zeros(n)
    rows = []
    for threads in (1, 2):
        kernel = sparse.STAGE[threads > 1]
        kernel(indptr, indices, data, b, v, v, acc, acc, 0.0, 1.0, False)
        cost = _best_of(lambda: [kernel(indptr, indices, data, b, v, v, acc, acc, 0.0, 1.0, False)
                                 for _ in range(repeats)], 5) / repeats
        rows.append(dict(case="thread_start", dim=0, N=n, threads=threads, step_s=cost,
                         note="per call of the stage kernel on 16 rows"))
    return rows


def _whole_process(args: list[str], env: dict | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "sph", "run", *args, "-q"], check=False,
                   env={**os.environ, **(env or {})}, cwd=ROOT)
    return time.perf_counter() - start


def fixed_cost_rows() -> list[dict]:
    """Whole-process wall time of the paper's plate (nx = 40): cold and warm numba cache."""
    with tempfile.TemporaryDirectory() as cache:
        cold = _whole_process([str(PLATE)], {"NUMBA_CACHE_DIR": cache})
        warm = min(_whole_process([str(PLATE)], {"NUMBA_CACHE_DIR": cache}) for _ in range(3))
    return [dict(case="fixed_cost", dim=2, N=1600, kernel="cubic_spline", operator="gradient",
                 threads=0, wall_s=cold, note="python -m sph run examples/paper_2d.yaml, cold cache"),
            dict(case="fixed_cost", dim=2, N=1600, kernel="cubic_spline", operator="gradient",
                 threads=0, wall_s=warm, note="the same, warm cache (best of 3)")]


def plate_exact(x: np.ndarray, t: float, modes: int = 401) -> np.ndarray:
    """u = sum_{m,n odd} 16 / (pi^2 m n) sin(m pi x / 2) sin(n pi y / 2) e^{-(m^2+n^2) pi^2 t / 4}."""
    m = np.arange(1, modes + 1, 2)
    sx = np.sin(np.outer(x[:, 0], m) * np.pi / 2) / m
    sy = np.sin(np.outer(x[:, 1], m) * np.pi / 2) / m
    decay = np.exp(-np.add.outer(m ** 2, m ** 2) * np.pi ** 2 * t / 4)
    return 16 / np.pi ** 2 * np.einsum("im,mn,in->i", sx, decay, sy)


PLATE160 = dict(yaml.safe_load(PLATE.read_text()), nx=160, ghost_layers=3, integrator="euler")


def plate160_rows() -> list[dict]:
    """The PySPH comparison case: ours as a whole process, then PySPH's where installed."""
    from sph.result import Result

    with tempfile.TemporaryDirectory() as tmp:
        spec_path, out = Path(tmp) / "plate160.yaml", Path(tmp) / "out.npz"
        spec_path.write_text(yaml.safe_dump(PLATE160))
        _whole_process([str(spec_path), "-o", str(out)])  # warm the cache
        wall = min(_whole_process([str(spec_path), "-o", str(out)]) for _ in range(3))
        result = Result.load(out)
    error = float(np.sqrt(np.sum(result.volume * (result.u - plate_exact(result.x, 0.05)) ** 2)))
    rows = [dict(case="plate160", dim=2, N=len(result.u), kernel="cubic_spline", operator="gradient",
                 threads=1 + sparse.threaded(result.meta["n_pairs"]), pairs=result.meta["n_pairs"],
                 wall_s=wall, error=error, note="sph whole process, warm, best of 3")]
    try:
        import pysph  # noqa: F401
    except ImportError:
        print("plate160: PySPH is not installed (pip install -e '.[peers]'); peer row skipped")
        return rows
    walls = []
    for _ in range(2):  # the first run compiles PySPH's kernels
        start = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "analysis.peers.pysph_plate"], cwd=ROOT,
                              capture_output=True, text=True, check=True)
        walls.append(time.perf_counter() - start)
    peer = json.loads(proc.stdout.strip().splitlines()[-1])
    rows.append(dict(case="plate160", dim=2, N=len(result.u), kernel="cubic_spline",
                     operator="gradient", threads=1, wall_s=walls[-1], error=peer.get("error"),
                     note=f"pysph whole process, warm; ratio to sph {walls[-1] / wall:.1f}x"))
    return rows


def write(rows: list[dict], out: Path) -> pd.DataFrame:
    frame = pd.DataFrame(rows).reindex(columns=COLUMNS)
    out.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(out, index=False)
    return frame


def scaling_figure(frame: pd.DataFrame, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    scaling = frame[frame.case == "scaling"]
    for (dim, threads), group in scaling.groupby(["dim", "threads"]):
        slope = np.polyfit(np.log(group.N), np.log(group.step_s), 1)[0]
        ax.loglog(group.N, group.step_s, "o-", label=f"{dim}D, {threads} thread(s), slope {slope:.2f}")
    ax.set_xlabel("particles N")
    ax.set_ylabel("time per explicit stage [s]")
    ax.set_title("SPH step cost (gradient, cubic spline, h = 1.2 dx)")
    ax.legend()
    fig.tight_layout()
    for suffix in (".png", ".svg"):
        fig.savefig(path.with_suffix(suffix))
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m analysis.bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="small sizes only (about a minute)")
    parser.add_argument("--out", default=str(ROOT / "results" / "tables" / "bench.csv"))
    parser.add_argument("--figures", default=str(ROOT / "results" / "figures"))
    args = parser.parse_args(argv)
    sizes2 = (32, 100, 316) if args.quick else (32, 100, 316, 1000)
    sizes3 = (10, 22) if args.quick else (10, 22, 46, 100)
    rows = thread_start_rows() + scaling_rows(2, sizes2) + scaling_rows(3, sizes3)
    rows += fixed_cost_rows()
    if not args.quick:
        rows += plate160_rows()
    frame = write(rows, Path(args.out))
    figures = Path(args.figures)
    figures.mkdir(parents=True, exist_ok=True)
    scaling_figure(frame, figures / "bench_scaling")
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(frame.drop(columns=["kernel"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
