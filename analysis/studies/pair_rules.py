"""The pair conductivity rules on a conductivity of T (the config's ``nonlinear:``).

Two problems with exact solutions, k = 1 + beta T:

* ``slab``: the steady slab 0 < x < 1, T(0) = 0, T(1) = 1, against the Kirchhoff
  transform's closed form (``reference.kirchhoff``): phi = T + beta T^2 / 2 is linear in x;
* ``manufactured``: T = 1 + a sin(pi x) e^-t on 0 < x < 1 with T = 1 at both ends,
  rho C = 1 + c T and the source that makes it exact,

      s = rho C T_t - k'(T) T_x^2 - k T_xx
        = -(1 + c T) a S - beta (a pi C)^2 + (1 + beta T) a pi^2 S,

  S = sin(pi x) e^-t, C = cos(pi x) e^-t, compared at t_end.

Every operator x ``pair_conductivity`` rule x beta x nx of the settings is run
(:func:`study`); :func:`orders` fits each line's order and takes its bias (the mean signed
error at the finest nx: the rule's systematic offset of the profile); :func:`findings`
states per problem each rule's largest error and its order range, and which rule to use.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
import pandas as pd

import reference
import sph

COLUMNS = [
    "problem",
    "operator",
    "pair_conductivity",
    "beta",
    "nx",
    "status",
    "max_error",
    "mean_error",
    "iterations",
    "steps",
    "wall_s",
]
AMPLITUDE = 0.5  # a of the manufactured solution
ROUND_OFF = 1e-12  # a max error below this is round-off: no order to fit


def slab_spec(beta: float) -> dict[str, Any]:
    """The steady slab of the module docstring."""
    return dict(
        dim=1,
        domain=[[0.0, 1.0]],
        conductivity=f"1 + {beta:g}*T",
        initial=0.0,
        boundary={"x-": {"type": "dirichlet", "value": 0}, "x+": {"type": "dirichlet", "value": 1}},
        t_end="steady",
    )


def manufactured_spec(beta: float, capacity: float, t_end: float) -> dict[str, Any]:
    """The manufactured transient of the module docstring."""
    a = AMPLITUDE
    T = f"(1 + {a:g}*sin(pi*x)*exp(-t))"
    S, C = "sin(pi*x)*exp(-t)", "cos(pi*x)*exp(-t)"
    source = (
        f"-(1 + {capacity:g}*{T})*{a:g}*{S} - {beta:g}*({a:g}*pi*{C})**2"
        f" + (1 + {beta:g}*{T})*{a:g}*pi**2*{S}"
    )
    return dict(
        dim=1,
        domain=[[0.0, 1.0]],
        conductivity=f"1 + {beta:g}*T",
        heat_capacity=f"1 + {capacity:g}*T",
        initial=f"1 + {a:g}*sin(pi*x)",
        source=source,
        boundary={"default": {"type": "dirichlet", "value": 1}},
        t_end=t_end,
    )


def manufactured_exact(x: np.ndarray, t: float) -> np.ndarray:
    return 1 + AMPLITUDE * np.sin(np.pi * x) * np.exp(-t)


def _row(problem: str, method: Mapping, beta: float, nx: int, run) -> dict[str, Any]:
    started = time.perf_counter()
    result, error = run()
    ok = result.status == "ok"
    return {
        "problem": problem,
        "operator": method["operator"],
        "pair_conductivity": method["pair_conductivity"],
        "beta": beta,
        "nx": nx,
        "status": result.status,
        "max_error": float(np.abs(error).max()) if ok else math.nan,
        "mean_error": float(error.mean()) if ok else math.nan,
        "iterations": result.meta.get("iterations", math.nan),
        "steps": result.meta.get("steps", math.nan),
        "wall_s": time.perf_counter() - started,
    }


def study(settings: Mapping) -> pd.DataFrame:
    """A row per problem x operator x rule x beta x nx (``settings``: ``operators``,
    ``pair_conductivity``, ``slab: {beta, nx}``, ``manufactured: {beta, nx,
    heat_capacity, t_end, integrator}``): the max and mean signed error against the exact
    solution, Newton's iterations (steady) or the steps, and the wall time."""
    rows = []
    for operator in settings["operators"]:
        for rule in settings["pair_conductivity"]:
            method = {"operator": operator, "pair_conductivity": rule}
            slab = settings["slab"]
            for beta in slab["beta"]:
                spec = slab_spec(beta)
                for nx in slab["nx"]:

                    def steady(spec=spec, nx=nx):
                        result = sph.run({**spec, "nx": nx, **method})
                        if not result.ok:
                            return result, None
                        exact = reference.solve(spec, result.x, None, "kirchhoff").u[0]
                        return result, result.u - exact

                    rows.append(_row("slab", method, beta, nx, steady))
            posed = settings["manufactured"]
            for beta in posed["beta"]:
                spec = manufactured_spec(beta, posed["heat_capacity"], posed["t_end"])
                for nx in posed["nx"]:

                    def transient(spec=spec, nx=nx):
                        run = {**spec, "nx": nx, "integrator": posed["integrator"], **method}
                        result = sph.run(run)
                        if not result.ok:
                            return result, None
                        return result, result.u - manufactured_exact(result.x[:, 0], spec["t_end"])

                    rows.append(_row("manufactured", method, beta, nx, transient))
    return pd.DataFrame(rows, columns=COLUMNS)


