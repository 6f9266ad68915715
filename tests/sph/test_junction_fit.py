"""The junction fit of probes where materials meet (sph.discretise.mls.junction_weights):
exact on fields linear in each material that satisfy the interface conditions, across
two materials and at a junction of three, in the fit itself and through a steady run."""

import numpy as np
import pytest

import sph
from sph.discretise.interfaces import RAY_RADIUS, sectors_at
from sph.discretise.kernels import KERNELS
from sph.discretise.mls import junction_modes, junction_weights

KERNEL = KERNELS["cubic_spline"]
H = 0.12  # h_factor 1.2 at dx = 0.1


class Wedges:
    """k by angle about the origin: k[s] between rays[s] and rays[s + 1] (radians, ccw)."""

    def __init__(self, rays, k):
        self.rays, self.k = np.asarray(rays), np.asarray(k, dtype=float)

    def __call__(self, points, t=0.0):
        angle = np.mod(np.arctan2(points[:, 1], points[:, 0]) - self.rays[0], 2 * np.pi)
        return self.k[np.searchsorted(self.rays - self.rays[0], angle, side="right") - 1]


def _lattice(seed=0):
    rng = np.random.default_rng(seed)
    g = (np.arange(-15, 15) + 0.5) * 0.1
    x = np.stack(np.meshgrid(g, g, indexing="ij"), -1).reshape(-1, 2)
    return x + rng.uniform(-0.3, 0.3, x.shape) * 0.1


def _conditions(rays, k):
    """The interface conditions on the gradients (g_0, g_1, ...) of a field linear in each
    wedge: t . (g_s - g_s+1) = 0 and n . (k_s g_s - k_s+1 g_s+1) = 0 on each ray."""
    m = len(k)
    rows = []
    for s in range(m):
        ray, a, b = rays[(s + 1) % m], s, (s + 1) % m
        t = np.array([np.cos(ray), np.sin(ray)])
        n = np.array([-t[1], t[0]])
        for vector, ka, kb in ((t, 1.0, 1.0), (n, k[a], k[b])):
            row = np.zeros(2 * m)
            row[2 * a : 2 * a + 2] += ka * vector
            row[2 * b : 2 * b + 2] -= kb * vector
            rows.append(row)
    return np.array(rows)


def _piecewise_linear(rays, k, nullity):
    """The gradients of a field linear in each wedge that satisfies every condition (a
    combination of the ``nullity`` null vectors of _conditions), one per wedge."""
    _u, sigma, vt = np.linalg.svd(_conditions(rays, k))
    assert np.all(sigma[-nullity:] < 1e-13 * sigma[0]) and sigma[-nullity - 1] > 1e-3 * sigma[0]
    return (np.array([1.0, -0.6])[:nullity] @ vt[-nullity:]).reshape(-1, 2)


def _exact_at(point, field, x, u, wedges):
    sectors = sectors_at(wedges, point, RAY_RADIUS * H)
    assert sectors
    cols, w = junction_weights(point, sectors, x, wedges(x), KERNEL, H)
    value = w @ u[cols]
    assert len(np.unique(wedges(x[cols]))) > 1  # the fit spans the materials
    assert value == pytest.approx(field(point[None])[0], rel=1e-12, abs=1e-12)


def test_across_a_straight_interface_the_fit_is_exact_and_its_modes_are_linear():
    angle = 0.37
    rays, k = [angle, angle + np.pi], [1.0, 7.0]
    wedges = Wedges(rays, k)
    assert [lam for lam, _ab in junction_modes(sectors_at(wedges, np.zeros(2), 1e-4))] == [1, 1]
    g = _piecewise_linear(rays, k, 2)
    x = _lattice()
    field = lambda p: 3.1 + np.einsum("na,na->n", p, g[(wedges(p) == k[1]).astype(int)])
    u = field(x)
    t = np.array([np.cos(angle), np.sin(angle)])
    for point in (np.zeros(2), 0.05 * t, -0.033 * t):  # the interface's points
        _exact_at(point, field, x, u, wedges)


