"""The per-study table ``results/tables/<study>.csv``: a row per run (docs/workflow-config.md).

Columns: ``study``, ``run_id``, ``status``, ``n_particles``, the error norms against the
study's reference at the particle positions, at the final time (``l1``, ``l2``, ``linf``,
``l2_rel``) and their maxima over the stored times (``*_tmax``); with ``also_against`` the
same norms against further references (``l2_rel_vs_fd`` ...); with ``semidiscrete`` the
norms against the exact solution of the run's own ODE (``l2_rel_semi`` ..., the pure time
error); the heat balance (``heat_drift`` = (Q(t_end) - Q(0)) / |Q(0)| with Q = sum V rho C u,
``heat_error`` = Q(t_end) / Q_ref(t_end) - 1); the maximum principle (``mp_violations``,
``mp_undershoot``, see :func:`maximum_principle`); for particles carried by a flow
(``velocity``) the norms are taken at their positions at each stored time, and
``disorder_sum`` and ``disorder_moment`` are the largest |sum_j V_j W_ij - 1| and
|sum_j V_j (x_j - x_i) W_ij| / h at the final time (``sph.motion.disorder``; NaN at rest);
the run's ``dt_used``, ``dt_limit``,
``n_steps``, ``t_final``, ``n_ghosts``, ``n_pairs``, ``wall_s``, ``message``; then every spec key (nested
values as JSON).
"""

from __future__ import annotations

import functools
import json
import logging
import time
from pathlib import Path
from typing import Iterable, Mapping

import numpy as np
import pandas as pd

import sph
from analysis.measure import references
from analysis.measure.keys import SPEC_KEYS, problem_part
from analysis.measure.norms import NORMS, heat, norms_over_time
from sph.problem.spec import Problem

log = logging.getLogger(__name__)

# The result columns of a study table, defined here only: a column is a result (never a
# method setting) when it is one of these or starts with RESULT_PREFIXES.
LEAD_COLUMNS = ["study", "run_id", "status", "n_particles", "n_ghosts", "n_pairs"]
META_COLUMNS = ["dt_used", "dt_limit", "n_steps", "t_final", "wall_s", "message"]
RESULT_PREFIXES = tuple(NORMS) + ("heat_", "mp_", "disorder_")
DISORDER_COLUMNS = ["disorder_sum", "disorder_moment"]  # moving particles (disorder)
PRINCIPLE_COLUMNS = ["mp_violations", "mp_undershoot"]  # the maximum principle (maximum_principle)
MP_TOL = 1e-12  # of the range: round-off is not a violation
HEAT_FLOOR = 1e-9  # a net heat below this share of sum V rho C |u0| has no relative drift
RESULT_COLUMNS = frozenset(LEAD_COLUMNS + META_COLUMNS + ["description"])
# What the report shows of a table, where present.
SUMMARY_COLUMNS = [
    "run_id",
    "status",
    "n_particles",
    "l1",
    "l2",
    "linf",
    "l2_rel",
    "l2_rel_tmax",
    "l2_rel_vs_fd",
    "l2_rel_semi",
    "heat_drift",
    "heat_error",
    "dt_used",
    "dt_limit",
    "n_steps",
    "wall_s",
]


def is_result(column: str) -> bool:
    """True for a column that a run produced, False for one of its settings."""
    return column in RESULT_COLUMNS or column.startswith(RESULT_PREFIXES)


def norm_columns(suffix: str = "") -> list[str]:
    return [f"{n}{suffix}" for n in NORMS] + [f"{n}_tmax{suffix}" for n in NORMS]


def table_columns(study: Mapping) -> list[str]:
    """Every column the table of ``study`` (schema defaults filled in) will have."""
    suffixes = [""] + [f"_vs_{m}" for m in study["also_against"]]
    suffixes += ["_semi"] if study["semidiscrete"] else []
    norms = [c for suffix in suffixes for c in norm_columns(suffix)]
    return (
        LEAD_COLUMNS
        + norms
        + ["heat_drift", "heat_error"]
        + PRINCIPLE_COLUMNS
        + DISORDER_COLUMNS
        + META_COLUMNS
        + list(SPEC_KEYS)
    )


