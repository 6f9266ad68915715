"""Claim 7's evidence: the error near the wall of SPH and of finite elements on one domain.

For a problem on a shape with an exact solution (reference ``analytic``), every SPH
configuration at every nx, and P1 and P2 finite elements (``reference.fem`` on a gmsh
mesh) at every n, give a row (:func:`measure`): the unknowns N (particles; degrees of
freedom), the wall time of the solve (``sph.run`` after a first run that compiles;
``reference.solve``, meshing included; neither with process start-up), the equivalent spacing s = (|domain| / N)^(1/dim), and the
largest |u - exact| at the final time over the method's own nodes (the particles; the
mesh vertices, where P1 and P2 hold their values) within ``band`` s of the wall
(``wall_error``) and beyond (``interior_error``).

:func:`compare` sets one SPH configuration against each element at equal unknowns and at
equal wall time: the element's error at the SPH run's N (or wall time) by piecewise linear
interpolation in log-log, extended along the end segments beyond its range.
:func:`comparison` gives the report's table: a row per SPH configuration at its finest nx
beside each element at equal unknowns and at equal wall time, best wall error first.
"""

from __future__ import annotations

import time
from typing import Mapping, Sequence

import numpy as np
import pandas as pd

import reference
import sph
from analysis.measure.keys import problem_part

COLUMNS = [
    "method",
    "operator",
    "ghosts",
    "particles",
    "nx",
    "order",
    "n",
    "status",
    "unknowns",
    "wall_s",
    "spacing",
    "band",
    "wall_error",
    "interior_error",
]


def _errors(shape, points, error, spacing, band) -> tuple[float, float]:
    near = -shape.sdf(points) <= band * spacing
    return tuple(float(error[part].max()) if part.any() else np.nan for part in (near, ~near))


def measure(
    spec: Mapping,
    nx: Sequence[int],
    configs: Sequence[Mapping],
    fem_orders: Sequence[int],
    fem_n: Sequence[int],
    band: float = 2.0,
) -> pd.DataFrame:
    """The rows of the module docstring for the problem ``spec`` (a run spec without nx)."""
    problem = sph.parse_spec({**spec, "nx": nx[0]}).problem
    shape, dim = problem.shape, problem.dim
    only_problem = problem_part(spec)
    rows = []
    for config in configs:
        sph.run({**spec, **config, "nx": nx[0]})  # numba compiles here, not in a timed run
        for n in nx:
            result = sph.run({**spec, **config, "nx": n})
            row = {
                "method": "sph",
                "nx": n,
                "status": result.status,
                "band": band,
                "unknowns": len(result.x),
                "wall_s": result.meta["wall_s"],
                **config,
            }
            if result.status == "ok":
                exact = reference.solve(only_problem, result.x, [result.times[-1]], "analytic").u[0]
                row["spacing"] = (shape.measure / len(result.x)) ** (1 / dim)
                row["wall_error"], row["interior_error"] = _errors(
                    shape, result.x, np.abs(result.u - exact), row["spacing"], band
                )
            rows.append(row)
    from reference.meshing import mesh_shape

    for order in fem_orders:
        for n in fem_n:
            vertices = mesh_shape(shape, float(problem.lengths[0] / n), order).p.T
            started = time.perf_counter()
            sol = reference.solve(only_problem, vertices, None, "fem", n=n, order=order)
            wall_s = time.perf_counter() - started
            exact = reference.solve(only_problem, vertices, [sol.times[-1]], "analytic").u[0]
            spacing = (shape.measure / sol.meta["dofs"]) ** (1 / dim)
            wall, interior = _errors(shape, vertices, np.abs(sol.u[-1] - exact), spacing, band)
            rows.append(
                {
                    "method": f"fem_p{order}",
                    "order": order,
                    "n": n,
                    "status": "ok",
                    "unknowns": sol.meta["dofs"],
                    "wall_s": wall_s,
                    "spacing": spacing,
                    "band": band,
                    "wall_error": wall,
                    "interior_error": interior,
                }
            )
    return pd.DataFrame(rows).reindex(columns=COLUMNS)


def loglog(x: np.ndarray, xs: np.ndarray, ys: np.ndarray) -> np.ndarray:
    """y at x on the piecewise linear log-log curve through (xs, ys) (xs increasing),
    extended along its end segments."""
    lx, lxs, lys = np.log(x), np.log(xs), np.log(ys)
    inner = np.interp(lx, lxs, lys)
    low = lys[0] + (lx - lxs[0]) * (lys[1] - lys[0]) / (lxs[1] - lxs[0])
    high = lys[-1] + (lx - lxs[-1]) * (lys[-1] - lys[-2]) / (lxs[-1] - lxs[-2])
    return np.exp(np.where(lx < lxs[0], low, np.where(lx > lxs[-1], high, inner)))


def compare(sph_rows: pd.DataFrame, fem_rows: pd.DataFrame) -> pd.DataFrame:
    """For each SPH row, each element's wall error at equal unknowns and at equal wall time
    (``<method>_at_unknowns``, ``<method>_at_time``) and the ratios SPH / element."""
    out = sph_rows[["nx", "unknowns", "wall_s", "wall_error"]].reset_index(drop=True).copy()
    for method, rows in fem_rows.groupby("method"):
        for axis, name in (("unknowns", "at_unknowns"), ("wall_s", "at_time")):
            curve = rows.sort_values(axis)
            value = loglog(
                out[axis].to_numpy(float),
                curve[axis].to_numpy(float),
                curve["wall_error"].to_numpy(float),
            )
            out[f"{method}_{name}"] = value
            out[f"ratio_{method}_{name}"] = out["wall_error"] / value
    return out


CONFIG = ("operator", "ghosts", "particles")


def comparison(table: pd.DataFrame) -> pd.DataFrame:
    """A row per SPH configuration (operator, ghosts, particles) at its finest ok nx: its
    unknowns, wall time, wall and interior errors, and per element the wall error at equal
    unknowns and at equal time with the ratio SPH / element (:func:`compare`); the lowest
    wall error first. Empty without SPH rows or without an element."""
    sph_rows = table[(table["method"] == "sph") & (table["status"] == "ok")]
    sph_rows = sph_rows[np.isfinite(pd.to_numeric(sph_rows["wall_error"], errors="coerce"))]
    fem_rows = table[table["method"].astype(str).str.startswith("fem")]
    if sph_rows.empty or fem_rows.empty:
        return pd.DataFrame()
    rows = []
    for key, runs in sph_rows.groupby(list(CONFIG), sort=False):
        finest = runs.loc[[runs["nx"].astype(float).idxmax()]]
        compared = compare(finest, fem_rows).iloc[0]
        rows.append(
            {
                **dict(zip(CONFIG, key)),
                "nx": float(finest["nx"].iloc[0]),
                "unknowns": float(finest["unknowns"].iloc[0]),
                "wall_s": float(finest["wall_s"].iloc[0]),
                "wall_error": float(finest["wall_error"].iloc[0]),
                "interior_error": float(
                    pd.to_numeric(finest.get("interior_error"), errors="coerce").iloc[0]
                )
                if "interior_error" in finest
                else np.nan,
                **{k: float(v) for k, v in compared.items() if k.startswith(("fem", "ratio"))},
            }
        )
    return pd.DataFrame(rows).sort_values("wall_error", kind="stable").reset_index(drop=True)
