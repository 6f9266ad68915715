"""Figures (matplotlib, PNG and SVG): the paper's figures 1-5 and the study plots.

Paper figures, each beside its error against the exact solution:

* fig1: 1D, Laplace SPH (nx = 50, dt = 0.001, 1000 steps): u(x) at the stored times.
* fig2: the same problem by finite differences (``reference.solve(..., 'fd')`` at the same
  points and times).
* fig3, fig4: the 2D plate at t_end with the gradient and the Laplace operator (nx = 40,
  dt = 5e-5, 1000 steps), as maps.
* fig5: the exact (Fourier series) solution in place of Liu's figure, beside the
  centre-line profiles u(x, y = centre) of the exact solution and of figs. 3 and 4.

Study plots (``plot:`` of a study): ``kind`` ``convergence`` (error against nx, log-log,
with reference slopes), ``parameter`` (error against ``x``, e.g. jitter or h_factor),
``time`` (time error against dt, log-log), ``heat`` (|heat drift| per run). Runs whose
status is not ok are listed under the plot and not drawn. The title is the study's name
(its description goes in the caption); one legend stands beside the panels, never over a
line; a series whose points all lie on another's (within ``COINCIDE_FRACTION`` of the
axis span) is drawn dashed with open markers and its legend entry says "coincides with";
the reference slopes fan out below every data point with their labels apart; a sweep's
few x values are the ticks, written plainly.

Every figure draws an operator in one colour and a kernel with one marker
(``analysis.figures.style``); in a study plot the other keys that tell series apart (ghosts,
jitter, h_factor, ...) set the linestyle. The paper's set-up behind figures 1-5 is in
docs/paper-notes.md.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from typing import Mapping, Sequence

import matplotlib

matplotlib.use("Agg")
import matplotlib.lines  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import sph  # noqa: E402
from analysis.figures import style
from analysis.measure import references  # noqa: E402
from analysis.measure.convergence import method_columns, varying  # noqa: E402
from analysis.measure.keys import ghosts_text, problem_part  # noqa: E402

FORMATS = ("png", "svg")
HEAT_FLOOR = 1e-17  # where a heat drift of exactly 0 is drawn on a log axis


def save(fig: plt.Figure, stem: str | Path) -> list[Path]:
    """Write ``stem``.png and ``stem``.svg; returns the paths."""
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = []
    for fmt in FORMATS:
        path = stem.with_suffix(f".{fmt}")
        fig.savefig(
            path,
            dpi=style.DPI,
            bbox_inches="tight",
            metadata={"Date": None} if fmt == "svg" else None,
        )
        paths.append(path)
    plt.close(fig)
    return paths


def _title(fig: plt.Figure, title: str) -> None:
    """A (possibly two-line) title above the panels, never over them."""
    fig.suptitle(title, fontsize=10)
    lines = title.count("\n") + 1
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.045 * lines))


def _describe(result: sph.Result) -> str:
    spec = result.meta.get("spec", {})
    text = (
        f"{spec.get('operator')}, {spec.get('kernel')}, h = {spec.get('h_factor')} dx, "
        f"{ghosts_text(spec.get('ghosts'))}, nx = {spec.get('nx')}"
    )
    if spec.get("t_end") == "steady":  # a steady solve has no integrator and no step
        return text + ", steady"
    return (
        text + f", {spec.get('integrator')}, dt = {result.meta.get('dt', float('nan')):.3g}, "
        f"{result.meta.get('steps')} steps"
    )


def _status_note(ax, result: sph.Result) -> None:
    if result.status != "ok":
        ax.text(
            0.5,
            0.5,
            f"status: {result.status}\n{result.meta.get('message', '')}",
            transform=ax.transAxes,
            ha="center",
            va="center",
            color="crimson",
            wrap=True,
        )


def profile_figure(
    x: np.ndarray, times: np.ndarray, u: np.ndarray, exact: np.ndarray, title: str, label: str
) -> plt.Figure:
    """1D: u(x) at each stored time (markers) with the exact solution (lines); the error."""
    fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(10.5, 4.2))
    order = np.argsort(x)
    colours = plt.cm.viridis(np.linspace(0, 0.9, len(times)))
    for k, (t, c) in enumerate(zip(times, colours)):
        ax.plot(x[order], exact[k, order], "-", color=c, lw=1)
        ax.plot(x[order], u[k, order], "o", color=c, ms=3, label=f"t = {t:.3g}")
        ax_err.plot(
            x[order], (u[k] - exact[k])[order], "-o", color=c, ms=2, lw=1, label=f"t = {t:.3g}"
        )
    ax.set(xlabel="x", ylabel="u", title=f"{label} (markers) and exact (lines)")
    ax.legend(fontsize=style.SMALL, ncol=2)
    ax_err.axhline(0, color="k", lw=0.5)
    ax_err.set(xlabel="x", ylabel=f"u_{label} - u_exact", title="error against the exact solution")
    _title(fig, title)
    return fig


def fig_1d_sph(run_path: str | Path, title: str) -> plt.Figure:
    """Figure 1: the 1D SPH run beside its error."""
    result = sph.Result.load(run_path)
    problem = problem_part(result.meta["spec"])
    exact = references.at_particles(problem, result.x, result.times, "analytic")
    fig = profile_figure(
        result.x[:, 0],
        result.times,
        result.snapshots,
        exact,
        f"{title}\n{_describe(result)}",
        "SPH",
    )
    _status_note(fig.axes[0], result)
    return fig


def fig_1d_reference(
    run_path: str | Path, method: str, title: str, options: Mapping | None = None
) -> plt.Figure:
    """Figure 2: ``method`` (fd) at the run's points and times beside its error."""
    result = sph.Result.load(run_path)
    problem = problem_part(result.meta["spec"])
    exact = references.at_particles(problem, result.x, result.times, "analytic")
    other = references.at_particles(problem, result.x, result.times, method, options)
    return profile_figure(
        result.x[:, 0],
        result.times,
        other,
        exact,
        f"{title}\n{method} at the {len(result.x)} SPH particle positions, "
        f"times {', '.join(f'{t:.3g}' for t in result.times)}",
        method.upper(),
    )


