"""Observed spatial orders against the exact decaying sine mode (cf. scikit-fem's
test_convergence): the consistent operator converges at order 2 in 1D, 2D and 3D, on the
lattice and on jittered particles; the kernel-sum operators do not converge at fixed
h / dx, and their error is exactly their effective-diffusivity bias."""

import numpy as np
import pytest
from helpers import l2, observed_order, sides_for, sine_mode, sine_mode_exact

import sph
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.method import parse_spec
from sph.solver import build_system

RESOLUTIONS = {1: (20, 40, 80), 2: (10, 20, 40), 3: (6, 9, 12)}


def errors(dim, **method):
    out = []
    for nx in RESOLUTIONS[dim]:
        result = sph.run(sine_mode(dim, nx, **method))
        assert result.status == "ok"
        out.append(l2(result, sine_mode_exact(result.x, 0.02)))
    return out


@pytest.mark.slow
@pytest.mark.parametrize("dim", [1, 2, 3])
@pytest.mark.parametrize("jitter", [0.0, 0.1])
def test_corrected_is_second_order(dim, jitter):
    order = observed_order(RESOLUTIONS[dim], errors(dim, operator="corrected", jitter=jitter))
    print(f"corrected dim={dim} jitter={jitter}: observed L2 order {order:.2f}")
    assert order >= 1.7


@pytest.mark.parametrize("dim", [1, 2])
@pytest.mark.parametrize("operator", ["gradient", "laplace"])
def test_kernel_sum_error_is_its_diffusivity_bias(dim, operator):
    """On a lattice with mirror ghosts the sine mode is an eigenvector of A, so
    u = exp(-lambda_eff k^2 t) u0 with lambda_eff read off (A u0) at the centre."""
    nx = RESOLUTIONS[dim][-1]
    spec = sine_mode(dim, nx, operator=operator)
    result = sph.run(spec)
    _, _, system, _ = build_system(parse_spec(spec))
    u0 = np.prod(np.sin(np.pi * result.x), axis=1)
    k2 = dim * np.pi**2
    centre = np.argmin(np.linalg.norm(result.x - 0.5, axis=1))
    lam_eff = -(system.A @ u0 + system.b)[centre] / (k2 * u0[centre])
    predicted = np.exp(-lam_eff * k2 * 0.02) * u0
    error = l2(result, sine_mode_exact(result.x, 0.02))
    bias_error = l2(result, predicted)
    print(
        f"{operator} dim={dim} nx={nx}: lambda_eff - 1 = {lam_eff - 1:+.2e}, L2 error {error:.2e}"
    )
    assert bias_error < 0.02 * error  # the error is the bias, nothing else
    assert abs(lam_eff - 1) > 5e-3  # and the bias does not vanish at fixed h/dx


def test_gradient_plateaus_on_the_lattice():
    errs = errors(2, operator="gradient")
    order = observed_order(RESOLUTIONS[2], errs)
    print(f"gradient dim=2 errors {errs}, observed order {order:.2f}")
    assert order < 1.0
    assert errs[-1] > 0.5 * errs[-2]


def test_corrected_beats_gradient_on_jittered_particles():
    nx = 40
    e = {
        op: l2(r, sine_mode_exact(r.x, 0.02))
        for op in ("corrected", "gradient")
        for r in [sph.run(sine_mode(2, nx, operator=op, jitter=0.1))]
    }
    print(f"jitter 0.1, nx={nx}: corrected {e['corrected']:.2e}, gradient {e['gradient']:.2e}")
    assert e["corrected"] * 2 <= e["gradient"]


@pytest.mark.parametrize("kernel", list(KERNELS))
@pytest.mark.parametrize("operator", list(OPERATORS))
def test_every_kernel_operator_pair_is_bounded_or_flagged(kernel, operator):
    h_factor = max(1.2, 2.4 / KERNELS[kernel].support)  # a support of 2.4 dx at least
    result = sph.run(
        sides_for(sine_mode(2, 12, kernel=kernel, operator=operator, h_factor=h_factor))
    )
    assert result.status in sph.result.STATUSES
    if result.status == "ok":
        assert np.all(np.isfinite(result.u))
        assert np.abs(result.u).max() <= 1.0 + 1e-9
