"""Wall data that vary along the wall or in time, patches and a source that depends on t in
the grid references (reference.fd on py-pde, reference.fem on scikit-fem): manufactured
exact solutions, exact linear states, fd against fem where both apply, and the refusals of
the series."""

import numpy as np
import pytest
import skfem

import reference
from reference.fem import Data, SideTerms
from sph.problem.errors import SpecError
from sph.problem.expressions import parse_expression


def order(resolutions, errors):
    return float(-np.polyfit(np.log(resolutions), np.log(errors), 1)[0])


BAR_X = np.linspace(0, 1, 101)[:, None]  # walls included
BAR_T = [0.02, 0.1]


def bar(**keys):
    return {"dim": 1, "domain": [[0, 1]], "diffusivity": 1.0, "t_end": 0.1, **keys}


# u = exp(-pi^2 t) sin(pi x) + x t solves u_t = u_xx + x with u(0) = 0, u(1) = t
HOT_END = bar(
    initial="sin(pi*x)",
    source="x",
    boundary={"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": "t"}},
)
HOT_END_EXACT = np.array(
    [np.exp(-(np.pi**2) * t) * np.sin(np.pi * BAR_X[:, 0]) + BAR_X[:, 0] * t for t in BAR_T]
)

# u = exp(-pi^2 t) cos(pi x) + t x^2 / 2 solves u_t = u_xx + x^2/2 - t with du/dx(0) = 0 and
# du/dx(1) = t: at x+ a flux q = -t, or a robin wall h = 2 with T_inf = u(1) + t / h
COOLED = bar(
    initial="cos(pi*x)", source="x**2/2 - t", boundary={"x-": {"type": "neumann", "flux": 0}}
)
COOLED_WALLS = {
    "neumann": {"type": "neumann", "flux": "-t"},
    "robin": {"type": "robin", "h": 2.0, "T_inf": "t - exp(-pi**2*t)"},
}
COOLED_EXACT = np.array(
    [
        np.exp(-(np.pi**2) * t) * np.cos(np.pi * BAR_X[:, 0]) + BAR_X[:, 0] ** 2 * t / 2
        for t in BAR_T
    ]
)


def max_error(problem, exact, method, **options):
    return float(
        np.abs(reference.solve(problem, BAR_X, BAR_T, method=method, **options).u - exact).max()
    )


def test_time_dependent_wall_value_converges_at_order_two_in_fd_and_fem():
    fd = [
        max_error(HOT_END, HOT_END_EXACT, "fd", nx=n, rtol=1e-10, atol=1e-13) for n in (16, 32, 64)
    ]
    # measured 3.44e-3, 8.59e-4, 2.15e-4: order 2.00
    assert order([16, 32, 64], fd) == pytest.approx(2.0, abs=0.1) and fd[-1] < 3e-4
    p1 = [max_error(HOT_END, HOT_END_EXACT, "fem", n=n, order=1, dt=1e-4) for n in (8, 16, 32)]
    # measured 1.75e-2, 4.44e-3, 1.07e-3: order 2.01 (space, P1)
    assert order([8, 16, 32], p1) == pytest.approx(2.0, abs=0.1) and p1[-1] < 1.5e-3
    # BDF2 in time on P2 (space error far below): the wall value taken at t_{n+1} (at t_n it
    # is order 1 and 5e-3 at dt = 1e-2); measured 1.01e-3, 2.76e-4, 7.19e-5: order 1.90
    steps = [0.01, 0.005, 0.0025]
    p2 = [max_error(HOT_END, HOT_END_EXACT, "fem", n=32, order=2, dt=dt) for dt in steps]
    assert order(1 / np.array(steps), p2) == pytest.approx(2.0, abs=0.15) and p2[-1] < 1e-4
    for method in ("fd", "fem"):  # the wall point holds u = t at each time
        sol = reference.solve(HOT_END, [[1.0], [0.0]], [0.0, 0.037, 0.1], method=method)
        assert np.abs(sol.u - [[0, 0], [0.037, 0], [0.1, 0]]).max() < 1e-12, method


