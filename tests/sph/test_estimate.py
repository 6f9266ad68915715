"""``sph.estimate`` against the run it estimates: exact counts on the lattice, a step limit
below the solver's, and the solver's own threading threshold; the interior row of a
non-pairwise operator from its closed form against its matrix."""

import itertools

import numpy as np
import pytest
from helpers import sides_for, sine_mode

import sph
from sph.discretise.ghosts import GHOSTS
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.sizing import THREADED_MIN_NNZ, THREADED_MIN_PASSES

CASES = list(itertools.product([1, 2, 3], KERNELS, GHOSTS))


@pytest.mark.parametrize("dim,kernel,ghosts", CASES)
def test_counts_equal_the_run_on_a_lattice(dim, kernel, ghosts):
    nx = {1: 40, 2: 16, 3: 8}[dim]
    spec = sine_mode(
        dim,
        nx,
        t_end=1e-4,
        kernel=kernel,
        ghosts=ghosts,
        operator="gradient",
        h_factor=max(1.2, 2.4 / KERNELS[kernel].support),
    )
    guess, run = sph.estimate(spec), sph.run(spec)
    assert (guess.n_particles, guess.n_ghosts) == (run.meta["n_particles"], run.meta["n_ghosts"])
    if GHOSTS[ghosts].covers_support:
        assert guess.n_pairs == run.meta["n_pairs"]
    else:  # wall particles, not a lattice beyond: an estimate, measured -0.8 % to +13 %
        assert abs(guess.n_pairs - run.meta["n_pairs"]) <= 0.2 * run.meta["n_pairs"]


@pytest.mark.parametrize("operator", list(OPERATORS))
@pytest.mark.parametrize("dim", [1, 2])
def test_step_limit_is_a_lower_bound_within_a_factor_two(operator, dim):
    spec = sides_for(
        sine_mode(dim, {1: 40, 2: 16}[dim], t_end=1e-4, operator=operator, integrator="heun")
    )
    guess, run = sph.estimate(spec), sph.run(spec)
    ratio = run.meta["dt_limit"] / guess.dt_limit
    print(f"{operator} {dim}D: solver {run.meta['dt_limit']:.4g}, estimate {guess.dt_limit:.4g}")
    assert 1 - 1e-9 <= ratio <= 2.0
    assert guess.steps >= run.meta["steps"]


def test_threads_follow_the_solver_threshold():
    spec = sine_mode(2, 16)
    small = sph.estimate(spec)
    assert small.n_pairs < THREADED_MIN_NNZ and small.threads(8) == 1
    big = sph.estimate({**spec, "nx": 1000})  # 1e6 particles, 2e7 pairs: nothing is built
    assert big.n_pairs == 20 * 10**6 and big.threads(8) == 8 and big.threads(2) == 2
    assert big.matrix_passes >= THREADED_MIN_PASSES
    # few products with A (a steady state: none): the serial assembly is the run, one thread
    short = sph.estimate({**spec, "nx": 1000, "t_end": 1e-9})
    steady = sph.estimate({**spec, "nx": 1000, "t_end": "steady"})
    assert short.matrix_passes < THREADED_MIN_PASSES and short.threads(8) == 1
    assert steady.matrix_passes == 0 and steady.threads(8) == 1
    assert big.memory_bytes > 20 * 10**6 * 200


def same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("kernel", list(KERNELS))
@pytest.mark.parametrize("dim", [1, 2, 3])
def test_two_derivatives_lattice_row_is_its_matrix_row_bit_for_bit(kernel, dim, monkeypatch):
    """``sph.sizing.interior_row`` of two_derivatives from its closed form on the lattice
    (``LATTICE_ROWS``) is the centre row of the operator's own sparse matrix
    (``OPERATORS["two_derivatives"].weights`` on the periodic lattice, ``_matrix_row``):
    offsets, weights and diagonal bit for bit and in the same order, for supports of 0.9 to
    5.3 cells (the first two within the particle's own cell: no neighbours), at dx = 1 and
    0.05, lam = 1 and 3 (the symbol table's row has dx = lam = 1, an estimate's not)."""
    from sph import sizing

    radii = [0.9, 1.0, 1.2, 1.5, 2.3, 3.1] + ([5.3] if dim < 3 else [])
    for radius, dx, lam in itertools.product(radii, [1.0, 0.05], [1.0, 3.0]):
        h = radius * dx / KERNELS[kernel].support
        fast = sizing.interior_row("two_derivatives", kernel, dim, h, dx, lam)
        with monkeypatch.context() as patch:
            patch.delitem(sizing.LATTICE_ROWS, "two_derivatives")
            matrix = sizing.interior_row("two_derivatives", kernel, dim, h, dx, lam)
        assert len(fast[1]) == len(matrix[1]) and (len(fast[1]) > 0) == (radius > 1.0)
        assert all(same_bits(a, b) for a, b in zip(fast, matrix)), (radius, dx, lam)


@pytest.mark.parametrize("integrator, dt", [("euler", 2e-4), ("crank_nicolson", "auto")])
def test_steps_are_the_runs_with_output_times_the_steps_do_not_divide(integrator, dt):
    """The steps land on each output time, so an interval that the steps of dt do not
    divide takes one step more: the estimate counts the run's steps (251 against
    ceil(0.05 / 2e-4) = 250 with euler, 101 against 100 with crank_nicolson's auto)."""
    times = [0.0037, 0.0051, 0.021]
    spec = sine_mode(2, 8, t_end=0.05, integrator=integrator, dt=dt, output_times=times)
    guess, run = sph.estimate(spec), sph.run(spec)
    assert run.times.tolist() == [*times, 0.05]
    assert guess.steps == run.meta["steps"] > round(0.05 / guess.dt)
    assert guess.matrix_passes == run.meta["steps"] * (1 if integrator == "euler" else 2)
