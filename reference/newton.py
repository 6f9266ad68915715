"""Newton's method with a backtracking line search, shared by the nonlinear references
(``reference.fem_nonlinear``, ``reference.fd_nonlinear``).

R(u) = 0 on the ``free`` unknowns: each step J du = -R is halved until |R|_2 falls by at
least ARMIJO of the fraction taken (at most HALVINGS; a trial whose evaluation is a
SpecError, the material not positive or a radiating wall below 0 K, is halved too), until
the relative residual max_i |R_i| / max_i size_i <= TOL, size the scale of R's terms the
evaluation returns with R and J.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
import scipy.sparse as sparse
from scipy.sparse.linalg import splu

from sph.problem.errors import SpecError

TOL = 1e-12  # Newton's relative residual
ARMIJO = 1e-4
HALVINGS = 30

Evaluation = tuple[np.ndarray, sparse.spmatrix, np.ndarray]  # R, J, the size of R's terms


def newton(
    evaluate: Callable[[np.ndarray], Evaluation],
    u: np.ndarray,
    free: np.ndarray,
    maxiter: int,
    who: str,
) -> tuple[np.ndarray, list[float]]:
    """R(u) = 0 on the free DOFs by Newton's method with the backtracking line search of the
    module docstring; u and the relative residuals max|R| / max(size) of its iterates.
    A RuntimeError (beginning with ``who``) where it does not converge in ``maxiter`` steps
    or the line search fails; the SpecError of the last trial where every trial left the
    material's range."""
    R, J, size = evaluate(u)
    history = [float(np.abs(R[free]).max(initial=0.0) / max(size[free].max(initial=0.0), 1e-300))]
    for _ in range(maxiter):
        if history[-1] <= TOL:
            return u, history
        step = np.zeros_like(u)
        step[free] = splu(J.tocsr()[free][:, free].tocsc()).solve(-R[free])
        norm, fraction, error = np.linalg.norm(R[free]), 1.0, None
        for _ in range(HALVINGS):
            try:
                trial = evaluate(u + fraction * step)
            except SpecError as err:
                error, fraction = err, fraction / 2
                continue
            if np.linalg.norm(trial[0][free]) <= (1 - ARMIJO * fraction) * norm:
                break
            error, fraction = None, fraction / 2
        else:
            if error is not None:
                raise error
            raise RuntimeError(
                f"{who}: Newton's line search cannot reduce the residual {history[-1]:.3g} "
                f"(relative) after {len(history) - 1} steps"
            )
        u = u + fraction * step
        R, J, size = trial
        history.append(float(np.abs(R[free]).max() / max(size[free].max(), 1e-300)))
    if history[-1] <= TOL:
        return u, history
    raise RuntimeError(
        f"{who}: Newton's method did not converge in {maxiter} steps: relative residual "
        f"{history[-1]:.3g} > {TOL:g}"
    )
