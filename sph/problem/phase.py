"""The phase-change keys of a run spec: ``latent_heat`` with ``melting_temperature`` (an
isothermal change) or ``solidus`` and ``liquidus`` (a mushy range), at the top level or in
each region of ``materials`` (docs/nonlinear-conduction.md, "Phase change").

A material with a phase change absorbs the latent heat L (per unit mass) as it melts
between its solidus T_s and liquidus T_l (T_s = T_l: at the one melting temperature) and
gives it back as it freezes. The solver's state is then the volumetric enthalpy
(``sph.nonlinear.enthalpy``); this module only reads and checks the keys. Each bad value
is refused naming its key: a latent heat that is not > 0, a solidus above its liquidus,
a temperature range without a latent heat or a latent heat without a range, both forms
of the range at once.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from sph.problem.errors import SpecError
from sph.problem.validate import number

PHASE_KEYS = ("latent_heat", "melting_temperature", "solidus", "liquidus")


@dataclass(frozen=True)
class PhaseChange:
    """One material's change of phase: latent heat per unit mass absorbed over
    [solidus, liquidus] (equal for an isothermal change)."""

    latent_heat: float
    solidus: float
    liquidus: float

    @property
    def isothermal(self) -> bool:
        return self.solidus == self.liquidus


@dataclass(frozen=True)
class Phases:
    """The phase change of each material: one entry for a material given at the top level,
    one per region of ``materials`` (None: that region does not change phase)."""

    changes: tuple[PhaseChange | None, ...]

    def values(self, region: np.ndarray | None, n: int) -> tuple[np.ndarray, ...]:
        """(L, T_s, T_l) at n particles whose region indices are ``region`` (None: the
        top-level material); L = 0 and T_s = T_l = 0 where there is no change."""
        table = np.array(
            [
                (c.latent_heat, c.solidus, c.liquidus) if c is not None else (0.0, 0.0, 0.0)
                for c in self.changes
            ]
        )
        rows = np.zeros(n, dtype=np.int64) if region is None else np.asarray(region)
        picked = table[rows]
        return picked[:, 0], picked[:, 1], picked[:, 2]

    @property
    def any(self) -> bool:
        return any(c is not None for c in self.changes)


def parse_phase(value: Mapping[str, Any], prefix: str = "") -> PhaseChange | None:
    """The phase change given by the keys of ``value`` (a spec or a region of
    ``materials``; ``prefix`` the region's key, e.g. ``materials[0].``), or None when it
    gives none of them."""
    given = [k for k in PHASE_KEYS if k in value]
    if not given:
        return None

    def key(name: str) -> str:
        return f"{prefix}{name}"

    if "latent_heat" not in value:
        raise SpecError(
            key("latent_heat"),
            f"missing: {given[0]} describes a phase change, which needs its latent heat "
            "per unit mass (a number > 0)",
        )
    latent = number(key("latent_heat"), value["latent_heat"])
    if not latent > 0:
        raise SpecError(
            key("latent_heat"),
            f"must be > 0 (the heat per unit mass a material absorbs as it melts), got {latent:g}",
        )
    if "melting_temperature" in value:
        for other in ("solidus", "liquidus"):
            if other in value:
                raise SpecError(
                    key(other),
                    "give either melting_temperature (an isothermal change) or solidus and "
                    "liquidus (a mushy range), not both",
                )
        melting = number(key("melting_temperature"), value["melting_temperature"])
        return PhaseChange(latent, melting, melting)
    if "solidus" not in value and "liquidus" not in value:
        raise SpecError(
            key("melting_temperature"),
            "missing: latent_heat needs the temperatures of the change: melting_temperature, "
            "or solidus and liquidus",
        )
    for name, other in (("solidus", "liquidus"), ("liquidus", "solidus")):
        if name not in value:
            raise SpecError(
                key(name), f"missing: {other} needs its {name} (the other end of the range)"
            )
    solidus = number(key("solidus"), value["solidus"])
    liquidus = number(key("liquidus"), value["liquidus"])
    if solidus > liquidus:
        raise SpecError(
            key("solidus"),
            f"{solidus:g} is above the liquidus {liquidus:g}: the solidus is the lower end "
            "of the melting range, where melting begins",
        )
    return PhaseChange(latent, solidus, liquidus)


def parse_phases(spec: Mapping[str, Any], regions: Sequence[Any] | None) -> Phases | None:
    """The phase change of the spec's material: from its top-level keys, or from each of
    ``regions`` (the ``materials`` list, already checked by the spec's parser); None where
    nothing changes phase."""
    top = parse_phase(spec)
    if regions is None:
        return None if top is None else Phases((top,))
    if top is not None:
        first = next(k for k in PHASE_KEYS if k in spec)
        raise SpecError(
            first,
            "with materials give the phase change in the regions that change phase "
            "(latent_heat and melting_temperature, or solidus and liquidus, in the region)",
        )
    changes = tuple(
        parse_phase(region, f"materials[{index}].") for index, region in enumerate(regions)
    )
    phases = Phases(changes)
    return phases if phases.any else None
