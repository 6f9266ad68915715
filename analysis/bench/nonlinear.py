"""The nonlinear steady solve beside the linear one of the same size:
``python -m analysis.bench.nonlinear [--quick] [--out CSV]``.

The 2D slab on the unit square, x- held at 0 and x+ at 1, y insulated, steady, the
gradient operator, cubic spline, h = 1.2 dx, at nx = 316 (99,856 particles; ``--quick``:
nx = 100, 10,000): once with k = 1 (the linear solve, one system) and with k = 1 + 2 T by
Newton's method (``sph.nonlinear.run``), by the harmonic and by the kirchhoff pair rule.
Each is one ``sph.run`` in this process after a warm-up run of the same size that
compiles; its wall time is ``meta["wall_s"]`` (building the particles, the pairs, each
Newton step's assembly and solve: BiCGStab with algebraic multigrid above 50,000
particles, SuperLU below), its error the max against the closed form (the linear profile;
for k(T) the Kirchhoff transform's). A ``nonlinear_steady`` row per run, the note giving
the Newton iterations, the ratio of its wall time to the linear run's in the same process
and the machine's load; nothing here is asserted.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pandas as pd

import reference
import sph
from analysis.bench.cases import _load

ROOT = Path(__file__).resolve().parents[2]
RUNS = (("linear", "1", "harmonic"), ("harmonic", "1 + 2*T", "harmonic"))
RUNS += (("kirchhoff", "1 + 2*T", "kirchhoff"),)


def slab(nx: int, conductivity: str, rule: str) -> dict:
    """The benchmark's run (module docstring)."""
    return {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": conductivity,
        "initial": 0,
        "boundary": {
            "x-": {"type": "dirichlet", "value": 0},
            "x+": {"type": "dirichlet", "value": 1},
            "default": {"type": "neumann", "flux": 0},
        },
        "t_end": "steady",
        "nx": nx,
        "operator": "gradient",
        "pair_conductivity": rule,
    }


def nonlinear_rows(quick: bool) -> list[dict]:
    """A row per run of the module docstring, printed as it is measured."""
    nx = 100 if quick else 316
    sph.run(slab(nx, "1 + 2*T", "harmonic"))  # compiles and warms the caches
    rows, linear = [], None
    for name, conductivity, rule in RUNS:
        spec = slab(nx, conductivity, rule)
        result = sph.run(spec)
        wall = float(result.meta["wall_s"])
        linear = wall if linear is None else linear
        problem = {
            k: v for k, v in spec.items() if k not in ("nx", "operator", "pair_conductivity")
        }
        exact = reference.solve(problem, result.x, None, "kirchhoff").u[0]
        iterations = result.meta.get("iterations")
        row = dict(
            case="nonlinear_steady",
            dim=2,
            N=len(result.u),
            kernel="cubic_spline",
            operator="gradient",
            threads=1,
            wall_s=wall,
            error=float(np.abs(result.u - exact).max()),
            note=f"{name}: k = {conductivity}"
            + (f", {iterations} Newton iterations" if iterations else ", one linear solve")
            + f"; {wall / linear:.2f} x the linear run; {_load()}",
        )
        print(row, flush=True)
        rows.append(row)
    return rows


def main(argv=None) -> int:
    from analysis.bench.cases import write

    parser = argparse.ArgumentParser(
        prog="python -m analysis.bench.nonlinear",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--quick", action="store_true", help="nx = 100")
    parser.add_argument("--out", default=str(ROOT / "results" / "tables" / "bench_nonlinear.csv"))
    args = parser.parse_args(argv)
    frame = write(nonlinear_rows(args.quick), Path(args.out))
    with pd.option_context("display.width", 200, "display.max_colwidth", 120):
        print(frame[["N", "wall_s", "error", "note"]].to_string(index=False))
    print(f"written: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