def _map(
    ax,
    x: np.ndarray,
    values: np.ndarray,
    title: str,
    cmap: str,
    symmetric=False,
    limits: tuple[float, float] | None = None,
):
    """A filled contour map on one colour scale: ``limits`` (shared with the figures it is
    compared with), else the values' own (symmetric about 0 for an error)."""
    if limits is None:
        if symmetric:
            vmax = float(np.nanmax(np.abs(values))) or 1.0
            limits = (-vmax, vmax)
        else:
            limits = (float(np.nanmin(values)), float(np.nanmax(values)))
    lo, hi = limits
    if not hi > lo:
        hi = lo + 1.0
    levels = np.linspace(lo, hi, 22)
    art = ax.tricontourf(
        x[:, 0], x[:, 1], np.clip(values, lo, hi), levels=levels, cmap=cmap, extend="neither"
    )
    ax.set_aspect("equal")
    ax.set(xlabel="x", ylabel="y", title=title)
    plt.colorbar(art, ax=ax, shrink=0.85)


def _field_and_error(result: sph.Result) -> tuple[np.ndarray, np.ndarray] | None:
    """u at t_end and u - exact of a 2D run, or None when the run has no finite field."""
    if not (result.status == "ok" or np.all(np.isfinite(result.u))):
        return None
    problem = problem_part(result.meta["spec"])
    exact = references.at_particles(problem, result.x, result.times[-1:], "analytic")[0]
    return result.u, result.u - exact