@pytest.mark.parametrize("wall", list(COOLED_WALLS))
def test_time_dependent_flux_robin_and_source_converge_at_order_two(wall):
    problem = {**COOLED, "boundary": {**COOLED["boundary"], "x+": COOLED_WALLS[wall]}}
    fd = [
        max_error(problem, COOLED_EXACT, "fd", nx=n, rtol=1e-10, atol=1e-13) for n in (16, 32, 64)
    ]
    # measured robin 3.43e-3, 8.56e-4, 2.14e-4; neumann 3.44e-3, 8.61e-4, 2.15e-4: order 2.00
    assert order([16, 32, 64], fd) == pytest.approx(2.0, abs=0.1) and fd[-1] < 3e-4
    # the loads (flux or h T_inf, and the source) at the stage times: measured robin 1.01e-3,
    # 2.77e-4, 7.23e-5, neumann 1.01e-3, 2.76e-4, 7.19e-5 (order 1.9; with the loads half a
    # step late it is order 1.0 and 3.2e-3 at dt = 2.5e-3)
    steps = [0.01, 0.005, 0.0025]
    p2 = [max_error(problem, COOLED_EXACT, "fem", n=32, order=2, dt=dt) for dt in steps]
    assert order(1 / np.array(steps), p2) == pytest.approx(2.0, abs=0.15) and p2[-1] < 1e-4


def grid_points(dim, count=11, lengths=(1, 1, 1)):
    axes = [np.linspace(0, L, count) for L in lengths[:dim]]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)


def test_a_position_dependent_wall_value_gives_the_linear_steady_state_exactly():
    """u = x + 2 y: the 5-point Laplacian, Q1/Q2/P1 and the ghost rules are exact on it, and
    the corner ghosts (the affine part continued linearly along the wall) too."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "initial": 0,
        "boundary": {"default": {"type": "dirichlet", "value": "x + 2*y"}},
        "t_end": "steady",
    }
    points = grid_points(2, 21)  # walls and corners included
    exact = points @ [1.0, 2.0]
    for method, options in [
        ("fd", {"nx": 10}),
        ("fd", {"nx": 7}),
        ("fem", {"n": 4}),
        ("fem", {"n": 7, "order": 1, "cells": "tri"}),
    ]:
        u = reference.solve(problem, points, [np.inf], method=method, **options).u[0]
        assert np.abs(u - exact).max() < 1e-12, (method, options)  # measured <= 2.7e-15


def linear_patches(U, grad, rate, dim):
    """A problem whose exact solution is the linear U(x, t) with gradient ``grad + t rate``
    on the unit box: every side patched or varying, each condition's datum taken from U."""
    g = lambda a: f"({grad[a]} + t*({rate[a]}))"  # noqa: E731  du/dx_a
    boundary = {
        "x-": [
            {"type": "dirichlet", "value": U, "where": "y < 0.5", "name": "x_low"},
            {"type": "neumann", "flux": g(0), "name": "x_high"},
        ],  # q = -du/dn = du/dx
        "x+": {"type": "dirichlet", "value": U},
        "y-": {"type": "neumann", "flux": g(1)},
        "y+": [
            {
                "type": "robin",
                "h": 2.0,
                "T_inf": f"{U} + {g(1)}/2",
                "where": "x > 0.5",
                "name": "y_robin",
            },  # -du/dy = 2 (U - T_inf)
            {"type": "dirichlet", "value": U, "name": "y_fixed"},
        ],
    }
    if dim == 3:
        boundary["z-"] = [
            {"type": "neumann", "flux": g(2), "where": "x < 0.5", "name": "z_a"},
            {"type": "dirichlet", "value": U, "where": "y < 0.5", "name": "z_b"},
            {"type": "robin", "h": 0.5, "T_inf": f"{U} - {g(2)}/0.5", "name": "z_c"},
        ]
        boundary["z+"] = {"type": "dirichlet", "value": U}
    return {
        "dim": dim,
        "domain": [[0, 1]] * dim,
        "diffusivity": 1.0,
        "t_end": 0.1,
        "initial": U.replace("t*", "0*"),
        "boundary": boundary,
        "source": " + ".join(f"({r})*{a}" for r, a in zip(rate, "xyz")),
    }


