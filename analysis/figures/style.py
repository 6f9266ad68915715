"""One look per method across every figure: a colour per operator, a marker per kernel.

* ``operator_colour(name)``: the operators in registration order (``sph.discretise.operators``), then
  the reference methods ``fd``, ``fem``, ``analytic`` (the benchmark's work-precision
  figure draws them beside the operators), take the colours of ``PALETTE`` in turn
  (matplotlib's tab10, then Dark2, without grey).
* ``kernel_marker(name)``: the kernels in registration order (``sph.discretise.kernels``) take the
  markers of ``MARKERS`` in turn; a series without a kernel (a reference method) gets
  ``NO_KERNEL_MARKER``.
* ``value_colour(key, value)``: the colour of a series coloured by another key (e.g. the
  integrator, when the operator is not what a figure compares): that key's registry order
  where there is one.
* ``linestyle(index)``, ``fillstyle(index)``: the look of the n-th value of any other key
  that varies (ghosts, jitter, h_factor, ...), from a fixed order the caller sets once per
  figure.

A name no registry knows gets a deterministic fallback from its text (CRC-32), never an
error, so figures of old tables still draw.

Legibility, the same for every figure: the report shows a PNG at its size in inches (96 CSS
px per inch, ``analysis.report.page.figure``), so a figure at most ``MAX_WIDTH_IN`` wide
with no text below ``MIN_FONT`` points reads at 100 % zoom in the report's column
(1100 px at a window of 1400 px); a legend lists at most ``MAX_LEGEND`` entries (a figure
with more series facets them). ``rcParams`` below set the sizes every figure starts from.
"""

from __future__ import annotations

import math
import zlib
from typing import Callable, Mapping, Sequence

import pandas as pd

import reference

DPI = 120  # every PNG is saved at this resolution (plots.save); the report shows it at 96 / DPI
MIN_FONT = 9.0  # points: the smallest text of a figure
SMALL = MIN_FONT  # slope labels, annotations, legends, cell values
MAX_WIDTH_IN = 11.0  # inches: the report's column at a window of 1400 px, 96 px per inch
MAX_LEGEND = 8  # entries of one legend


def apply_sizes() -> None:
    """The rcParams every figure starts from: no text below MIN_FONT."""
    import matplotlib

    matplotlib.rcParams.update(
        {
            "font.size": 10,
            "axes.titlesize": 10,
            "axes.labelsize": 10,
            "xtick.labelsize": SMALL,
            "ytick.labelsize": SMALL,
            "legend.fontsize": SMALL,
            "legend.title_fontsize": SMALL,
            "figure.titlesize": 11,
        }
    )


apply_sizes()

# tab10, then Dark2, their greys left out (grey draws the reference slopes): 16
# qualitative colours, distinct on white.
PALETTE: tuple[str, ...] = (
    "#1f77b4",
    "#ff7f0e",
    "#2ca02c",
    "#d62728",
    "#9467bd",
    "#8c564b",
    "#e377c2",
    "#bcbd22",
    "#17becf",
    "#1b9e77",
    "#d95f02",
    "#7570b3",
    "#e7298a",
    "#66a61e",
    "#e6ab02",
    "#a6761d",
)
MARKERS: tuple[str, ...] = ("o", "s", "^", "v", "D", "P", "X", "*", "<", ">", "h", "p", "d", "8")
NO_KERNEL_MARKER = "x"
# ":" last but one: the study plots draw their reference slopes dotted (in grey)
LINESTYLES: tuple = ("-", "--", "-.", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)), ":")
FILLSTYLES: tuple[str, ...] = ("full", "none", "left", "bottom")


def _names(registry) -> tuple[str, ...]:
    """The names of a registry in registration order (a dict or a Registry: iterate only)."""
    return tuple(str(name) for name in registry)


def operator_names() -> tuple[str, ...]:
    from sph.discretise.operators import OPERATORS

    return _names(OPERATORS)


def kernel_names() -> tuple[str, ...]:
    from sph.discretise.kernels import KERNELS

    return _names(KERNELS)


def integrator_names() -> tuple[str, ...]:
    from sph.integrate.integrators import INTEGRATORS

    return _names(INTEGRATORS)


def reference_names() -> tuple[str, ...]:
    return _names(reference.METHODS)


def _fallback(name: str, n: int, taken: int) -> int:
    """A deterministic index for an unknown name: among the slots after the ``taken``
    known ones where any are left, else over all ``n``."""
    h = zlib.crc32(name.encode("utf-8"))
    free = n - taken
    return taken + h % free if free > 0 else h % n


def _is_missing(name) -> bool:
    return (
        name is None
        or (isinstance(name, float) and math.isnan(name))
        or str(name) in ("", "nan", "None")
    )


def _colour_order() -> tuple[str, ...]:
    names = list(operator_names())
    names += [m for m in reference_names() if m not in names]
    return tuple(names)


def _pick(order: tuple[str, ...], name: str, choices: tuple):
    if name in order:
        return choices[order.index(name) % len(choices)]
    return choices[_fallback(name, len(choices), len(order))]


def operator_colour(name) -> str:
    """The colour of an operator (or a reference method: fd, fem, analytic), as hex."""
    return _pick(_colour_order(), str(name), PALETTE)


def colour_rank(name) -> tuple[int, str]:
    """A sort key putting names in their colour order (operators, then fd, fem, analytic,
    then unknown names alphabetically): legends list methods in one order everywhere."""
    order = _colour_order()
    return (order.index(str(name)), "") if str(name) in order else (len(order), str(name))