def fig_2d_sph(run_path: str | Path, title: str, peers: Sequence[str | Path] = ()) -> plt.Figure:
    """Figures 3, 4: the 2D field at t_end beside its error map, on colour scales shared
    with the ``peers`` (the runs of the figures it is compared with: figures 3 and 4 on one
    scale for u and one for the error)."""
    result = sph.Result.load(run_path)
    fig, (ax, ax_err) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    mine = _field_and_error(result)
    if mine is not None:
        fields = [mine] + [
            f for f in (_field_and_error(sph.Result.load(p)) for p in peers) if f is not None
        ]
        u_lo = min(float(np.nanmin(u)) for u, _e in fields)
        u_hi = max(float(np.nanmax(u)) for u, _e in fields)
        e_max = max(float(np.nanmax(np.abs(e))) for _u, e in fields) or 1.0
        u, error = mine
        _map(
            ax, result.x, u, f"SPH u at t = {result.times[-1]:.3g}", "inferno", limits=(u_lo, u_hi)
        )
        _map(
            ax_err,
            result.x,
            error,
            "u_SPH - u_exact" + (" (scale shared with the compared figure)" if peers else ""),
            "RdBu_r",
            limits=(-e_max, e_max),
        )
    _status_note(ax, result)
    _title(fig, f"{title}\n{_describe(result)}")
    return fig


def _run_styles(runs: Sequence[sph.Result]) -> list[dict]:
    """Colour by each run's operator, marker by its kernel; runs alike in both are told
    apart by the fill of their markers."""
    looks, seen = [], {}
    for result in runs:
        spec = result.meta.get("spec", {})
        colour = style.operator_colour(spec.get("operator"))
        marker = style.kernel_marker(spec.get("kernel"))
        n = seen[colour, marker] = seen.get((colour, marker), -1) + 1
        looks.append(
            {
                "color": colour,
                "marker": marker,
                "fillstyle": style.FILLSTYLES[n % len(style.FILLSTYLES)],
            }
        )
    return looks


def fig_2d_exact(run_paths: Sequence[str | Path], labels: Sequence[str], title: str) -> plt.Figure:
    """Figure 5: the exact solution at the particles of the first run; centre-line profiles."""
    runs = [sph.Result.load(p) for p in run_paths]
    first = runs[0]
    problem = problem_part(first.meta["spec"])
    exact = references.at_particles(problem, first.x, first.times[-1:], "analytic")[0]
    fig, (ax, ax_line) = plt.subplots(1, 2, figsize=(10.5, 4.6))
    _map(ax, first.x, exact, f"exact (Fourier series) u at t = {first.times[-1]:.3g}", "inferno")
    lo, hi = problem["domain"][1]
    centre = 0.5 * (lo + hi)
    y_line = centre
    looks = _run_styles(runs)
    for result, label, look in zip(runs, labels, looks):
        y = result.x[:, 1]
        if len(y) == 0 or not np.all(np.isfinite(result.u)):
            continue
        dx = float(result.meta.get("dx") or (hi - lo) / max(1, int(result.meta["spec"]["nx"])))
        nearest = y[np.argmin(np.abs(y - centre))]
        if float(result.meta["spec"].get("jitter", 0) or 0) == 0:
            row = np.abs(y - nearest) <= 1e-9 * (hi - lo)  # the lattice row nearest the centre
            y_line = nearest
        else:
            row = np.abs(y - centre) <= 0.5 * dx  # a band one spacing wide
        order = np.argsort(result.x[row, 0])
        ax_line.plot(
            result.x[row, 0][order],
            result.u[row][order],
            ls="none",
            ms=3,
            label=f"{label} (y = {nearest:.3g})",
            **look,
        )
    fine = np.linspace(problem["domain"][0][0], problem["domain"][0][1], 201)
    pts = np.stack([fine, np.full_like(fine, y_line)], axis=1)
    line = references.at_particles(problem, pts, first.times[-1:], "analytic")[0]
    ax_line.plot(fine, line, "k-", lw=1, label=f"exact (y = {y_line:.3g})")
    ax_line.set(
        xlabel="x", ylabel="u", title=f"profiles along the particle row nearest y = {centre:g}"
    )
    ax_line.legend(fontsize=style.SMALL)
    _title(fig, title)
    return fig


