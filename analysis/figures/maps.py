"""Heat maps of the error map and the stability map (``analysis.studies.maps``), PNG and SVG.

* :func:`error_heatmaps`: a panel per operator (rows) and kernel x jitter (columns);
  in each, log10(l2_rel) of the smooth mode over nx (x axis) and h_factor (y axis), both
  categorical, on one colour scale shared by every panel, with one colour bar. A cell
  whose run is not ``ok`` (operator_unstable, diverged, failed, refused) has no error: it
  is left blank over a hatched ground and names its status.
* :func:`stability_heatmap`: a panel per jitter; rows are kernel x operator, columns
  h_factor; the colour is the largest max Re(eig A) dx^2 / lambda over the seeds, on a
  diverging map centred at 0 (symmetric log norm, linear within ``LINTHRESH``), so the
  cells with growing modes (red) stand out from the stable ones (blue or white); every
  cell above ``analysis.studies.maps.GROWING`` is written with its value, refused cells are
  hatched.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors as mcolors  # noqa: E402
import matplotlib.patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402
from analysis.studies.maps import GROWING  # noqa: E402

LINTHRESH = 1e-6  # the stability map's colour scale is linear within +-LINTHRESH
CELL_WIDTH, CELL_HEIGHT = 0.7, 0.34  # inches per heat-map cell: room for a 9-pt value
HATCH = "////"
STATUS_LABELS = {
    "operator_unstable": "unstable",
    "diverged": "diverged",
    "failed": "failed",
    "refused": "refused",
    "dt_above_limit": "dt > limit",
}


def _order(values) -> list:
    """Distinct values in their first order of appearance (registry order for names)."""
    return list(dict.fromkeys(values))


def _hatched(ax, shape: tuple[int, int]) -> None:
    """A hatched ground under a panel's cells: a blank (NaN) cell shows it."""
    ax.add_patch(
        matplotlib.patches.Rectangle(
            (-0.5, -0.5),
            shape[1],
            shape[0],
            fill=False,
            hatch=HATCH,
            edgecolor="0.75",
            lw=0,
            zorder=0,
        )
    )
    ax.set_facecolor("white")


def _grid(table: pd.DataFrame, x: str, y: str, xs: list, ys: list, value: str) -> tuple:
    """(values, status) of a panel: a ys x xs array of ``value`` (NaN where the run is not
    ok) and the status of each cell ('' where there is no row)."""
    values = np.full((len(ys), len(xs)), np.nan)
    status = np.full((len(ys), len(xs)), "", dtype=object)
    for _index, row in table.iterrows():
        i, j = ys.index(row[y]), xs.index(row[x])
        status[i, j] = row["status"]
        v = float(row[value]) if pd.notna(row[value]) else np.nan
        if row["status"] == "ok" and np.isfinite(v):
            values[i, j] = v
    return values, status


def error_heatmaps(table: pd.DataFrame, stem: str | Path) -> list[Path]:
    """The error map as heat maps (module docstring); returns the PNG and SVG paths."""
    kernels, jitters = _order(table["kernel"]), sorted(_order(table["jitter"]))
    operators = _order(table["operator"])
    nxs, hs = sorted(_order(table["nx"])), sorted(_order(table["h_factor"]))
    error = pd.to_numeric(table["l2_rel"], errors="coerce")
    shown = error[(table["status"] == "ok") & np.isfinite(error) & (error > 0)]
    lo, hi = (
        (np.floor(np.log10(shown.min())), np.ceil(np.log10(shown.max()))) if len(shown) else (-3, 0)
    )
    norm = mcolors.Normalize(vmin=lo, vmax=max(hi, lo + 1))
    columns = [(k, j) for k in kernels for j in jitters]
    fig, axes = plt.subplots(
        len(operators),
        len(columns),
        squeeze=False,
        layout="constrained",
        figsize=(
            min(style.MAX_WIDTH_IN - 0.2, CELL_WIDTH * len(nxs) * len(columns) + 2.4),
            CELL_HEIGHT * len(hs) * len(operators) + 1.2,
        ),
    )
    image = None
    for r, operator in enumerate(operators):
        for c, (kernel, jitter) in enumerate(columns):
            ax = axes[r, c]
            sub = table[
                (table["kernel"] == kernel)
                & (table["jitter"] == jitter)
                & (table["operator"] == operator)
            ].copy()
            sub["l2_rel"] = pd.to_numeric(sub["l2_rel"], errors="coerce")
            values, status = _grid(sub, "nx", "h_factor", nxs, hs, "l2_rel")
            with np.errstate(divide="ignore", invalid="ignore"):
                logs = np.where(values > 0, np.log10(values), np.nan)
            _hatched(ax, logs.shape)
            image = ax.imshow(
                np.ma.masked_invalid(logs),
                origin="lower",
                cmap="viridis",
                norm=norm,
                aspect="auto",
                zorder=1,
            )
            for i in range(len(hs)):
                for j in range(len(nxs)):
                    if np.isfinite(logs[i, j]):
                        text, colour = (
                            f"{values[i, j]:.1g}",
                            "white" if norm(logs[i, j]) < 0.6 else "black",
                        )
                    else:
                        text, colour = (
                            STATUS_LABELS.get(status[i, j], status[i, j] or "no run"),
                            "crimson",
                        )
                    ax.text(
                        j,
                        i,
                        text,
                        ha="center",
                        va="center",
                        fontsize=style.SMALL,
                        color=colour,
                        zorder=2,
                    )
            ax.set_xticks(range(len(nxs)), [str(n) for n in nxs])
            ax.set_yticks(range(len(hs)), [f"{h:g}" for h in hs])
            if r == len(operators) - 1:
                ax.set_xlabel("nx")
            if c == 0:
                ax.set_ylabel(f"{operator}\nh / dx")
            if r == 0:
                ax.set_title(f"{kernel}\njitter {jitter:g}")
    if image is not None:
        fig.colorbar(image, ax=axes, shrink=0.5, label="log10 l2_rel at t_end")
    fig.suptitle(
        "Error map of the smooth mode (mode_2d, rk4): relative L2 error at t_end\n"
        "hatched: no error (status named)",
    )
    return save(fig, stem)


