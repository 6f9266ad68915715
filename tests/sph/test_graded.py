"""Graded resolution (``resolution``): the graded lattice, h per particle, the variable
support, and what the operators keep on it (docs/graded-resolution.md)."""

import numpy as np
import pytest
from helpers import observed_order

import reference
import sph
from sph.discretise.neighbours import neighbour_lists
from sph.discretise.particles import graded_particles
from sph.method import parse_spec
from sph.problem.catalogue import problem
from sph.problem.errors import SpecError
from sph.problem.resolution import features, size_field
from sph.solver import build_system

DIRICHLET0 = {"default": {"type": "dirichlet", "value": 0}}
PLATE = dict(
    dim=2,
    domain=[[0, 2], [0, 1]],
    diffusivity=1.0,
    initial=1,
    boundary={**DIRICHLET0, "y+": {"type": "neumann", "flux": 0.5}},
    t_end=0.01,
    nx=16,
)
BAND = {"near": ["x-", "y+"], "finest": 0.25, "grading": 1.5}


def _particles(spec):
    spec = parse_spec(spec)
    return graded_particles(spec.problem, spec.method.nx, spec.method.resolution)


@pytest.mark.parametrize(
    "resolution",
    [BAND, {"points": [[0.7, 0.3]], "finest": 0.5, "band": 0.1, "grading": 2.0}],
)
def test_the_graded_lattice_fills_the_box_with_a_bounded_grading(resolution):
    spec = {**PLATE, "resolution": resolution}
    p = _particles(spec)
    dx, grading = 2 / 16, resolution["grading"]
    assert abs(p.volume.sum() - 2.0) < 1e-14 * 2
    assert len(p.x) > 16 * 8  # finer than the uniform lattice
    for axis, edges in enumerate(p.edges):
        w = np.diff(edges)
        assert edges[0] == PLATE["domain"][axis][0] and edges[-1] == PLATE["domain"][axis][1]
        assert w.max() <= dx * (1 + 1e-12)  # nx is the coarsest spacing
        # cells equidistribute 1/s in n = ceil(Phi) cells: each at least (n - 1) / n of the field
        assert w.min() >= resolution["finest"] * dx * (len(w) - 1) / len(w)
        ratio = np.maximum(w[1:] / w[:-1], w[:-1] / w[1:])
        assert ratio.max() <= grading
    # the first particle of each axis is half its cell's width from the wall
    first = np.unique(p.x[:, 0])[0]
    assert first == pytest.approx(np.diff(p.edges[0])[0] / 2, rel=1e-14)


def _segment_fill(lo, hi, dx, resolution, axis, n):
    """c = Phi / n of the segment [lo, hi] cut into n cells (Phi by a fine trapezoid rule)."""
    x = np.linspace(lo, hi, 200001)
    s = size_field(x, features(resolution, axis, 0.0, 2.0), dx, resolution)
    return np.trapezoid(1 / s, x) / n