# -- study plots ------------------------------------------------------------------------

# Two series of a panel whose every point lies within this fraction of the panel's span
# (in decades on a log axis) of another series' point at the same x coincide: the later
# one is drawn dashed with open, larger markers on top of the earlier and its legend entry
# says which series it coincides with. The fraction is capped (COINCIDE_MAX_DECADES on a
# log axis, 5 % of the value on a linear one) so that "coincides" stays numerically true.
COINCIDE_FRACTION = 0.012
COINCIDE_MAX_DECADES = 0.02
COINCIDENT_LOOK = {
    "linestyle": (0, (4, 3)),
    "fillstyle": "none",
    "markersize": 7,
    "markeredgewidth": 1.3,
    "zorder": 3,
}
PANEL_COLUMNS = 2  # panels per row: with the legend beside them, within style.MAX_WIDTH_IN
PANEL_WIDTH, PANEL_HEIGHT = 3.7, 3.0  # inches per panel
GUIDE_BELOW = 0.4  # the reference slopes run at least 1/GUIDE_BELOW below every data point
SLOPE_LABEL_PT = 5.2 * style.SMALL  # 'order 2' (7 characters), its offset and a gap
NARROW = 0.04  # the margin after the data, as a power of the data's range (hi / lo)
LABEL_GAP = 1.5  # the least gap between two slope labels' centres, in lines of their font


def _plain_value(value) -> str:
    number = pd.to_numeric(value, errors="coerce")
    return str(value) if isinstance(value, str) or pd.isna(number) else f"{float(number):g}"


def _excluded(frame: pd.DataFrame, x: str = "nx") -> str:
    """Every run that is not ok, grouped by method and status with its values of ``x``:
    'not ok, not drawn: corrected, ghosts wall, jitter 0: diverged at nx = 16, 32, 64'.
    Complete: no run is left out of the list."""
    bad = frame[frame["status"] != "ok"]
    if bad.empty:
        return ""
    keys = [c for c in varying(frame, method_columns(frame, x)) if c in bad and c != x]
    groups: dict[tuple[str, str], list[str]] = {}
    for _, r in bad.iterrows():
        label = ", ".join(
            _plain_value(r[c]) if c == "operator" else f"{c} {_plain_value(r[c])}" for c in keys
        )
        value = _plain_value(r[x]) if x in bad else str(r.get("run_id", ""))
        groups.setdefault((label or "run", str(r["status"])), []).append(value)
    items = [
        f"{label}: {status} at {x} = {', '.join(values)}"
        for (label, status), values in groups.items()
    ]
    return "not ok, not drawn: " + "; ".join(items)


def _coincide(
    a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray], tol: float, log: bool
) -> bool:
    """Whether every point of series ``b`` lies on a point of ``a`` (same x, y within
    ``tol``: decades on a log axis, absolute on a linear one)."""
    (xa, ya), (xb, yb) = a, b
    if len(xb) == 0:
        return False
    for x, y in zip(xb, yb):
        at = np.isclose(xa, x, rtol=1e-9, atol=0)
        if not at.any():
            return False
        other = ya[at][0]
        gap = abs(np.log10(y) - np.log10(other)) if log else abs(y - other)
        if not gap <= tol:
            return False
    return True


def _tolerance(values: np.ndarray, log: bool) -> float:
    values = values[np.isfinite(values) & ((values > 0) if log else True)]
    if len(values) == 0:
        return 0.0
    if log:
        span = float(np.log10(values.max()) - np.log10(values.min())) or 1.0
        return min(COINCIDE_FRACTION * span, COINCIDE_MAX_DECADES)
    span = float(values.max() - values.min()) or float(abs(values).max()) or 1.0
    return min(COINCIDE_FRACTION * span, 0.05 * float(abs(values).max() or 1.0))


