"""The three references against each other and against exact states, on the problem catalogue
(sph/problem/problems.yaml) at their default resolutions."""

import json

import numpy as np
import pytest

import reference
from sph.problem import catalogue
from sph.problem.errors import SpecError
from sph.problem.spec import PROBLEM_KEYS, parse_problem

# the references that solve any problem they can pose (reference.pulse has one closed form)
SOLVERS = ("analytic", "fd", "fem")

CATALOGUE = catalogue.load()


def interior(problem, count=200, margin=0.1, seed=0):
    lo, hi = np.array(problem["domain"], dtype=float).T
    rng = np.random.default_rng(seed)
    return lo + (hi - lo) * rng.uniform(margin, 1 - margin, (count, problem["dim"]))


def test_catalogue_entries_are_valid_problems_with_a_description():
    assert {
        "paper_1d",
        "paper_2d",
        "mode_2d",
        "cube_3d",
        "insulated_2d",
        "two_material_bar",
        "iso10211_case1",
        "iso10211_case2",
        "nafems_t3",
        "nafems_t4",
    } <= set(CATALOGUE)
    for name, problem in CATALOGUE.items():
        assert set(problem) <= set(PROBLEM_KEYS), name
        parsed = parse_problem(problem)
        assert parsed.description and "\n" not in parsed.description
        assert parsed.t_end is not None
    assert {k: v for k, v in CATALOGUE["paper_2d"].items() if k != "description"} == {
        "dim": 2,
        "domain": [[0, 2], [0, 2]],
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "t_end": 0.05,
    }
    paper_1d = parse_problem(CATALOGUE["paper_1d"])
    assert (paper_1d.lam, paper_1d.initial.text, paper_1d.t_end) == (0.1, "sin(pi*x)", 1.0)


@pytest.mark.slow
def test_the_three_agree_on_the_paper_plate():
    problem = CATALOGUE["paper_2d"]
    points = interior(problem)
    u = {m: reference.solve(problem, points, [0.05], method=m).u[0] for m in SOLVERS}
    for a, b in [("analytic", "fd"), ("analytic", "fem"), ("fd", "fem")]:
        assert np.abs(u[a] - u[b]).max() <= 2e-3, (a, b)
    assert np.abs(u["fem"] - u["analytic"]).max() <= 1e-4  # Q2 is much closer than FD at 80^2


def test_two_material_bar_reaches_the_exact_steady_state():
    """Flux continuity 1 * s1 = 4 * s2 with s1 / 2 + s2 / 2 = 1: slopes 1.6 and 0.4."""
    problem = CATALOGUE["two_material_bar"]
    x = np.linspace(0, 1, 401)
    steady = np.where(x < 0.5, 1.6 * x, 0.8 + 0.4 * (x - 0.5))
    for method in ("fd", "fem"):
        sol = reference.solve(problem, x, None, method=method)
        assert np.abs(sol.u[-1] - steady).max() <= 1e-3, method
    p1 = reference.solve(problem, x, None, method="fem", order=1)
    assert np.abs(p1.u[-1] - steady).max() < 1e-9  # P1 is exact on a piecewise-linear state


def test_insulated_catalogue_case_keeps_its_mean_in_all_three():
    problem = CATALOGUE["insulated_2d"]
    times = [0.0, 0.01, 0.05]
    n = 40  # fd: midpoint rule on its own cells; fem: Simpson on its Q2 nodes; both exact
    centres = (np.arange(n) + 0.5) / n
    cells = np.stack(np.meshgrid(centres, centres, indexing="ij"), -1).reshape(-1, 2)
    fd = reference.solve(problem, cells, times, method="fd", nx=n)
    m = 10
    w = np.ones(2 * m + 1)
    w[1:-1:2], w[2:-1:2] = 4, 2
    w /= 6 * m
    nodes = np.linspace(0, 1, 2 * m + 1)
    grid = np.stack(np.meshgrid(nodes, nodes, indexing="ij"), -1).reshape(-1, 2)
    fem = reference.solve(problem, grid, times, method="fem", n=m)
    exact = reference.solve(problem, grid, times)
    assert np.abs(fd.u.mean(axis=1) - 1).max() < 1e-9
    assert np.abs(fem.u @ np.outer(w, w).ravel() - 1).max() < 1e-12
    assert np.abs(exact.u @ np.outer(w, w).ravel() - 1).max() < 1e-3  # Simpson on the series
    assert np.abs(fem.u - exact.u)[1:].max() < 1e-4


def test_the_three_agree_on_the_cube():
    problem = CATALOGUE["cube_3d"]
    points = interior(problem, count=100)
    u = {m: reference.solve(problem, points, None, method=m).u[-1] for m in SOLVERS}
    assert np.abs(u["fd"] - u["analytic"]).max() < 6e-3  # 16^3 cells
    assert np.abs(u["fem"] - u["analytic"]).max() < 1e-3  # Q2 on 6^3 elements


BAD = [
    ({"dim": 4}, "dim"),
    ({"boundary": {"x-": {"type": "convective"}}}, "boundary.x-.type"),
    ({"boundary": {"w+": {"type": "dirichlet", "value": 0}}}, "boundary.w+"),
    ({"initial": "sin(pi*x) + os.system('ls')"}, "initial"),
    ({"initial": "y"}, "initial"),
    ({"diffusivity": -1.0}, "diffusivity"),
    ({"t_end": 0}, "t_end"),
    ({"nx": 40}, "nx"),  # a method key of the SPH solver is not a problem key
]


@pytest.mark.parametrize("method", SOLVERS)
@pytest.mark.parametrize("change, key", BAD)
def test_bad_problems_get_the_solver_parser_message(method, change, key):
    problem = {**CATALOGUE["paper_1d"], **change}
    with pytest.raises(SpecError) as expected:
        parse_problem(problem)
    with pytest.raises(SpecError) as got:
        reference.solve(problem, [[0.5]], [0.1], method=method)
    assert got.value.key == key
    assert str(got.value) == str(expected.value)


@pytest.mark.parametrize("method", SOLVERS)
def test_meta_is_plain_json(method):
    sol = reference.solve(CATALOGUE["paper_1d"], [[0.5]], [0.0, 0.5], method=method)
    meta = json.loads(json.dumps(sol.meta))
    assert meta["method"] == method and meta["options"] == sol.meta["options"]


@pytest.mark.parametrize(
    "name, method",
    [
        ("paper_2d", "fd"),
        ("paper_2d", "fem"),
        ("two_material_bar", "fem"),
        ("aniso_mode", "analytic"),
    ],
)
@pytest.mark.slow
def test_a_field_gives_every_set_of_points_the_values_of_solve(name, method):
    """reference.field solves once; its values at each set of points are solve's, bitwise."""
    problem = CATALOGUE[name]
    times = [0.0, 0.02, 0.05] if method != "analytic" else [0.0, 0.01]
    if parse_problem(problem).steady:
        times = None
    fld = reference.field(problem, times, method)
    for seed, count in [(0, 50), (1, 300)]:
        points = interior(problem, count, seed=seed)
        assert np.array_equal(fld.at(points).u, reference.solve(problem, points, times, method).u)