@pytest.mark.parametrize("dim", [2, 3])
def test_patches_with_time_dependent_data_give_a_linear_state_exactly(dim):
    """u = g . x + t r . x solves u_t = lap u + r . x; the patches (dirichlet, neumann, robin,
    first `where` wins) and the data at each time are met exactly by both grids."""
    if dim == 2:
        U, grad, rate = "x + 2*y + t*(x - y)", (1, 2), (1, -1)
    else:
        U, grad, rate = "x + 2*y - z + t*(x - y + 2*z)", (1, 2, -1), (1, -1, 2)
    problem = linear_patches(U, grad, rate, dim)
    points = grid_points(dim, 11 if dim == 2 else 5)
    times = [0.0, 0.037, 0.1]
    exact = np.array(
        [points @ np.array(grad, float) + t * points @ np.array(rate, float) for t in times]
    )
    runs = (
        [
            ("fd", {"nx": 10}),
            ("fd", {"nx": 9}),
            ("fem", {"n": 4, "order": 1}),
            ("fem", {"n": 5, "order": 2, "cells": "tri"}),
        ]
        if dim == 2
        else [
            ("fd", {"nx": 6}),
            ("fd", {"nx": 5}),
            ("fem", {"n": 3, "order": 1}),
            ("fem", {"n": 2, "order": 2, "cells": "tet"}),
        ]
    )
    for method, options in runs:
        sol = reference.solve(problem, points, times, method=method, **options)
        # measured 2D: fd 8.9e-16, fem 8.0e-14; 3D: fd 1.3e-15, fem 4.6e-14
        assert np.abs(sol.u - exact).max() < 1e-11, (method, options)
    fd = reference.solve(problem, points[:1], [0.1], method="fd", nx=5)
    assert fd.meta["rule_sides"] == sorted(problem["boundary"])  # every side by the rule


PATCHED_WALL = {
    "dim": 2,
    "domain": [[0, 1], [0, 1]],
    "diffusivity": 1.0,
    "initial": 0,
    "t_end": "steady",
    "boundary": {
        "x-": [
            {"type": "dirichlet", "value": 1, "where": "y < 0.25", "name": "hot"},
            {"type": "dirichlet", "value": 0.5, "where": "y < 0.5", "name": "warm"},
            {"type": "neumann", "flux": 0, "name": "shut"},
        ],
        "x+": {"type": "dirichlet", "value": 0},
        "default": {"type": "neumann", "flux": 0},
    },
}