def _spread(positions: list[float], gap: float, lo: float, hi: float) -> list[float]:
    """``positions`` moved apart to at least ``gap``, in their order, kept below ``hi``."""
    order = np.argsort(positions)
    placed = np.array(positions, dtype=float)[order]
    for i in range(1, len(placed)):
        placed[i] = max(placed[i], placed[i - 1] + gap)
    overflow = placed[-1] - (hi - gap / 2)
    if overflow > 0:
        placed -= overflow
    out = np.empty_like(placed)
    out[order] = placed
    return list(out)


def _guides(ax, ok: pd.DataFrame, x: str, y: str, slopes: Sequence[float]) -> list[tuple]:
    """The reference slopes of one panel: a fan from one point at the end where they are
    lowest (the finest nx, the smallest dt), low enough that every slope runs below every
    data point, so no slope crosses a series. Returns the labels to place at the other
    end, where the slopes are furthest apart: (x, y, text, side)."""
    xs = np.array(sorted(ok[x].astype(float).unique()))
    if len(xs) < 2:
        return []
    px, py = ok[x].astype(float).to_numpy(), ok[y].astype(float).to_numpy()
    if not (np.all(px > 0) and np.all(py > 0)):
        return []
    sign = -1 if x == "nx" else 1  # the error falls with nx and rises with dt
    origin = xs[-1] if sign < 0 else xs[0]
    scale = GUIDE_BELOW * min(float(np.min(py / (px / origin) ** (sign * p))) for p in slopes)
    labels = []
    for p in slopes:
        ref = scale * (xs / origin) ** (sign * p)
        ax.plot(xs, ref, ":", color="grey", lw=1)
        end = 0 if sign < 0 else -1
        labels.append((xs[end], ref[end], f"order {p:g}", "left" if sign < 0 else "right"))
    return labels


def _place_slope_labels(ax, labels: list[tuple], logy: bool) -> None:
    """Each label beyond the end of its slope (outside the data's x range), apart from
    the others by at least LABEL_GAP lines of their font."""
    if not labels:
        return
    lo, hi = ax.get_ylim()
    tr = np.log10 if logy else (lambda v: v)
    inv = (lambda v: 10.0**v) if logy else (lambda v: v)
    tlo, thi = tr(lo), tr(hi)
    height_pt = ax.get_position().height * ax.figure.get_figheight() * 72
    gap = LABEL_GAP * style.SMALL / height_pt  # as a fraction of the axis height
    ys = _spread([tr(v) for _x, v, _t, _s in labels], gap * (thi - tlo), tlo, thi)
    for (xe, _ye, text, side), yt in zip(labels, ys):
        left = side == "left"
        ax.annotate(
            text,
            (xe, inv(yt)),
            xytext=(-7 if left else 7, 0),
            textcoords="offset points",
            fontsize=style.SMALL,
            color="dimgrey",
            va="center",
            ha="right" if left else "left",
        )


