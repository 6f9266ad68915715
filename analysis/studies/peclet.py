"""Lagrangian SPH against Eulerian references across Péclet numbers (the config's
``peclet:``).

The Péclet number Pe = U L / lambda (U the flow's largest speed, L the box's length along
x) is set by the diffusivity, lambda = U L / Pe. For each Pe the SPH methods run at one
resolution ``nx`` and each Eulerian solver (a reference method that poses the advection
term, e.g. ``fd``) at each of its resolutions; every solution is compared with the
accurate reference (e.g. ``spectral``) at the SPH particles' final positions (the
Eulerian fields interpolated there) at t_end:

* *equal unknowns*: the Eulerian solve whose unknowns (grid cells, nx^dim on a box) equal
  the particles';
* *equal wall time*: the Eulerian solve whose wall time is nearest the SPH run's: the
  run's own ``wall_s`` (its numba functions compiled, as in any run after the first) and
  the grid's solve with its interpolation to the particles, after an untimed first solve
  on that grid, each without the accurate reference's solve.

SPH has no advection term to discretise, so its error should not grow with Pe the way
a grid's does once the cell Péclet number U dx / lambda exceeds 2 (central differences
oscillate there; Morton 1996, ch. 2). :func:`compare` gives a row per (Pe, solver);
:func:`verdicts` the two comparisons per Pe.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pandas as pd

import reference
import sph
from analysis.measure.norms import norms_over_time

COLUMNS = [
    "peclet",
    "diffusivity",
    "solver",
    "method",
    "nx",
    "unknowns",
    "status",
    "wall_s",
    "l2_rel",
    "contrast",
]
DECAYED = 1e-6  # a reference contrast below this: the field is its mean to round-off


def _speed(problem: Mapping) -> float:
    """max |v| at t = 0 over a grid of the box (the flow's U)."""
    parsed = sph.parse_problem(dict(problem))
    assert parsed.velocity is not None
    axes = [np.linspace(lo, hi, 33) for lo, hi in parsed.domain]
    points = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, parsed.dim)
    return float(np.abs(parsed.velocity(points)).max())


def _label(method: Mapping) -> str:
    return ", ".join(f"{k} = {v}" for k, v in method.items())


def compare(settings: Mapping, problem: Mapping) -> pd.DataFrame:
    """A row per Péclet number and solver (module docstring); ``problem`` holds the
    problem keys with a ``velocity`` (its diffusivity is replaced)."""
    lengths = [hi - lo for lo, hi in problem["domain"]]
    speed = _speed(problem)
    ref_method, ref_options = settings["reference"]["method"], settings["reference"]["options"]
    rows = []
    warmed: set[tuple[str, int]] = set()
    for pe in settings["peclet"]:
        lam = speed * lengths[0] / pe
        posed = {**problem, "diffusivity": lam}
        posed.pop("conductivity", None)
        t_end = float(posed["t_end"])
        points = volume = None  # where the fields are compared: the first ok SPH run's
        for method in settings["methods"]:
            result = sph.run({**posed, "nx": settings["nx"], **method})
            row = {
                "peclet": pe,
                "diffusivity": lam,
                "solver": "sph",
                "method": _label(method),
                "nx": settings["nx"],
                "unknowns": result.meta.get("n_particles", len(result.u)),
                "status": result.status,
                "wall_s": result.meta.get("wall_s"),
                "l2_rel": math.nan,
                "contrast": math.nan,
            }
            if result.ok:
                exact = reference.solve(posed, result.x, [t_end], ref_method, **ref_options).u
                row["l2_rel"] = norms_over_time(result.u[None, :], exact, result.volume)["l2_rel"]
                row["contrast"] = float(np.ptp(exact) / np.abs(exact).max())
                if points is None:
                    points, volume = result.x, result.volume
            rows.append(row)
        if points is None:  # no SPH run to compare the grids with at this Pe
            continue
        exact = reference.solve(posed, points, [t_end], ref_method, **ref_options).u
        for solver, options in settings["eulerian"].items():
            for nx in options["nx"]:
                if (solver, nx) not in warmed:  # a first solve compiles the grid's operators
                    warmed.add((solver, nx))
                    try:
                        reference.field(posed, [t_end], solver, nx=nx)
                    except RuntimeError:
                        pass  # the timed solve below records the failure
                started = time.perf_counter()  # the grid's solve and its interpolation
                status, error = "ok", math.nan
                try:
                    values = reference.field(posed, [t_end], solver, nx=nx).at(points).u
                except RuntimeError as err:  # a grid solve that failed (non-finite values)
                    status = f"failed: {err}"
                wall = time.perf_counter() - started
                if status == "ok":
                    error = norms_over_time(values, exact, volume)["l2_rel"]
                rows.append(
                    {
                        "peclet": pe,
                        "diffusivity": lam,
                        "solver": solver,
                        "method": solver,
                        "nx": nx,
                        "unknowns": nx ** len(lengths),
                        "status": status,
                        "wall_s": wall,
                        "l2_rel": error,
                        "contrast": math.nan,
                    }
                )
    return pd.DataFrame(rows, columns=COLUMNS)


def verdicts(table: pd.DataFrame) -> pd.DataFrame:
    """Per Péclet number and SPH method: its error, and each Eulerian solver's at equal
    unknowns and at the nearest wall time (with that solve's nx), and their ratios."""
    out = []
    for pe, group in table.groupby("peclet", sort=True):
        sph_rows = group[group["solver"] == "sph"]
        for _, s in sph_rows.iterrows():
            for solver, grid in group[group["solver"] != "sph"].groupby("solver"):
                equal = grid[grid["unknowns"] == s["unknowns"]]
                timed = grid.iloc[(grid["wall_s"] - s["wall_s"]).abs().argsort()[:1]]
                row = {"peclet": pe, "method": s["method"], "sph_l2_rel": s["l2_rel"]}
                row["contrast"] = s.get("contrast", math.nan)
                row["eulerian"] = solver
                row["equal_unknowns_l2_rel"] = (
                    float(equal["l2_rel"].iloc[0]) if len(equal) else math.nan
                )
                row["equal_time_nx"] = int(timed["nx"].iloc[0]) if len(timed) else -1
                row["equal_time_l2_rel"] = (
                    float(timed["l2_rel"].iloc[0]) if len(timed) else math.nan
                )
                out.append(row)
    frame = pd.DataFrame(out)
    if len(frame):
        frame["ratio_equal_unknowns"] = frame["equal_unknowns_l2_rel"] / frame["sph_l2_rel"]
        frame["ratio_equal_time"] = frame["equal_time_l2_rel"] / frame["sph_l2_rel"]
    return frame


@dataclass(frozen=True)
class PecletFinding:
    """At one Péclet number: an SPH method's error, and an Eulerian solver's at equal
    unknowns and at (nearly) equal wall time, with that solve's nx."""

    peclet: float
    method: str
    sph: float
    eulerian: str
    equal_unknowns: float
    equal_time_nx: int
    equal_time: float
    contrast: float  # (max - min) / max |u| of the reference at t_end


def findings(verdicts_table: pd.DataFrame) -> list[PecletFinding]:
    """A finding per row of :func:`verdicts`, in Péclet order."""
    return [
        PecletFinding(
            float(r["peclet"]),
            str(r["method"]),
            float(r["sph_l2_rel"]),
            str(r["eulerian"]),
            float(r["equal_unknowns_l2_rel"]),
            int(r["equal_time_nx"]),
            float(r["equal_time_l2_rel"]),
            float(r.get("contrast", math.nan)),
        )
        for _, r in verdicts_table.iterrows()
    ]
