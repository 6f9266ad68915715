"""Every figure of the report reads at 100 % zoom (analysis.figures.style): at most
MAX_WIDTH_IN wide as saved (the report shows a PNG at its size in inches), no text below
MIN_FONT points, no legend over MAX_LEGEND entries; outliers on their own axis, colour
scales shared where panels are compared, the runs not drawn all named. Constructed tables,
small runs; no workflow."""

import itertools

import numpy as np
import pandas as pd
import pytest
from helpers import assert_legible, legibility, saved_figures

from analysis.figures import maps as map_figures
from analysis.figures import plots, style
from analysis.figures import symbol as symbol_figures
from analysis.report.page import png_size
from analysis.studies import symbol


def _study(operators, kernels, nxs=(10, 20, 40, 80), bad=(), **extra):
    rows = []
    extras = list(extra.items())
    for i, (operator, kernel, nx, *rest) in enumerate(
        itertools.product(operators, kernels, nxs, *[v for _k, v in extras])
    ):
        status = "diverged" if (operator, kernel) in bad else "ok"
        rows.append(
            {
                "study": "s",
                "run_id": f"run{i}",
                "status": status,
                "operator": operator,
                "kernel": kernel,
                "nx": nx,
                "l2_rel": (1 + operators.index(operator)) * (1.3 ** kernels.index(kernel)) / nx,
                "t_final": 0.05,
                "t_end": 0.05,
                **dict(zip([k for k, _v in extras], rest)),
            }
        )
    return pd.DataFrame(rows)


OPS = ["laplace_naive", "laplace", "gradient", "corrected"]
KERNELS = ["cubic_spline", "quintic_spline", "wendland_c2", "wendland_c4", "gaussian", "muller"]


def test_a_study_plot_with_many_series_facets_them_and_stays_legible():
    frame = _study(OPS, KERNELS)  # 24 series: too many for one legend
    fig = plots.study_plot(frame, {"kind": "convergence", "hue": ["operator"]}, "mode_operators")
    titles = [ax.get_title() for ax in fig.axes if ax.get_visible()]
    assert titles == [f"kernel = {k}" for k in sorted(KERNELS)]  # a panel per kernel
    fig.canvas.draw()  # the slope labels inside their axes, clear of its left spine
    renderer = fig.canvas.get_renderer()
    slope_labels = [
        (ax, t) for ax in fig.axes for t in ax.texts if t.get_text().startswith("order ")
    ]
    assert len(slope_labels) == 2 * len(KERNELS)
    assert all(t.get_window_extent(renderer).x0 > ax.bbox.x0 for ax, t in slope_labels)
    found = legibility(fig)
    assert_legible(found)
    assert found["legend"] == 4  # the operators
    # the same with a facet given and three panels: two columns at most, within the width
    jitter = _study(OPS, ["cubic_spline"], jitter=[0.0, 0.1, 0.2])
    fig = plots.study_plot(
        jitter, {"kind": "parameter", "x": "nx", "facet": "jitter", "logx": False}, "jitter"
    )
    assert_legible(legibility(fig))


def test_the_runs_not_drawn_are_all_named_legibly():
    frame = _study(OPS, KERNELS[-2:], bad=[("corrected", "muller"), ("laplace_naive", "muller")])
    fig = plots.study_plot(frame, {"kind": "convergence", "facet": "kernel"}, "s")
    found = legibility(fig)
    assert_legible(found)
    (note,) = [t for t in found["texts"] if t.startswith("not ok, not drawn")]
    flat = " ".join(note.split())
    assert "corrected, kernel muller: diverged at nx = 10, 20, 40, 80" in flat
    assert "laplace_naive" in flat and "more" not in flat  # every run named, none cut
    assert plots._excluded(frame) == flat  # wrapped, not shortened


def test_a_steady_study_plot_says_steady_state():
    frame = _study(["corrected"], ["cubic_spline"]).assign(t_end="steady", t_final=np.inf)
    fig = plots.study_plot(frame, {"kind": "convergence"}, "s")
    assert fig.axes[0].get_ylabel() == "l2_rel, steady state"
    plots.plt.close(fig)


@pytest.fixture(scope="module")
def symbols():
    return symbol.symbol_table(
        dims=(1, 2), grid=[0.8, 1.0, 1.2, 1.5, 2.0], kernels=["cubic_spline", "wendland_c2"]
    )