def study_plot(frame: pd.DataFrame, plot: Mapping, title: str) -> plt.Figure:
    """A study plot from its table, per ``plot`` (kind, x, y, hue, facet, slopes).

    The title is short (the study's name); its description goes in the caption. Series
    that coincide are drawn so that both show and their legend says so; the reference
    slopes run below the data with labels that do not overlap; one legend, beside the
    panels."""
    kind = plot.get("kind", "convergence")
    x = plot.get("x") or {"convergence": "nx", "time": "dt_used", "heat": "nx"}.get(kind, "nx")
    y = plot.get("y") or {"time": "l2_rel_semi", "heat": "heat_drift"}.get(kind, "l2_rel")
    facet = plot.get("facet")
    facet = facet if facet in frame and frame[facet].nunique() > 1 else None
    hue = [h for h in (plot.get("hue") or ["operator"]) if h in frame]
    # never merge two methods into one line: add every other varying input column
    inputs = method_columns(frame, "dt" if x in ("dt", "dt_used") else x)
    hue += [c for c in varying(frame, inputs) if c not in hue and c != facet and c != x]
    if facet is None and _series(frame, hue) > style.MAX_LEGEND:
        # too many series for one legend: a panel per value of the key with most values
        # (not the colour's), the rest in the legend
        others = [h for h in hue if h != hue[0]] if len(hue) > 1 else []
        if others:
            facet = max(others, key=lambda h: frame[h].astype(str).nunique())
            hue = [h for h in hue if h != facet]
    panels = sorted(frame[facet].dropna().unique(), key=str) if facet else [None]
    ncols = min(PANEL_COLUMNS, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    fig, axes = plt.subplots(
        nrows,
        ncols,
        figsize=(max(5.6, PANEL_WIDTH * ncols), PANEL_HEIGHT * nrows),
        squeeze=False,
        sharex=True,
        sharey=bool(plot.get("sharey", True)),
    )
    data = frame.copy()
    data[y] = pd.to_numeric(data.get(y), errors="coerce")
    # the colour follows the operator, the marker the kernel, the linestyle the other keys,
    # all fixed over the whole table: every panel (and every figure) agrees
    styles = style.SeriesStyles(data, hue)
    if kind == "heat":  # |drift|, an exact 0 drawn at the floor below machine epsilon
        data[y] = data[y].abs().clip(lower=HEAT_FLOOR)
    logx = plot.get("logx", kind in ("convergence", "time"))
    logy = plot.get("logy", True)
    slopes = plot.get("slopes", [1, 2]) if kind in ("convergence", "time") else []
    drawn = data[(data["status"] == "ok") & np.isfinite(data[y])]
    if kind != "heat":
        drawn = drawn[drawn[y] > 0] if logy else drawn
    shared_tol = _tolerance(drawn[y].to_numpy(dtype=float), logy)
    legend: dict[str, dict] = {}  # label -> its look, panels drawn, {panel: coincides with}
    pending = []
    for ax, panel in zip(axes.flat, panels):
        sub = drawn if panel is None else drawn[drawn[facet] == panel]
        tol = (
            shared_tol
            if plot.get("sharey", True)
            else _tolerance(sub[y].to_numpy(dtype=float), logy)
        )
        groups = sub.groupby(hue, sort=True) if hue else [((), sub)]
        series = []
        for key, g in groups:
            g = g.sort_values(x)
            key = key if isinstance(key, tuple) else (key,)
            label = ", ".join(str(k) for k in key) or "all"
            look = styles(g.iloc[0])
            points = (g[x].astype(float).to_numpy(), g[y].clip(lower=1e-300).to_numpy(dtype=float))
            same = next(
                (
                    other
                    for other, other_points in series
                    if _coincide(other_points, points, tol, logy)
                ),
                None,
            )
            drawn_look = {**look, **COINCIDENT_LOOK} if same else look
            if same and look["linestyle"] not in ("-", "solid"):
                drawn_look["linestyle"] = look["linestyle"]  # already broken: keep it
            ax.plot(*points, ms=drawn_look.pop("markersize", 4), label=label, **drawn_look)
            series.append((label, points))
            entry = legend.setdefault(label, {"look": look, "panels": [], "same": {}})
            entry["panels"].append(panel)
            if same:
                entry["same"][panel] = same
        if slopes and not sub.empty:
            pending.append((ax, _guides(ax, sub, x, y, slopes)))
        if kind == "heat":
            ax.axhline(np.finfo(float).eps, color="grey", ls=":", lw=1)
            ax.annotate(
                "machine epsilon",
                (0.02, np.finfo(float).eps),
                xycoords=("axes fraction", "data"),
                fontsize=style.SMALL,
                color="grey",
                va="bottom",
            )
        if logx:
            ax.set_xscale("log")
        if logy:
            ax.set_yscale("log")
        ax.set(
            xlabel=x, ylabel=_ylabel(kind, y, frame), title=f"{facet} = {panel}" if facet else ""
        )
        ax.grid(True, which="both", alpha=0.25)
    xvalues = drawn[x].astype(float).unique() if x in drawn else []
    for ax in list(axes.flat)[: len(panels)]:
        if not style.value_ticks(ax.xaxis, xvalues) and logx:
            style.readable_log(ax.xaxis)
        if slopes and len(xvalues) > 1 and logx:  # room for the slope labels at their end
            lo, hi = float(np.min(xvalues)), float(np.max(xvalues))
            # the room a label takes ('order 2' at style.SMALL and its offset), as a share
            # of the axis width: the margin before the data that holds it
            width_pt = ax.get_position().width * fig.get_figwidth() * 72
            share = min(0.4, SLOPE_LABEL_PT / max(width_pt, 1.0))
            edge = share * (1 + NARROW) / (1 - share)
            wide, narrow = (hi / lo) ** edge, (hi / lo) ** NARROW
            ax.set_xlim(*((lo / wide, hi * narrow) if x == "nx" else (lo / narrow, hi * wide)))
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_visible(False)
    fig.suptitle(textwrap.fill(title, width=70 * ncols), fontsize=10)
    note = _excluded(frame, x)
    if note:  # wrapped to the panels' width at style.SMALL: every run named, legibly
        width = int(fig.get_figwidth() * 72 / (0.55 * style.SMALL))
        fig.text(
            0.01,
            -0.02,
            textwrap.fill(note, width=width),
            fontsize=style.SMALL,
            color="crimson",
            va="top",
        )
    fig.tight_layout()
    for ax in list(axes.flat)[: len(panels)]:
        if logy:
            style.readable_log(ax.yaxis, ax.get_ylim())
    for ax, labels in pending:
        _place_slope_labels(ax, labels, logy)
    if legend:
        handles, texts = [], []
        for label, entry in legend.items():
            handles.append(matplotlib.lines.Line2D([], [], ms=4, **entry["look"]))
            texts.append(label + _coincides_text(entry, facet))
        fig.legend(
            handles,
            [textwrap.fill(t, LEGEND_WRAP) for t in texts],
            loc="upper left",
            bbox_to_anchor=(1.0, 0.97),
            fontsize=style.SMALL,
            title=", ".join(hue) if hue else None,
            title_fontsize=style.SMALL,
            framealpha=0.9,
        )
    return fig


LEGEND_WRAP = 40  # characters per line of a legend entry: the legend stays narrow


def _series(frame: pd.DataFrame, hue: Sequence[str]) -> int:
    """The number of series (legend entries) ``hue`` makes of ``frame``."""
    return len(frame[list(hue)].astype(str).drop_duplicates()) if hue else 1


def _ylabel(kind: str, y: str, frame: pd.DataFrame) -> str:
    if kind == "heat":
        return "|heat drift| (0 drawn at 1e-17)"
    if "t_end" in frame and len(frame) and (frame["t_end"].astype(str) == "steady").all():
        return y if "_tmax" in y else f"{y}, steady state"
    times = (
        pd.to_numeric(frame.get("t_final", pd.Series(dtype=float)), errors="coerce")
        .dropna()
        .unique()
    )
    times = times[np.isfinite(times)]
    if "_tmax" in y or len(times) != 1:
        return y
    return f"{y} at t = {times[0]:g}"


def _coincides_text(entry: Mapping, facet) -> str:
    """' (coincides with X)' for a series that coincides with X in every panel it is drawn
    in, ' (coincides with X at facet = a, b)' where only in some; '' otherwise."""
    same = entry["same"]
    if not same:
        return ""
    others = ", ".join(sorted({str(v) for v in same.values()}))
    if facet is None or len(same) == len(entry["panels"]):
        return f" (coincides with {others})"
    return f" (coincides with {others} at {facet} = {', '.join(str(p) for p in same)})"