def _cell(value):
    """A spec value as a table cell: scalars as they are, containers as JSON."""
    if isinstance(value, (dict, list, tuple)):
        return json.dumps(value, sort_keys=True)
    return value


def _nan_norms(suffix: str = "") -> dict:
    return {c: float("nan") for c in norm_columns(suffix)}


def run_row(
    result: sph.Result,
    study: str,
    run_id: str,
    settings: Mapping,
    cache_dir: str | Path | None = None,
) -> dict:
    """The table row of one run; ``settings`` are the study's reference keys, schema
    defaults filled in (``reference``, ``reference_options``, ``also_against``,
    ``also_options``, ``semidiscrete``)."""
    meta = result.meta
    spec = meta.get("spec", {})
    row = {
        "study": study,
        "run_id": run_id,
        "status": result.status,
        "n_particles": meta.get("n_particles", len(result.u)),
        "n_ghosts": meta.get("n_ghosts"),
        "n_pairs": meta.get("n_pairs"),
    }
    has_data = len(result.u) > 0 and len(result.times) > 0
    reference_name = settings["reference"]
    options = settings["reference_options"]
    problem = problem_part(spec)
    final_ref = None
    if has_data:
        ref = _reference(result, problem, reference_name, options, cache_dir)
        final_ref = ref[-1]
        row.update(norms_over_time(result.snapshots, ref, result.volume, final=result.u))
    else:
        row.update(_nan_norms())
    for extra in settings["also_against"]:
        if has_data:
            ref_x = _reference(
                result, problem, extra, settings["also_options"].get(extra, {}), cache_dir
            )
            row.update(
                {
                    f"{k}_vs_{extra}": v
                    for k, v in norms_over_time(
                        result.snapshots, ref_x, result.volume, final=result.u
                    ).items()
                }
            )
        else:
            row.update(_nan_norms(f"_vs_{extra}"))
    if settings["semidiscrete"]:
        if has_data:
            exact, x = references.semidiscrete(spec, result.times)
            if not np.allclose(x, result.x):
                raise ValueError(f"{study}/{run_id}: semi-discrete particles differ from the run's")
            row.update(
                {
                    f"{k}_semi": v
                    for k, v in norms_over_time(
                        result.snapshots, exact, result.volume, final=result.u
                    ).items()
                }
            )
        else:
            row.update(_nan_norms("_semi"))
    parsed = _parsed(json.dumps(problem, sort_keys=True)) if len(result.u) else None
    row.update(heat_balance(result, parsed, final_ref))
    row.update(maximum_principle(result, parsed))
    row.update(disorder(result))
    row.update(
        {
            "dt_used": meta.get("dt"),
            "dt_limit": meta.get("dt_limit"),
            "n_steps": meta.get("steps"),
            "t_final": meta.get("t_end"),
            "wall_s": meta.get("wall_s"),
            "message": meta.get("message", ""),
        }
    )
    for key, value in spec.items():
        row[key] = _cell(value)
    return row


def _reference(
    result: sph.Result, problem: Mapping, method: str, options: Mapping, cache_dir
) -> np.ndarray:
    """The reference at the particles at each stored time: where they stood then, for
    particles carried by a flow."""
    if result.positions is None:
        return references.at_particles(problem, result.x, result.times, method, options, cache_dir)
    return references.along_paths(problem, result.positions, result.times, method, options)


def disorder(result: sph.Result) -> dict:
    """The disorder of moving particles at the final time (module docstring); NaN at rest
    and for a run that did not reach it."""
    measured = result.meta.get("disorder") or {}
    reached = lambda name: name in measured and len(measured[name]) == len(result.times) > 0
    last = lambda name: measured[name][-1] if reached(name) else float("nan")
    return {"disorder_sum": last("sum_max"), "disorder_moment": last("moment_max")}


@functools.lru_cache(maxsize=16)
def _parsed(problem: str) -> Problem:
    """The Problem of a run's problem keys (as JSON) for the heat balance and the maximum
    principle: parsed once for every run of a study that shares them (a shape's walls are
    sampled at each parse)."""
    return sph.parse_problem(json.loads(problem))


