"""The run spec (docs/run-spec.md): one flat mapping of problem keys and method keys.

This module is the problem layer: the names of every spec key with the method defaults
(each method key is declared in ``sph.problem.method_keys``), and ``parse_problem``, which
turns the problem keys into a validated, typed :class:`Problem` (the reference solvers
take problems). The method keys are checked against the solver's registries by
``sph.method.parse_spec``. Every bad value raises :class:`SpecError` naming the key; an
unknown key is refused with a "did you mean".
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence  # faster isinstance than typing's aliases
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from sph.problem import method_keys
from sph.problem.anisotropy import is_tensor, parse_tensor
from sph.problem.conditions import Condition, parse_condition
from sph.problem.errors import SpecError
from sph.problem.expressions import Expression, parse_expression
from sph.problem.flows import Flow, check_flow, parse_velocity
from sph.problem.geometry import Box, Shape, parse_shape
from sph.problem.lattice import lattice_shape, spacing
from sph.problem.phase import PHASE_KEYS, Phases, parse_phases
from sph.problem.validate import (
    integer,
    listing,
    mapping,
    number,
    plain_data,
    shown,
    unknown_key,
)

AXES = "xyz"
SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")

PROBLEM_KEYS = (
    "dim",
    "domain",
    "diffusivity",
    "conductivity",
    "density",
    "heat_capacity",
    "initial",
    "boundary",
    "t_end",
    "output_times",
    "description",
    "probes",
    "materials",
    "source",
    "velocity",
    *PHASE_KEYS,
)
METHOD_DEFAULTS: dict[str, Any] = {k: key.default for k, key in method_keys.KEYS.items()}
MATERIAL_KEYS = ("conductivity", "density", "heat_capacity")


def sides_of(dim: int) -> tuple[str, ...]:
    """The box sides of a ``dim``-dimensional domain, in axis order."""
    return SIDES[: 2 * dim]


@dataclass(frozen=True)
class Problem:
    """The heat problem rho C u_t = div(k grad u) (eq. 15) on a box, with its data."""

    dim: int
    domain: tuple[tuple[float, float], ...]
    conductivity: Expression
    density: Expression
    heat_capacity: Expression
    initial: Expression
    boundary: Mapping[str, Condition]
    t_end: float | None
    output_times: tuple[float, ...]
    diffusivity: float | None = None
    description: str = ""
    probes: Mapping[str, tuple[float, ...]] = field(default_factory=dict)
    source: Expression | None = None  # s in rho C u_t = div(k grad u) + s
    shape: Shape | None = None  # a domain other than a box (``domain`` is then its bounds)
    tensor: tuple[tuple[float, ...], ...] | None = (
        None  # K of div(K grad u) (sph.problem.anisotropy)
    )
    velocity: Flow | None = None  # the flow that carries the material (sph.problem.flows)
    phase: Phases | None = None  # latent heat and melting range (sph.problem.phase)

    @property
    def sides(self) -> tuple[str, ...]:
        """The names of the boundary's sides: a box's x-, x+, ...; a shape's parts."""
        return sides_of(self.dim) if self.shape is None else self.shape.parts

    @property
    def steady(self) -> bool:
        """True for ``t_end: steady``: the state that A u + b = 0 gives (t_end is inf)."""
        return self.t_end == math.inf

    def parts(self) -> tuple[tuple[str, str, Condition], ...]:
        """The boundary's parts, (name, side, condition) in side order: a side of one
        condition is one part named after the side, a list of patches one part per patch."""
        return tuple(
            (side if p is c or p.name is None else p.name, side, p)  # a patch has a name
            for side in self.sides
            for c in [self.boundary[side]]
            for p in c.patches
        )

    @property
    def radiates(self) -> bool:
        """True when a wall's flux depends on its temperature (``radiation``): the nonlinear
        run (``sph.nonlinear``) solves it."""
        return any(c.nonlinear for _n, _s, c in self.parts())

    @property
    def unsteady_data(self) -> bool:
        """True when a wall datum or the source depends on t (b of du/dt = A u + b varies)."""
        data = [p.datum for c in self.boundary.values() for p in c.patches] + [self.source]
        return any(d is not None and d.uses_time for d in data)

    def probe_points(self) -> tuple[tuple[str, ...], np.ndarray]:
        """The probe names and their positions (n, dim)."""
        names = tuple(self.probes)
        return names, np.array([self.probes[n] for n in names], dtype=float).reshape(-1, self.dim)

    @property
    def homogeneous(self) -> bool:
        """True when k, rho and C are all constants."""
        return all(getattr(self, key).constant is not None for key in MATERIAL_KEYS)

    @property
    def K(self) -> np.ndarray | None:
        """The conductivity tensor (dim x dim) of an anisotropic material, else None; then
        ``conductivity`` is its largest principal value (the scale of step-size bounds)."""
        return None if self.tensor is None else np.array(self.tensor)

    @property
    def lam(self) -> float | None:
        """The diffusivity lambda = k / (rho C) of a homogeneous material (eq. 17)."""
        if not self.homogeneous:
            return None
        return self.conductivity.constant / (self.density.constant * self.heat_capacity.constant)

    @property
    def lengths(self) -> np.ndarray:
        return np.array([hi - lo for lo, hi in self.domain])

    def lattice(self, nx: int) -> tuple[float, tuple[int, ...]]:
        """dx and the particle count per axis of the lattice with ``nx`` along axis 0 (of
        the bounding box of a shape, whose lattice covers the box and is then clipped)."""
        if self.shape is not None:
            dx = spacing(self.lengths, nx, self.domain)
            return dx, tuple(int(math.ceil(L / dx - 1e-9)) for L in self.lengths)
        return lattice_shape(self.lengths, nx, self.domain)

    def wall_points(self, side: str) -> np.ndarray:
        """Points on ``side`` (``side_points``)."""
        return side_points(self.domain, self.shape, side)

    @property
    def nonlinear(self) -> bool:
        """True when the conductivity, density or heat capacity depends on the temperature
        T: rho C(T) u_t = div(k(T) grad u), the nonlinear run (``sph.nonlinear``)."""
        return any(getattr(self, key).uses_temperature for key in MATERIAL_KEYS)

    def material(
        self, points: np.ndarray, T: np.ndarray | float | None = None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """k, rho, C at ``points`` (n, dim) and, for a material that depends on the
        temperature, at the temperatures ``T`` there (without T such a material is
        refused, naming its key); each must come out finite and positive."""
        values = []
        for key in MATERIAL_KEYS:
            expression = getattr(self, key)
            if T is None and expression.uses_temperature:
                raise SpecError(
                    key,
                    f"{shown(expression.text)} depends on the temperature T, which only the "
                    "SPH solver's nonlinear run evaluates; give a material independent of T",
                )
            v = expression(points, T=T) if expression.uses_temperature else expression(points)
            if not np.all(np.isfinite(v)) or np.any(v <= 0):
                where = ""
                if expression.uses_temperature and T is not None:
                    at = np.flatnonzero(~(np.isfinite(v) & (v > 0)))[0]
                    temperature = np.broadcast_to(np.asarray(T, dtype=float), (len(v),))[at]
                    where = f" (at T = {temperature:.6g})"
                raise SpecError(
                    key,
                    f"must be finite and > 0 everywhere in the domain, "
                    f"got min {np.nanmin(v):g}{where} from {shown(expression.text)}",
                )
            values.append(v)
        return tuple(values)

    def phase_values(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The latent heat L, solidus T_s and liquidus T_l at ``points`` (each of its
        region's, with ``materials``; L = 0, T_s = T_l = 0 where nothing changes phase)."""
        if self.phase is None:
            zero = np.zeros(len(points))
            return zero, zero.copy(), zero.copy()
        regions = self.conductivity if isinstance(self.conductivity, Regions) else None
        index = regions.index(points) if regions is not None else None
        L, solidus, liquidus = self.phase.values(index, len(points))
        return L, solidus, liquidus

    def source_values(self, points: np.ndarray, t: float = 0.0) -> np.ndarray:
        """s at ``points`` and time t (zeros without a source); it must come out finite."""
        if self.source is None:
            return np.zeros(len(points))
        s = self.source(points, t)
        if not np.all(np.isfinite(s)):
            raise SpecError(
                "source", f"{shown(self.source.text)} is not finite everywhere in the domain"
            )
        return s

    def initial_values(self, points: np.ndarray) -> np.ndarray:
        u = self.initial(points)
        if not np.all(np.isfinite(u)):
            raise SpecError(
                "initial", f"{shown(self.initial.text)} is not finite everywhere in the domain"
            )
        return u


# -- problem ----------------------------------------------------------------------------


def _domain(value: Any, dim: int) -> tuple[tuple[tuple[float, float], ...], Shape | None]:
    """The bounding box and, for a domain other than a box, its shape (``sph.problem.geometry``)."""
    if isinstance(value, Mapping):
        shape = parse_shape("domain", value, dim)
        if isinstance(shape, Box):
            return shape.bounds, None
        return shape.bounds, shape
    return _box_domain(value, dim), None


def _box_domain(value: Any, dim: int) -> tuple[tuple[float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) != dim:
        raise SpecError(
            "domain",
            f"must be {dim} pairs [lo, hi] (one per axis for dim = {dim}), got {shown(value)}",
        )
    pairs = []
    for axis, pair in zip(AXES, value):
        key = f"domain.{axis}"
        if not isinstance(pair, (list, tuple)) or len(pair) != 2:
            raise SpecError(key, f"must be a pair [lo, hi], got {shown(pair)}")
        lo, hi = (number(key, v) for v in pair)
        if not hi > lo:
            raise SpecError(key, f"needs lo < hi, got [{lo:g}, {hi:g}]")
        if not math.isfinite(hi - lo):
            raise SpecError(key, f"is wider than floating point holds: [{lo:g}, {hi:g}]")
        pairs.append((lo, hi))
    return tuple(pairs)


WALL_SAMPLES = 201  # points per axis along a side at which a list of patches must hold


def wall_samples(domain: Sequence[tuple[float, float]], side: str) -> np.ndarray:
    """A grid of points on ``side`` of the box ``domain`` (its corners and edges included)."""
    axis, dim = AXES.index(side[0]), len(domain)
    count = WALL_SAMPLES if dim <= 2 else 41
    axes = [
        np.array([domain[a][0 if side[1] == "-" else 1]])
        if a == axis
        else np.linspace(*domain[a], count)
        for a in range(dim)
    ]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)


def side_points(
    domain: Sequence[tuple[float, float]], shape: Shape | None, side: str
) -> np.ndarray:
    """Points on ``side``: a grid on a box's face, or a shape's boundary samples on that part
    (WALL_SAMPLES along the largest extent of its bounding box)."""
    if shape is None:
        return wall_samples(domain, side)
    return shape.part_samples(shape.scale / WALL_SAMPLES, side)


def _boundary(
    value: Any, dim: int, domain: Sequence[tuple[float, float]], shape: Shape | None
) -> dict[str, Condition]:
    value = mapping("boundary", value)
    sides = sides_of(dim) if shape is None else shape.parts
    known = set(sides)
    for side in value:
        if side != "default" and side not in known:
            raise SpecError(
                f"boundary.{side}",
                f"unknown side for dim = {dim}; valid: {listing([*sides, 'default'])}",
            )
    resolved: dict[str, Condition] = {}
    taken: dict[str, tuple[int, set[int]]] = {}
    default = None  # the default condition, parsed once (a list of patches: once per side)
    for side in sides:
        key = f"boundary.{side}" if side in value else "boundary.default"
        if side in value:
            resolved[side] = parse_condition(key, value[side], dim, side)
        elif "default" in value:
            if default is None or isinstance(value["default"], (list, tuple)):
                default = parse_condition(key, value["default"], dim, side)
            resolved[side] = default
        else:
            raise SpecError("boundary", f"no condition for side {shown(side)} and no 'default'")
        if resolved[side].patches[0] is resolved[side]:  # one condition: it covers the side
            chosen = np.zeros(1, dtype=np.int64)
        else:  # patches must cover the side
            chosen = resolved[side].select(side_points(domain, shape, side))
        count, seen = taken.setdefault(key, (len(resolved[side].patches), set()))
        seen.update(chosen.tolist())
        if shape is not None and resolved[side].periodic:
            raise SpecError(f"boundary.{side}", "only the sides of a box can be periodic")
    for key, (count, seen) in taken.items():
        idle = sorted(set(range(count)) - seen)
        if count > 1 and idle:
            raise SpecError(
                f"{key}[{idle[0]}]",
                "selects no point of the wall that an earlier patch does not take",
            )
    names = [p.name for c in resolved.values() for p in c.patches if p.name is not None]
    if set(names) & set(SIDES):
        raise SpecError(
            "boundary",
            f"the patch name {sorted(set(names) & set(SIDES))[0]!r} is "
            "a side's name; the heat flows are reported by name",
        )
    for lo, hi in zip(sides[::2], sides[1::2]) if shape is None else ():
        if resolved[lo].periodic != resolved[hi].periodic:
            one, other = (lo, hi) if resolved[lo].periodic else (hi, lo)
            raise SpecError(
                f"boundary.{other}",
                f"{one} is periodic, so {other} must be "
                f"periodic too (an axis wraps round as a whole)",
            )
    return resolved


def _probes(
    value: Any, domain: Sequence[tuple[float, float]], shape: Shape | None = None
) -> dict[str, tuple[float, ...]]:
    """name -> a point of the closed domain (a point on a wall is allowed)."""
    value = mapping("probes", value)
    out = {}
    for name, point in value.items():
        key = f"probes.{name}"
        if not isinstance(point, (list, tuple)) or len(point) != len(domain):
            raise SpecError(
                key, f"must be a point of {len(domain)} coordinates, got {shown(point)}"
            )
        point = tuple(number(key, v) for v in point)
        for (lo, hi), v, axis in zip(domain, point, AXES):
            slack = 1e-12 * (hi - lo)
            if not lo - slack <= v <= hi + slack:
                raise SpecError(key, f"{axis} = {v:g} is outside the domain [{lo:g}, {hi:g}]")
        if shape is not None and shape.sdf(np.array([point]))[0] > 1e-9 * shape.scale:
            raise SpecError(key, f"{list(point)} is outside the domain")
        out[str(name)] = point
    return out


class Regions(Expression):
    """A material field given by regions (``materials``): at each point the value of the
    first region whose ``where`` holds there (a region without ``where`` holds everywhere)."""

    def __init__(
        self, key: str, regions: list[tuple[str, Expression | None, Expression]], dim: int
    ):
        text = "; ".join(f"{name}: {value.text}" for name, _w, value in regions)
        super().__init__(text, dim, None, None)
        self.key, self.regions = key, regions

    def index(self, points: ArrayLike) -> np.ndarray:
        """The index of the region that holds at each point."""
        points = np.asarray(points, dtype=np.float64)
        out = np.full(len(points), -1, dtype=np.int64)
        for number_ in reversed(
            range(len(self.regions))
        ):  # an earlier region overrides a later one
            where = self.regions[number_][1]
            out = (
                np.where(where(points) != 0, number_, out)
                if where is not None
                else np.full_like(out, number_)
            )
        if np.any(out < 0):
            raise SpecError(
                "materials",
                f"the point {points[out < 0][0].tolist()} lies in no "
                "region; end the list with a region without 'where'",
            )
        return out

    def holds(self, number: int, points: ArrayLike) -> np.ndarray:
        """index(points) == number, from the regions up to ``number`` only (the later ones
        cannot change it) when the last region holds everywhere (no point lies in none)."""
        if self.regions[-1][1] is not None:
            return self.index(points) == number
        points = np.asarray(points, dtype=np.float64)
        where = self.regions[number][1]
        out = np.ones(len(points), dtype=bool) if where is None else where(points) != 0
        for _name, earlier, _value in self.regions[:number]:
            assert earlier is not None  # only the last region may omit where (_regions)
            out &= earlier(points) == 0
        return out

    def __call__(self, points: ArrayLike, t: float = 0.0, T: object = None) -> np.ndarray:
        points = np.asarray(points, dtype=np.float64)  # (no region depends on T)
        region, out = self.index(points), np.full(len(points), np.nan)
        for number_, (_name, _where, value) in enumerate(self.regions):
            hit = region == number_
            out[hit] = value(points[hit]) if hit.any() else out[hit]
        return out


MATERIAL_REGION_KEYS = ("name", "where") + MATERIAL_KEYS + PHASE_KEYS


def _regions(value: Any, dim: int) -> dict[str, Expression]:
    """The material fields of ``materials: [{name, where, conductivity, density,
    heat_capacity}, ...]`` (first match wins; only the last may omit ``where``)."""
    if not isinstance(value, (list, tuple)) or not value:
        raise SpecError("materials", f"must be a non-empty list of regions, got {shown(value)}")
    regions = []
    for index, region in enumerate(value):
        key = f"materials[{index}]"
        region = mapping(key, region)
        for k in region:
            if k not in MATERIAL_REGION_KEYS:
                raise unknown_key(f"{key}.{k}", MATERIAL_REGION_KEYS)
        name = str(region.get("name", f"region{index}"))
        if "where" not in region and index != len(value) - 1:
            raise SpecError(
                f"{key}.where",
                "only the last region may omit 'where' (the regions after it could never apply)",
            )
        where = (
            parse_expression(region["where"], f"{key}.where", dim) if "where" in region else None
        )
        fields = {}
        for k in MATERIAL_KEYS:
            expr = parse_expression(region.get(k, 1.0), f"{key}.{k}", dim)
            if expr.constant is not None:
                number(f"{key}.{k}", expr.constant, positive=True)
            fields[k] = expr
        regions.append((name, where, fields))
    return {k: Regions(k, [(n, w, f[k]) for n, w, f in regions], dim) for k in MATERIAL_KEYS}


def _material_conflicts(spec: Mapping) -> None:
    """Refuse two ways of giving the material at once: ``materials`` beside any of the
    others, ``diffusivity`` beside conductivity, density or heat_capacity (a tensor or not:
    one of them would be ignored)."""
    given = [k for k in MATERIAL_KEYS if k in spec]
    if "materials" in spec and (given or "diffusivity" in spec):
        raise SpecError(
            "materials",
            "give either materials or diffusivity / conductivity / density / heat_capacity, "
            "not both",
        )
    if "diffusivity" in spec and given:
        raise SpecError(
            given[0], "give either diffusivity or conductivity/density/heat_capacity, not both"
        )


def _tensor_material(spec: Mapping, dim: int) -> tuple[dict[str, Expression], np.ndarray] | None:
    """k, rho, C and K when ``conductivity`` or ``diffusivity`` is a tensor (sph.problem.anisotropy):
    k is then K's largest principal value; a diffusivity tensor has rho = C = 1."""
    key = next((k for k in ("conductivity", "diffusivity") if is_tensor(spec.get(k))), None)
    if key is None:
        return None
    if "materials" in spec:
        raise SpecError("materials", "give either materials or a conductivity tensor, not both")
    if key == "diffusivity" and any(k in spec for k in MATERIAL_KEYS):
        raise SpecError(
            "diffusivity", "give either diffusivity or conductivity/density/heat_capacity, not both"
        )
    K = parse_tensor(spec[key], dim, key)
    fields = {"conductivity": parse_expression(float(np.linalg.eigvalsh(K).max()), key, dim)}
    for k in ("density", "heat_capacity"):
        fields[k] = parse_expression(spec.get(k, 1.0) if key == "conductivity" else 1.0, k, dim)
        if fields[k].constant is None:
            raise SpecError(
                k, "with a conductivity tensor, density and heat_capacity must be constants"
            )
        number(k, fields[k].constant, positive=True)
    return fields, K


def _material(spec: Mapping, dim: int) -> tuple[dict[str, Expression], float | None]:
    given = [k for k in MATERIAL_KEYS if k in spec]
    if "materials" in spec:
        if given or "diffusivity" in spec:
            raise SpecError(
                "materials",
                "give either materials or diffusivity / conductivity "
                "/ density / heat_capacity, not both",
            )
        return _regions(spec["materials"], dim), None
    if "diffusivity" in spec:
        if given:
            raise SpecError(
                given[0], "give either diffusivity or conductivity/density/heat_capacity, not both"
            )
        lam = number("diffusivity", spec["diffusivity"], positive=True)
        return (
            {
                "conductivity": parse_expression(lam, "conductivity", dim),
                "density": parse_expression(1.0, "density", dim),
                "heat_capacity": parse_expression(1.0, "heat_capacity", dim),
            },
            lam,
        )
    if "conductivity" not in spec:
        raise SpecError(
            "diffusivity",
            "missing: give diffusivity, or conductivity "
            "(with optional density and heat_capacity), or materials",
        )
    fields = {}
    for key in MATERIAL_KEYS:
        raw = spec.get(key, 1.0)
        expr = parse_expression(raw, key, dim, temperature=True)
        if expr.constant is not None:
            number(key, expr.constant, positive=True)
        fields[key] = expr
    return fields, None


def _times(spec: Mapping) -> tuple[float | None, tuple[float, ...]]:
    t_end = None
    if spec.get("t_end") == "steady":  # the limit t -> inf: solve A u + b = 0
        if spec.get("output_times"):
            raise SpecError("output_times", "a steady problem has no times to store")
        t_end = math.inf
    elif "t_end" in spec:
        t_end = number("t_end", spec["t_end"], positive=True)
    raw = spec.get("output_times", [])
    if not isinstance(raw, (list, tuple)):
        raise SpecError("output_times", f"must be a list of times, got {shown(raw)}")
    times = tuple(number("output_times", t, nonnegative=True) for t in raw)
    if any(b <= a for a, b in zip(times, times[1:])):
        raise SpecError("output_times", f"must be strictly increasing, got {list(times)}")
    if t_end is not None and times and times[-1] > t_end * (1 + 1e-12):
        raise SpecError("output_times", f"{times[-1]:g} is after t_end = {t_end:g}")
    return t_end, times


PROBLEMS_KEPT = 64  # distinct problems a process keeps parsed (shared_problem)
_PARSED: dict[tuple, Problem] = {}


def shared_problem(spec: Mapping) -> Problem:
    """``problem_from(spec)``, parsed once per distinct problem part: the runs of a sweep
    share their problem (planning the eleven studies of the default config parsed 1,202
    run specs of a few dozen problems, each checking its walls' patches at WALL_SAMPLES
    points a side). The key is an exact copy of the problem keys' plain data (dicts in
    their order, lists, strings, numbers by type and bits); a spec holding anything else
    is parsed every time. Only a box's Problem is shared: a shape keeps state from its use
    (a Composite's search tree at the finest spacing it has seen), so a domain with a
    shape is parsed anew for each spec, as before."""
    try:
        key = _plain_key({k: spec[k] for k in PROBLEM_KEYS if k in spec})
    except TypeError:
        return problem_from(spec)
    if key in _PARSED:
        return _PARSED[key]
    problem = problem_from(spec)
    if problem.shape is None:
        if len(_PARSED) >= PROBLEMS_KEPT:
            del _PARSED[next(iter(_PARSED))]
        _PARSED[key] = problem
    return problem


def _plain_key(value: object) -> tuple:
    if isinstance(value, Mapping):
        return ("map", tuple((_plain_key(k), _plain_key(v)) for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_plain_key(v) for v in value))
    if type(value) is float:  # by its bits: -0.0 is not 0.0
        return ("float", value.hex())
    if value is None or type(value) in (str, bool, int):
        return (type(value).__name__, value)
    raise TypeError(f"not plain data: {type(value).__name__}")


def problem_from(spec: Mapping) -> Problem:
    """The Problem of a mapping whose keys have been checked (the method keys are ignored)."""
    if "dim" not in spec:
        raise SpecError("dim", "missing: give the space dimension 1, 2 or 3")
    dim = integer("dim", spec["dim"])
    if dim not in (1, 2, 3):
        raise SpecError("dim", f"must be 1, 2 or 3, got {dim}")
    for key in ("domain", "initial", "boundary"):
        if key not in spec:
            raise SpecError(key, "missing")
    domain, shape = _domain(spec["domain"], dim)
    _material_conflicts(spec)
    tensor = _tensor_material(spec, dim)
    material, lam = (tensor[0], None) if tensor else _material(spec, dim)
    t_end, output_times = _times(spec)
    description = spec.get("description", "")
    if not isinstance(description, str):
        raise SpecError("description", f"must be a string, got {shown(description)}")
    source = (
        parse_expression(spec["source"], "source", dim, time=True) if "source" in spec else None
    )
    problem = Problem(
        dim=dim,
        domain=domain,
        initial=parse_expression(spec["initial"], "initial", dim),
        probes=_probes(spec.get("probes", {}), domain, shape),
        source=source,
        boundary=_boundary(spec["boundary"], dim, domain, shape),
        t_end=t_end,
        output_times=output_times,
        diffusivity=lam,
        description=description,
        shape=shape,
        tensor=None if tensor is None else tuple(map(tuple, tensor[1])),
        conductivity=material["conductivity"],
        density=material["density"],
        heat_capacity=material["heat_capacity"],
    )
    if tensor is not None:
        _tensor_walls(problem)
    phases = parse_phases(spec, spec["materials"] if "materials" in spec else None)
    if phases is not None:
        problem = replace(problem, phase=phases)
        _phase_material(problem)
    if problem.radiates and problem.initial.constant is not None and problem.initial.constant < 0:
        raise SpecError(
            "initial",
            f"{problem.initial.constant:g} is a negative absolute temperature: with a "
            "radiation wall the temperatures are kelvin (>= 0)",
        )
    for _name, side, condition in problem.parts() if problem.radiates else ():
        datum = condition.datum
        if condition.fixes_value and datum is not None and (datum.constant or 0.0) < 0:
            raise SpecError(
                f"boundary.{side}.value",
                f"{datum.constant:g} is a negative absolute temperature: with a radiation "
                "wall the temperatures are kelvin (>= 0)",
            )
    if "velocity" in spec and problem.radiates:
        raise SpecError("velocity", "a radiation wall is solved for a material at rest here")
    if "velocity" in spec and problem.phase is not None:
        raise SpecError(
            "velocity",
            "a material that changes phase (latent_heat) is solved at rest here; give no velocity",
        )
    if "velocity" in spec and problem.nonlinear:
        raise SpecError(
            "velocity",
            "a material whose conductivity, density or heat capacity depends on T is "
            "solved at rest here; give no velocity, or a material independent of T",
        )
    if "velocity" in spec:
        problem = replace(problem, velocity=_velocity(spec["velocity"], problem))
    if problem.steady and problem.unsteady_data:
        raise SpecError(
            "t_end",
            "steady: the wall data and the source must not depend on t "
            "(a steady state needs constant data); give a t_end",
        )
    return problem


def _phase_material(problem: Problem) -> None:
    """A phase change takes a density and heat capacity independent of T (its enthalpy
    rho C (T - T_s) + rho L f(T) is then piecewise linear, sph.nonlinear.enthalpy), a
    material at rest and a transient run."""
    for key in ("density", "heat_capacity"):
        expression = getattr(problem, key)
        if expression.uses_temperature:
            raise SpecError(
                key,
                f"{shown(expression.text)} depends on T: with a phase change (latent_heat) "
                "the density and heat capacity are independent of T, the latent heat "
                "giving the change of the heat content at melting",
            )
    if problem.steady:
        raise SpecError(
            "t_end",
            "steady: a steady state does not depend on the latent heat; give a t_end for "
            "the melting or freezing, or no latent_heat for the steady state",
        )
    if problem.tensor is not None:
        raise SpecError("latent_heat", "a phase change takes a scalar conductivity here")


def _velocity(value: Any, problem: Problem) -> Flow:
    """The ``velocity`` key, checked against the problem: no steady state, no divergence,
    no flow across a wall (``sph.problem.flows.check_flow``)."""
    flow = parse_velocity(value, problem.dim)
    if problem.steady:
        raise SpecError("velocity", "a moving material has no steady state here; give a t_end")
    walls = []
    for name, side, condition in problem.parts():
        if condition.periodic:
            continue
        points = problem.wall_points(side)
        if problem.shape is None:
            normal = np.zeros(problem.dim)
            normal[AXES.index(side[0])] = 1.0 if side[1] == "+" else -1.0
            normals = np.broadcast_to(normal, points.shape)
        else:
            normals = problem.shape.project(points)[1]
        walls.append((name, points, normals))
    inside = problem.shape.contains if problem.shape is not None else None
    check_flow(flow, problem.domain, walls, inside, problem.t_end)
    return flow


def _tensor_walls(problem: Problem) -> None:
    """A tensor's walls fix the value or wrap round: the flux of a neumann or robin side is
    n . K grad u, with a tangential part that the wall treatments do not model."""
    for name, side, condition in problem.parts():
        if not (condition.fixes_value or condition.periodic):
            raise SpecError(
                f"boundary.{side}",
                f"{name} is {condition.describe()}, but with a "
                "conductivity tensor only dirichlet and periodic "
                "sides are modelled",
            )


def parse_problem(spec: Mapping | Problem) -> Problem:
    """Validate the problem keys of a run spec (no method keys allowed)."""
    if isinstance(spec, Problem):
        return spec
    spec = mapping("problem", spec)
    plain_data("problem", spec)  # bounded plain data before anything walks it
    for key in spec:
        if key not in PROBLEM_KEYS:
            raise unknown_key(key, PROBLEM_KEYS)
    return problem_from(spec)


def set_key(spec: dict, dotted: str, value: Any, remove: bool = False) -> dict:
    """A copy of ``spec`` with ``dotted`` (e.g. ``boundary.default.value``) set to value,
    or with it removed (``remove``: to switch ``t_end`` to ``steps``, say)."""
    out = dict(spec)
    head, _, rest = dotted.partition(".")
    if not head:
        raise SpecError(dotted, "empty key")
    if rest:
        inner = out.get(head, {})
        if not isinstance(inner, Mapping):
            raise SpecError(head, f"is not a mapping, cannot set {dotted}")
        out[head] = set_key(dict(inner), rest, value, remove)
    elif remove:
        out.pop(head, None)
    else:
        out[head] = value
    return out
