"""The run spec (SPEC section 1): one flat mapping of problem keys and method keys.

``parse_spec`` turns a mapping into a validated, typed :class:`RunSpec` with every
default filled in; ``parse_problem`` does the same for the problem keys alone (the
reference solvers take problems). Every bad value raises :class:`SpecError` naming the
key; an unknown key is refused with a "did you mean" suggestion.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from .errors import SpecError
from .expressions import Expression, parse_expression

AXES = "xyz"
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")
BOUNDARY_TYPES = ("dirichlet", "neumann")
GHOSTS = ("mirror", "phantom")

PROBLEM_KEYS = (
    "dim", "domain", "diffusivity", "conductivity", "density", "heat_capacity",
    "initial", "boundary", "t_end", "output_times", "description",
)
METHOD_DEFAULTS: dict[str, Any] = {
    "nx": 40,
    "kernel": "cubic_spline",
    "h_factor": 1.2,
    "operator": "gradient",
    "ghosts": "mirror",
    "ghost_layers": "auto",
    "integrator": "heun",
    "dt": "auto",
    "dt_safety": 0.9,
    "steps": None,
    "jitter": 0.0,
    "seed": 0,
}
MATERIAL_KEYS = ("conductivity", "density", "heat_capacity")


def sides_of(dim: int) -> tuple[str, ...]:
    """The box sides of a ``dim``-dimensional domain, in axis order."""
    return SIDES[: 2 * dim]


@dataclass(frozen=True)
class Boundary:
    """One side's condition: u = value (dirichlet) or -k du/dn = flux (neumann)."""

    type: str
    value: float = 0.0
    flux: float = 0.0