def test_patches_fd_and_fem_agree_and_the_difference_shrinks():
    """Dirichlet patches on the lower half of x- (the first `where` that holds wins: "warm"
    holds on y < 0.5 but gets only 0.25 <= y < 0.5), insulation above: the mixed condition is
    singular at y = 0.5, so both converge at order about 1 there."""
    points = np.vstack(
        [np.random.default_rng(0).uniform(0.1, 0.9, (200, 2)), [[0.0, 0.1], [0.0, 0.4]]]
    )
    differences = []
    for n in (16, 32, 64):
        fd = reference.solve(PATCHED_WALL, points, [np.inf], method="fd", nx=n).u[0]
        fem = reference.solve(PATCHED_WALL, points, [np.inf], method="fem", n=n // 2).u[0]
        for u in (fd, fem):
            assert u[-2:] == pytest.approx([1.0, 0.5], abs=1e-12)
        differences.append(np.abs(fd - fem)[:-2].max())
    # measured 3.09e-2, 1.34e-2, 6.20e-3: halving with the cells
    assert differences[-1] < 8e-3
    assert np.all(np.array(differences[:-1]) / differences[1:] > 1.8)


@pytest.mark.slow
def test_time_dependent_robin_and_flux_in_2d_fd_agrees_with_fem():
    """A robin wall with T_inf = t (1 + y) and a heating flux -4 t x (1 - x) (zero at the
    dirichlet corner) on a plate from u = 0: fd converges to fem at order 2."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "initial": 0,
        "t_end": 0.1,
        "boundary": {
            "x-": {"type": "robin", "h": 3.0, "T_inf": "t*(1 + y)"},
            "y-": {"type": "neumann", "flux": "-4*t*x*(1 - x)"},
            "x+": {"type": "dirichlet", "value": 0},
            "y+": {"type": "neumann", "flux": 0},
        },
    }
    points = np.vstack(
        [np.random.default_rng(0).uniform(0, 1, (100, 2)), [[0, 0.5], [0.5, 0], [0, 0], [0.3, 1]]]
    )
    times = [0.05, 0.1]
    fem = reference.solve(problem, points, times, method="fem", n=16, dt=1e-3).u
    coarse = reference.solve(problem, points, times, method="fem", n=8, dt=1e-3).u
    assert np.abs(fem - coarse).max() < 1e-4  # measured 3.9e-5 (4.9e-6 against n = 32)
    assert fem.max() > 0.05  # the wall heats the plate (measured max 0.074)
    differences = [
        np.abs(reference.solve(problem, points, times, method="fd", nx=n).u - fem).max()
        for n in (16, 32, 64)
    ]
    # measured 2.29e-4, 5.83e-5, 1.52e-5: order 1.96
    assert order([16, 32, 64], differences) == pytest.approx(2.0, abs=0.2)
    assert differences[-1] < 3e-5


def test_fem_patches_take_the_facets_by_midpoint_and_never_twice():
    mesh = skfem.MeshQuad.init_tensor(np.linspace(0, 1, 5), np.linspace(0, 1, 9))
    basis = skfem.Basis(mesh, skfem.ElementQuad1())
    side = SideTerms(
        Data(basis.N), mesh, basis, mesh.facets_satisfying(lambda x: np.abs(x[0]) < 1e-12)
    )
    low = side.part(parse_expression("y < 0.3", "where", 2))
    middle = side.part(parse_expression("y < 0.6", "where", 2))
    rest = side.part(None)
    empty = side.part(None)

    def midpoints(part):
        return np.sort(mesh.p[1, mesh.facets[:, part.facets]].mean(axis=0))

    assert midpoints(low) == pytest.approx([0.0625, 0.1875])
    assert midpoints(middle) == pytest.approx([0.3125, 0.4375, 0.5625])
    assert midpoints(rest) == pytest.approx([0.6875, 0.8125, 0.9375])
    assert len(empty.facets) == 0
    empty.fix(parse_expression(1.0, "value", 2))  # a part with no facets adds nothing
    middle.fix(parse_expression("y + t", "value", 2, time=True))
    data = side.data
    assert data.fixed.sum() == 4  # the nodes y = 0.25 ... 0.625 of x = 0
    fixed = np.flatnonzero(data.fixed)
    assert data.wall_at(0.5)[fixed] == pytest.approx(basis.doflocs[1, fixed] + 0.5)


@pytest.mark.parametrize("method", ["fd", "fem"])
def test_a_cell_face_or_facet_that_no_patch_holds_at_is_refused(method):
    """The spec checks the patches on 201 points per side; a gap between two of them is
    found where a grid's wall point falls in it (y = 1/6: face centre at nx = 3, facet
    midpoint at n = 3), and refused as Patches.select refuses it."""
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "initial": 0,
        "t_end": 0.1,
        "boundary": {
            "x-": [
                {"type": "dirichlet", "value": 1, "where": "y < 1/6 - 0.001"},
                {"type": "neumann", "flux": 0, "where": "y > 1/6 + 0.001"},
            ],
            "default": {"type": "dirichlet", "value": 0},
        },
    }
    with pytest.raises(SpecError, match="no patch holds at the wall point") as error:
        reference.solve(
            problem,
            [[0.5, 0.5]],
            [0.1],
            method=method,
            **{"fd": {"nx": 3}, "fem": {"n": 3}}[method],
        )
    assert error.value.key == "boundary.x-"


@pytest.mark.parametrize(
    "boundary, words",
    [
        ({"x+": {"type": "dirichlet", "value": "t"}}, "dirichlet side whose value 't' varies"),
        ({"x+": {"type": "neumann", "flux": "y"}}, "neumann side whose flux 'y' varies"),
        (
            {
                "x+": [
                    {"type": "dirichlet", "value": 1, "where": "y < 0.5"},
                    {"type": "neumann", "flux": 0},
                ]
            },
            "a side of patches",
        ),
        ({"x+": [{"type": "dirichlet", "value": 1}]}, "a side of patches"),
        ({"x+": {"type": "robin", "h": 1.0, "T_inf": 0}}, "a robin side"),
    ],
)
def test_the_series_refuses_varying_data_and_patches_naming_the_side(boundary, words):
    problem = {
        "dim": 2,
        "domain": [[0, 1], [0, 1]],
        "diffusivity": 1.0,
        "initial": 0,
        "t_end": 0.1,
        "boundary": {**boundary, "default": {"type": "dirichlet", "value": 0}},
    }
    with pytest.raises(SpecError) as error:
        reference.solve(problem, [[0.5, 0.5]], [0.1])
    assert error.value.key == "boundary.x+"
    assert words in str(error.value) and "use method 'fd' or 'fem'" in str(error.value)
    with pytest.raises(SpecError) as error:  # and a source, one that depends on t too
        reference.solve(
            {**problem, "boundary": {"default": {"type": "dirichlet", "value": 0}}, "source": "t"},
            [[0.5, 0.5]],
            [0.1],
        )
    assert error.value.key == "source"
