"""The enthalpy method's melting front against Neumann's solution (``reference.stefan``).

A slab 0 < x < length, k = rho = C = 1, melting temperature 0, solid at T_0 <= 0, the wall
x = 0 held at 1 from t = 0, the far end insulated; latent heat L = 1 / St (St = C (T_w -
T_m) / L). The run stores many times, and at each the front is read from the particles
four ways (:func:`fronts`):

* ``volume``: the melted volume per unit area, a + sum_i f_i V_i / A (A the cross-section);
  in 1D the liquid particles' cells plus the melting particle's fraction of its cell;
* ``half``: where the liquid fraction, linearly interpolated between particles, crosses 1/2;
* ``jumps``: a + dx x the number of particles wholly melted (f = 1), the staircase;
* ``isotherm``: where T, linearly interpolated between particles, crosses T_m last.

The enthalpy method melts one particle at a time: while the front crosses a particle's
cell the particle absorbs its latent heat with T held at T_m (the plateau), and the
particles beyond it see a wall at T_m that does not move; f_i, and so ``volume``, keeps
moving, while ``jumps`` and ``isotherm`` step by dx once per particle (:func:`plateaus`
gives each particle's melting interval against the times the exact front enters and
leaves its cell).

:func:`study_table` runs the config's ``nonlinear: stefan:`` settings (rule
``nonlinear``) and :func:`front_findings` states the front error at the default
resolution, per operator and problem, with its order. ``python -m analysis.studies.stefan`` prints the front errors against nx per Stefan
number, their orders, and the plateaus (docs/nonlinear-conduction.md quotes them).
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd

import reference
import sph
from reference.stefan import Neumann, setup
from sph.problem.spec import PROBLEM_KEYS, parse_problem

ESTIMATES = ("volume", "half", "jumps", "isotherm")
TIMES = (
    0.3,
    0.6,
    0.9,
)  # shares of the run at which the front's signed error is given (X/2 = sqrt(share): off the cell edges, where a subcooled run pauses on a whole particle count)


def stefan_spec(
    st: float,
    nx: int,
    t_end: float | None = None,
    T_0: float = 0.0,
    length: float | None = None,
    stored: int = 200,
    **method: Any,
) -> dict:
    """The slab of the module docstring with ``nx`` particles per unit length; t_end by
    default the time the exact front takes to reach x = 1/2; the length by default 1 for
    the one-phase problem (T_0 = 0: the solid stays at T_m, the far end is never felt) and
    for the two-phase one 1/2 + 7 sqrt(alpha_2 t_end) rounded up (the erfc tail there below
    1e-6, as reference.stefan asks); ``stored`` output times evenly over (0, t_end]."""
    spec: dict[str, Any] = dict(
        dim=1,
        domain=[[0.0, 1.0]],
        conductivity=1.0,
        initial=T_0,
        boundary={"x-": {"type": "dirichlet", "value": 1.0}, "x+": {"type": "neumann", "flux": 0}},
        latent_heat=1.0 / st,
        melting_temperature=0.0,
        t_end=1.0,
    )
    solution = exact(spec)
    if t_end is None:
        t_end = (0.5 / (2 * solution.lam)) ** 2
    if length is None:
        length = 1.0 if T_0 == 0 else math.ceil(0.5 + 7 * math.sqrt(solution.alpha2 * t_end))
    spec["domain"] = [[0.0, float(length)]]
    spec["t_end"] = t_end
    spec["output_times"] = [t_end * (i + 1) / stored for i in range(stored - 1)]
    return {**spec, "nx": int(round(nx * length)), **method}


def exact(spec: dict, check: bool = False) -> Neumann:
    """Neumann's solution of the spec's problem (``check``: refused, as reference.stefan
    refuses it, where the far end would feel the front by t_end)."""
    problem = parse_problem({k: v for k, v in spec.items() if k in PROBLEM_KEYS})
    if check:
        reference.field(problem, None, method="stefan")
    return setup(problem)[0]


def fronts(result: sph.Result, T_m: float = 0.0, a: float = 0.0) -> dict[str, np.ndarray]:
    """The front at each stored time by each of ESTIMATES (module docstring), in 1D on a
    lattice (particles ordered along x)."""
    assert result.liquid_fraction is not None
    x = result.x[:, 0]
    order = np.argsort(x)
    x = x[order]
    f = result.liquid_fraction[:, order]
    T = result.snapshots[:, order]
    V = result.volume[order]
    dx = float(np.diff(x).mean()) if len(x) > 1 else 1.0
    area = float(V.mean() / dx)
    out = {name: np.zeros(len(result.times)) for name in ESTIMATES}
    for k in range(len(result.times)):
        out["volume"][k] = a + float(f[k] @ V) / area
        out["jumps"][k] = a + dx * float(np.sum(f[k] >= 1.0))
        out["half"][k] = _crossing(x, f[k], 0.5, a)
        out["isotherm"][k] = _crossing(x, T[k], T_m, a)
    return out


def _crossing(x: np.ndarray, values: np.ndarray, level: float, a: float) -> float:
    """The last x where ``values`` (falling through ``level`` with x) crosses it, linearly
    interpolated; a where it is below everywhere, x[-1] where above."""
    above = np.flatnonzero(values > level)
    if not len(above):
        return a
    i = int(above[-1])
    if i == len(x) - 1:
        return float(x[-1])
    v0, v1 = values[i], values[i + 1]
    return float(x[i] + (v0 - level) / (v0 - v1) * (x[i + 1] - x[i]))


def front_errors(result: sph.Result, solution: Neumann) -> dict[str, float]:
    """The largest |front - X(t)| over the stored times after the first tenth of the run,
    per estimate, and the mean signed error of ``volume``."""
    times = result.times
    X = solution.front(times)
    later = times >= 0.1 * times[-1]
    estimates = fronts(result, solution.T_m, solution.a)
    out = {name: float(np.abs(v - X)[later].max()) for name, v in estimates.items()}
    out["volume_bias"] = float((estimates["volume"] - X)[later].mean())
    for share in TIMES:  # the melted volume's signed error at these shares of the run
        at = int(np.argmin(np.abs(times - share * times[-1])))
        out[f"volume@{share:g}"] = float(estimates["volume"][at] - X[at])
    return out


def plateaus(result: sph.Result, solution: Neumann) -> list[dict[str, float]]:
    """Each particle that melts completely: the stored times when its f leaves 0 and
    reaches 1, the times the exact front enters and leaves its cell, and how far its T
    moved while it melted (0 on an isothermal plateau)."""
    assert result.liquid_fraction is not None
    x = result.x[:, 0]
    times = result.times
    dx = float(result.volume.mean())  # 1D: V = dx
    rows = []
    for i in np.argsort(x):
        f = result.liquid_fraction[:, i]
        if not (f[-1] >= 1 and f[0] < 1):
            continue
        start = int(np.argmax(f > 0))
        done = int(np.argmax(f >= 1))
        melting = (f > 0) & (f < 1)
        span = np.ptp(result.snapshots[melting, i]) if melting.any() else math.nan
        enter, leave = (
            ((xe - solution.a) / (2 * solution.lam)) ** 2 / solution.alpha1
            for xe in (x[i] - dx / 2, x[i] + dx / 2)
        )
        rows.append(
            dict(
                x=float(x[i]),
                starts=float(times[start]),
                ends=float(times[done]),
                enters=float(enter),
                leaves=float(leave),
                T_span=float(span),
            )
        )
    return rows


def mushy_count(result: sph.Result) -> int:
    """The most particles melting (0 < f < 1) at once over the stored times."""
    assert result.liquid_fraction is not None
    f = result.liquid_fraction
    return int(((f > 0) & (f < 1)).sum(axis=1).max())


def order(errors: list[float], nxs: list[int]) -> list[float]:
    """log2 ratios of successive errors at doubling nx."""
    return [
        math.log(e0 / e1) / math.log(n1 / n0)
        for e0, e1, n0, n1 in zip(errors, errors[1:], nxs, nxs[1:])
    ]


def with_range(spec: dict, width: float) -> dict:
    """``spec`` melting over the mushy range [T_m, T_m + width] (``solidus``,
    ``liquidus``) instead of at T_m: melting starts where the sharp problem's does, so the
    one-phase problem's solid at T_m stays solid; itself for width 0."""
    if width == 0:
        return spec
    out = {k: v for k, v in spec.items() if k != "melting_temperature"}
    T_m = float(spec["melting_temperature"])
    return {**out, "solidus": T_m, "liquidus": T_m + width}


