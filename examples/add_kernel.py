"""Register a new smoothing kernel and run with it.

    python examples/add_kernel.py

A kernel is a radial profile ``f(q, dim) -> (f, df/dq, Laplacian)`` on 0 <= q < support
(q = r / h), with Laplacian = f'' + (dim - 1) / q f'. The package scales it to
W(r, h) = sigma_d / h^dim f(r / h) and derives sigma_d itself, by quadrature, so that W
integrates to 1: the profile need not be normalised. Registering it is the only edit a
kernel needs; from then on ``kernel: lucy_quartic`` is valid in a spec in this process.

The kernel here is Lucy's (1977) quartic, f = (1 + 3q/2) (1 - q/2)^3 on [0, 2], whose
sigma_d is known in closed form (5/8, 5/(4 pi), 105/(128 pi) in 1, 2, 3D) to check against.
With the corrected operator the error falls as nx^-2, with this kernel as with the cubic
spline; the gradient (Brookshaw) form has a lattice bias that depends on the kernel and
h / dx and does not fall as nx grows.
"""

from __future__ import annotations

import numpy as np

import reference
import sph
from analysis.measure.norms import error_norms
from sph.discretise.kernels import KERNELS

NAME = "lucy_quartic"
SIGMA_EXACT = {1: 5 / 8, 2: 5 / (4 * np.pi), 3: 105 / (128 * np.pi)}

PROBLEM = {
    "dim": 1,
    "domain": [[0, 1]],
    "diffusivity": 0.1,
    "initial": "sin(pi*x)",
    "boundary": {"default": {"type": "dirichlet", "value": 0}},
    "t_end": 0.5,
}


# Registering at import: a second registration of the same name is an error, and
# KERNELS.remove(NAME) undoes it (the test does).
@KERNELS.register(NAME, support=2.0)
def lucy_quartic(q, dim):
    """Lucy's quartic (Lucy 1977): f = (1 + 3q/2) (1 - q/2)^3 on [0, 2].

    f' = -3 q (1 - q/2)^2 and f'' = 3 (1 - q/2) (3q/2 - 1). Since f' / q = -3 (1 - q/2)^2
    is regular, the Laplacian needs no special case at q = 0.
    """
    s = 1.0 - q / 2
    f = (1 + 1.5 * q) * s**3
    df = -3 * q * s**2
    d2f = 3 * s * (1.5 * q - 1)
    df_over_q = -3 * s**2
    return f, df, d2f + (dim - 1) * df_over_q


def integral_of_w(dim: int, h: float = 0.3) -> float:
    """int W(|x|, h) dx over the kernel's support, by the midpoint rule on a lattice."""
    n = {1: 2000, 2: 400, 3: 100}[dim]
    reach = KERNELS[NAME].support * h
    dx = 2 * reach / n
    axis = -reach + (np.arange(n) + 0.5) * dx
    grid = np.meshgrid(*[axis] * dim, indexing="ij")
    r = np.sqrt(sum(g**2 for g in grid))
    return float(KERNELS[NAME].w(r, h, dim).sum() * dx**dim)


def error(nx: int, operator: str, kernel: str = NAME) -> dict:
    spec = {**PROBLEM, "nx": nx, "kernel": kernel, "operator": operator}
    result = sph.run(spec, progress=False)
    exact = reference.solve(PROBLEM, result.x, [PROBLEM["t_end"]], "analytic").u[-1]
    return {"status": result.status, **error_norms(result.u, exact, result.volume)}


def main(
    resolutions=(20, 40), operators=("corrected", "gradient"), kernels=(NAME, "cubic_spline")
) -> dict:
    """Check the normalisation, then the 1D sine mode with the new kernel and a built-in one."""
    kernel = KERNELS[NAME]
    print(f"{kernel.name}: {kernel.description}")
    out = {"sigma": {}, "integral": {}, "runs": {}}
    for dim in (1, 2, 3):
        out["sigma"][dim] = kernel.sigma(dim)
        out["integral"][dim] = integral_of_w(dim)
        print(
            f"  {dim}D: sigma = {kernel.sigma(dim):.10f} (closed form {SIGMA_EXACT[dim]:.10f}), "
            f"int W = {out['integral'][dim]:.6f}"
        )
    print(f"1D sine mode, l2_rel at t = {PROBLEM['t_end']}:")
    for operator in operators:
        for name in kernels:
            runs = {nx: error(nx, operator, name) for nx in resolutions}
            out["runs"].update({(operator, name, nx): run for nx, run in runs.items()})
            print(
                f"  {operator:>9} {name:>13}: "
                + ", ".join(
                    f"nx = {nx} {run['l2_rel']:.2e} ({run['status']})" for nx, run in runs.items()
                )
            )
    return out


if __name__ == "__main__":
    main()
