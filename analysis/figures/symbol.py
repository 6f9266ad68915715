"""Figures of the lattice Fourier symbols (analysis.studies.symbol).

* ``bias``: lambda_eff / lambda against h / dx, a panel per kernel, a colour per operator,
  a line style per dimension; 1 (no bias) drawn grey.
* ``growth``: the symbol's largest real part over the Brillouin zone (times dx^2 / lambda)
  against h / dx, likewise: above zero, a growing mode on the lattice.
* ``dispersion``: sigma(k) / (-lambda |k|^2) against |k| dx along axis 0 (solid) and the
  diagonal (dashed), per operator, for one kernel, dimension and h / dx. An operator whose
  symbol does not vanish at k = 0 (it does not map a constant to zero: ``laplace_naive``)
  has a ratio that grows without bound as k -> 0; it is drawn on an axis of its own, so
  that the others' scale shows their differences.

Two legends, one by colour (the operators) and one by line style (the dimensions, or the
direction), each at most ``style.MAX_LEGEND`` entries. An operator whose curves equal an
earlier one's everywhere (``brookshaw_tensor`` is ``gradient`` for a scalar conductivity)
would be hidden under it: it is drawn as marks on that line and its legend entry says so.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402
from analysis.studies.symbol import dispersion as dispersion_of  # noqa: E402

SAME = 1e-9  # two curves within this (relative) everywhere are the same curve
SAME_LOOK = {"linestyle": "none", "marker": "x", "markevery": 4, "markersize": 6, "zorder": 3}
PANEL = (3.7, 2.6)  # inches per panel
COLUMNS = 2  # panels per row, the legends beside them: within style.MAX_WIDTH_IN


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape or not len(a):
        return False
    both = np.isfinite(a) & np.isfinite(b)
    if not np.array_equal(both, np.isfinite(a) | np.isfinite(b)):
        return False
    return bool(np.all(np.abs(a[both] - b[both]) <= SAME * np.maximum(1.0, np.abs(a[both]))))


def coinciding(table: pd.DataFrame, column: str) -> dict[str, str]:
    """operator -> the earlier operator whose ``column`` it equals at every kernel,
    dimension and h / dx of ``table`` (its curves would be hidden under that one's)."""
    operators = list(dict.fromkeys(table["operator"]))
    keys = ["kernel", "dim", "h_factor"]
    curves = {
        op: table[table["operator"] == op].sort_values(keys).set_index(keys)[column]
        for op in operators
    }
    out: dict[str, str] = {}
    for i, op in enumerate(operators):
        for earlier in operators[:i]:
            if earlier in out:
                continue
            a, b = curves[earlier], curves[op]
            if a.index.equals(b.index) and _close(a.to_numpy(), b.to_numpy()):
                out[op] = earlier
                break
    return out


def _legends(fig, operators: Sequence[str], same: dict[str, str], styles: Sequence[tuple]):
    """The colour legend (operators) and the line-style legend, beside the panels."""
    handles, labels = [], []
    for op in operators:
        if op in same:
            handles.append(
                matplotlib.lines.Line2D([], [], color=style.operator_colour(op), **SAME_LOOK)
            )
            labels.append(f"{op}\n(× marks: the same as {same[op]})")
        else:
            handles.append(matplotlib.lines.Line2D([], [], color=style.operator_colour(op)))
            labels.append(op)
    first = fig.legend(
        handles, labels, loc="upper left", bbox_to_anchor=(1.0, 0.97), title="operator"
    )
    fig.canvas.draw()  # where the first legend ends: the second starts below it
    box = first.get_window_extent().transformed(fig.transFigure.inverted())
    fig.legend(
        [matplotlib.lines.Line2D([], [], color="0.3", linestyle=ls) for _label, ls in styles],
        [label for label, _ls in styles],
        loc="upper left",
        bbox_to_anchor=(1.0, box.y0 - 0.02),
        title="line",
    )
    return first


def _per_kernel(
    table: pd.DataFrame, column: str, stem, ylabel: str, reference: float, symlog: bool = False
):
    kernels = list(dict.fromkeys(table["kernel"]))
    operators = list(dict.fromkeys(table["operator"]))
    dims = sorted(table["dim"].unique())
    same = coinciding(table, column)
    cols = min(COLUMNS, len(kernels))
    rows = int(np.ceil(len(kernels) / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(PANEL[0] * cols, PANEL[1] * rows), squeeze=False, sharex=True
    )
    for ax, kernel in zip(axes.flat, kernels):
        part = table[table["kernel"] == kernel]
        for (operator, dim), line in part.groupby(["operator", "dim"], sort=False):
            look = (
                {**SAME_LOOK, "color": style.operator_colour(operator)}
                if operator in same
                else {
                    "color": style.operator_colour(operator),
                    "linestyle": style.linestyle(dims.index(dim)),
                    "lw": 1.2,
                }
            )
            ax.plot(line["h_factor"], line[column], **look)
        ax.axhline(reference, color="0.6", lw=0.8)
        if symlog:
            ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(kernel)
        ax.set_xlabel("h / dx")
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(kernels) :]:
        ax.set_visible(False)
    fig.tight_layout()
    _legends(fig, operators, same, [(f"{d}D", style.linestyle(i)) for i, d in enumerate(dims)])
    paths = save(fig, stem)
    plt.close(fig)
    return paths


def bias(table: pd.DataFrame, stem: str | Path):
    """The figure ``bias`` of the module docstring; its (png, svg) paths."""
    return _per_kernel(table, "lambda_eff_ratio", stem, "λ_eff / λ", 1.0)


def growth(table: pd.DataFrame, stem: str | Path):
    """The figure ``growth`` of the module docstring."""
    return _per_kernel(table, "max_real", stem, "max Re σ  dx² / λ", 0.0, symlog=True)


def consistent(kernel: str, operator: str, dim: int, h_factor: float) -> bool:
    """Whether the operator's interior row maps a constant to zero: sigma(0) = 0 (to
    round-off against its largest weight)."""
    from analysis.studies.symbol import interior_row

    offsets, w, diag = interior_row(operator, kernel, dim, h_factor)
    return abs(diag + w.sum()) <= 1e-9 * max(1.0, float(np.abs(w).max()), abs(diag))


def dispersion(kernel: str, dim: int, h_factor: float, operators: Sequence[str], stem: str | Path):
    """The figure ``dispersion`` of the module docstring."""
    curves = {op: dispersion_of(kernel, op, dim, h_factor) for op in operators}
    apart = [op for op in operators if not consistent(kernel, op, dim, h_factor)]
    main = [op for op in operators if op not in apart]
    same: dict[str, str] = {}
    for i, op in enumerate(operators):
        for earlier in operators[:i]:
            if earlier not in same and all(
                _close(curves[op][j], curves[earlier][j]) for j in (1, 2)
            ):
                same[op] = earlier
                break
    panels = [(main, "operators with σ(0) = 0")] if main else []
    if apart:
        panels.append((apart, "σ(0) ≠ 0: the ratio grows as k → 0"))
    fig, axes = plt.subplots(
        1,
        len(panels),
        squeeze=False,
        figsize=(4.6 if len(panels) == 1 else 7.6, 3.4),
        gridspec_kw={"width_ratios": [1.4, 1][: len(panels)]},
    )
    for ax, (names, title) in zip(axes[0], panels):
        for operator in names:
            k, along, diagonal = curves[operator]
            colour = style.operator_colour(operator)
            if operator in same:
                ax.plot(k, along, color=colour, **SAME_LOOK)
                continue
            ax.plot(k, along, color=colour, lw=1.2)
            if dim > 1:
                ax.plot(k, diagonal, color=colour, lw=1.2, linestyle="--")
        ax.axhline(1.0, color="0.6", lw=0.8)
        if names is apart and all(np.all(curves[op][1] > 0) for op in names):
            ax.set_yscale("log")  # the ratio runs over decades as k -> 0
        ax.set_xlabel("|k| dx")
        ax.set_ylabel("σ(k) / (-λ |k|²)")
        ax.set_title(title)
    fig.suptitle(f"{kernel}, {dim}D, h = {h_factor:g} dx", fontsize=10)
    fig.tight_layout()
    lines = [("along an axis", "-")] + ([("along the diagonal", "--")] if dim > 1 else [])
    _legends(fig, list(operators), same, lines)
    paths = save(fig, stem)
    plt.close(fig)
    return paths