def study(
    stefan_numbers: tuple[float, ...] = (0.1, 1.0, 10.0),
    nxs: tuple[int, ...] = (20, 40, 80, 160),
    T_0: float = 0.0,
    mushy_range: float = 0.0,
    **method: Any,
) -> list[dict[str, Any]]:
    """A row per (St, nx): the front errors of each estimate, the run's steps and wall time.
    With a ``mushy_range`` the runs melt over that range about T_m (:func:`with_range`)
    and are judged against the sharp front of Neumann's solution: the error then holds the
    model's difference too."""
    rows = []
    for st in stefan_numbers:
        for nx in nxs:
            spec = stefan_spec(st, nx, T_0=T_0, **method)
            started = time.perf_counter()
            result = sph.run(with_range(spec, mushy_range))
            assert result.status == "ok", result.meta["message"]
            errors = front_errors(result, exact(spec, check=True))
            rows.append(
                dict(
                    st=st,
                    nx=nx,
                    t_end=spec["t_end"],
                    steps=result.meta["steps"],
                    particles=result.meta["n_particles"],
                    mushy=mushy_count(result),
                    wall_s=time.perf_counter() - started,
                    drift=abs(result.meta["enthalpy_total"][-1] - result.meta["enthalpy_initial"]),
                    **errors,
                )
            )
    return rows