def worst_over_seeds(table: pd.DataFrame) -> pd.DataFrame:
    """A row per kernel x operator x jitter x h_factor: the largest max_real over the ok
    seeds, and 'ok' where any seed is ok (else the first status)."""
    out = []
    for key, group in table.groupby(["kernel", "operator", "jitter", "h_factor"], sort=False):
        ok = group[group["status"] == "ok"]
        out.append(
            {
                **dict(zip(["kernel", "operator", "jitter", "h_factor"], key)),
                "status": "ok" if len(ok) else group["status"].iloc[0],
                "max_real": float(ok["max_real"].max()) if len(ok) else np.nan,
            }
        )
    return pd.DataFrame(
        out, columns=["kernel", "operator", "jitter", "h_factor", "status", "max_real"]
    )


def stability_heatmap(table: pd.DataFrame, stem: str | Path) -> list[Path]:
    """The stability map as heat maps (module docstring); returns the PNG and SVG paths."""
    worst = worst_over_seeds(table)
    worst["row"] = worst["kernel"] + " / " + worst["operator"]
    labels, hs = _order(worst["row"]), sorted(_order(worst["h_factor"]))
    jitters = sorted(_order(worst["jitter"]))
    finite = worst["max_real"][np.isfinite(worst["max_real"])]
    top = max(float(finite.abs().max()) if len(finite) else 0.0, 10 * LINTHRESH)
    norm = mcolors.SymLogNorm(linthresh=LINTHRESH, linscale=0.5, vmin=-top, vmax=top, base=10)
    fig, axes = plt.subplots(
        1,
        len(jitters),
        squeeze=False,
        layout="constrained",
        figsize=(
            min(style.MAX_WIDTH_IN - 0.2, 0.62 * len(hs) * len(jitters) + 4.2),
            0.22 * len(labels) + 1.6,
        ),
    )
    image = None
    for c, jitter in enumerate(jitters):
        ax = axes[0, c]
        values, status = _grid(
            worst[worst["jitter"] == jitter], "h_factor", "row", hs, labels, "max_real"
        )
        _hatched(ax, values.shape)
        image = ax.imshow(
            np.ma.masked_invalid(values),
            origin="upper",
            cmap="RdBu_r",
            norm=norm,
            aspect="auto",
            zorder=1,
        )
        for i in range(len(labels)):
            for j in range(len(hs)):
                if np.isfinite(values[i, j]) and values[i, j] > GROWING:
                    ax.text(
                        j,
                        i,
                        f"{values[i, j]:.2g}",
                        ha="center",
                        va="center",
                        fontsize=style.SMALL,
                        color="white" if values[i, j] > 0.1 * top else "black",
                        zorder=2,
                    )
                elif not np.isfinite(values[i, j]):
                    ax.text(
                        j,
                        i,
                        STATUS_LABELS.get(status[i, j], status[i, j] or "no run"),
                        ha="center",
                        va="center",
                        fontsize=style.SMALL,
                        color="crimson",
                        zorder=2,
                    )
        ax.set_xticks(range(len(hs)), [f"{h:g}" for h in hs])
        ax.set_yticks(range(len(labels)), labels if c == 0 else [""] * len(labels))
        ax.set_xlabel("h / dx")
        ax.set_title(f"jitter {jitter:g}")
    if image is not None:
        fig.colorbar(
            image, ax=axes, shrink=0.7, label="max Re(eig A) dx² / λ\n(largest over the seeds)"
        )
    fig.suptitle(
        "Stability map, periodic lattice: growing modes in red\n"
        f"(values written above {GROWING:g})",
    )
    return save(fig, stem)
