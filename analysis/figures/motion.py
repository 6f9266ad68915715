"""The figure of a study of particles carried by a flow: the particles of one run at its
stored times coloured by temperature (top), and each method's error against the study's
reference over time (after t = 0), at the study's finest nx (bottom), where they stood at each time.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sph  # noqa: E402
from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402
from analysis.measure import references  # noqa: E402
from analysis.measure.keys import problem_part  # noqa: E402
from analysis.measure.norms import norms_over_time  # noqa: E402

PANELS = 4  # stored times drawn in the top row, at most


def _label(spec: Mapping) -> str:
    shifting = spec.get("shifting", "none")
    jitter = float(spec.get("jitter", 0) or 0)
    return (
        f"{spec['operator']}, {spec['kernel']}"
        + ("" if shifting == "none" else f", {shifting} shifting")
        + (f", jitter {jitter:g}" if jitter else "")
    )


def motion_figure(
    runs: Sequence[sph.Result],
    reference: str,
    options: Mapping,
    stem: str | Path,
    title: str = "",
) -> list[Path]:
    """The figure (module docstring) of ``runs`` (a study's moving results); the top row is
    the first ok run at the finest nx, the lines below the ok runs there with its kernel
    (a study that sweeps kernels shows one kernel's: the table has the others)."""
    finest = max(int(r.meta["spec"]["nx"]) for r in runs)
    top = [r for r in runs if int(r.meta["spec"]["nx"]) == finest and r.status == "ok"]
    shown = top[0] if top else runs[0]
    top = [r for r in top if r.meta["spec"]["kernel"] == shown.meta["spec"]["kernel"]]
    count = min(PANELS, len(shown.times))
    picks = np.unique(np.linspace(0, len(shown.times) - 1, count).round().astype(int))
    fig = plt.figure(figsize=(3.0 * max(len(picks), 2), 6.4), layout="constrained")
    grid = fig.add_gridspec(2, len(picks))
    values = shown.snapshots[picks]
    finite = values[np.isfinite(values)]
    lo, hi = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    scatter = None
    for k, index in enumerate(picks):
        ax = fig.add_subplot(grid[0, k])
        x = shown.positions[index] if shown.positions is not None else shown.x
        scatter = ax.scatter(
            x[:, 0], x[:, 1], c=shown.snapshots[index], s=4, cmap="inferno", vmin=lo, vmax=hi
        )
        ax.set_title(f"t = {shown.times[index]:.3g}", fontsize=style.SMALL)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
    if scatter is not None:
        fig.colorbar(scatter, ax=fig.axes, shrink=0.8, label="u")
    ax = fig.add_subplot(grid[1, :])
    for result in top:
        spec = result.meta["spec"]
        problem = problem_part(spec)
        ref = references.along_paths(problem, result.positions, result.times, reference, options)
        times, errors = [], []
        for t, u, exact in zip(result.times, result.snapshots, ref):
            if t == 0:  # the initial values themselves: no error to draw on a log scale
                continue
            times.append(t)
            errors.append(norms_over_time(u[None, :], exact[None, :], result.volume)["l2_rel"])
        ax.plot(times, errors, marker="o", label=_label(spec))
    ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel(f"l2_rel against {reference}")
    ax.legend(fontsize=style.SMALL, ncols=2)
    fig.suptitle(title or f"{_label(shown.meta['spec'])} at nx = {finest}", fontsize=style.SMALL)
    return save(fig, stem)


def peclet_figure(table, stem: str | Path) -> list[Path]:
    """Each solver's l2_rel against the Péclet number (``analysis.studies.peclet``): a line
    per SPH method and per Eulerian solver and resolution, with its unknowns."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    for (solver, method, nx), rows in table.groupby(["solver", "method", "nx"], sort=False):
        rows = rows.sort_values("peclet")
        label = f"SPH {method}, nx = {nx}" if solver == "sph" else f"{solver}, {nx}^d cells"
        style_kw = {"marker": "o"} if solver == "sph" else {"marker": "s", "linestyle": "--"}
        ax.plot(rows["peclet"], rows["l2_rel"], label=label, **style_kw)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("Péclet number U L / lambda")
    ax.set_ylabel("l2_rel at t_end")
    ax.legend(fontsize=style.SMALL)
    return save(fig, stem)
