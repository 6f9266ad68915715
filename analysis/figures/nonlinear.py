"""Figures of the nonlinear studies: the pair rules' errors against nx
(``analysis.studies.pair_rules``) and the Stefan fronts' (``analysis.studies.stefan``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402

RULE_STYLE = {"harmonic": "-", "arithmetic": "--", "kirchhoff": ":"}
FLOOR = 1e-17  # errors at round-off are drawn here, not dropped


def _panels(count: int, columns: int, width: float, height: float):
    """A figure of ``count`` panels, ``columns`` to a row, each width x height inches (the
    whole no wider than the report's column); the panels' axes as a 2D array."""
    columns = min(columns, count)
    rows = -(-count // columns)
    return plt.subplots(
        rows,
        columns,
        figsize=(min(style.MAX_WIDTH_IN, width * columns), height * rows),
        layout="constrained",
        squeeze=False,
    )


def pair_rules_figure(table: pd.DataFrame, stem: str | Path) -> list[Path]:
    """A panel per problem x beta: the max error against nx, a line per operator x rule
    (line style the rule), round-off drawn at FLOOR."""
    panels = list(table.groupby(["problem", "beta"], sort=False))
    fig, axes = _panels(len(panels), 3, 3.6, 3.0)
    operators = list(dict.fromkeys(table["operator"]))
    for ax, ((problem, beta), group) in zip(axes.flat, panels):
        for (operator, rule), line in group.groupby(["operator", "pair_conductivity"], sort=False):
            line = line[line["status"] == "ok"].sort_values("nx")
            ax.plot(
                line["nx"],
                line["max_error"].clip(lower=FLOOR),
                linestyle=RULE_STYLE.get(rule, "-"),
                marker="o",
                color=f"C{operators.index(operator)}",
                label=f"{operator}, {rule}",
            )
        ax.set_xscale("log")
        ax.set_yscale("log")
        style.value_ticks(ax.xaxis, group["nx"])
        ax.set_title(f"{problem}, beta = {beta:g}", fontsize=style.SMALL)
        ax.set_xlabel("nx")
        ax.set_ylabel("max error")
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, fontsize=style.SMALL, loc="outside right upper")
    return save(fig, stem)


def stefan_figure(table: pd.DataFrame, stem: str | Path) -> list[Path]:
    """A panel per initial solid temperature and mushy range: the melted volume's largest
    front error (solid) and the whole-particle count's (dashed) against nx, per operator
    and St."""
    if "mushy_range" not in table:
        table = table.assign(mushy_range=0.0)
    panels = list(table.groupby(["T_0", "mushy_range"], sort=False))
    fig, axes = _panels(len(panels), 2, 4.4, 3.4)
    keys = list(dict.fromkeys(zip(table["operator"], table["st"])))
    for ax, ((T_0, width), group) in zip(axes.flat, panels):
        for (operator, st), line in group.groupby(["operator", "st"], sort=False):
            line = line.sort_values("nx")
            color = f"C{keys.index((operator, st)) % 10}"
            ax.plot(line["nx"], line["volume"], "-o", color=color, label=f"{operator}, St = {st:g}")
            ax.plot(line["nx"], line["jumps"], "--", color=color)
        phases = "one-phase" if T_0 == 0 else f"two-phase, T_0 = {T_0:g}"
        mushy = f", mushy range {width:g}" if width else ", sharp front"
        ax.set_title(f"{phases}{mushy}", fontsize=style.SMALL)
        ax.set_xscale("log")
        ax.set_yscale("log")
        style.value_ticks(ax.xaxis, group["nx"])
        ax.set_xlabel("nx (particles per unit length)")
        ax.set_ylabel("largest |front - X(t)|")
    for ax in axes.flat[len(panels) :]:
        ax.set_visible(False)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles,
        labels,
        fontsize=style.SMALL,
        loc="outside right upper",
        title="dashed: whole particles",
        title_fontsize=style.SMALL,
    )
    return save(fig, stem)