def _order(nx: np.ndarray, errors: np.ndarray) -> float:
    """The least-squares slope of -log error against log nx (nan below two points or
    with an error at round-off, where there is no order to fit)."""
    keep = np.isfinite(errors) & (errors > ROUND_OFF)
    if keep.sum() < 2:
        return math.nan
    return float(-np.polyfit(np.log(nx[keep]), np.log(errors[keep]), 1)[0])


def orders(table: pd.DataFrame) -> pd.DataFrame:
    """Per problem x operator x rule x beta: the max error at each nx, the fitted order,
    the bias (mean signed error at the finest ok nx) and the most Newton iterations."""
    out = []
    keys = ["problem", "operator", "pair_conductivity", "beta"]
    for key, group in table.groupby(keys, sort=False):
        ok = group[group["status"] == "ok"].sort_values("nx")
        row = dict(zip(keys, key))
        for _, r in group.iterrows():
            row[f"max_error@nx={int(r['nx'])}"] = r["max_error"]
        row["order"] = _order(ok["nx"].to_numpy(float), ok["max_error"].to_numpy(float))
        row["finest_nx"] = int(ok["nx"].max()) if len(ok) else -1
        row["error_at_finest"] = float(ok["max_error"].iloc[-1]) if len(ok) else math.nan
        row["bias_at_finest"] = float(ok["mean_error"].iloc[-1]) if len(ok) else math.nan
        row["newton_max"] = float(pd.to_numeric(ok["iterations"], errors="coerce").max())
        row["not ok"] = ", ".join(sorted(set(group.loc[group["status"] != "ok", "status"])))
        out.append(row)
    return pd.DataFrame(out)


@dataclass(frozen=True)
class RuleOnProblem:
    """One rule on one problem, over the operators and betas: its largest error at the
    finest nx, the range of its fitted orders (nan where it is exact to round-off), its
    largest |bias| and the most Newton iterations (steady; nan for the transient)."""

    problem: str
    rule: str
    largest_error: float
    finest_nx: int
    orders: tuple[float, float]
    largest_bias: float
    newton_max: float
    failed: int


@dataclass(frozen=True)
class RuleChoice:
    """For one operator, the rule whose largest error at the finest nx over every problem
    and beta is the smallest, that error, the default rule's and the largest of any
    rule's."""

    operator: str
    best: str
    best_error: float
    default_error: float
    worst_error: float


@dataclass(frozen=True)
class PairRuleFindings:
    """Per problem and rule what :func:`orders` says, and per operator the rule to use."""

    rules: tuple[RuleOnProblem, ...]
    choices: tuple[RuleChoice, ...]
    default: str


DEFAULT_RULE = "harmonic"


def _largest(values: pd.Series) -> float:
    values = pd.to_numeric(values, errors="coerce").dropna()
    return float(values.max()) if len(values) else math.nan


def findings(table: pd.DataFrame) -> PairRuleFindings | None:
    """The findings of a table of :func:`orders` (None when empty)."""
    if table.empty:
        return None
    rules = []
    for (problem, rule), group in table.groupby(["problem", "pair_conductivity"], sort=False):
        order = pd.to_numeric(group["order"], errors="coerce").dropna()
        rules.append(
            RuleOnProblem(
                str(problem),
                str(rule),
                _largest(group["error_at_finest"]),
                int(group["finest_nx"].max()),
                (float(order.min()), float(order.max())) if len(order) else (math.nan, math.nan),
                _largest(pd.to_numeric(group["bias_at_finest"], errors="coerce").abs()),
                _largest(group["newton_max"]),
                int(group["not ok"].astype(object).fillna("").astype(str).ne("").sum()),
            )
        )
    choices = []
    for operator, group in table.groupby("operator", sort=False):
        worst = group.groupby("pair_conductivity", sort=False)["error_at_finest"].max()
        best = str(worst.idxmin())
        choices.append(
            RuleChoice(
                str(operator),
                best,
                float(worst[best]),
                float(worst.get(DEFAULT_RULE, math.nan)),
                float(worst.max()),
            )
        )
    return PairRuleFindings(tuple(rules), tuple(choices), DEFAULT_RULE)
