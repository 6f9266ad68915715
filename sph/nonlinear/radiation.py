"""The ghosts of radiation walls: a rule that is nonlinear in the wall temperature.

A box's mirror ghost g is the image of its parent p (a real particle, or an earlier ghost
of a corner's chain) across one wall, at distance d on either side. Across a radiation
wall (``sph.problem.conditions.Radiation``) its rule is neumann's,

    u_g = u_p - 2 d q / k,

k the conductivity of the chain's real particle, with the flux q = e sigma (u_w^4 -
T_inf^4) at the wall temperature u_w = (u_p + u_g) / 2, the two-point balance at the
wall. Eliminating u_g gives the wall temperature as the root of a quartic,

    beta u_w^4 + u_w = u_p + beta T_inf^4 = r,    beta = e sigma d / k,

which for r >= 0 has exactly one root u_w >= 0, found by Newton's method from above
(``sph.problem.quartic.wall_temperature``). Then
q = e sigma (u_w^4 - T_inf^4) is the ghost's datum (``Ghosts.G`` maps it into the ghost
values as it maps a neumann flux) and

    du_g / du_p = 1 - 2 (d / k) dq / du_p = (1 - 4 beta u_w^3) / (1 + 4 beta u_w^3),

in (-1, 1]: the ghost's row of dT_ghost / dT is its rule's scale times this factor for
each radiation reflection of its chain, so the Gershgorin bounds of the linear rule
still hold. The data of a generation of ghosts (those whose parents are real, then
those whose parents are ghosts of the first generation, ...) are solved in turn, each
from its parents' values. A parent temperature that makes r < 0 (a negative absolute
temperature) is refused, naming the wall.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from sph.discretise.system import PairGeometry
from sph.nonlinear.errors import NegativeTemperature
from sph.problem.conditions import SIGMA
from sph.problem.quartic import wall_temperature
from sph.problem.spec import Problem


@dataclass(frozen=True)
class RadiationGhosts:
    """The radiation reflections of a box's mirror ghosts (module docstring)."""

    ghost: np.ndarray  # the ghosts (and their data: one datum per reflection) across them
    parent: np.ndarray  # of every ghost: a real particle, or n_real + an earlier ghost
    generations: tuple[np.ndarray, ...]  # positions into ``ghost``, generation by generation
    beta: np.ndarray  # e sigma d / k per radiation ghost
    emissivity: np.ndarray
    part: np.ndarray  # the boundary part of each (for messages)
    names: tuple[str, ...]  # the side of each boundary part
    n_real: int
    levels: tuple[np.ndarray, ...]  # every ghost whose parent is a ghost, by generation

    def data(
        self, T: np.ndarray, base: np.ndarray, S: sp.csr_matrix, G: sp.csr_matrix
    ) -> tuple[np.ndarray, np.ndarray]:
        """The wall data with each radiation datum T_inf replaced by its flux q at the
        state T, and the factors du_g / du_p of the radiation ghosts."""
        d = base.copy()
        factor = np.ones(len(self.ghost))
        n = self.n_real
        linear = S @ T
        for at in self.generations:
            g = self.ghost[at]
            p = self.parent[g]
            if np.any(p >= n):
                ghosts = linear + G @ d
                u_p = np.where(p < n, T[np.minimum(p, n - 1)], ghosts[np.maximum(p - n, 0)])
            else:
                u_p = T[p]
            T_inf = base[g]
            r = u_p + self.beta[at] * T_inf**4
            if np.any(r < 0):
                worst = int(np.argmin(r))
                raise NegativeTemperature(
                    f"boundary.{self.names[self.part[at][worst]]}",
                    f"radiation takes absolute (kelvin) temperatures: the temperature next "
                    f"to the wall reached {u_p[worst]:.6g}",
                )
            u_w = wall_temperature(self.beta[at], r)
            d[g] = self.emissivity[at] * SIGMA * (u_w**4 - T_inf**4)
            cube = 4 * self.beta[at] * u_w**3
            factor[at] = (1 - cube) / (1 + cube)
        return d, factor

    def ghost_jacobian(self, S: sp.csr_matrix, factor: np.ndarray) -> sp.csr_matrix:
        """dT_ghost / dT: the linear rule S with each ghost's row times the product of the
        factors of the radiation reflections in its chain (a box's mirror ghost has one
        entry per row, its chain's real particle)."""
        product = np.ones(len(self.parent))
        product[self.ghost] = factor
        for level in self.levels:  # a generation's parents are the one before
            product[level] *= product[self.parent[level] - self.n_real]
        return (sp.diags(product) @ S).tocsr()


def radiation_ghosts(problem: Problem, geometry: PairGeometry) -> RadiationGhosts | None:
    """The radiation reflections of ``geometry``'s ghosts, or None without a radiation wall."""
    if not problem.radiates:
        return None
    ghosts = geometry.ghosts
    chain = ghosts.reflections
    assert chain is not None  # a box's mirror ghosts (sph.method refuses the others)
    conditions = ghosts.data.conditions
    radiating = np.array([conditions[p].nonlinear for p in ghosts.data.part], dtype=bool)
    ghost = np.flatnonzero(radiating)  # datum r is the reflection that made ghost r
    n = geometry.n
    x = geometry.x
    parent = chain.parent
    distance = np.linalg.norm(x[n + ghost] - x[parent[ghost]], axis=1) / 2
    k = problem.material(x[:n])[0][ghosts.source[ghost]]
    emissivity = np.array([conditions[p].emissivity for p in ghosts.data.part[ghost]])
    generation = np.zeros(len(parent), dtype=np.int64)
    for g in range(len(parent)):
        if parent[g] >= n:
            generation[g] = generation[parent[g] - n] + 1
    levels = generation[ghost]
    generations = tuple(np.flatnonzero(levels == level) for level in np.unique(levels))
    chained = tuple(
        np.flatnonzero(generation == level)
        for level in range(1, int(generation.max(initial=0)) + 1)
    )
    return RadiationGhosts(
        ghost=ghost,
        parent=parent,
        generations=generations,
        beta=emissivity * SIGMA * distance / k,
        emissivity=emissivity,
        part=ghosts.data.part[ghost],
        names=tuple(side for _name, side, _c in problem.parts()),
        n_real=n,
        levels=chained,
    )
