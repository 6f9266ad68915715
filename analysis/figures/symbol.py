"""Figures of the lattice Fourier symbols (analysis.studies.symbol).

* ``bias``: lambda_eff / lambda against h / dx, a panel per kernel, a colour per operator,
  a line style per dimension; 1 (no bias) drawn grey.
* ``growth``: the symbol's largest real part over the Brillouin zone (times dx^2 / lambda)
  against h / dx, likewise: above zero, a growing mode on the lattice.
* ``dispersion``: sigma(k) / (-lambda |k|^2) against |k| dx along axis 0 (solid) and the
  diagonal (dashed), per operator, for one kernel, dimension and h / dx.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402
from analysis.studies.symbol import dispersion as dispersion_of  # noqa: E402


def _per_kernel(
    table: pd.DataFrame, column: str, stem, ylabel: str, reference: float, symlog: bool = False
):
    kernels = list(dict.fromkeys(table["kernel"]))
    dims = sorted(table["dim"].unique())
    cols = min(3, len(kernels))
    rows = int(np.ceil(len(kernels) / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.2 * cols, 3.2 * rows), squeeze=False, sharex=True
    )
    for ax, kernel in zip(axes.flat, kernels):
        part = table[table["kernel"] == kernel]
        for (operator, dim), line in part.groupby(["operator", "dim"], sort=False):
            ax.plot(
                line["h_factor"],
                line[column],
                color=style.operator_colour(operator),
                linestyle=style.linestyle(dims.index(dim)),
                lw=1.2,
                label=f"{operator}, {dim}D",
            )
        ax.axhline(reference, color="0.6", lw=0.8)
        if symlog:
            ax.set_yscale("symlog", linthresh=1e-3)
        ax.set_title(kernel, fontsize=10)
        ax.set_xlabel("h / dx")
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(kernels) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles,
        labels,
        loc="upper center",
        ncol=min(6, len(labels)),
        fontsize=7,
        frameon=False,
        bbox_to_anchor=(0.5, 1.0),
    )
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    paths = save(fig, stem)
    plt.close(fig)
    return paths


def bias(table: pd.DataFrame, stem: str | Path):
    """The figure ``bias`` of the module docstring; its (png, svg) paths."""
    return _per_kernel(table, "lambda_eff_ratio", stem, "λ_eff / λ", 1.0)


def growth(table: pd.DataFrame, stem: str | Path):
    """The figure ``growth`` of the module docstring."""
    return _per_kernel(table, "max_real", stem, "max Re σ  dx² / λ", 0.0, symlog=True)


def dispersion(kernel: str, dim: int, h_factor: float, operators: Sequence[str], stem: str | Path):
    """The figure ``dispersion`` of the module docstring."""
    fig, ax = plt.subplots(figsize=(6, 4))
    for operator in operators:
        k, along, diagonal = dispersion_of(kernel, operator, dim, h_factor)
        colour = style.operator_colour(operator)
        ax.plot(k, along, color=colour, lw=1.2, label=f"{operator}, axis")
        if dim > 1:
            ax.plot(
                k, diagonal, color=colour, lw=1.2, linestyle="--", label=f"{operator}, diagonal"
            )
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel("|k| dx")
    ax.set_ylabel("σ(k) / (-λ |k|²)")
    ax.set_title(f"{kernel}, {dim}D, h = {h_factor:g} dx", fontsize=10)
    ax.legend(fontsize=7, frameon=False, ncol=2)
    fig.tight_layout()
    paths = save(fig, stem)
    plt.close(fig)
    return paths
