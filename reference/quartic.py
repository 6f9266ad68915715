"""The temperature of a radiating wall: the root of beta u^4 + u = r.

A wall that radiates, -k du/dn = e sigma (u_w^4 - T_inf^4), between a point inside at
u_p and the wall at distance d, balances k (u_p - u_w) / d against that flux:

    beta u_w^4 + u_w = u_p + beta T_inf^4 = r,    beta = e sigma d / k.

For r >= 0 there is exactly one root u_w >= 0: the left side increases from 0 for
u_w >= 0, and at u_w = min(r, (r / beta)^(1/4)) it is >= r. Newton's method from there
(the left side convex) falls monotonically onto the root; QUARTIC_STEPS steps at most,
stopping at a change of QUARTIC_TOL of u_w (a handful of steps in practice): the
finite-difference reference's ghost cells of a radiation wall (``reference.fd``), for a
material independent of T (the SPH ghosts solve the general balance of a k(T),
``sph.nonlinear.walls``).
"""

from __future__ import annotations

import numpy as np

QUARTIC_STEPS = 60
QUARTIC_TOL = 1e-15


def wall_temperature(beta: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The root u >= 0 of beta u^4 + u = r (r >= 0, beta >= 0), by Newton from above."""
    with np.errstate(divide="ignore"):
        start = np.where(beta > 0, (r / np.where(beta > 0, beta, 1.0)) ** 0.25, np.inf)
    u = np.minimum(r, start)
    for _ in range(QUARTIC_STEPS):
        step = (beta * u**4 + u - r) / (4 * beta * u**3 + 1)
        u = u - step
        if np.all(np.abs(step) <= QUARTIC_TOL * np.maximum(np.abs(u), 1e-300)):
            break
    return u
