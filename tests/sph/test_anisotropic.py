"""Anisotropic conduction (sph.problem.anisotropy, the tensor operators of sph.discretise.operators): tensors
refused when they are not symmetric positive definite, the operators against exact
anisotropic solutions (reference.anisotropic), heat conserved, the stable steps, and the
symbol's prediction of the error that does not converge away."""

import numpy as np
import pytest
import scipy.sparse as sp

import reference
import sph
from reference import anisotropic as exact
from sph.method import parse_spec
from sph.problem.catalogue import problem
from sph.problem.errors import SpecError
from sph.solver import build_system

K30 = exact.tensor([1.0, 0.1], 30)
MODE = problem("aniso_mode")  # cos(2 pi (x + 2 y)) under K30, periodic


def mode_error(operator, nx, jitter=0.0, **extra):
    r = sph.run(
        {**MODE, "nx": nx, "operator": operator, "jitter": jitter, "integrator": "rk4", **extra}
    )
    assert r.status == "ok"
    u = exact.mode(r.x, r.times[-1], K30, [0, 0], [1, 1], [1, 2])
    return np.sqrt(np.sum(r.volume * (r.u - u) ** 2) / np.sum(r.volume * u**2)), r


# --- the spec -------------------------------------------------------------------------


def test_principal_values_and_angle_give_the_rotated_matrix():
    matrix = sph.parse_problem({**MODE, "conductivity": K30.tolist()}).K
    assert np.allclose(sph.parse_problem(MODE).K, matrix, rtol=0, atol=1e-15)
    assert np.allclose(matrix, [[0.775, 0.3897114317], [0.3897114317, 0.325]], atol=1e-10)


@pytest.mark.parametrize(
    "value, words",
    [
        ([[1, 0.5], [0.4, 1]], "symmetric"),
        ([[1, 2], [2, 1]], "positive definite"),
        ({"principal": [1, -0.1], "angle": 10}, "positive definite"),
        ([[1, 0, 0], [0, 1, 0], [0, 0, 1]], "2 x 2"),
        ({"principal": [1, 1, 1]}, "needs 2 values"),
        ({"principal": [1, 1], "angel": 3}, "unknown key"),
    ],
)
def test_bad_tensors_are_refused(value, words):
    with pytest.raises(SpecError, match=words):
        sph.parse_problem({**MODE, "conductivity": value})


def test_a_tensor_takes_only_walls_it_models_and_operators_that_discretise_it():
    with pytest.raises(SpecError, match="only dirichlet and periodic"):
        sph.parse_problem({**MODE, "boundary": {"default": {"type": "neumann", "flux": 0}}})
    with pytest.raises(SpecError, match="scalar conductivity"):
        parse_spec({**MODE, "nx": 8, "operator": "gradient"})
    with pytest.raises(SpecError, match="every side periodic"):
        parse_spec({**problem("aniso_linear"), "nx": 8, "operator": "two_derivatives"})


# --- the operators ----------------------------------------------------------------------


def test_brookshaw_tensor_of_an_isotropic_tensor_is_the_gradient_operator():
    spec = {**MODE, "conductivity": [[2.0, 0.0], [0.0, 2.0]], "nx": 16, "jitter": 0.1}
    A = build_system(parse_spec({**spec, "operator": "brookshaw_tensor"}))[2].A
    B = build_system(parse_spec({**spec, "conductivity": 2.0, "operator": "gradient"}))[2].A
    assert abs(A - B).max() <= 1e-13 * abs(B).max()


@pytest.mark.parametrize("operator", ["corrected", "brookshaw_tensor"])
def test_the_linear_steady_state_is_exact(operator):
    r = sph.run(
        {
            **problem("aniso_linear"),
            "nx": 16,
            "operator": operator,
            "ghosts": "mirror",
            "jitter": 0.0,
        }
    )
    assert np.abs(r.u - (r.x[:, 0] + 2 * r.x[:, 1])).max() < 1e-12


@pytest.mark.parametrize("jitter", [0.0, 0.1])
def test_corrected_converges_at_second_order_on_the_rotated_mode(jitter):
    errors = [mode_error("corrected", nx, jitter)[0] for nx in (16, 32, 64)]
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert orders.min() > 1.8, (errors, orders)


def manufactured_problem(K):
    """u = sin(pi x) sin(pi y) in the unit square, zero on the walls, steady, with the source
    -div(K grad u), cross term included."""
    pi2 = np.pi**2
    return {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "conductivity": K.tolist(),
        "initial": 0,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "t_end": "steady",
        "source": f"{pi2 * (K[0, 0] + K[1, 1])}*sin(pi*x)*sin(pi*y) - "
        f"{2 * pi2 * K[0, 1]}*cos(pi*x)*cos(pi*y)",
    }


def test_corrected_with_a_tensor_on_the_manufactured_steady_state():
    K = K30
    spec = {**manufactured_problem(K), "operator": "corrected", "ghosts": "mirror"}
    errors = []
    for nx in (16, 32):
        r = sph.run({**spec, "nx": nx})
        assert np.allclose(
            exact.manufactured_source(r.x, K),
            sph.parse_problem(manufactured_problem(K)).source_values(r.x),
        )
        errors.append(np.abs(r.u - exact.manufactured(r.x)).max())
    assert np.log2(errors[0] / errors[1]) > 1.8, errors