@pytest.mark.parametrize("finest, grading", [(0.25, 1.5), (0.5, 2.0), (1.0, 1.2)])
def test_planes_are_cell_faces_and_bound_the_grading_by_the_segments_fill(finest, grading):
    """Each plane is a cell edge; inside a segment neighbours differ by at most g, across a
    plane by at most g max(c_left / c_right, c_right / c_left), c = Phi_k / n_k of each
    segment (sph.problem.resolution)."""
    planes = {"x": [0.13, 0.61, 0.64, 1.37], "y": [0.5]}
    resolution = {"points": [[0.6, 0.5]], "finest": finest, "grading": grading, "planes": planes}
    spec = parse_spec({**PLATE, "resolution": resolution})
    parsed = spec.method.resolution
    p = graded_particles(spec.problem, 16, parsed)
    dx = 2 / 16
    assert abs(p.volume.sum() - 2.0) < 1e-14 * 2
    across = []
    for axis, name in enumerate("xy"):
        edges = p.edges[axis]
        bounds = [PLATE["domain"][axis][0], *planes[name], PLATE["domain"][axis][1]]
        at = [int(np.flatnonzero(edges == b)[0]) for b in bounds]  # every plane an edge, exactly
        w = np.diff(edges)
        assert w.max() <= dx * (1 + 1e-12)
        fill = []
        for k in range(len(bounds) - 1):
            inside = w[at[k] : at[k + 1]]
            ratio = np.maximum(inside[1:] / inside[:-1], inside[:-1] / inside[1:])
            assert ratio.max(initial=1.0) <= grading * (1 + 1e-12)
            fill.append(_segment_fill(bounds[k], bounds[k + 1], dx, parsed, axis, len(inside)))
        for k, edge in enumerate(at[1:-1]):
            ratio = max(w[edge] / w[edge - 1], w[edge - 1] / w[edge])
            bound = grading * max(fill[k] / fill[k + 1], fill[k + 1] / fill[k])
            assert ratio <= bound * (1 + 1e-6)
            across.append(ratio)
        # the particles beside each plane are half their cell's width from it
        centres = np.unique(p.x[:, axis])
        for edge in at[1:-1]:
            assert centres[edge - 1] == pytest.approx(edges[edge] - w[edge - 1] / 2, rel=1e-14)
            assert centres[edge] == pytest.approx(edges[edge] + w[edge] / 2, rel=1e-14)
    assert max(across) > grading  # the bound g alone does not hold across a plane


def test_a_uniform_resolution_is_the_uniform_run_bit_for_bit():
    for operator in ("gradient", "corrected"):
        uniform = sph.run({**PLATE, "operator": operator})
        for pair_kernel in ("mean_h", "mean_kernel"):
            graded = sph.run(
                {
                    **PLATE,
                    "operator": operator,
                    "pair_kernel": pair_kernel,
                    "resolution": {"near": ["x-"], "finest": 1},
                }
            )
            assert np.array_equal(graded.x, uniform.x)
            assert np.array_equal(graded.u, uniform.u)
            assert graded.meta["n_pairs"] == uniform.meta["n_pairs"]


@pytest.mark.parametrize("operator", ["gradient", "laplace", "brookshaw_tensor"])
@pytest.mark.parametrize("pair_kernel", ["mean_h", "mean_kernel"])
def test_the_conservative_operators_conserve_heat_on_graded_particles(operator, pair_kernel):
    spec = {**PLATE, "operator": operator, "pair_kernel": pair_kernel, "resolution": BAND}
    result = sph.run(spec)
    assert result.meta["n_particles"] > 16 * 8
    assert result.meta["heat_imbalance"] < 1e-13
    assert result.status in ("ok", "operator_unstable")  # laplace: its known growing modes


def _decay_errors(finest, nxs, **method):
    """Relative L2 errors of the decaying mode sin(pi x) on [0, 1] with a band refined to
    ``finest`` dx within 0.2 of x-."""
    errors = []
    for nx in nxs:
        spec = dict(
            dim=1,
            domain=[[0, 1]],
            diffusivity=1.0,
            initial="sin(pi*x)",
            boundary=DIRICHLET0,
            t_end=0.05,
            nx=nx,
            operator="corrected",
            resolution={"near": ["x-"], "finest": finest, "band": 0.2, "grading": 1.5},
            **method,
        )
        r = sph.run(spec)
        assert r.status == "ok"
        exact = np.exp(-(np.pi**2) * 0.05) * np.sin(np.pi * r.x[:, 0])
        errors.append(np.sqrt(r.volume @ (r.u - exact) ** 2 / (r.volume @ exact**2)))
    return errors


@pytest.mark.parametrize("ratio", [2, 4])
def test_corrected_keeps_second_order_on_graded_particles(ratio):
    nxs = (20, 40, 80)
    errors = _decay_errors(1 / ratio, nxs)
    order = observed_order(nxs, errors)
    print(f"corrected, grading ratio {ratio}: errors {errors}, order {order:.2f}")
    assert order >= 1.7


