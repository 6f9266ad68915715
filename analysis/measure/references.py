"""Reference values at a run's particle positions and stored times.

* :func:`at_particles` evaluates ``reference.field(problem, times, method, **options)``
  (``analytic``, ``fd`` or ``fem``; the values of ``reference.solve``) at the points and
  caches the answer on disk, addressed by a hash of everything it depends on, so a table
  rebuilt or two studies on the same lattice pay once. A process keeps the last
  ``FIELDS_KEPT`` fields (keyed by all but the points): fd's grid on a box, fem's mesh and
  a tensor's series are solved once for the particles of every run (a study's
  resolutions), then interpolated, probed or summed; the other series are summed anew.
* method ``exact`` (this module's, not ``reference``'s): a solution known in closed form,
  given as an expression of x, y, z (and t for a time-dependent problem) in the option
  ``u`` (the grammar of docs/run-spec.md, e.g. the re-entrant corner's r^(2/3) sin(2 theta
  / 3)), evaluated at the points and times; nothing is solved, so nothing is cached. It
  states a solution, it does not check one: the problem's data must be that solution's.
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

import reference
from sph.atomic import atomic_write
from sph.problem.errors import SpecError

CACHE_VERSION = 1
FIELDS_KEPT = 2  # reference.field solutions a process keeps (_field)
_FIELDS: dict = {}  # digest of (method, options, problem, times) -> reference.Field
EXACT = "exact"  # a closed form given in the config (``reference_options: {u: <expression>}``)


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for part in parts:
        if isinstance(part, np.ndarray):
            h.update(np.ascontiguousarray(part, dtype=float).tobytes())
            h.update(str(part.shape).encode())
        else:
            h.update(json.dumps(part, sort_keys=True, default=str).encode())
    return h.hexdigest()[:24]


def methods() -> list[str]:
    """What a study's reference may name: the methods of ``reference.METHODS``, then exact."""
    return [*reference.METHODS, EXACT]


def unknown_method(method) -> str:
    """The refusal of a study's reference that is none of :func:`methods`."""
    return reference.METHODS.unknown(method, also=[EXACT])


def _reference_version(method: str) -> str:
    """What the answers of ``method`` depend on besides its inputs: the package's version,
    and a plugin method's distribution and version."""
    origin = reference.METHODS.origin(method)
    return str(reference.__version__) + (f" {origin}" if origin else "")


def exact_expression(problem: Mapping, options: Mapping | None, key: str = "reference_options"):
    """The expression of method ``exact`` (its option ``u``), parsed for ``problem``: of x, y, z
    up to its dimension, and of t unless the problem is steady. A SpecError names the option
    (``<key>.u``) when it is missing, unknown or does not parse."""
    from sph import parse_problem
    from sph.problem.expressions import parse_expression
    from sph.problem.validate import unknown_key

    options = dict(options or {})
    for name in options:
        if name != "u":
            raise unknown_key(f"{key}.{name}", ["u"], f"option for method {EXACT!r}")
    if "u" not in options:
        raise SpecError(
            f"{key}.u",
            f"method {EXACT!r} needs the solution as an expression of "
            "x, y, z (and t), e.g. {u: 'exp(-2*pi**2*t)*sin(pi*x)*sin(pi*y)'}",
        )
    parsed = parse_problem(dict(problem))
    expression = parse_expression(options["u"], f"{key}.u", parsed.dim, time=True)
    if parsed.steady and expression.uses_time:
        raise SpecError(
            f"{key}.u",
            f"the problem is steady (t_end: steady), so its solution "
            f"cannot depend on t: {options['u']!r}",
        )
    return expression


def _exact(problem: Mapping, points: np.ndarray, times: np.ndarray, options: Mapping) -> np.ndarray:
    expression = exact_expression(problem, options)
    points = np.asarray(points, dtype=float)
    u = np.empty((len(times), len(points)))
    for i, t in enumerate(times):
        u[i] = expression(points, float(t) if np.isfinite(t) else 0.0)  # steady: no t
    if not np.all(np.isfinite(u)):
        raise SpecError(
            "reference_options.u",
            f"the exact solution {options['u']!r} is not finite at every point",
        )
    return u


def solve(
    problem: Mapping,
    points: np.ndarray,
    times: np.ndarray,
    method: str,
    options: Mapping | None = None,
) -> np.ndarray:
    """u (n_times, n_points) from ``reference.field`` (the values of ``reference.solve``), or
    from the closed form of method ``exact``."""
    options = dict(options or {})
    if method == EXACT:
        return _exact(problem, points, np.asarray(times, dtype=float), options)
    points, times = np.asarray(points, dtype=float), np.asarray(times, dtype=float)
    result = _field(problem, times, method, options).at(points)
    u = np.asarray(result.u, dtype=float)
    expected = (len(times), len(points))
    if u.shape != expected:
        raise ValueError(f"reference.solve({method}) returned shape {u.shape}, expected {expected}")
    return u


