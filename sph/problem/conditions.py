"""Boundary conditions of the heat problem, one class per type (docs/run-spec.md,
"Boundary conditions").

A condition is parsed from its spec mapping and holds its data (``datum``: the wall value,
the flux or T_inf, an expression of the wall point and of t; robin's ``h``) and what the
problem and the SPH solver need of it:

* ``rule``: the ghost rule. A ghost at distance d beyond the wall, the image of a point at
  distance d inside it, takes u_g = factor u_image + coefficient g, where g is the
  condition's datum at the wall point between them. SPH mirror ghosts and reference.fd's
  ghost cells of a varying side both use it; composing it per axis gives the edge and
  corner ghosts.
* ``phantom_value``: whether a fixed phantom particle may hold the datum (the paper's layers).
* ``fixes_value``, ``anchors``, ``periodic``: whether it fixes the wall value, ties u to a
  level, wraps round.

How a reference solver poses a condition (py-pde's conditions, scikit-fem's terms, the
exact series) is that reference's table keyed by condition type, in ``reference``: a new
condition type is one class here and an entry (or a stated refusal) in each of those.

A side may instead hold a list of conditions, each with ``where`` (an expression of the
coordinates) selecting its part of the side, the first that holds winning: a
:class:`Patches`, which answers ``select`` (the patch of each wall point) and whose
``patches`` the solvers treat one by one (a single condition is its own only patch).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import ClassVar, Mapping

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.expressions import Expression, parse_expression
from sph.problem.registry import Entry, Registry
from sph.problem.validate import mapping, number, shown, unknown_key


@dataclass(frozen=True)
class ConditionType(Entry):
    """A registered condition type: its spec keys and the class that implements it."""

    name: str
    description: str
    cls: type = field(repr=False)

    def constraints(self) -> dict:
        return {"keys": self.cls.keys, "fixes_value": self.cls.fixes_value}


CONDITIONS: Registry[ConditionType] = Registry("boundary condition", ConditionType, "cls")


@dataclass(frozen=True)
class Condition:
    """Base of the condition types (``@CONDITIONS.register(name)`` on a subclass)."""

    keys: ClassVar[tuple[str, ...]]
    fixes_value: ClassVar[bool]
    datum_key: ClassVar[str | None] = None  # the spec key of the datum g of ``rule``
    anchors: ClassVar[bool] = True  # ties u to a level (a steady state is unique with one)
    periodic: ClassVar[bool] = False  # the side wraps round to its partner (no wall)
    nonlinear: ClassVar[bool] = False  # its flux depends on the wall temperature (radiation)
    lowest: ClassVar[float] = -np.inf  # the lowest wall temperature its flux takes

    datum: Expression | None = None
    where: Expression | None = None  # the part of the side it holds on (a patch)
    name: str | None = None  # the patch's name in the heat flows

    @classmethod
    def parse(cls, key: str, spec: Mapping, dim: int) -> "Condition":
        raise NotImplementedError

    def rule(self, distance: np.ndarray, conductivity: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(factor, coefficient): u_ghost = factor u_image + coefficient g (arrays)."""
        raise NotImplementedError

    def describe(self) -> str:
        """The condition as an equation, for people."""
        raise NotImplementedError

    def solved(self, material_of_T: bool) -> bool:
        """Whether the nonlinear run solves this wall's flux per ghost from the state
        (``sph.nonlinear.walls``): a flux of the wall temperature, or any flux with a
        conductivity of T (the rule needs k at the unknown wall temperature). Its ghosts
        then take ``image``, their data the state's."""
        return self.nonlinear

    def image(
        self, distance: np.ndarray, conductivity: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Neumann's symmetric image with the flux as datum, u_g = u_s - 2 d q / k_s."""
        return np.ones_like(distance), -2 * distance / conductivity

    def flux(self, u: np.ndarray, datum: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, dq/du): the flux -k du/dn at wall temperature u, given the datum."""
        raise SpecError("boundary", f"a {self.type} wall has no flux of its wall temperature")

    def at_wall(self, conductivity: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(alpha, beta, scale) of the condition as alpha u + beta du/dn = scale g at the
        wall point (n outward): the constraint of a wall particle's fit
        (``sph.discretise.mls.constrained_weights``)."""
        raise NotImplementedError

    def data(self, points: np.ndarray, t: float = 0.0) -> np.ndarray:
        """The datum g at wall ``points`` (n, dim) at time t (zeros for a condition without)."""
        if self.datum is None:
            return np.zeros(len(points))
        return self.datum(points, t)

    @property
    def varies(self) -> bool:
        """True when the datum depends on the wall point or on t."""
        return self.datum is not None and self.datum.constant is None

    @property
    def patches(self) -> tuple["Condition", ...]:
        return (self,)

    def select(self, points: np.ndarray) -> np.ndarray:
        """The index into ``patches`` of the patch holding at each wall point."""
        return np.zeros(len(points), dtype=np.int64)

    def phantom_value(self, side: str) -> None:
        """Refuse phantoms beyond ``side`` unless the condition fixes the wall value."""
        if not self.fixes_value:
            raise SpecError(
                "ghosts",
                f"phantom particles hold a wall value (dirichlet) but side "
                f"{side} is {self.type}; use ghosts: mirror",
            )

    @property
    def type(self) -> str:
        """The spec name this class is registered under."""
        return next(e.name for e in CONDITIONS.entries() if e.cls is type(self))


def _datum(key: str, spec: Mapping, name: str, dim: int, default=None) -> Expression:
    """The datum ``name`` of a condition: a number or an expression of x, y, z and t."""
    if name not in spec and default is None:
        raise SpecError(f"{key}.{name}", "missing")
    return parse_expression(spec.get(name, default), f"{key}.{name}", dim, time=True)


@CONDITIONS.register("dirichlet")
@dataclass(frozen=True)
class Dirichlet(Condition):
    """u = value on the side (value: a number or an expression of x, y, z and t)."""

    keys: ClassVar[tuple[str, ...]] = ("type", "value")
    fixes_value: ClassVar[bool] = True
    datum_key: ClassVar[str] = "value"

    @classmethod
    def parse(cls, key, spec, dim):
        if "value" not in spec:
            raise SpecError(f"{key}.value", "a dirichlet condition needs a value")
        return cls(datum=_datum(key, spec, "value", dim))

    def rule(self, distance, conductivity):
        """Antisymmetric image through the wall value: u_g = 2 g - u_s."""
        return -np.ones_like(distance), np.full_like(distance, 2.0)

    def describe(self):
        return f"u = {self.datum.text}"

    def at_wall(self, conductivity):
        """u = g."""
        one = np.ones_like(conductivity)
        return one, 0 * one, one


@CONDITIONS.register("neumann")
@dataclass(frozen=True)
class Neumann(Condition):
    """-k du/dn = flux on the side (n the outward normal; flux 0 = insulated)."""

    keys: ClassVar[tuple[str, ...]] = ("type", "flux")
    fixes_value: ClassVar[bool] = False
    datum_key: ClassVar[str] = "flux"
    anchors: ClassVar[bool] = False

    @classmethod
    def parse(cls, key, spec, dim):
        return cls(datum=_datum(key, spec, "flux", dim, default=0.0))

    def rule(self, distance, conductivity):
        """Symmetric image with the flux term: u_g = u_s - 2 d q / k_s."""
        return self.image(distance, conductivity)

    def solved(self, material_of_T):
        """A flux other than 0 with a conductivity of T."""
        return material_of_T and not (self.datum is not None and self.datum.constant == 0)

    def flux(self, u, datum):
        """q, a datum of the wall point and t."""
        return datum + 0 * u, 0 * u

    def at_wall(self, conductivity):
        """-k du/dn = q."""
        return np.zeros_like(conductivity), -conductivity, np.ones_like(conductivity)

    def describe(self):
        return f"-k du/dn = {self.datum.text}" + (
            " (insulated)" if self.datum.constant == 0 else ""
        )


@CONDITIONS.register("robin")
@dataclass(frozen=True)
class Robin(Condition):
    """-k du/dn = h (u - T_inf) on the side: a convective wall (h = 1 / resistance)."""

    keys: ClassVar[tuple[str, ...]] = ("type", "h", "resistance", "T_inf")
    fixes_value: ClassVar[bool] = False
    datum_key: ClassVar[str] = "T_inf"

    h: float = 0.0

    @classmethod
    def parse(cls, key, spec, dim):
        given = [k for k in ("h", "resistance") if k in spec]
        if len(given) != 1:
            raise SpecError(
                f"{key}.h",
                "a robin condition needs exactly one of h (the heat "
                f"transfer coefficient) and resistance = 1/h, got "
                f"{' and '.join(given) or 'neither'}",
            )
        value = number(f"{key}.{given[0]}", spec[given[0]], positive=True)
        if "T_inf" not in spec:
            raise SpecError(
                f"{key}.T_inf",
                "a robin condition needs T_inf, the temperature the wall exchanges heat with",
            )
        return cls(
            h=value if given[0] == "h" else 1.0 / value, datum=_datum(key, spec, "T_inf", dim)
        )

    def rule(self, distance, conductivity):
        """The ghost that makes the two-point flux balance hold at the wall: with
        u_w = (u_s + u_g) / 2 and du/dn = (u_g - u_s) / 2d, -k du/dn = h (u_w - T_inf) gives
        u_g = ((1 - b) u_s + 2 b T_inf) / (1 + b), b = h d / k (Neumann at b = 0,
        Dirichlet T_inf as b -> inf)."""
        b = self.h * distance / conductivity
        return (1 - b) / (1 + b), 2 * b / (1 + b)

    def at_wall(self, conductivity):
        """h u + k du/dn = h T_inf."""
        h = np.full_like(conductivity, self.h)
        return h, conductivity, h

    def solved(self, material_of_T):
        return material_of_T

    def flux(self, u, datum):
        """h (u - T_inf)."""
        return self.h * (u - datum), np.full_like(u, self.h)

    def describe(self):
        return f"-k du/dn = {self.h:g} (u - {self.datum.text})"


SIGMA = 5.670374419e-8  # the Stefan-Boltzmann constant, W m^-2 K^-4 (CODATA 2018, exact)


@CONDITIONS.register("radiation")
@dataclass(frozen=True)
class Radiation(Condition):
    """-k du/dn = emissivity sigma (u^4 - T_inf^4) on the side: a grey wall radiating to
    surroundings at T_inf, temperatures absolute (kelvin).

    Its ghost rule is nonlinear: the flux depends on the wall temperature. ``rule`` gives
    its linear part, the symmetric image of neumann, u_g = u_s - 2 d q / k_s, whose datum
    q (the flux) the nonlinear run fills in from the state (``sph.nonlinear.walls``):
    with u_w = (u_s + u_g) / 2 and
    beta = emissivity sigma d / k_s, the flux balance is the quartic
    beta u_w^4 + u_w = u_s + beta T_inf^4 in the wall temperature."""

    keys: ClassVar[tuple[str, ...]] = ("type", "emissivity", "T_inf")
    fixes_value: ClassVar[bool] = False
    datum_key: ClassVar[str] = "T_inf"
    nonlinear: ClassVar[bool] = True
    lowest: ClassVar[float] = 0.0

    emissivity: float = 1.0

    @classmethod
    def parse(cls, key, spec, dim):
        if "emissivity" not in spec:
            raise SpecError(f"{key}.emissivity", "a radiation condition needs its emissivity")
        emissivity = number(f"{key}.emissivity", spec["emissivity"], positive=True)
        if emissivity > 1:
            raise SpecError(
                f"{key}.emissivity", f"must be in (0, 1] (a grey surface), got {emissivity:g}"
            )
        if "T_inf" not in spec:
            raise SpecError(
                f"{key}.T_inf",
                "a radiation condition needs T_inf, the absolute temperature (K) of the "
                "surroundings it radiates to",
            )
        datum = _datum(key, spec, "T_inf", dim)
        if datum.constant is not None and datum.constant < 0:
            raise SpecError(
                f"{key}.T_inf",
                f"{datum.constant:g} is a negative absolute temperature: radiation takes "
                "kelvin temperatures (>= 0)",
            )
        return cls(emissivity=emissivity, datum=datum)

    def data(self, points, t=0.0):
        values = super().data(points, t)
        if np.any(values < 0):
            raise SpecError(
                f"boundary.{self.datum_key}",
                f"{shown(self.datum.text)} is {values.min():g} on the wall at t = {t:g}: a "
                "negative absolute temperature (radiation takes kelvin temperatures)",
            )
        return values

    def rule(self, distance, conductivity):
        """The linear part: neumann's symmetric image with the flux as its datum."""
        return self.image(distance, conductivity)

    def flux(self, u, datum):
        """emissivity sigma (u^4 - T_inf^4)."""
        return self.emissivity * SIGMA * (u**4 - datum**4), 4 * self.emissivity * SIGMA * u**3

    def at_wall(self, conductivity):
        raise SpecError(
            "ghosts",
            "a radiation wall's condition is nonlinear in the wall temperature: use ghosts: mirror",
        )

    def describe(self):
        return f"-k du/dn = {self.emissivity:g} sigma (u^4 - {self.datum.text}^4)"


@CONDITIONS.register("periodic")
@dataclass(frozen=True)
class Periodic(Condition):
    """The side wraps round to the opposite side of its axis (give it on both)."""

    keys: ClassVar[tuple[str, ...]] = ("type",)
    fixes_value: ClassVar[bool] = False
    anchors: ClassVar[bool] = False
    periodic: ClassVar[bool] = True

    @classmethod
    def parse(cls, key, spec, dim):
        return cls()

    def rule(self, distance, conductivity):
        """A periodic ghost is a translated copy of a real particle: u_g = u_s."""
        return np.ones_like(distance), np.zeros_like(distance)

    def describe(self):
        return "periodic"


@dataclass(frozen=True)
class Patches(Condition):
    """A side of several conditions, each on the part where its ``where`` holds (the first
    that holds wins; the last may omit ``where`` to cover the rest)."""

    keys: ClassVar[tuple[str, ...]] = ()
    fixes_value: ClassVar[bool] = False

    parts: tuple[Condition, ...] = ()
    side: str = ""

    @property
    def patches(self):
        return self.parts

    @property
    def anchors(self):
        return any(p.anchors for p in self.parts)

    @property
    def varies(self):
        return True

    @property
    def type(self):
        return "patches"

    def select(self, points):
        """First match wins; a wall point no patch holds is a SpecError."""
        out = np.full(len(points), -1, dtype=np.int64)
        for index, patch in enumerate(self.parts):
            hit = (out < 0) & ((patch.where(points) != 0) if patch.where is not None else True)
            out[hit] = index
        if np.any(out < 0):
            point = ", ".join(f"{v:g}" for v in points[np.argmax(out < 0)])
            raise SpecError(
                f"boundary.{self.side}",
                f"no patch holds at the wall point "
                f"({point}); end the list with a condition "
                "without 'where'",
            )
        return out

    def phantom_value(self, side):
        for patch in self.parts:
            patch.phantom_value(side)

    def describe(self):
        return "; ".join(f"{p.name}: {p.describe()}" for p in self.parts)

    def rule(self, distance, conductivity):
        raise SpecError(f"boundary.{self.side}", "a side of patches has a rule per patch")


PATCH_KEYS = ("where", "name")


def parse_condition(key: str, spec, dim: int, side: str = "") -> Condition:
    """The condition of one side from its spec mapping ``{type: ..., ...}``, or the
    :class:`Patches` of a list of such mappings, each with ``where`` (and ``name``)."""
    if isinstance(spec, (list, tuple)):
        return _patches(key, spec, dim, side)
    spec = mapping(key, spec)
    cls = CONDITIONS[CONDITIONS.choose(f"{key}.type", spec.get("type"))].cls
    for k in spec:
        if k not in cls.keys:
            raise unknown_key(f"{key}.{k}", cls.keys)
    return cls.parse(key, spec, dim)


def _patches(key: str, specs, dim: int, side: str) -> Patches:
    if not specs:
        raise SpecError(key, "a list of patches must not be empty")
    parts = []
    for index, spec in enumerate(specs):
        here = f"{key}[{index}]"
        spec = dict(mapping(here, spec))
        where, name = spec.pop("where", None), spec.pop("name", f"{side}[{index}]")
        if where is None and index != len(specs) - 1:
            raise SpecError(
                f"{here}.where",
                "only the last patch may omit 'where' (the patches after it could never apply)",
            )
        condition = parse_condition(here, spec, dim)
        if condition.periodic:
            raise SpecError(
                f"{here}.type", "a periodic side wraps round as a whole; it cannot be a patch"
            )
        if not isinstance(name, str) or not name:
            raise SpecError(f"{here}.name", f"must be a non-empty string, got {shown(name)}")
        parts.append(
            dataclasses.replace(
                condition,
                name=name,
                where=None if where is None else parse_expression(where, f"{here}.where", dim),
            )
        )
    return Patches(parts=tuple(parts), side=side)