def test_symbol_figures_split_their_legend_and_mark_coinciding_operators(
    symbols, tmp_path, monkeypatch
):
    drawn = saved_figures(monkeypatch)
    symbol_figures.bias(symbols, tmp_path / "bias")
    (fig,) = drawn
    labels = [t.get_text() for legend in fig.legends for t in legend.get_texts()]
    assert "gradient" in labels and any(
        t.startswith("brookshaw_tensor") and "the same as gradient" in t for t in labels
    )  # not hidden under gradient: marked
    assert symbol_figures.coinciding(symbols, "lambda_eff_ratio")["brookshaw_tensor"] == "gradient"
    width, _height = png_size((tmp_path / "bias.png").read_bytes())
    assert width / style.DPI <= style.MAX_WIDTH_IN
    assert all(len(legend.get_texts()) <= style.MAX_LEGEND for legend in fig.legends)


def test_the_dispersion_puts_an_inconsistent_operator_on_its_own_axis(tmp_path, monkeypatch):
    operators = ["laplace_naive", "laplace", "gradient", "corrected", "brookshaw_tensor"]
    assert not symbol_figures.consistent("cubic_spline", "laplace_naive", 2, 1.2)
    assert symbol_figures.consistent("cubic_spline", "gradient", 2, 1.2)
    drawn = saved_figures(monkeypatch)
    symbol_figures.dispersion("cubic_spline", 2, 1.2, operators, tmp_path / "d")
    (fig,) = drawn
    main, apart = fig.axes[:2]
    assert main.get_ylim()[1] < 2  # the others' scale: no spike to 330
    assert apart.get_ylim()[1] > 10 and "σ(0) ≠ 0" in apart.get_title()
    assert_legible(legibility(fig))


def test_the_maps_are_legible(tmp_path, monkeypatch):
    rows = []
    for kernel, jitter, operator, nx, h in itertools.product(
        ["cubic_spline", "wendland_c2"],
        [0.0, 0.1],
        OPS + ["brookshaw_tensor"],
        [16, 32, 64],
        [1.0, 1.2, 1.5, 2.0],
    ):
        rows.append(
            {
                "kernel": kernel,
                "jitter": jitter,
                "operator": operator,
                "nx": nx,
                "h_factor": h,
                "status": "operator_unstable" if operator == "laplace" and h > 1.2 else "ok",
                "l2_rel": 1e-3 * h / nx,
            }
        )
    stability = pd.DataFrame(
        [
            {**r, "seed": s, "max_real": 0.1 if r["status"] != "ok" else -1.0, "status": "ok"}
            for r in rows
            if r["nx"] == 16
            for s in (0, 1)
        ]
    )
    drawn = saved_figures(monkeypatch)
    map_figures.error_heatmaps(pd.DataFrame(rows), tmp_path / "error_map")
    map_figures.stability_heatmap(stability, tmp_path / "stability")
    error_map, stability_map = list(drawn)
    assert len(error_map.axes) == 5 * 4 + 1  # a row per operator, the colour bar
    found = legibility(error_map)
    assert_legible(found)
    assert found["texts"].count("unstable") == 2 * 2 * 3 * 2  # each cell without an error
    assert_legible(legibility(stability_map))


def test_figures_3_and_4_share_their_colour_scales(tmp_path):
    import sph

    spec = {
        "dim": 2,
        "domain": [[0, 2], [0, 2]],
        "diffusivity": 1.0,
        "initial": 1,
        "boundary": {"default": {"type": "dirichlet", "value": 0}},
        "t_end": 0.01,
        "nx": 10,
        "dt": 1e-4,
    }
    paths = []
    for operator in ("gradient", "laplace"):
        path = tmp_path / f"{operator}.npz"
        sph.run({**spec, "operator": operator}).save(path)
        paths.append(path)
    figs = [
        plots.fig_2d_sph(paths[0], "Fig. 3", [paths[1]]),
        plots.fig_2d_sph(paths[1], "Fig. 4", [paths[0]]),
    ]

    def scales(fig):
        return [tuple(ax.collections[0].levels[[0, -1]]) for ax in fig.axes[:2]]

    limits = [scales(fig) for fig in figs]
    assert limits[0] == limits[1]  # u and the error: one scale each, in both figures
    alone = plots.fig_2d_sph(paths[0], "Fig. 3")
    own = scales(alone)
    assert own[1] != limits[0][1]  # without its peer the error scale is its own
    for fig in (*figs, alone):
        assert_legible(legibility(fig))