def test_brookshaw_tensor_error_is_the_lattice_symbol_prediction():
    """At fixed h/dx the fourth moments of the lattice are not isotropic, so the cross term is
    biased and the error does not converge away: it equals |exp(sigma(k) t) / exp(-k.K k t) - 1|
    with sigma(k) = sum_j w_j (cos(k . x_j) - 1) of one interior row."""
    coarse = mode_error("brookshaw_tensor", 32)[0]
    error, r = mode_error("brookshaw_tensor", 64)
    A = build_system(parse_spec({**MODE, "nx": 64, "operator": "brookshaw_tensor"}))[2].A
    k = 2 * np.pi * np.array([1.0, 2.0])
    row = A.getrow(0)
    x = r.x
    sigma = float(np.sum(row.data * np.cos((x[row.indices] - x[0]) @ k)))  # A's symbol at k
    t = r.times[-1]
    predicted = abs(np.exp(sigma * t) / np.exp(-(k @ K30 @ k) * t) - 1)
    assert np.log2(coarse / error) < 0.5, (coarse, error)  # does not converge
    assert abs(error / predicted - 1) < 0.05, (error, predicted)


def test_two_derivatives_has_no_growing_mode_on_jittered_particles():
    """V A = -G^T V K G: real eigenvalues <= 0 on any particle set (dense, 144 particles)."""
    spec = parse_spec({**MODE, "nx": 12, "jitter": 0.3, "operator": "two_derivatives"})
    particles, _g, system, _n = build_system(spec)
    A = system.A.toarray()
    eig = np.linalg.eigvals(A)
    scale = np.abs(eig).max()
    assert eig.real.max() < 1e-10 * scale
    assert np.abs(eig.imag).max() < 1e-10 * scale
    VA = sp.diags(particles.volume) @ system.A
    assert abs(VA - VA.T).max() < 1e-12 * abs(VA).max()


@pytest.mark.parametrize("operator", ["two_derivatives", "brookshaw_tensor", "corrected"])
def test_heat_is_conserved_where_the_operator_says_so(operator):
    r = sph.run(
        {**problem("aniso_pulse"), "nx": 24, "jitter": 0.1, "operator": operator, "t_end": 0.002}
    )
    assert r.times[-1] == pytest.approx(0.002)
    start = sph.parse_problem(problem("aniso_pulse")).initial_values(r.x) @ r.volume
    drift = abs(r.u @ r.volume - start) / start
    if sph.discretise.operators.OPERATORS[operator].conservative:
        assert drift < 1e-12
    else:
        assert drift > 1e-9  # the corrected operator conserves to truncation error only


def test_two_derivatives_takes_a_larger_stable_step():
    """Biriukov & Price (2019): the scheme of two first derivatives is stable with a 3-8x
    larger time step than a direct second derivative (here brookshaw_tensor, h = 1.2 dx)."""
    limits = {
        op: mode_error(op, 32)[1].meta["dt_limit"] for op in ("two_derivatives", "brookshaw_tensor")
    }
    assert limits["two_derivatives"] / limits["brookshaw_tensor"] > 3


# --- the references -----------------------------------------------------------------------


def test_analytic_reference_of_a_periodic_tensor_problem_is_the_image_sum():
    pulse = problem("aniso_pulse")
    t0 = 1 / 392
    points = np.random.default_rng(3).random((200, 2))
    sol = reference.solve(pulse, points, np.array([0.0, 0.005]), "analytic", grid=512)
    mass = 4 * np.pi * t0 * np.sqrt(np.linalg.det(K30))  # the pulse of peak 1
    for i, t in enumerate(sol.times):
        images = exact.pulse_periodic(points, t, K30, [0.5, 0.5], [0, 0], [1, 1], mass=mass, t0=t0)
        assert np.abs(sol.u[i] - images).max() < 1e-10
        assert np.abs(sol.u[i] - images).max() <= 1.01 * sol.meta["error_bound"][i]


def test_fem_with_a_tensor_converges_on_the_manufactured_state():
    spec = manufactured_problem(K30)
    points = np.random.default_rng(4).random((100, 2)) * 0.8 + 0.1
    errors = [
        np.abs(
            reference.solve(spec, points, None, "fem", n=n, order=2).u[0]
            - exact.manufactured(points)
        ).max()
        for n in (8, 16)
    ]
    assert np.log2(errors[0] / errors[1]) > 2.5, errors
    with pytest.raises(SpecError, match="isotropic"):
        reference.solve(spec, points, None, "fd")


def test_corrected_with_a_3d_tensor_converges_on_a_rotated_mode():
    """3D: K turned about z (k3 along z), the mode cos(2 pi (x + y + z)) in the periodic cube."""
    K = exact.tensor([1.0, 0.2, 0.5], 30)
    spec = {
        "dim": 3,
        "domain": [[0, 1]] * 3,
        "conductivity": {"principal": [1.0, 0.2, 0.5], "angle": 30},
        "initial": "cos(2*pi*(x + y + z))",
        "boundary": {"default": {"type": "periodic"}},
        "t_end": 0.005,
        "operator": "corrected",
        "integrator": "rk4",
    }
    assert np.allclose(
        sph.parse_problem({k: v for k, v in spec.items() if k not in ("operator", "integrator")}).K,
        K,
    )
    errors = []
    for nx in (8, 16):
        r = sph.run({**spec, "nx": nx})
        u = exact.mode(r.x, r.times[-1], K, [0] * 3, [1] * 3, [1, 1, 1])
        errors.append(np.sqrt(np.sum(r.volume * (r.u - u) ** 2) / np.sum(r.volume * u**2)))
    assert np.log2(errors[0] / errors[1]) > 1.8, errors
