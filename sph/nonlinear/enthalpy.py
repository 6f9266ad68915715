"""The enthalpy method's map between the volumetric enthalpy H and the temperature T.

At a particle of heat capacity per volume c = rho C (independent of T), volumetric latent
heat l = rho L, solidus T_s and liquidus T_l (width w = T_l - T_s >= 0), the enthalpy
measured from the solid at its solidus is

    H(T) = c (T - T_s) + l f(T),   f(T) = min(1, max(0, (T - T_s) / w)),

the liquid fraction f linear over the mushy range (Voller & Cross 1981; Voller 1990, with
the latent heat released linearly over [T_s, T_l]). H increases strictly with T, so
T(H) is a function, piecewise linear with two kinks; with H_l = c w + l the enthalpy of
the liquid at its liquidus:

    H <= 0         (solid):  T = T_s + H / c,                 f = 0,
    0 < H < H_l    (mushy):  T = T_s + w H / H_l,             f = H / H_l,
    H >= H_l       (liquid): T = T_s + (H - l) / c,           f = 1.

For an isothermal change (w = 0) the mushy branch is the plateau T = T_s while the
particle absorbs its latent heat, f = H / l running from 0 to 1: the limit w -> 0 of the
same map, which needs no special case (the plateau's T is T_s exactly, no round-off).
The slope dT/dH is 1 / c on the solid and liquid branches, w / H_l < 1 / c in the mushy
range (0 on a plateau): 1 / c is T(H)'s Lipschitz constant. Where a particle has no phase
change (l = 0, w = 0, T_s = 0) H = c T.

The initial enthalpy of a particle that starts exactly at an isothermal melting
temperature is that of the solid (f = 0).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EnthalpyMap:
    """H <-> T at each particle (module docstring)."""

    c: np.ndarray  # rho C
    latent: np.ndarray  # rho L (0: no phase change)
    solidus: np.ndarray
    width: np.ndarray  # T_l - T_s >= 0

    @classmethod
    def of(
        cls,
        c: np.ndarray,
        rho: np.ndarray,
        L: np.ndarray,
        solidus: np.ndarray,
        liquidus: np.ndarray,
    ) -> "EnthalpyMap":
        return cls(c, rho * L, solidus, liquidus - solidus)

    @property
    def liquid_top(self) -> np.ndarray:
        """H_l = c w + l: the enthalpy of the liquid at its liquidus."""
        return self.c * self.width + self.latent

    def fraction_of_temperature(self, T: np.ndarray) -> np.ndarray:
        """f(T): linear over [T_s, T_l]; on an isothermal change 0 at T_s and below, 1 above."""
        above = T - self.solidus
        safe = np.where(self.width > 0, self.width, 1.0)
        mushy = np.clip(above / safe, 0.0, 1.0)
        step = (above > 0).astype(float)
        return np.where(self.latent > 0, np.where(self.width > 0, mushy, step), 0.0)

    def enthalpy(self, T: np.ndarray) -> np.ndarray:
        """H(T) = c (T - T_s) + l f(T)."""
        return self.c * (T - self.solidus) + self.latent * self.fraction_of_temperature(T)

    def fraction(self, H: np.ndarray) -> np.ndarray:
        """f(H) = min(1, max(0, H / H_l)) (0 where nothing changes phase)."""
        top = self.liquid_top
        safe = np.where(top > 0, top, 1.0)
        return np.where(self.latent > 0, np.clip(H / safe, 0.0, 1.0), 0.0)

    def temperature(self, H: np.ndarray) -> np.ndarray:
        """T(H) of the module docstring."""
        top = self.liquid_top
        safe = np.where(top > 0, top, 1.0)
        solid, liquid = H <= 0, H >= top
        above = np.where(solid, H / self.c, np.where(liquid, (H - self.latent) / self.c, 0.0))
        mushy = ~(solid | liquid)
        above = np.where(mushy, self.width * H / safe, above)
        return self.solidus + above
