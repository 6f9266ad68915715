"""analysis.figures.style: one colour per operator and one marker per kernel in every figure, and
in every panel of a faceted study plot (no simulation runs here)."""

import itertools

import numpy as np
import pandas as pd
import pytest
from matplotlib import colors as mcolors

from analysis.figures import plots as figures
from analysis.figures import style
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS

OPERATOR_NAMES = list(OPERATORS)
KERNEL_NAMES = list(KERNELS)


def _table(operators, kernels, nxs=(10, 20, 40), drop=(), **extra):
    """A study table as ``analysis.measure.tables`` writes it: one row per run, errors falling, every
    series apart from the others (a decade per operator, a factor 1.3 per other combination:
    series that coincide would be drawn differently, see tests/test_report.py)."""
    rows = []
    values = list(extra.items())
    combos = list(itertools.product(kernels, *[v for _, v in values]))
    for operator, kernel, nx, *rest in itertools.product(
        operators, kernels, nxs, *[v for _, v in values]
    ):
        if (operator, kernel) in drop:
            continue
        factor = 10.0 ** OPERATOR_NAMES.index(operator) * 1.3 ** combos.index((kernel, *rest))
        rest = dict(zip([k for k, _ in values], rest))
        rows.append(
            {
                "study": "s",
                "run_id": f"{operator}_{kernel}_{nx}_{rest}",
                "status": "ok",
                "operator": operator,
                "kernel": kernel,
                "nx": nx,
                "ghosts": "mirror",
                **rest,
                "n_particles": nx * nx,
                "l2_rel": factor * nx**-2.0,
                "linf": 2.0 * nx**-2.0,
            }
        )
    return pd.DataFrame(rows)


def _series(fig):
    """{axes index: {label: Line2D}} of the data lines (the slope guides have no label)."""
    out = {}
    for i, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        out[i] = {
            line.get_label(): line for line in ax.lines if not line.get_label().startswith("_")
        }
    return out


def _rgba(line):
    return mcolors.to_rgba(line.get_color())


def test_operators_keep_their_colour_in_every_panel():
    # the muller panel lacks laplace_naive and laplace (e.g. runs that failed): before,
    # the colour cycle restarted per panel and `gradient` took another operator's colour
    kernels = KERNEL_NAMES[:2] + ["muller"] if "muller" in KERNEL_NAMES else KERNEL_NAMES[:3]
    drop = {(op, kernels[-1]) for op in OPERATOR_NAMES[:2]}
    frame = _table(OPERATOR_NAMES, kernels, drop=drop)
    fig = figures.study_plot(
        frame, {"kind": "convergence", "hue": ["operator"], "facet": "kernel"}, "faceted"
    )
    panels = _series(fig)
    assert len(panels) == len(kernels)
    colours = {}
    for labels in panels.values():
        for label, line in labels.items():
            colours.setdefault(label, set()).add(_rgba(line))
    assert set(colours) == set(OPERATOR_NAMES)
    for label, seen in colours.items():
        assert seen == {mcolors.to_rgba(style.operator_colour(label))}, label
    distinct = {next(iter(c)) for c in colours.values()}
    assert len(distinct) == len(OPERATOR_NAMES)
    # the marker follows the kernel of each panel
    for i, labels in panels.items():
        kernel = fig.axes[i].get_title().removeprefix("kernel = ")
        assert kernel in kernels
        assert {line.get_marker() for line in labels.values()} == {style.kernel_marker(kernel)}
    figures.plt.close(fig)


def test_colour_follows_the_operator_and_linestyle_the_other_keys():
    frame = _table(OPERATOR_NAMES[-2:], KERNEL_NAMES[:2], jitter=(0.0, 0.1))
    fig = figures.study_plot(frame, {"kind": "convergence", "hue": ["operator"]}, "all")
    (labels,) = _series(fig).values()
    assert len(labels) == 2 * 2 * 2  # operator x kernel x jitter, never merged
    for label, line in labels.items():
        operator, kernel, jitter = (part.strip() for part in label.split(","))
        assert _rgba(line) == mcolors.to_rgba(style.operator_colour(operator))
        assert line.get_marker() == style.kernel_marker(kernel)
    styles_by_jitter = {}
    for label, line in labels.items():
        styles_by_jitter.setdefault(label.split(",")[-1].strip(), set()).add(
            str(line.get_linestyle())
        )
    assert all(len(s) == 1 for s in styles_by_jitter.values())
    assert len(set.union(*styles_by_jitter.values())) == 2
    figures.plt.close(fig)


def test_distinct_names_get_distinct_looks_and_unknown_names_a_stable_fallback():
    names = OPERATOR_NAMES + list(style.reference_names())
    colours = [style.operator_colour(n) for n in names]
    assert len(set(colours)) == len(names)
    markers = [style.kernel_marker(k) for k in KERNEL_NAMES]
    assert len(set(markers)) == len(KERNEL_NAMES)
    assert style.NO_KERNEL_MARKER not in markers
    assert style.kernel_marker(None) == style.kernel_marker(np.nan) == style.NO_KERNEL_MARKER
    # unknown names: no error, the same answer every time, a valid matplotlib look
    for unknown in ("not_an_operator", "xyz", 3):
        c = style.operator_colour(unknown)
        assert c == style.operator_colour(unknown)
        mcolors.to_rgba(c)
        assert style.kernel_marker(unknown) == style.kernel_marker(unknown) in style.MARKERS
    assert style.operator_colour("not_an_operator") not in colours[: len(OPERATOR_NAMES)] or len(
        style.PALETTE
    ) <= len(names)


@pytest.mark.parametrize("name", OPERATOR_NAMES)
def test_colour_is_the_registry_order_in_the_palette(name):
    assert style.operator_colour(name) == style.PALETTE[OPERATOR_NAMES.index(name)]