def _field(problem: Mapping, times: np.ndarray, method: str, options: Mapping) -> reference.Field:
    """``reference.field`` of ``problem`` at ``times``, solved once for every set of points
    that asks for it while it is among the last FIELDS_KEPT."""
    key = _digest(method, dict(options), dict(problem), times)
    if key not in _FIELDS:
        _FIELDS[key] = reference.field(dict(problem), times, method, **options)
        while len(_FIELDS) > FIELDS_KEPT:
            _FIELDS.pop(next(iter(_FIELDS)))
    return _FIELDS[key]


def at_particles(
    problem: Mapping,
    points: np.ndarray,
    times: np.ndarray,
    method: str,
    options: Mapping | None = None,
    cache_dir: str | Path | None = None,
) -> np.ndarray:
    """Reference u at ``points`` for each of ``times``, cached in ``cache_dir`` if given."""
    if len(points) == 0 or len(times) == 0:
        return np.zeros((len(times), len(points)))
    if cache_dir is None or method == EXACT:
        return solve(problem, points, times, method, options)
    key = _digest(
        CACHE_VERSION,
        _reference_version(method),
        method,
        dict(options or {}),
        dict(problem),
        np.asarray(points),
        np.asarray(times),
    )
    path = Path(cache_dir) / f"{method}_{key}.npy"
    if path.exists():
        try:
            return np.load(path)
        except (OSError, ValueError):
            pass  # a broken cache entry is recomputed
    u = solve(problem, points, times, method, options)
    atomic_write(path, lambda fh: np.save(fh, u))
    return u


def along_paths(
    problem: Mapping,
    positions: np.ndarray,
    times: np.ndarray,
    method: str,
    options: Mapping | None = None,
) -> np.ndarray:
    """Reference u (n_times, n_points) for particles that move: at time k, at
    ``positions[k]``. The field is solved once for all the times (``reference.field``) and
    evaluated at each time's positions; a time whose positions are not finite (a run that
    diverged before it) is NaN."""
    positions, times = np.asarray(positions, dtype=float), np.asarray(times, dtype=float)
    out = np.full(positions.shape[:2], np.nan)
    reached = [k for k in range(len(times)) if np.all(np.isfinite(positions[k]))]
    if not reached:
        return out
    if method == EXACT:
        for k in reached:
            out[k] = _exact(problem, positions[k], times[k : k + 1], dict(options or {}))[0]
        return out
    field = _field(problem, times[reached], method, dict(options or {}))
    for j, k in enumerate(reached):
        out[k] = np.asarray(field.at(positions[k]).u, dtype=float)[j]
    return out


def unknowns(problem: Mapping, method: str, options: Mapping | None = None) -> float:
    """The degrees of freedom of ``method`` on ``problem`` at ``options`` (its defaults
    filled in), for a method that counts them (``unknowns(problem, options)`` in its module:
    fem); NaN for the others."""
    from reference.common import check_options
    from sph.problem.spec import parse_problem

    module = reference.METHODS[reference.METHODS.choose("method", method)].load()
    count = getattr(module, "unknowns", None)
    if count is None:
        return float("nan")
    parsed = parse_problem(dict(problem))
    return float(count(parsed, check_options(method, dict(options or {}), module.defaults(parsed))))


def semidiscrete(spec: Mapping, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact solution of the run's own ODE system at ``times``; also the particle positions."""
    from sph.method import parse_spec
    from sph.solver import build_system

    parsed = parse_spec(dict(spec))
    particles, _ghosts, system, _pairs = build_system(parsed)
    u0 = parsed.problem.initial_values(particles.x)
    n = len(u0)
    A = sp.csr_matrix(system.A)
    aug = sp.bmat(
        [
            [A, sp.csr_matrix(system.b.reshape(-1, 1))],
            [sp.csr_matrix((1, n)), sp.csr_matrix((1, 1))],
        ],
        format="csr",
    )
    v0 = np.concatenate([u0, [1.0]])
    times = np.asarray(times, dtype=float)
    out = np.empty((len(times), n))
    for k, t in enumerate(times):
        out[k] = u0 if t == 0 else expm_multiply(aug * t, v0)[:n]
    return out, particles.x