def test_the_variable_support_is_the_larger_of_each_pair():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, 1, size=(300, 2))
    radius = rng.uniform(0.05, 0.2, size=300)
    indptr, col = neighbour_lists(x, x, radius, source_radius=radius)
    d = np.sqrt(((x[:, None] - x[None]) ** 2).sum(axis=2))
    expected = (d < np.maximum(radius[:, None], radius[None])) & ~np.eye(300, dtype=bool)
    found = np.zeros_like(expected)
    found[np.repeat(np.arange(300), np.diff(indptr)), col] = True
    assert np.array_equal(found, expected)


def test_the_estimate_counts_graded_particles_and_the_finest_step():
    spec = {**PLATE, "operator": "corrected", "resolution": BAND}
    size, result = sph.estimate(spec), sph.run(spec)
    assert size.n_particles == result.meta["n_particles"]
    assert size.n_ghosts == result.meta["n_ghosts"]
    assert abs(size.n_pairs / result.meta["n_pairs"] - 1) < 0.15  # an estimate
    # a lower bound of the solver's limit, taken at the finest local spacing: the limit
    # scales as h^2, and the finest cells are a quarter of dx on both axes in the corner
    assert size.dt_limit <= result.meta["dt_limit"]
    uniform = sph.estimate({**PLATE, "operator": "corrected"})
    finest = result.meta["dx_min"] / result.meta["dx"]
    assert size.dt_limit == pytest.approx(uniform.dt_limit * finest**2, rel=1e-12)


@pytest.mark.parametrize(
    "change,key,fragment",
    [
        ({"domain": {"disk": {"center": [0, 0], "radius": 1}}}, "resolution", "curved or slanted"),
        ({"ghosts": "phantom", "boundary": DIRICHLET0}, "resolution", "mirror ghosts only"),
        ({"ghosts": "wall"}, "resolution", "mirror ghosts only"),
        ({"ghost_layers": 2}, "resolution", "ghost_layers"),
        ({"resolution": {"near": ["z-"]}}, "resolution.near", "not a side of a 2D box"),
        (
            {"resolution": {"near": ["x+"]}, "boundary": {"default": {"type": "periodic"}}},
            "resolution.near",
            "periodic",
        ),
        ({"resolution": {"near": ["q-"]}}, "resolution.near", "unknown side"),
        ({"resolution": {"points": [[3, 0.5]]}}, "resolution.points[0]", "outside"),
        ({"resolution": {"points": [[0.5]]}}, "resolution.points[0]", "coordinates"),
        ({"resolution": {"near": ["x-"], "finest": 2}}, "resolution.finest", "<= 1"),
        ({"resolution": {"near": ["x-"], "grading": 3}}, "resolution.grading", "<= 2"),
        ({"resolution": {"near": ["x-"], "band": -1}}, "resolution.band", ">= 0"),
        ({"resolution": {"nearr": ["x-"]}}, "resolution.nearr", "did you mean 'near'"),
        ({"resolution": {}}, "resolution", "names no feature"),
        ({"resolution": {"planes": {"z": [0.5]}}}, "resolution.planes.z", "not an axis"),
        ({"resolution": {"planes": {"x": [2.0]}}}, "resolution.planes.x", "strictly inside"),
        ({"resolution": {"planes": {"q": [0.5]}}}, "resolution.planes.q", "unknown axis"),
        (
            {"resolution": {"planes": {"y": [0.5]}}, "boundary": {"default": {"type": "periodic"}}},
            "resolution.planes.y",
            "periodic",
        ),
        ({"resolution": [1]}, "resolution", "must be a mapping"),
    ],
)
def test_what_graded_particles_do_not_support_is_refused(change, key, fragment):
    spec = {**PLATE, "resolution": BAND, **change}
    if "domain" in change:
        spec["dim"] = 2
        spec["boundary"] = DIRICHLET0
    with pytest.raises(SpecError) as err:
        parse_spec(spec)
    assert err.value.key == key and fragment in str(err.value), err.value
    assert "\n" not in str(err.value)


