"""The solver's compiled functions, compiled (or loaded from numba's cache) by one job
before the jobs that run the solver, so that two jobs side by side do not compile the
same functions twice on a cold cache.

Tiny runs reach the common paths: every registered operator in 1D to 3D, every kernel,
the phantom and wall treatments of a box, and a disk's mirror and wall ghosts on relaxed
particles; the stage and rate kernels of every sparse layout, which such runs do not all
reach, are called directly (``sph.integrate.sparse.load_serial_kernels``).
"""

from __future__ import annotations

import logging
import time

import sph
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.integrate.sparse import load_serial_kernels
from sph.problem.catalogue import problem


def compile_specs() -> list[dict]:
    """The tiny runs that compile the common paths (a few steps each)."""
    base = {"t_end": 2e-4, "dt": 1e-4, "integrator": "euler"}
    specs = []
    for name in ("paper_1d", "paper_2d", "cube_3d"):
        for operator in OPERATORS:
            specs.append({**problem(name), "nx": 8, "operator": operator, **base})
    for kernel in KERNELS:
        specs.append({**problem("paper_2d"), "nx": 8, "kernel": kernel, **base})
    for ghosts in ("mirror", "wall"):
        specs.append(
            {
                **problem("disk_mode"),
                "nx": 12,
                "operator": "corrected",
                "ghosts": ghosts,
                "particles": "relaxed",
                **base,
            }
        )
    return specs


def compile_solver(log: logging.Logger) -> None:
    """Run ``compile_specs`` and load every layout's kernels; a run that fails only leaves
    its functions to the first job that needs them."""
    started = time.perf_counter()
    load_serial_kernels()
    specs = compile_specs()
    for spec in specs:
        try:
            sph.run(spec)
        except Exception as err:  # noqa: BLE001 (a warm-up failure is not the workflow's)
            log.warning("compile run %r: %s", spec.get("description", ""), err)
    log.info("%d compile runs in %.1f s", len(specs), time.perf_counter() - started)