def study_table(settings: Mapping) -> pd.DataFrame:
    """:func:`study`'s rows per operator, initial solid temperature and mushy range of
    ``settings`` (``operators``, ``T_0``, ``mushy_range`` (default [0]),
    ``stefan_numbers``, ``nx``), with those three as columns."""
    rows = []
    for operator in settings["operators"]:
        for T_0 in settings["T_0"]:
            for width in settings.get("mushy_range", [0.0]):
                found = study(
                    tuple(settings["stefan_numbers"]),
                    tuple(settings["nx"]),
                    T_0=float(T_0),
                    mushy_range=float(width),
                    operator=operator,
                )
                rows += [
                    {"operator": operator, "T_0": float(T_0), "mushy_range": float(width), **row}
                    for row in found
                ]
    return pd.DataFrame(rows)


@dataclass(frozen=True)
class FrontError:
    """One operator on one problem (T_0 = 0: one-phase; a mushy range or none) at one
    Stefan number: the largest front error of the melted volume and of the whole-particle
    count at ``nx``, with the orders fitted over every nx of the study."""

    operator: str
    T_0: float
    mushy_range: float
    st: float
    nx: int
    volume: float
    volume_order: float
    jumps: float
    jumps_order: float


def _fitted(nx: np.ndarray, errors: np.ndarray) -> float:
    """The least-squares slope of -log error against log nx."""
    if len(nx) < 2:
        return math.nan
    return float(-np.polyfit(np.log(nx), np.log(errors), 1)[0])


def front_findings(table: pd.DataFrame, nx: int) -> list[FrontError]:
    """A :class:`FrontError` per operator, T_0 and St of a :func:`study_table` at ``nx``
    (one of its resolutions)."""
    out = []
    if "mushy_range" not in table:
        table = table.assign(mushy_range=0.0)
    keys = ["operator", "T_0", "mushy_range", "st"]
    for (operator, T_0, width, st), group in table.groupby(keys, sort=False):
        group = group.sort_values("nx")
        at = group[group["nx"] == nx]
        if at.empty:
            continue
        n = group["nx"].to_numpy(float)
        out.append(
            FrontError(
                str(operator),
                float(T_0),
                float(width),
                float(st),
                int(nx),
                float(at["volume"].iloc[0]),
                _fitted(n, group["volume"].to_numpy(float)),
                float(at["jumps"].iloc[0]),
                _fitted(n, group["jumps"].to_numpy(float)),
            )
        )
    return out


@dataclass(frozen=True)
class FrontLine:
    """The :class:`FrontError` of one operator, problem and mushy range, one per Stefan
    number."""

    operator: str
    T_0: float
    mushy_range: float
    errors: tuple[FrontError, ...]