MATERIALS = [
    {"name": "left", "where": "x < 0.7", "conductivity": 1},
    {"name": "right", "conductivity": 10, "density": 4},
]


def test_a_steady_run_with_materials_reproduces_a_field_linear_in_each_layer():
    """rho C does not enter; a field linear in each layer with continuous flux (k u' =
    10/4.6 on both sides) is reproduced by corrected to round-off."""
    steady = {
        **PLATE,
        "materials": MATERIALS,
        "t_end": "steady",
        "operator": "corrected",
        "boundary": {
            "x-": {"type": "dirichlet", "value": 0},
            "x+": {"type": "dirichlet", "value": 1},
            "default": {"type": "neumann", "flux": 0},
        },
        "resolution": {"near": ["x-"], "finest": 0.5},
    }
    steady.pop("diffusivity")
    result = sph.run(steady)
    x = result.x[:, 0]
    exact = np.where(x < 0.7, 10 * x, 7 + (x - 0.7)) / 8.3
    assert result.status == "ok" and np.abs(result.u - exact).max() < 1e-10


TILTED = [
    {"name": "below", "where": "y < 0.3 + 0.37*x", "density": 3.0, "heat_capacity": 2.0},
    {"name": "above", "conductivity": 2.0},
]


@pytest.mark.parametrize(
    "resolution", [BAND, {"points": [[0.9, 0.63]], "finest": 0.3, "band": 0.05, "grading": 2.0}]
)
def test_graded_cells_hold_the_heat_capacity_of_a_tilted_planar_interface_exactly(resolution):
    """sum_i <rho C>_i V_i over the graded cells (boxes of aspect ratio up to 4) of the
    plate [0, 2] x [0, 1] with rho C = 6 below the line y = 0.3 + 0.37 x and 1 above is
    int rho C = 6 A + (2 - A), A = 0.3 b + 0.37 b^2 / 2 + 2 - b, b = 0.7 / 0.37, to the
    bisection that places each crossing (2^-30 of an edge): measured relative errors 1e-12
    to 7e-14 at nx = 8, 16, 32. A jittered particle keeps the cell it was jittered in,
    so jitter leaves the capacities as they are."""
    b = 0.7 / 0.37
    below = 0.3 * b + 0.37 * b**2 / 2 + (2 - b)
    exact = 6 * below + (2 - below)
    spec = {**PLATE, "materials": TILTED, "resolution": resolution}
    spec.pop("diffusivity")
    for nx in (8, 32):
        particles, _ghosts, system, _pairs = build_system(parse_spec({**spec, "nx": nx}))
        widths = particles.cells[1]
        assert (widths.max(axis=1) / widths.min(axis=1)).max() > 2  # boxes, not cubes
        assert system.flow.capacity.sum() == pytest.approx(exact, rel=1e-11)
        jittered = build_system(parse_spec({**spec, "nx": nx, "jitter": 0.3}))
        assert not np.array_equal(jittered[0].x, particles.x)
        assert np.array_equal(jittered[2].flow.capacity, system.flow.capacity)


