"""Volume-weighted error norms of a particle field against a reference (docs/run-spec.md).

With the particle volumes V_i = m_i / rho_i as quadrature weights and e_i = u_i - u_ref,i:

* ``l1``     = sum_i V_i |e_i|                (the integral of |e| over the domain)
* ``l2``     = sqrt(sum_i V_i e_i^2)
* ``linf``   = max_i |e_i|
* ``l2_rel`` = l2(e) / l2(u_ref)

``norms_over_time`` evaluates them at every stored time and reports the final-time values
and the maximum over the stored times (suffix ``_tmax``). ``heat`` is sum_i V_i u_i (for
a homogeneous material of unit rho C, the heat content).
"""

from __future__ import annotations

import numpy as np

NORMS = ("l1", "l2", "linf", "l2_rel")


def l2(values: np.ndarray, volume: np.ndarray) -> float:
    """sqrt(sum_i V_i values_i^2): the L2 norm of a particle field, volumes as weights."""
    values = np.asarray(values, dtype=float)
    return float(np.sqrt(np.sum(np.asarray(volume, dtype=float) * values * values)))


def error_norms(u: np.ndarray, reference: np.ndarray, volume: np.ndarray) -> dict[str, float]:
    """l1, l2, linf and l2_rel of u - reference, weighted by ``volume``."""
    u, reference, volume = (np.asarray(a, dtype=float) for a in (u, reference, volume))
    if u.shape != reference.shape or u.shape != volume.shape:
        raise ValueError(
            f"shapes differ: u {u.shape}, reference {reference.shape}, volume {volume.shape}"
        )
    if u.size == 0 or not np.all(np.isfinite(u)):
        return {name: float("nan") for name in NORMS}
    e = u - reference
    l2_err, l2_ref = l2(e, volume), l2(reference, volume)
    return {
        "l1": float(np.sum(volume * np.abs(e))),
        "l2": l2_err,
        "linf": float(np.max(np.abs(e))),
        "l2_rel": l2_err / l2_ref if l2_ref > 0 else float("nan"),
    }


def norms_over_time(
    snapshots: np.ndarray,
    reference: np.ndarray,
    volume: np.ndarray,
    final: np.ndarray | None = None,
    final_reference: np.ndarray | None = None,
) -> dict[str, float]:
    """Norms at the final time (``l2`` ...) and their maximum over the stored times (``l2_tmax``).

    ``snapshots`` and ``reference`` are (n_times, N); a row of NaN (a time the run never
    reached) makes the maxima NaN. ``final`` overrides the last row (e.g. a diverged run).
    """
    out = error_norms(
        snapshots[-1] if final is None else final,
        reference[-1] if final_reference is None else final_reference,
        volume,
    )
    per_time = [error_norms(s, r, volume) for s, r in zip(snapshots, reference)]
    for name in NORMS:
        values = np.array([p[name] for p in per_time], dtype=float)
        out[f"{name}_tmax"] = (
            float(np.max(values)) if values.size and np.all(np.isfinite(values)) else float("nan")
        )
    return out


def heat(u: np.ndarray, volume: np.ndarray, weight: np.ndarray | None = None) -> float:
    """sum_i V_i w_i u_i (w = rho C per particle; 1 if not given)."""
    w = 1.0 if weight is None else weight
    return float(np.sum(volume * w * u))