@dataclass(frozen=True)
class Problem:
    """The heat problem rho C u_t = div(k grad u) (eq. 15) on a box, with its data."""

    dim: int
    domain: tuple[tuple[float, float], ...]
    conductivity: Expression
    density: Expression
    heat_capacity: Expression
    initial: Expression
    boundary: Mapping[str, Boundary]
    t_end: float | None
    output_times: tuple[float, ...]
    diffusivity: float | None = None
    description: str = ""

    @property
    def homogeneous(self) -> bool:
        """True when k, rho and C are all constants."""
        return all(getattr(self, key).constant is not None for key in MATERIAL_KEYS)

    @property
    def lam(self) -> float | None:
        """The diffusivity lambda = k / (rho C) of a homogeneous material (eq. 17)."""
        if not self.homogeneous:
            return None
        return self.conductivity.constant / (self.density.constant * self.heat_capacity.constant)

    @property
    def lengths(self) -> np.ndarray:
        return np.array([hi - lo for lo, hi in self.domain])

    def material(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k, rho, C at ``points`` (n, dim); each must come out finite and positive."""
        values = []
        for key in MATERIAL_KEYS:
            v = getattr(self, key)(points)
            if not np.all(np.isfinite(v)) or np.any(v <= 0):
                raise SpecError(key, f"must be finite and > 0 everywhere in the domain, "
                                     f"got min {np.nanmin(v):g} from {getattr(self, key).text!r}")
            values.append(v)
        return tuple(values)

    def initial_values(self, points: np.ndarray) -> np.ndarray:
        u = self.initial(points)
        if not np.all(np.isfinite(u)):
            raise SpecError("initial", f"{self.initial.text!r} is not finite everywhere in the domain")
        return u


@dataclass(frozen=True)
class Method:
    """The SPH method keys of a run (SPEC section 1), defaults filled in."""

    nx: int
    kernel: str
    h_factor: float
    operator: str
    ghosts: str
    ghost_layers: int | None  # None = as many as the kernel support needs
    integrator: str
    dt: float | None  # None = auto
    dt_safety: float
    steps: int | None
    jitter: float
    seed: int


@dataclass(frozen=True)
class RunSpec:
    """A validated run: the problem, the method, and the spec as a plain mapping."""

    problem: Problem
    method: Method
    mapping: dict = field(repr=False)

    @property
    def t_end(self) -> float:
        """Final time: the problem's t_end, or steps * dt."""
        if self.problem.t_end is not None:
            return self.problem.t_end
        return self.method.steps * self.method.dt


# -- small validators -------------------------------------------------------------------

def _unknown(key: str, allowed) -> SpecError:
    close = difflib.get_close_matches(key, list(allowed), n=1)
    hint = f"; did you mean {close[0]!r}?" if close else ""
    return SpecError(key, f"unknown key{hint} (allowed: {', '.join(allowed)})")


def _number(key: str, value, *, positive=False, nonnegative=False) -> float:
    if isinstance(value, bool):
        raise SpecError(key, f"must be a number, got {value!r}")
    if isinstance(value, str):  # YAML 1.1 reads 5e-5 as a string
        try:
            value = float(value)
        except ValueError:
            raise SpecError(key, f"must be a number, got {value!r}") from None
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise SpecError(key, f"must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SpecError(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise SpecError(key, f"must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise SpecError(key, f"must be >= 0, got {value!r}")
    return value


def _integer(key: str, value, *, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SpecError(key, f"must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise SpecError(key, f"must be >= {minimum}, got {value}")
    return value


def _choice(key: str, value, allowed) -> str:
    if value not in allowed:
        close = difflib.get_close_matches(str(value), list(allowed), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise SpecError(key, f"unknown value {value!r}{hint}; valid: {', '.join(allowed)}")
    return value


def _mapping(key: str, value) -> Mapping:
    if not isinstance(value, Mapping):
        raise SpecError(key, f"must be a mapping, got {type(value).__name__} {value!r}")
    return value


# -- problem ----------------------------------------------------------------------------

def _domain(value, dim: int) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError("domain", f"must be {dim} pairs [lo, hi] (one per axis for dim = {dim}), "
                                  f"got {value!r}")
    pairs = []
    for axis, pair in zip(AXES, value):
        key = f"domain.{axis}"
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise SpecError(key, f"must be a pair [lo, hi], got {pair!r}")
        lo, hi = (_number(key, v) for v in pair)
        if not hi > lo:
            raise SpecError(key, f"needs lo < hi, got [{lo:g}, {hi:g}]")
        pairs.append((lo, hi))
    return tuple(pairs)


def _condition(key: str, value) -> Boundary:
    value = _mapping(key, value)
    kind = _choice(f"{key}.type", value.get("type"), BOUNDARY_TYPES)
    allowed = ("type", "value") if kind == "dirichlet" else ("type", "flux")
    for k in value:
        if k not in allowed:
            raise _unknown(f"{key}.{k}", allowed)
    if kind == "dirichlet":
        if "value" not in value:
            raise SpecError(f"{key}.value", "a dirichlet condition needs a value")
        return Boundary("dirichlet", value=_number(f"{key}.value", value["value"]))
    return Boundary("neumann", flux=_number(f"{key}.flux", value.get("flux", 0.0)))


def _boundary(value, dim: int) -> dict[str, Boundary]:
    value = _mapping("boundary", value)
    sides = sides_of(dim)
    for side in value:
        if side != "default" and side not in sides:
            raise SpecError(f"boundary.{side}", f"unknown side for dim = {dim}; "
                                                f"valid: {', '.join(sides)}, default")
    resolved = {}
    for side in sides:
        if side in value:
            resolved[side] = _condition(f"boundary.{side}", value[side])
        elif "default" in value:
            resolved[side] = _condition("boundary.default", value["default"])
        else:
            raise SpecError("boundary", f"no condition for side {side!r} and no 'default'")
    return resolved


def _material(spec: Mapping, dim: int) -> tuple[dict[str, Expression], float | None]:
    given = [k for k in MATERIAL_KEYS if k in spec]
    if "diffusivity" in spec:
        if given:
            raise SpecError(given[0], "give either diffusivity or conductivity/density/"
                                      "heat_capacity, not both")
        lam = _number("diffusivity", spec["diffusivity"], positive=True)
        return ({"conductivity": parse_expression(lam, "conductivity", dim),
                 "density": parse_expression(1.0, "density", dim),
                 "heat_capacity": parse_expression(1.0, "heat_capacity", dim)}, lam)
    if "conductivity" not in spec:
        raise SpecError("diffusivity", "missing: give diffusivity, or conductivity "
                                       "(with optional density and heat_capacity)")
    fields = {}
    for key in MATERIAL_KEYS:
        raw = spec.get(key, 1.0)
        expr = parse_expression(raw, key, dim)
        if expr.constant is not None:
            _number(key, expr.constant, positive=True)
        fields[key] = expr
    return fields, None


def _times(spec: Mapping, allow_missing_t_end: bool) -> tuple[float | None, tuple[float, ...]]:
    t_end = None
    if "t_end" in spec:
        t_end = _number("t_end", spec["t_end"], positive=True)
    elif not allow_missing_t_end:
        raise SpecError("t_end", "missing: give the final time t_end (or steps with dt)")
    raw = spec.get("output_times", [])
    if not isinstance(raw, (list, tuple)):
        raise SpecError("output_times", f"must be a list of times, got {raw!r}")
    times = tuple(_number("output_times", t, nonnegative=True) for t in raw)
    if any(b <= a for a, b in zip(times, times[1:])):
        raise SpecError("output_times", f"must be strictly increasing, got {list(times)}")
    if t_end is not None and times and times[-1] > t_end * (1 + 1e-12):
        raise SpecError("output_times", f"{times[-1]:g} is after t_end = {t_end:g}")
    return t_end, times


def _problem(spec: Mapping, allow_missing_t_end: bool) -> Problem:
    if "dim" not in spec:
        raise SpecError("dim", "missing: give the space dimension 1, 2 or 3")
    dim = _integer("dim", spec["dim"])
    if dim not in (1, 2, 3):
        raise SpecError("dim", f"must be 1, 2 or 3, got {dim}")
    for key in ("domain", "initial", "boundary"):
        if key not in spec:
            raise SpecError(key, "missing")
    domain = _domain(spec["domain"], dim)
    material, lam = _material(spec, dim)
    t_end, output_times = _times(spec, allow_missing_t_end)
    description = spec.get("description", "")
    if not isinstance(description, str):
        raise SpecError("description", f"must be a string, got {description!r}")
    return Problem(dim=dim, domain=domain, initial=parse_expression(spec["initial"], "initial", dim),
                   boundary=_boundary(spec["boundary"], dim), t_end=t_end,
                   output_times=output_times, diffusivity=lam, description=description,
                   **material)


def parse_problem(spec: Mapping | Problem) -> Problem:
    """Validate the problem keys of SPEC section 1 (no method keys allowed)."""
    if isinstance(spec, Problem):
        return spec
    spec = _mapping("problem", spec)
    for key in spec:
        if key not in PROBLEM_KEYS:
            raise _unknown(key, PROBLEM_KEYS)
    return _problem(spec, allow_missing_t_end=True)


# -- method -----------------------------------------------------------------------------

def _method(values: Mapping) -> Method:
    from .integrators import INTEGRATORS
    from .kernels import KERNELS
    from .operators import OPERATORS

    layers = values["ghost_layers"]
    if layers != "auto":
        layers = _integer("ghost_layers", layers, minimum=1)
    dt = values["dt"]
    if dt != "auto":
        dt = _number("dt", dt, positive=True)
    steps = values["steps"]
    if steps is not None:
        steps = _integer("steps", steps, minimum=1)
    return Method(
        nx=_integer("nx", values["nx"], minimum=2),
        kernel=_choice("kernel", values["kernel"], KERNELS),
        h_factor=_number("h_factor", values["h_factor"], positive=True),
        operator=_choice("operator", values["operator"], OPERATORS),
        ghosts=_choice("ghosts", values["ghosts"], GHOSTS),
        ghost_layers=None if layers == "auto" else layers,
        integrator=_choice("integrator", values["integrator"], INTEGRATORS),
        dt=None if dt == "auto" else dt,
        dt_safety=_number("dt_safety", values["dt_safety"], positive=True),
        steps=steps,
        jitter=_number("jitter", values["jitter"], nonnegative=True),
        seed=_integer("seed", values["seed"], minimum=0),
    )


def _check_consistency(problem: Problem, method: Method) -> None:
    from .particles import lattice_shape

    lattice_shape(problem, method.nx)
    if method.jitter >= 0.5:
        raise SpecError("jitter", f"must be < 0.5 (a fraction of dx), got {method.jitter:g}")
    if problem.t_end is not None and method.steps is not None:
        raise SpecError("steps", "give either t_end or steps (with dt), not both")
    if problem.t_end is None:
        if method.steps is None:
            raise SpecError("t_end", "missing: give t_end, or steps with a numeric dt")
        if method.dt is None:
            raise SpecError("dt", "steps needs a numeric dt, not auto")
        if problem.output_times and problem.output_times[-1] > method.steps * method.dt * (1 + 1e-12):
            raise SpecError("output_times", "a time is after steps * dt")
    if method.ghosts == "phantom":
        neumann = [s for s, b in problem.boundary.items() if b.type == "neumann"]
        if neumann:
            raise SpecError("ghosts", f"phantom particles hold a wall value (dirichlet) but "
                                      f"side {neumann[0]} is neumann; use ghosts: mirror")
    if method.operator in ("laplace", "laplace_naive") and problem.conductivity.constant is None:
        raise SpecError("operator", f"{method.operator} discretises k Laplacian(u) and needs a "
                                    "constant conductivity; use gradient or corrected for "
                                    "div(k grad u) with variable k")


def parse_spec(spec: Mapping | RunSpec) -> RunSpec:
    """Validate a run spec (problem and method keys side by side) into a RunSpec."""
    if isinstance(spec, RunSpec):
        return spec
    spec = _mapping("spec", spec)
    for key in spec:
        if key not in PROBLEM_KEYS and key not in METHOD_DEFAULTS:
            raise _unknown(key, PROBLEM_KEYS + tuple(METHOD_DEFAULTS))
    problem = _problem(spec, allow_missing_t_end=True)
    values = {key: spec.get(key, default) for key, default in METHOD_DEFAULTS.items()}
    method = _method(values)
    _check_consistency(problem, method)
    mapping = {key: spec[key] for key in PROBLEM_KEYS if key in spec}
    mapping.update(values)
    return RunSpec(problem=problem, method=method, mapping=_plain(mapping))


def _plain(value):
    """A JSON-able copy (numpy scalars to Python, tuples to lists)."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value


def set_key(spec: dict, dotted: str, value) -> dict:
    """A copy of ``spec`` with ``dotted`` (e.g. ``boundary.default.value``) set to value."""
    out = dict(spec)
    head, _, rest = dotted.partition(".")
    if not head:
        raise SpecError(dotted, "empty key")
    if rest:
        inner = out.get(head, {})
        if not isinstance(inner, Mapping):
            raise SpecError(head, f"is not a mapping, cannot set {dotted}")
        out[head] = set_key(dict(inner), rest, value)
    else:
        out[head] = value
    return out
