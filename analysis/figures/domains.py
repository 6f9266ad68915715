"""Figures of domains beyond boxes: where the particles and ghosts of a shape sit, and
where the error of a run sits (walls, corners, interior).

* ``particles``: a coarse disk under each particle distribution (``lattice``,
  ``relaxed``) and wall treatment (``mirror``: ghosts beyond the wall, each joined to its
  image inside by a thin line for a few of them; ``wall``: wall particles on the wall, so
  named in the panel and its counts), the wall drawn from the shape's own samples.
* ``error_maps``: |u - exact| at every particle, per operator, on a log colour scale
  shared by the panels, for a problem with a closed-form solution.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.colors  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import sph  # noqa: E402
from analysis.figures import style  # noqa: E402
from analysis.figures.plots import save  # noqa: E402
from analysis.measure.keys import ghosts_text  # noqa: E402
from sph.method import parse_spec  # noqa: E402
from sph.solver import build_system  # noqa: E402

IMAGE_LINES = 12  # ghosts whose image is drawn, per panel


def _wall(ax, problem) -> None:
    points, _normals, part = problem.shape.sample(problem.shape.scale / 400)
    ax.plot(points[:, 0], points[:, 1], ",", color="0.2")


def particles(
    spec: Mapping,
    stem: str | Path,
    distributions: Sequence[str] = ("lattice", "relaxed"),
    treatments: Sequence[str] = ("mirror", "wall"),
) -> tuple[list[Path], dict]:
    """A panel per (distribution, treatment) of the 2D shape ``spec`` (a run spec); also
    the particle and ghost counts of each panel."""
    counts = {}
    fig, axes = plt.subplots(
        len(treatments),
        len(distributions),
        squeeze=False,
        figsize=(3.9 * len(distributions), 3.9 * len(treatments)),
    )
    for row, treatment in enumerate(treatments):
        for col, distribution in enumerate(distributions):
            ax = axes[row, col]
            run = parse_spec({**spec, "ghosts": treatment, "particles": distribution})
            real, ghosts, _system, _pairs = build_system(run)
            counts[distribution, treatment] = (len(real.x), len(ghosts))
            _wall(ax, run.problem)
            ax.plot(
                real.x[:, 0], real.x[:, 1], "o", ms=3, color=style.PALETTE[0], label="particles"
            )
            ax.plot(
                ghosts.x[:, 0],
                ghosts.x[:, 1],
                "s",
                ms=3,
                mfc="none",
                color=style.PALETTE[3],
                label=ghosts_text(treatment),
            )
            if treatment == "mirror":
                wall = ghosts.data.points
                step = max(1, len(ghosts) // IMAGE_LINES)
                for g in range(0, len(ghosts), step):
                    image = 2 * wall[g] - ghosts.x[g]
                    ax.plot(
                        [ghosts.x[g, 0], image[0]],
                        [ghosts.x[g, 1], image[1]],
                        "-",
                        lw=0.6,
                        color="0.5",
                    )
            ax.set_aspect("equal")
            outside = ghosts_text(treatment)
            ax.set_title(
                f"{distribution} particles, {outside}\n"
                f"{len(real.x)} particles, {len(ghosts)} {outside}",
                fontsize=style.SMALL,
            )
            ax.set_xticks([]), ax.set_yticks([])
    for row in range(len(treatments)):  # a legend per row: ghosts or wall particles
        axes[row, -1].legend(
            loc="upper left", bbox_to_anchor=(1.02, 1), fontsize=style.SMALL, frameon=False
        )
    fig.tight_layout()
    paths = save(fig, stem)
    plt.close(fig)
    return paths, counts


def error_maps(
    spec: Mapping,
    exact: Callable[[np.ndarray, float], np.ndarray],
    operators: Sequence[str],
    stem: str | Path,
    title: str = "",
) -> tuple[list[Path], dict]:
    """|u - exact(x, t_end)| per particle, a panel per operator, one log colour scale; also
    each operator's largest error (NaN for a run that is not ok)."""
    results = {op: sph.run({**spec, "operator": op}) for op in operators}
    errors = {}
    for op, result in results.items():
        t = result.times[-1] if np.isfinite(result.times[-1]) else 0.0
        errors[op] = np.abs(result.u - exact(result.x, t)) if result.status == "ok" else None
    finite = [e[e > 0] for e in errors.values() if e is not None and np.any(e > 0)]
    top = max(e.max() for e in finite) if finite else 1.0
    norm = matplotlib.colors.LogNorm(vmin=top * 1e-4, vmax=top)
    width = min(3.3, (style.MAX_WIDTH_IN - 1.4) / max(1, len(operators)))  # the colour bar beside
    fig, axes = plt.subplots(
        1, len(operators), squeeze=False, figsize=(width * len(operators) + 1.0, width + 0.6)
    )
    image = None
    for ax, (op, error) in zip(axes[0], errors.items()):
        result = results[op]
        ax.set_title(
            f"{op}: max {error.max():.2g}" if error is not None else f"{op}: {result.status}",
            fontsize=style.SMALL,
        )
        if error is not None:
            image = ax.scatter(
                result.x[:, 0],
                result.x[:, 1],
                c=np.maximum(error, top * 1e-4),
                s=6,
                norm=norm,
                cmap="viridis",
            )
        ax.set_aspect("equal"), ax.set_xticks([]), ax.set_yticks([])
    if image is not None:
        fig.colorbar(image, ax=list(axes[0]), label="|u - exact|", shrink=0.8)
    if title:
        fig.suptitle(title, fontsize=10)
    paths = save(fig, stem)
    plt.close(fig)
    return paths, {
        op: float(e.max()) if e is not None else float("nan") for op, e in errors.items()
    }
