"""One SPH run from Python, checked against the exact solution.

    python examples/run_from_python.py [OUT.npz]

The smooth mode u0 = sin(pi x) sin(pi y) on the unit square, u = 0 on the walls and
diffusivity 1, decays as exp(-2 pi^2 t) u0. The script sizes the run (``sph.estimate``),
runs it (``sph.run``), compares it with the exact Fourier solution (``reference.solve``)
in the volume-weighted norms of ``analysis.measure.norms`` and saves the result (an .npz that
``sph.Result.load`` reads back) to OUT.npz, or to a temporary folder.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import reference
import sph
from analysis.measure.norms import error_norms

# Problem keys (docs/run-spec.md): what is solved. reference.solve takes these alone.
PROBLEM = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1.0,
    "initial": "sin(pi*x)*sin(pi*y)",
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 0.05,
}

# Method keys: how SPH solves it. Every one has a default; these are spelled out.
METHOD = {
    "nx": 20,
    "kernel": "cubic_spline",
    "h_factor": 1.2,
    "operator": "corrected",
    "ghosts": "mirror",
    "integrator": "heun",
    "dt": "auto",
}


def main(out: str | Path | None = None, **method) -> dict:
    """Run the mode with METHOD (overridden by ``method``), print and return the numbers."""
    spec = {**PROBLEM, **METHOD, **method}

    size = sph.estimate(spec)  # closed forms on the lattice: nothing is built yet
    print(
        f"particles {size.n_particles}, ghosts {size.n_ghosts}, pairs {size.n_pairs}, "
        f"dt limit >= {size.dt_limit:.3g}, at most {size.steps} steps"
    )

    result = sph.run(spec, progress=False)
    meta = result.meta
    print(
        f"status {result.status}: dt {meta['dt']:.3g} (limit {meta['dt_limit']:.3g}), "
        f"{meta['steps']} steps in {meta['wall_s']:.2f} s"
    )

    t_end = PROBLEM["t_end"]
    exact = reference.solve(PROBLEM, result.x, [t_end], "analytic").u[-1]
    norms = error_norms(result.u, exact, result.volume)
    print(
        f"{spec['operator']} at nx = {spec['nx']}: l2_rel = {norms['l2_rel']:.3e}, "
        f"linf = {norms['linf']:.3e} at t = {t_end}"
    )

    if out is None:
        out = Path(tempfile.mkdtemp(prefix="sph-example-")) / "mode_2d.npz"
    path = result.save(out)
    print(f"saved {path}")
    return {
        "status": result.status,
        "path": Path(path),
        "n_particles": size.n_particles,
        "n_pairs": size.n_pairs,
        "steps": result.meta["steps"],
        **norms,
    }


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else None)
