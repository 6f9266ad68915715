"""The work-precision figure of a standard case (``analysis.studies.precision``): the error
ratio (largest error over the tabulated values divided by its tolerance) against the
unknowns, log axes, a line per SPH configuration and per reference family, the pass line
at 1.

An SPH line takes its operator's colour and its kernel's marker (``analysis.figures.style``),
a linestyle per value of the configuration's other parts; a reference family takes the
colour of its method, a cross, and a dashed linestyle after the first. Legends list at
most ``style.MAX_LEGEND`` entries each (more lines: more legends, stacked beside the
axes); the runs not drawn are named under the plot.
"""

from __future__ import annotations

import math
import textwrap
from pathlib import Path
from typing import Mapping

import numpy as np
import pandas as pd
from matplotlib import ticker

from analysis.figures import style
from analysis.figures.plots import plt, save
from analysis.studies import precision

WIDE_DECADES = 1.5  # an axis over this many decades is labelled at its decades alone
RATIO_FLOOR = 1e-6  # where a ratio of exactly 0 is drawn on the log axis
FAMILY_STYLES = ("-", "--", "-.", ":")


def _parts(line: str) -> dict[str, str]:
    out = {}
    for part in str(line).split("_"):
        key, _, value = part.partition("=")
        if value:
            out[key] = value
        elif out:  # a value with an underscore (cubic_spline): back to its key's value
            last = list(out)[-1]
            out[last] += "_" + part
    return out


def _labels(configurations: list[str]) -> dict[str, str]:
    """Each SPH configuration named by the parts that vary among them ('SPH' for one)."""
    parts = {c: _parts(c) for c in configurations}
    keys = list(dict.fromkeys(k for p in parts.values() for k in p))
    varying = [k for k in keys if len({p.get(k) for p in parts.values()}) > 1]
    out = {}
    for c, p in parts.items():
        text = ", ".join(
            p[k] if k in ("operator", "kernel") else f"{k} = {p[k]}" for k in varying if k in p
        )
        out[c] = "SPH " + text if text else "SPH"
    return out


def case_figure(
    points: pd.DataFrame, case: str, title: str, not_drawn: list[str] | None = None
) -> plt.Figure:
    """The figure of ``case`` from :func:`analysis.studies.precision.points`."""
    rows = points[points["case"] == case]
    fig, ax = plt.subplots(figsize=(7.0, 4.6))
    handles, labels = [], []
    sph = rows[rows["family"] == precision.SPH_FAMILY]
    configurations = list(dict.fromkeys(sph["line"]))
    names = _labels(configurations)
    rest_keys = [
        k
        for k in dict.fromkeys(k for c in configurations for k in _parts(c))
        if k not in ("operator", "kernel")
    ]
    rests = sorted({tuple(_parts(c).get(k, "") for k in rest_keys) for c in configurations})

    def order(c):
        first = sph[sph["line"] == c].iloc[0]
        return (style.colour_rank(first["operator"]), str(first["kernel"]), c)

    for c in sorted(configurations, key=order):
        line = sph[sph["line"] == c].sort_values("unknowns")
        first = line.iloc[0]
        index = rests.index(tuple(_parts(c).get(k, "") for k in rest_keys))
        (h,) = ax.plot(
            line["unknowns"],
            np.maximum(line[precision.RATIO], RATIO_FLOOR),
            color=style.operator_colour(first["operator"]),
            marker=style.kernel_marker(first["kernel"]),
            linestyle=style.linestyle(index),
            fillstyle=style.fillstyle(index),
            lw=1.3,
            ms=6,
        )
        handles.append(h)
        labels.append(names[c])
    checks = rows[rows["family"] != precision.SPH_FAMILY]
    for i, fam in enumerate(sorted(dict.fromkeys(checks["family"]))):
        line = checks[checks["family"] == fam].sort_values("unknowns")
        first = line.iloc[0]
        (h,) = ax.plot(
            line["unknowns"],
            np.maximum(line[precision.RATIO], RATIO_FLOOR),
            color=style.operator_colour(first["solver"]),
            marker=style.NO_KERNEL_MARKER,
            linestyle=FAMILY_STYLES[i % len(FAMILY_STYLES)],
            lw=1.3,
            ms=7,
            mew=1.5,
        )
        handles.append(h)
        labels.append(f"{fam}, dofs")
    h = ax.axhline(1.0, color="0.35", lw=1.0, ls=":", zorder=0)
    handles.append(h)
    labels.append("pass line: error = tolerance")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("unknowns (SPH: particles; finite elements: degrees of freedom)")
    ax.set_ylabel("largest |error| / tolerance")
    ax.set_title(title)
    if len(rows):
        x = rows["unknowns"].astype(float)
        y = np.maximum(rows[precision.RATIO].astype(float), RATIO_FLOOR)
        ax.set_xlim(x.min() / 1.6, x.max() * 1.6)
        ax.set_ylim(min(y.min(), 1.0) / 2, max(y.max(), 1.0) * 2)
    for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
        if math.log10(hi / lo) < WIDE_DECADES:
            style.readable_log(axis)
        else:  # labels of 1, 2 and 5 per decade would run into each other: decades only
            axis.set_major_locator(ticker.LogLocator(base=10, numticks=10))
            axis.set_major_formatter(ticker.LogFormatterSciNotation())
            axis.set_minor_formatter(ticker.NullFormatter())
    ax.grid(True, which="major", color="0.9", lw=0.6)
    if not_drawn:
        text = "not drawn: " + "; ".join(not_drawn)
        fig.text(0.02, -0.02, "\n".join(textwrap.wrap(text, 110)), fontsize=style.SMALL, va="top")
    fig.tight_layout()
    _legends(fig, ax, handles, labels)  # after the layout: placed by the axes' final box
    return fig


def _legends(fig, ax, handles, labels) -> None:
    """Legends of at most MAX_LEGEND entries, as even as they can be, stacked beside the
    axes (each below the one before it, by its drawn height)."""
    count = -(-len(handles) // style.MAX_LEGEND)  # ceil
    size = -(-len(handles) // max(count, 1))
    renderer = fig.canvas.get_renderer()
    top = 1.0
    for i in range(0, len(handles), size):
        legend = fig.legend(
            handles[i : i + size],
            labels[i : i + size],
            loc="upper left",
            bbox_to_anchor=(1.02, top),
            bbox_transform=ax.transAxes,
            borderaxespad=0.0,
            frameon=False,
        )
        top -= legend.get_window_extent(renderer).height / ax.bbox.height + 0.04


def draw(
    summary: pd.DataFrame, titles: Mapping[str, str], stems: Mapping[str, str | Path]
) -> dict[str, list[Path]]:
    """Every case's figure, saved at ``stems[case]`` (PNG and SVG)."""
    pts = precision.points(summary)
    out = {}
    for case, stem in stems.items():
        fig = case_figure(pts, case, titles.get(case, case), precision.not_drawn(summary, case))
        out[case] = save(fig, stem)
    return out