def front_lines(table: pd.DataFrame, nx: int) -> list[FrontLine]:
    """:func:`front_findings` grouped by operator, T_0 and mushy range, in table order."""
    found = front_findings(table, nx)
    keys = dict.fromkeys((f.operator, f.T_0, f.mushy_range) for f in found)
    return [
        FrontLine(*key, tuple(f for f in found if (f.operator, f.T_0, f.mushy_range) == key))
        for key in keys
    ]


def _table(rows: list[dict[str, Any]], nxs: tuple[int, ...]) -> str:
    lines = []
    for st in sorted({r["st"] for r in rows}):
        mine = [r for r in rows if r["st"] == st]
        lines.append(f"St = {st:g}, t_end = {mine[0]['t_end']:.4g}")
        for name in (*ESTIMATES, "volume_bias", *(f"volume@{share:g}" for share in TIMES)):
            errors = [r[name] for r in mine]
            orders = order([abs(e) for e in errors], list(nxs)) if name in ESTIMATES else []
            lines.append(
                f"  {name:12s} "
                + ", ".join(f"{e:.3e}" for e in errors)
                + ("   orders " + ", ".join(f"{o:.2f}" for o in orders) if orders else "")
            )
        lines.append(
            "  particles "
            + ", ".join(str(r["particles"]) for r in mine)
            + "; melting at once at most "
            + ", ".join(str(r["mushy"]) for r in mine)
        )
        lines.append(
            "  steps "
            + ", ".join(str(r["steps"]) for r in mine)
            + "; wall "
            + ", ".join(f"{r['wall_s']:.1f}" for r in mine)
            + " s; H gained through the wall "
            + ", ".join(f"{r['drift']:.1e}" for r in mine)
        )
    return "\n".join(lines)


def staircase(result: sph.Result, solution: Neumann) -> dict[str, float]:
    """How the front moves particle by particle: the most particles melting at once, the
    share of the run (after its first tenth) with none melting, and, relative to each
    cell's crossing time by the exact front, the pause between one particle's end of
    melting and the next one's start (negative: they overlap) and how long before the
    exact front leaves its cell each particle ends (its lag), as (min, max)."""
    assert result.liquid_fraction is not None
    f = result.liquid_fraction
    melting = ((f > 0) & (f < 1)).sum(axis=1)
    later = result.times >= 0.1 * result.times[-1]
    rows = plateaus(result, solution)[1:]  # the first starts at the wall
    crossing = [r["leaves"] - r["enters"] for r in rows]
    pauses = [(b["starts"] - a["ends"]) / c for a, b, c in zip(rows, rows[1:], crossing[1:])]
    lags = [(r["leaves"] - r["ends"]) / c for r, c in zip(rows, crossing)]
    return dict(
        most=int(melting.max()),
        idle=float((melting[later] == 0).mean()),
        pause=(min(pauses), max(pauses)),
        lag=(min(lags), max(lags)),
        T_span=max(r["T_span"] for r in rows),
    )


def main(argv: list[str]) -> None:
    """``python -m analysis.studies.stefan [--operator NAME] [nx ...]``"""
    method = {}
    if argv[:1] == ["--operator"]:
        method["operator"] = argv[1]
        argv = argv[2:]
    nxs = tuple(int(a) for a in argv) or (20, 40, 80, 160)
    for T_0 in (0.0, -0.5):
        print(f"T_0 = {T_0:g} ({'one' if T_0 == 0 else 'two'}-phase), nx = {list(nxs)}, {method}")
        print(_table(study(nxs=nxs, T_0=T_0, **method), nxs))
    print("staircase at nx = 20, 4000 stored times (pause and lag per cell crossing time)")
    for T_0 in (0.0, -0.5):
        for st in (0.1, 1.0, 10.0):
            spec = stefan_spec(st, 20, T_0=T_0, stored=4000, **method)
            stats = staircase(sph.run(spec), exact(spec))
            print(
                f"  T_0 = {T_0:g}, St = {st:g}: at once {stats['most']}, none melting "
                f"{stats['idle']:.3f} of the run, pause {stats['pause'][0]:.3f} .. "
                f"{stats['pause'][1]:.3f}, lag {stats['lag'][0]:.3f} .. {stats['lag'][1]:.3f}, "
                f"T span while melting {stats['T_span']:.1e}"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