def heat_balance(result: sph.Result, problem: Problem | None, final_ref: np.ndarray | None) -> dict:
    """Relative change of the heat content over the run, and its error at t_end;
    ``problem`` is the run's (``sph.parse_spec(spec).problem``)."""
    out = {"heat_drift": float("nan"), "heat_error": float("nan")}
    if problem is None or len(result.u) == 0 or not np.all(np.isfinite(result.u)):
        return out
    rho_c = getattr(result, "rho_c", None)  # the solver's, cut cells averaged
    if rho_c is None:
        _k, rho, C = problem.material(result.x)
        rho_c = rho * C
    weight = rho_c
    if result.positions is not None:  # the solver weighed the heat where the particles stood
        q0, q1 = result.meta["heat_initial"], result.meta["heat"][-1]
        if not abs(q0) > HEAT_FLOOR * result.meta.get("heat_scale", abs(q0)):
            q0 = 0.0  # a field of no net heat (a mode): no relative drift to state
    else:
        q0 = heat(problem.initial_values(result.x), result.volume, weight)
        q1 = heat(result.u, result.volume, weight)
    if q0 != 0:
        out["heat_drift"] = (q1 - q0) / abs(q0)
    if final_ref is not None:
        qr = heat(final_ref, result.volume, weight)
        if qr != 0:
            out["heat_error"] = q1 / qr - 1.0
    return out


def maximum_principle(result: sph.Result, problem: Problem | None) -> dict:
    """The maximum principle of a run without a source whose walls hold constant values or
    wrap round: every stored value lies in [lo, hi], the least and largest of the initial
    values and the wall values. ``mp_violations`` counts the stored values (particles x
    times) outside by more than MP_TOL of hi - lo, ``mp_undershoot`` is the largest
    excursion over hi - lo (0 when none). NaN where the principle does not bound u this way
    (a source, a flux or convective wall, a wall value that varies), or without data.
    ``problem`` is the run's (``sph.parse_spec(spec).problem``)."""
    out = {"mp_violations": float("nan"), "mp_undershoot": float("nan")}
    if problem is None or len(result.u) == 0 or not np.all(np.isfinite(result.snapshots)):
        return out
    if problem.source is not None:
        return out
    u0 = problem.initial_values(result.x)
    values = [u0.min(), u0.max()] if result.positions is None else result.meta["initial_range"]
    for _name, _side, condition in problem.parts():
        if condition.periodic:
            continue
        datum = condition.datum if condition.fixes_value else None
        if datum is None or datum.constant is None:
            return out
        values.append(datum.constant)
    lo, hi = min(values), max(values)
    span = hi - lo if hi > lo else max(abs(hi), 1.0)
    excess = np.maximum(lo - result.snapshots, result.snapshots - hi) / span
    out["mp_violations"] = int((excess > MP_TOL).sum())
    out["mp_undershoot"] = float(max(excess.max(), 0.0))
    return out


def build_table(
    study: str,
    run_paths: Iterable[str | Path],
    settings: Mapping,
    cache_dir: str | Path | None = None,
) -> pd.DataFrame:
    """The study table from its run files (run id = file stem)."""
    rows = []
    for path in run_paths:
        path = Path(path)
        started = time.perf_counter()
        result = sph.Result.load(path)
        row = run_row(result, study, path.stem, settings, cache_dir)
        rows.append(row)
        log.info(
            "%s/%s: %s, l2_rel %.3e (%.2f s)",
            study,
            path.stem,
            row["status"],
            row.get("l2_rel", float("nan")),
            time.perf_counter() - started,
        )
    frame = pd.DataFrame(rows)
    lead = [c for c in LEAD_COLUMNS if c in frame]
    norms = [c for c in frame.columns if c.startswith(RESULT_PREFIXES)]
    meta = [c for c in META_COLUMNS if c in frame]
    rest = [c for c in frame.columns if c not in lead + norms + meta]
    return frame[lead + norms + meta + rest]


def write_table(frame: pd.DataFrame, path: str | Path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    frame.to_csv(path, index=False, float_format="%.10g")
    return path


def read_table(path: str | Path) -> pd.DataFrame:
    return pd.read_csv(path, keep_default_na=True)
