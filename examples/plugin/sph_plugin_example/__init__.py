"""An out-of-tree kernel and operator of sph-diffusion, registered when the registries
import this module: the entry points of pyproject.toml name it under the groups
``sph.kernels`` and ``sph.operators`` (docs/extending.md).

* kernel ``quintic_2h``: the quintic spline on the support 2h, as codes that give every
  kernel that support define it: f(q) = f_quintic(3q/2), so W(r, h) is the built-in
  ``quintic_spline``'s W(r, 2h/3) (the package derives its normalisation) and a run with
  ``h_factor: 1.8`` is a run of ``quintic_spline`` with ``h_factor: 1.2``.
* operator ``gradient_x2``: twice the weights of the built-in ``gradient`` (a toy whose
  effect is known beforehand): a run with it at diffusivity a is a run of ``gradient`` at
  diffusivity 2a, so a mode decays twice as fast as it should.
"""

from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS, Pairs, gradient

STRETCH = 1.5  # the quintic spline's support 3, over 2


@KERNELS.register("quintic_2h", support=2.0, knots=(1 / STRETCH, 2 / STRETCH))
def quintic_2h(q, dim):
    """Quintic B-spline on the support 2h: W(r, h) = quintic_spline's W(r, 2h/3)."""
    f, df, laplacian = KERNELS["quintic_spline"].profile(STRETCH * q, dim)
    return f, STRETCH * df, STRETCH**2 * laplacian


@OPERATORS.register("gradient_x2", conservative=True)
def gradient_x2(p: Pairs):
    """Twice the gradient form (a toy): runs as gradient at twice the diffusivity."""
    w, diag = gradient(p)
    return 2 * w, 2 * diag