def test_graded_3d_cells_hold_the_heat_capacity_of_a_tilted_plane():
    """The unit cube graded towards x- and z+ (finest 0.3), rho C 6 below the plane
    z = 0.3 + 0.37 x + 0.11 y and 1 above: sum_i <rho C>_i V_i = 6 x 0.54 + 0.46 to
    round-off (measured 8e-14, 6e-14 of it at nx = 5, 8). The cut boxes slice across the
    axis of the smallest component of the plane's normal in the box's own lengths; taken
    in the box scaled to a unit cube the choice varied along a column of boxes of
    different heights, and the totals missed by 1.9e-6 and 6.4e-7 of it."""
    spec = {
        "dim": 3,
        "domain": [[0, 1]] * 3,
        "initial": 1,
        "t_end": 0.005,
        "boundary": {"default": {"type": "neumann", "flux": 0}},
        "materials": [{**TILTED[0], "where": "z < 0.3 + 0.37*x + 0.11*y"}, TILTED[1]],
        "resolution": {"near": ["x-", "z+"], "finest": 0.3, "grading": 1.5},
    }
    for nx in (5, 8):
        system = build_system(parse_spec({**spec, "nx": nx}))[2]
        assert system.flow.capacity.sum() == pytest.approx(6 * 0.54 + 0.46, rel=1e-11)


def test_a_layered_slab_refined_towards_its_interface_converges_at_second_order():
    """two_layer_slab (k 1 and 10, rho C 1 and 4, interface x = 0.7) with corrected (rk4,
    dt auto) on particles refined towards the interface point (finest 0.25, grading 1.5),
    against the exact series (reference.layered): the interface cuts its cell at 0.60 to
    0.63 of its width at every nx. Measured l2 errors 7.06e-4, 1.88e-4, 4.98e-5 at nx =
    20, 40, 80 (orders 1.91, 1.92; 1.95 on to nx = 160); with each cell's particle's region
    for the whole cell they were 7.02e-4, 4.56e-4, 2.58e-4 (orders 0.62, 0.82). The cells
    hold the slab's heat capacity 0.7 + 4 x 0.3 (measured to 3e-13 of it; with cells of
    width dx about each particle 3.7e-4, 2.0e-4, 1.0e-4 of it, and l2 orders 1.87, 1.82,
    1.75 from nx = 20 to 160)."""
    slab = problem("two_layer_slab")
    spec = {
        **slab,
        "operator": "corrected",
        "integrator": "rk4",
        "resolution": {"points": [[0.7]], "finest": 0.25, "grading": 1.5},
    }
    nxs, errors = (20, 40, 80), []
    for nx in nxs:
        edges = _particles({**spec, "nx": nx}).edges[0]
        cell = np.searchsorted(edges, 0.7) - 1
        assert 0.1 < (0.7 - edges[cell]) / (edges[cell + 1] - edges[cell]) < 0.9
        result = sph.run({**spec, "nx": nx})
        assert result.status == "ok"
        assert result.rho_c @ result.volume == pytest.approx(0.7 + 4 * 0.3, rel=1e-11)
        exact = reference.solve(slab, result.x[:, :1], [0.05]).u[0]
        errors.append(float(np.sqrt(result.volume @ (result.u - exact) ** 2)))
    assert observed_order(nxs, errors) > 1.8
    assert errors[-1] < 2 * 4.98e-5


def test_two_derivatives_is_refused_with_the_reason():
    spec = {**PLATE, "operator": "two_derivatives", "resolution": {"points": [[1, 0.5]]}}
    with pytest.raises(SpecError, match="resolution: two_derivatives is not built"):
        parse_spec(spec)


def test_an_absurd_graded_nx_is_refused_before_anything_is_built():
    with pytest.raises(SpecError, match="graded axis") as err:
        sph.estimate({**PLATE, "nx": 10**8, "resolution": BAND})
    assert err.value.key == "nx"


def test_jitter_keeps_each_graded_particle_inside_its_cell():
    spec = parse_spec({**PLATE, "resolution": BAND})
    p = graded_particles(spec.problem, spec.method.nx, spec.method.resolution, 0.49, seed=3)
    cells = np.unravel_index(np.arange(len(p.x)), p.shape)
    for axis, edges in enumerate(p.edges):
        assert np.all(edges[cells[axis]] < p.x[:, axis])
        assert np.all(p.x[:, axis] < edges[cells[axis] + 1])
    assert abs(p.volume.sum() - 2.0) < 1e-14 * 2
