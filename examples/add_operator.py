"""Register a new conduction operator and compare it with a built-in one.

    python examples/add_operator.py

An operator is a function ``weights(p: Pairs) -> (w, diag)`` of the fixed pair geometry:
du_i/dt = diag_i u_i + sum_j w_ij u_j, with one w_ij per pair (i = p.row[k] a real
particle, j = p.col[k] a real or ghost particle). The solver folds the ghosts into the
real particles, assembles the sparse matrix once and steps it. The flags say what a user
must know to choose it: ``constant_conductivity`` (it discretises k Laplacian(u), so it
refuses a varying k) and ``conservative`` (antisymmetric pair fluxes: heat is conserved).

The operator here is the gradient (Brookshaw 1985) form of the built-in ``gradient``,
with eta = 0.01 h instead of 0.1 h. eta keeps r^2 + eta^2 away from 0 for close pairs,
but as it scales with h it also shrinks every weight by r^2 / (r^2 + eta^2), 1.4 % for
the nearest neighbours at eta = 0.1 h, h = 1.2 dx: a bias of the diffusivity that
refinement does not remove. With eta = 0.01 h the error on the mode at nx = 20 drops
from 2.5e-2 to 1.5e-2; both forms conserve heat to round-off.
"""

from __future__ import annotations

import reference
import sph
from analysis.measure.norms import error_norms, heat
from sph.discretise.operators import OPERATORS, Pairs
from sph.problem import catalogue

NAME = "brookshaw_eta001"

MODE = catalogue.problem("mode_2d")  # the smooth mode, exact solution exp(-2 pi^2 t) u0
INSULATED = {  # no heat crosses the walls: sum V u must stay put
    **MODE,
    "initial": "1 + cos(pi*x)*cos(pi*y)",
    "boundary": {"default": {"type": "neumann", "flux": 0}},
    "output_times": [0],  # keep u0 as snapshots[0]
}


# Registering at import: a second registration of the same name is an error, and
# OPERATORS.remove(NAME) undoes it (the test does).
@OPERATORS.register(NAME, conservative=True)
def brookshaw_eta001(p: Pairs):
    """The gradient (Brookshaw) form with eta = 0.01 h, else the built-in ``gradient``.

    du_i/dt = 1/(rho_i C_i) sum_j 4 V_j k_i k_j / (k_i + k_j) (u_j - u_i) F_ij,
    F_ij = -x_ij . grad_i W_ij / (r_ij^2 + eta^2) = -r_ij dW/dr / (r_ij^2 + eta^2) > 0.
    """
    i, j = p.row, p.col  # pair k couples real i = row[k] with j = col[k]
    k, rho, c = p.conductivity, p.density, p.heat_capacity  # per particle, real then ghost
    k_mean = k[i] * k[j] / (k[i] + k[j])  # harmonic mean / 2: a jump in k is fine
    eta2 = (0.01 * p.h) ** 2
    F = -p.r * p.kernel.dw(p.r, p.h, p.dim) / (p.r**2 + eta2)  # p.kernel: the run's kernel
    w = 4 * p.volume[j] / (rho[i] * c[i]) * k_mean * F
    return w, -p.per_row(w)  # sum_j w_ij (u_j - u_i): constants are steady


def run(problem: dict, operator: str, nx: int) -> sph.Result:
    return sph.run({**problem, "nx": nx, "operator": operator}, progress=False)


def main(nx: int = 20, operators=(NAME, "gradient")) -> dict:
    """l2_rel on the mode and the relative heat drift on the insulated square, per operator."""
    entry = OPERATORS[NAME]
    print(f"{entry.name}: {entry.description}\n  {entry.constraints()}")
    out = {}
    for operator in operators:
        mode = run(MODE, operator, nx)
        exact = reference.solve(MODE, mode.x, [MODE["t_end"]], "analytic").u[-1]
        insulated = run(INSULATED, operator, nx)
        q0, q1 = (heat(u, insulated.volume) for u in (insulated.snapshots[0], insulated.u))
        out[operator] = {
            "status": mode.status,
            "insulated_status": insulated.status,
            "l2_rel": error_norms(mode.u, exact, mode.volume)["l2_rel"],
            "heat_drift": (q1 - q0) / abs(q0),
        }
        print(
            f"  {operator:>16} nx = {nx}: mode l2_rel = {out[operator]['l2_rel']:.4e} "
            f"({mode.status}), insulated heat drift = {out[operator]['heat_drift']:.1e}"
        )
    return out


if __name__ == "__main__":
    main()