def kernel_marker(name) -> str:
    """The marker of a kernel; ``NO_KERNEL_MARKER`` for a missing one (None, NaN, '')."""
    if _is_missing(name):
        return NO_KERNEL_MARKER
    return _pick(kernel_names(), str(name), MARKERS)


# keys other than the operator that a figure may colour by, with their registry order
_ORDERS: dict[str, Callable[[], tuple[str, ...]]] = {
    "operator": _colour_order,
    "kernel": kernel_names,
    "integrator": integrator_names,
}


def _order_of(key: str) -> tuple[str, ...]:
    func = _ORDERS.get(key)
    return func() if func else ()


def value_colour(key: str | None, value) -> str:
    """The colour of the series whose ``key`` is ``value``: the operator's colour for
    ``operator``, the registry order of ``key`` where it has one, a fallback otherwise."""
    if key in (None, "operator"):
        return operator_colour(value)
    return _pick(_order_of(key), str(value), PALETTE)


def linestyle(index: int):
    return LINESTYLES[index % len(LINESTYLES)]


def fillstyle(index: int) -> str:
    """Full markers for the first ``len(LINESTYLES)`` values, then open, half-filled, ..."""
    return FILLSTYLES[(index // len(LINESTYLES)) % len(FILLSTYLES)]


def _sort_key(value):
    try:
        return (0, float(value), "")
    except (TypeError, ValueError):
        return (1, 0.0, str(value))


class SeriesStyles:
    """The look of every series of one figure whose series are told apart by ``keys``
    (columns of ``frame``): colour by the operator where it is among ``keys`` (else by
    ``keys[0]``), marker by the series' kernel (its ``kernel`` column, whether it varies
    or not), and linestyle (then fillstyle) by the combination of the other keys, in an
    order fixed over the whole ``frame`` so that every panel agrees.

    ``styles(row)`` takes a mapping of a series' values (e.g. its first row) and returns
    keyword arguments for ``Axes.plot``: color, marker, linestyle, fillstyle.
    """

    def __init__(self, frame: pd.DataFrame, keys: Sequence[str], colour_key: str | None = None):
        self.keys = [k for k in keys if k in frame]
        self.colour_key = colour_key or (
            "operator" if "operator" in self.keys else (self.keys[0] if self.keys else None)
        )
        self.rest = [k for k in self.keys if k not in (self.colour_key, "kernel")]
        combos = (
            {tuple(str(v) for v in row) for row in frame[self.rest].itertuples(index=False)}
            if self.rest
            else set()
        )
        self.combos = sorted(combos, key=lambda c: tuple(_sort_key(v) for v in c))

    def colour(self, row: Mapping) -> str:
        if self.colour_key is not None and self.colour_key in row:
            return value_colour(self.colour_key, row[self.colour_key])
        if "operator" in row:
            return operator_colour(row["operator"])
        return PALETTE[0]

    def __call__(self, row: Mapping) -> dict:
        combo = tuple(str(row[k]) for k in self.rest)
        index = (
            self.combos.index(combo)
            if combo in self.combos
            else len(self.combos) + zlib.crc32("|".join(combo).encode()) % len(LINESTYLES)
        )
        return {
            "color": self.colour(row),
            "marker": kernel_marker(row.get("kernel")),
            "linestyle": linestyle(index),
            "fillstyle": fillstyle(index),
        }


# -- axes -------------------------------------------------------------------------------

MAX_FIXED_TICKS = 8  # up to this many distinct values: a tick at each, labelled plainly


def plain(value: float) -> str:
    """A tick label: the shortest plain form of ``value`` (10, 0.00025, 1.2)."""
    return f"{value:g}"


def value_ticks(axis, values) -> bool:
    """A labelled tick at each of ``values`` (the resolutions or steps of a sweep) when
    there are few of them, no minor labels; returns whether it set them."""
    from matplotlib import ticker

    values = sorted({float(v) for v in values if v is not None and math.isfinite(float(v))})
    if not 1 < len(values) <= MAX_FIXED_TICKS:
        return False
    axis.set_major_locator(ticker.FixedLocator(values))
    axis.set_major_formatter(ticker.FixedFormatter([plain(v) for v in values]))
    axis.set_minor_formatter(ticker.NullFormatter())
    return True


def readable_log(axis, limits: tuple[float, float] | None = None) -> None:
    """Log-axis labels that do not crowd: decades (10^k) over a wide range; over less than
    about two decades, ticks at 1, 2 and 5 times each decade written plainly (0.02, 0.05,
    0.1); minor ticks unlabelled either way."""
    from matplotlib import ticker

    lo, hi = limits if limits is not None else axis.get_view_interval()
    if not (lo > 0 and hi > 0):
        return
    decades = abs(math.log10(hi) - math.log10(lo))
    axis.set_minor_formatter(ticker.NullFormatter())
    if decades < 2.2:
        axis.set_major_locator(ticker.LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(ticker.FuncFormatter(lambda v, _pos: plain(v)))
    else:
        axis.set_major_locator(ticker.LogLocator(base=10, numticks=8))
        axis.set_major_formatter(ticker.LogFormatterSciNotation())


def threads_label(threads) -> str:
    """'1 thread', '2 threads'; '' for a missing count (a reference method)."""
    try:
        n = float(threads)
    except (TypeError, ValueError):
        return ""
    if not math.isfinite(n):
        return ""
    n = int(round(n))
    return f"{n} thread" + ("" if n == 1 else "s")
