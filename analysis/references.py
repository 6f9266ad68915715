"""Reference values at a run's particle positions and stored times.

* :func:`at_particles` calls ``reference.solve(problem, points, times, method, **options)``
  (``analytic``, ``fd`` or ``fem``) and caches the answer on disk, addressed by a hash of
  everything it depends on, so a table rebuilt or two studies on the same lattice pay once.
* :func:`semidiscrete` is the exact solution of the SPH system itself, du/dt = A u + b
  (``sph.solver.build_system``), by ``scipy.sparse.linalg.expm_multiply`` on the augmented
  matrix [[A, b], [0, 0]]: the error of a run against it is the time-integration error
  alone, which is what a time-integrator study measures.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Mapping

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import expm_multiply

from sph.atomic import atomic_write

CACHE_VERSION = 1


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(np.ascontiguousarray(part, dtype=float).tobytes())
            h.update(str(part.shape).encode())
        else:
            h.update(json.dumps(part, sort_keys=True, default=str).encode())
    return h.hexdigest()[:24]


def _reference_version() -> str:
    try:
        import reference
        return str(getattr(reference, "__version__", ""))
    except ImportError:
        return ""


def solve(problem: Mapping, points: np.ndarray, times: np.ndarray, method: str,
          options: Mapping | None = None) -> np.ndarray:
    """u (n_times, n_points) from ``reference.solve``."""
    import reference

    options = dict(options or {})
    result = reference.solve(dict(problem), np.asarray(points, dtype=float),
                             np.asarray(times, dtype=float), method, **options)
    u = np.asarray(result.u, dtype=float)
    expected = (len(times), len(points))
    if u.shape != expected:
        raise ValueError(f"reference.solve({method}) returned shape {u.shape}, expected {expected}")
    return u


def at_particles(problem: Mapping, points: np.ndarray, times: np.ndarray, method: str,
                 options: Mapping | None = None, cache_dir: str | Path | None = None) -> np.ndarray:
    """Reference u at ``points`` for each of ``times``, cached in ``cache_dir`` if given."""
    if len(points) == 0 or len(times) == 0:
        return np.zeros((len(times), len(points)))
    if cache_dir is None:
        return solve(problem, points, times, method, options)
    key = _digest(CACHE_VERSION, _reference_version(), method, dict(options or {}),
                  dict(problem), np.asarray(points), np.asarray(times))
    path = Path(cache_dir) / f"{method}_{key}.npy"
    if path.exists():
        try:
            return np.load(path)
        except (OSError, ValueError):
            pass  # a broken cache entry is recomputed
    u = solve(problem, points, times, method, options)
    atomic_write(path, lambda fh: np.save(fh, u))
    return u


def semidiscrete(spec: Mapping, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact solution of the run's own ODE system at ``times``; also the particle positions."""
    from sph.solver import build_system
    from sph.method import parse_spec

    parsed = parse_spec(dict(spec))
    particles, _ghosts, system, _pairs = build_system(parsed)
    u0 = parsed.problem.initial_values(particles.x)
    n = len(u0)
    A = sp.csr_matrix(system.A)
    aug = sp.bmat([[A, sp.csr_matrix(system.b.reshape(-1, 1))],
                   [sp.csr_matrix((1, n)), sp.csr_matrix((1, 1))]], format="csr")
    v0 = np.concatenate([u0, [1.0]])
    times = np.asarray(times, dtype=float)
    out = np.empty((len(times), n))
    for k, t in enumerate(times):
        out[k] = u0 if t == 0 else expm_multiply(aug * t, v0)[:n]
    return out, particles.x