def test_at_a_junction_of_three_materials_the_fit_is_exact():
    """Three wedges (rays at 0.2, 1.2 and 3.9 rad, k 1 and 5) and the third k (0.375) for
    which a field linear in each wedge satisfies all six conditions (the determinant of
    _conditions is a quadratic in it; a junction of generic k has no such field but the
    constants): the fit is exact at the junction, and has a mode of lambda = 1."""
    rays = [0.2, 1.2, 3.9]
    det = lambda k3: np.linalg.det(_conditions(rays, [1.0, 5.0, k3]))
    samples = np.array([0.5, 1.0, 2.0])
    roots = np.roots(np.polyfit(samples, [det(s) for s in samples], 2))
    k3 = float(max(r.real for r in roots if abs(r.imag) < 1e-12 and r.real > 0))
    k = [1.0, 5.0, k3]
    assert k3 == pytest.approx(0.37495, abs=1e-5)
    wedges = Wedges(rays, k)
    assert 1.0 in [lam for lam, _ab in junction_modes(sectors_at(wedges, np.zeros(2), 1e-4))]
    g = _piecewise_linear(rays, k, 1)
    assert np.abs(g).min() > 1e-3  # not a constant
    index = {value: s for s, value in enumerate(k)}
    x = _lattice(1)
    field = lambda p: -2.0 + np.einsum("na,na->n", p, g[np.array([index[v] for v in wedges(p)])])
    _exact_at(np.zeros(2), field, x, field(x), wedges)


def test_in_1d_the_fit_at_an_interface_is_exact():
    x = ((np.arange(-10, 10) + 0.5) * 0.1)[:, None]
    k = np.where(x[:, 0] < 0, 2.0, 0.5)
    u = np.where(x[:, 0] < 0, 1 + 0.5 * x[:, 0], 1 + 2.0 * x[:, 0])  # k u' = 1 on both sides
    cols, w = junction_weights(np.zeros(1), [(2.0, 0.5)], x, k, KERNEL, H)
    assert w @ u[cols] == pytest.approx(1.0, rel=1e-12)


def test_a_steady_run_gives_the_interface_and_junction_values_to_round_off():
    """Two layers (k 1 below y = 0.4, 10 above) between Dirichlet 0 and 1, insulated sides:
    the steady field is linear in each layer, reproduced by corrected to round-off, and
    the probes on the interface (inside and on the insulated walls) read it to round-off
    where the fit of one material also would; the probes off the interface likewise."""
    spec = dict(
        dim=2,
        domain=[[0, 1], [0, 1]],
        materials=[
            {"name": "low", "where": "y <= 0.4", "conductivity": 1},
            {"name": "high", "conductivity": 10},
        ],
        initial=0,
        boundary={
            "y-": {"type": "dirichlet", "value": 0},
            "y+": {"type": "dirichlet", "value": 1},
            "default": {"type": "neumann", "flux": 0},
        },
        t_end="steady",
        nx=20,
        operator="corrected",
        probes={"inside": [0.37, 0.4], "wall": [0.0, 0.4], "off": [0.5, 0.7]},
    )
    result = sph.run(spec)
    exact = lambda y: np.where(y <= 0.4, 10 * y, 4 + (y - 0.4)) / 4.6
    assert result.status == "ok"
    assert np.abs(result.u - exact(result.x[:, 1])).max() < 1e-10
    for name, point in spec["probes"].items():
        assert result.probes[name][-1] == pytest.approx(exact(point[1]), rel=1e-10)


def test_the_modes_at_iso_10211_case_2_point_g():
    """Wood (k 0.12) above-left, aluminium (230) below-left, insulation (0.029) on the right:
    the two exponents below 2, from the roots of the conditions' determinant (computed
    apart: 0.7982 and 1.2018)."""
    sectors = [
        (np.pi / 2, np.pi, 0.12),
        (np.pi, 1.5 * np.pi, 230.0),
        (1.5 * np.pi, 2.5 * np.pi, 0.029),
    ]
    exponents = [lam for lam, _ab in junction_modes(sectors)]
    assert exponents == pytest.approx([0.7982, 1.2018], abs=1e-4)
