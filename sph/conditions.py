"""Boundary conditions of the heat problem, one class per type (docs/run-spec.md,
"Boundary conditions").

A condition is parsed from its spec mapping and then answers, for every solver of the
project, how it enters that solver, so that a new condition type is one class here
(and its tests) and no branch elsewhere:

* ``mirror_rule``: the SPH ghost rule. A mirror ghost at distance d beyond the wall of a
  source particle with the affine value s u + c gets the value s' u + c'.
* ``phantom_value``: the value a fixed phantom particle holds (the paper's layers).
* ``pypde``: the py-pde boundary condition (its ``{"value": ...}``, ``{"derivative": ...}``,
  ``{"type": "mixed", ...}`` mappings), and ``reflection``: the factor r of a ghost cell
  u_g = r u_inner + beta.
* ``fem_terms``: the scikit-fem terms, on a side object that offers ``fix(value)``
  (essential), ``flux(q)`` (natural term -int q v ds) and ``robin(h, T)`` (the terms
  int h u v ds and int h T v ds).
* ``series``, ``fixes_value`` and ``value``/``flux``: what the exact series need (they
  take dirichlet and neumann sides: eigenfunctions vanish or have zero slope at the wall;
  the polynomial lift takes the data).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Mapping

import numpy as np

from .errors import SpecError
from .registry import Entry, Registry
from .validate import choice, mapping, number, unknown_key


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
    series: ClassVar[bool] = True  # the exact series of reference.analytic handle it
    anchors: ClassVar[bool] = True  # ties u to a level (a steady state is unique with one)
    periodic: ClassVar[bool] = False  # the side wraps round to its partner (no wall)

    value: float = 0.0
    flux: float = 0.0

    @classmethod
    def parse(cls, key: str, spec: Mapping) -> "Condition":
        raise NotImplementedError

    def mirror_rule(self, scale, offset, distance, conductivity):
        """(scale', offset') of a ghost mirrored at ``distance`` from the wall (arrays)."""
        raise NotImplementedError

    def describe(self) -> str:
        """The condition as an equation, for people."""
        raise NotImplementedError

    def reflection(self, distance: float, conductivity: float) -> float:
        """r in u_ghost = r u_image + c for a ghost at ``distance`` beyond the wall."""
        scale, _offset = self.mirror_rule(np.ones(1), np.zeros(1), np.full(1, distance),
                                          np.full(1, conductivity))
        return float(scale[0])

    def phantom_value(self, side: str) -> float:
        """The value of the phantom particles beyond ``side``; only a fixed value has one."""
        raise SpecError("ghosts", f"phantom particles hold a wall value (dirichlet) but side "
                                  f"{side} is {self.type}; use ghosts: mirror")

    def pypde(self, conductivity) -> dict:
        raise NotImplementedError

    def fem_terms(self, side) -> None:
        raise NotImplementedError

    @property
    def type(self) -> str:
        """The spec name this class is registered under."""
        return next(e.name for e in CONDITIONS.entries() if e.cls is type(self))

    @property
    def value_bound(self) -> float:
        """|u| the condition imposes on the wall (for the maximum-principle bound)."""
        return 0.0


@CONDITIONS.register("dirichlet")
@dataclass(frozen=True)
class Dirichlet(Condition):
    """u = value on the side."""

    keys: ClassVar[tuple[str, ...]] = ("type", "value")
    fixes_value: ClassVar[bool] = True

    @classmethod
    def parse(cls, key, spec):
        if "value" not in spec:
            raise SpecError(f"{key}.value", "a dirichlet condition needs a value")
        return cls(value=number(f"{key}.value", spec["value"]))

    def mirror_rule(self, scale, offset, distance, conductivity):
        """Antisymmetric image through the wall value: u_g = 2 v - u_s."""
        return -scale, 2 * self.value - offset

    def phantom_value(self, side):
        return self.value

    def describe(self):
        return f"u = {self.value:g}"

    def pypde(self, conductivity):
        return {"value": self.value}

    def fem_terms(self, side):
        side.fix(self.value)

    @property
    def value_bound(self):
        return abs(self.value)


@CONDITIONS.register("neumann")
@dataclass(frozen=True)
class Neumann(Condition):
    """-k du/dn = flux on the side (n the outward normal; flux 0 = insulated)."""

    keys: ClassVar[tuple[str, ...]] = ("type", "flux")
    fixes_value: ClassVar[bool] = False
    anchors: ClassVar[bool] = False

    @classmethod
    def parse(cls, key, spec):
        return cls(flux=number(f"{key}.flux", spec.get("flux", 0.0)))

    def mirror_rule(self, scale, offset, distance, conductivity):
        """Symmetric image with the flux term: u_g = u_s - 2 d q / k_s."""
        return scale, offset - 2 * distance * self.flux / conductivity

    def describe(self):
        return f"-k du/dn = {self.flux:g}" + (" (insulated)" if self.flux == 0 else "")

    def pypde(self, conductivity):
        """The outward derivative du/dn = -q / k at the wall."""
        return {"derivative": -self.flux / conductivity}

    def fem_terms(self, side):
        if self.flux:
            side.flux(self.flux)


@CONDITIONS.register("robin")
@dataclass(frozen=True)
class Robin(Condition):
    """-k du/dn = h (u - T_inf) on the side: a convective wall (h = 1 / resistance)."""

    keys: ClassVar[tuple[str, ...]] = ("type", "h", "resistance", "T_inf")
    fixes_value: ClassVar[bool] = False
    series: ClassVar[bool] = False

    h: float = 0.0
    T_inf: float = 0.0

    @classmethod
    def parse(cls, key, spec):
        given = [k for k in ("h", "resistance") if k in spec]
        if len(given) != 1:
            raise SpecError(f"{key}.h", "a robin condition needs exactly one of h (the heat "
                                        f"transfer coefficient) and resistance = 1/h, got "
                                        f"{' and '.join(given) or 'neither'}")
        value = number(f"{key}.{given[0]}", spec[given[0]], positive=True)
        if "T_inf" not in spec:
            raise SpecError(f"{key}.T_inf", "a robin condition needs T_inf, the temperature "
                                            "the wall exchanges heat with")
        return cls(h=value if given[0] == "h" else 1.0 / value,
                   T_inf=number(f"{key}.T_inf", spec["T_inf"]))

    def mirror_rule(self, scale, offset, distance, conductivity):
        """The ghost that makes the two-point flux balance hold at the wall: with
        u_w = (u_s + u_g) / 2 and du/dn = (u_g - u_s) / 2d, -k du/dn = h (u_w - T_inf) gives
        u_g = ((1 - b) u_s + 2 b T_inf) / (1 + b), b = h d / k (Neumann at b = 0,
        Dirichlet T_inf as b -> inf)."""
        b = self.h * distance / conductivity
        r = (1 - b) / (1 + b)
        return r * scale, r * offset + 2 * b / (1 + b) * self.T_inf

    def describe(self):
        return f"-k du/dn = {self.h:g} (u - {self.T_inf:g})"

    def pypde(self, conductivity):
        """py-pde's mixed condition du/dn + gamma u = beta, gamma = h / k, beta = h T_inf / k."""
        return {"type": "mixed", "value": self.h / conductivity,
                "const": self.h * self.T_inf / conductivity}

    def fem_terms(self, side):
        side.robin(self.h, self.T_inf)

    @property
    def value_bound(self):
        return abs(self.T_inf)


@CONDITIONS.register("periodic")
@dataclass(frozen=True)
class Periodic(Condition):
    """The side wraps round to the opposite side of its axis (give it on both)."""

    keys: ClassVar[tuple[str, ...]] = ("type",)
    fixes_value: ClassVar[bool] = False
    series: ClassVar[bool] = False
    anchors: ClassVar[bool] = False
    periodic: ClassVar[bool] = True

    @classmethod
    def parse(cls, key, spec):
        return cls()

    def mirror_rule(self, scale, offset, distance, conductivity):
        """A periodic ghost is a translated copy of a real particle: u_g = u_s."""
        return scale, offset

    def describe(self):
        return "periodic"

    def pypde(self, conductivity):
        return "periodic"

    def fem_terms(self, side):
        raise SpecError("boundary", "method 'fem' has no periodic sides; use method 'fd'")


def parse_condition(key: str, spec) -> Condition:
    """The condition of one side from its spec mapping ``{type: ..., ...}``."""
    spec = mapping(key, spec)
    cls = CONDITIONS[choice(f"{key}.type", spec.get("type"), CONDITIONS)].cls
    for k in spec:
        if k not in cls.keys:
            raise unknown_key(f"{key}.{k}", cls.keys)
    return cls.parse(key, spec)
