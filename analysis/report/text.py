"""The report's words: the problem set-up (domains, boundaries, materials), what a column
or a plot measures, the runs by status, the notes of a convergence table, the assumptions
the paper leaves open, table cells as text, and the command that rebuilds an output. Plain
text: the templates escape it.
"""

from __future__ import annotations

import json
import math
import re
from typing import Mapping, Sequence

import pandas as pd

from sph.problem.conditions import parse_condition
from sph.problem.errors import SpecError

# docs/run-spec.md, Statuses
STATUS_ORDER = ("ok", "dt_above_limit", "diverged", "operator_unstable", "failed")
STATUS_GLOSSARY = {
    "ok": "the run reached the final time.",
    "dt_above_limit": "the step exceeds the integrator's stability limit: nothing was "
    "integrated (its norms are empty); the message gives the step and the limit.",
    "diverged": "during the run the solution became non-finite or exceeded 10 times the bound "
    "of the maximum principle; stepping stopped at the step the message names.",
    "operator_unstable": "the assembled operator has an eigenvalue with a positive real part "
    "(a mode that grows); the run was carried out anyway.",
    "failed": "the solver refused the run for its particles (e.g. the corrected operator with "
    "too few neighbours in the kernel support) or, in the workflow, for its size "
    "(memory, max_steps); the reason, starting with the key, is in the message.",
}

# docs/workflow-config.md, Outputs
COLUMN_GLOSSARY = (
    (
        "n_particles, n_ghosts, n_pairs",
        "the real particles, the ghost (or phantom) particles "
        "beyond the walls, and the neighbour pairs of the operator; n_pairs / n_particles is the "
        "number of neighbours per particle",
    ),
    (
        "l1, l2, linf",
        "volume-weighted norms of the error e = u_SPH - u_ref at the particles at "
        "t_end: l1 = sum V|e|, l2 = sqrt(sum V e^2), linf = max|e|",
    ),
    (
        "l2_rel",
        "l2(e) / l2(u_ref), the relative error at t_end (1 means an error as large as the "
        "solution)",
    ),
    ("*_tmax", "the same norm, its largest value over the stored times (l2_rel_tmax, ...)"),
    (
        "*_vs_fd, *_vs_fem, *_vs_analytic",
        "the norms against a further reference (also_against): "
        "finite differences, finite elements, the exact solution",
    ),
    (
        "*_semi",
        "the norms against the exact solution of the run's own ODE system du/dt = A u + b "
        "(by expm_multiply): the time-integration error alone",
    ),
    (
        "heat_drift",
        "(Q(t_end) - Q(0)) / |Q(0)|, Q = sum V rho C u: the relative change of the heat "
        "content over the run (0 for a conservative scheme with insulated walls)",
    ),
    (
        "heat_error",
        "Q(t_end) / Q_ref(t_end) - 1: the heat content against the reference's; "
        "negative when the run lost too much heat",
    ),
    (
        "disorder_sum, disorder_moment",
        "particles carried by a flow, at t_end: the largest |sum_j V_j W_ij - 1| and "
        "|sum_j V_j (x_j - x_i) W_ij| / h over the particles (on a lattice about 2e-4 "
        "and 0)",
    ),
    (
        "dt_used, dt_limit, n_steps",
        "the step taken, the integrator's stability limit, the number of steps",
    ),
    ("t_final, wall_s", "the time reached, the run's wall time in seconds"),
    (
        "<norm>@nx=<v>, <norm>@dt=<v>",
        "in a convergence table: the error of the run at that "
        "resolution or step (– when the run is not ok)",
    ),
    ("n_fitted", "the ok runs the orders are fitted on"),
    (
        "order_<norm>",
        "the observed order p of e ~ s^p, least squares on log-log over every ok run, "
        "s = 1/nx (or the step); p = 2 is second order, p near 0 an error that does not fall",
    ),
    (
        "order_last_<norm>",
        "the order between the two finest points only: shows a plateau the overall "
        "fit averages away",
    ),
)

PACKAGES = ("sph-diffusion", "numpy", "numba", "scipy", "py-pde", "scikit-fem", "snakemake")

REFERENCES = {
    "analytic": "the exact (Fourier-series) solution",
    "fd": "finite differences (py-pde)",
    "fem": "finite elements (scikit-fem)",
    "exact": "the exact solution in closed form",
    "pulse": "the Gaussian pulse in its flow, in closed form",
    "kirchhoff": "the steady slab of a conductivity of T, in closed form (Kirchhoff transform)",
    "stefan": "the melting or freezing half-line, in closed form (Neumann's similarity solution)",
}


def rebuild_command(targets: Sequence[str], user_configfiles: Sequence[str] = ()) -> str:
    """The command that remakes ``targets`` (``--configfile`` after the targets: it takes
    several files)."""
    parts = ["snakemake -c2", *map(str, targets)]
    if user_configfiles:
        parts += ["--configfile", *map(str, user_configfiles)]
    return " ".join(parts)


# -- cells and tables ---------------------------------------------------------------------


def cell_text(value, float_format: str = "{:.4g}") -> str:
    """A table cell: NaN as –, whole floats as integers, others by ``float_format``."""
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, float) or hasattr(value, "dtype"):
        try:
            v = float(value)
        except (TypeError, ValueError):
            return str(value)
        if math.isnan(v):
            return "–"
        if v.is_integer() and abs(v) < 1e7:
            return str(int(v))
        return float_format.format(v)
    if isinstance(value, int):
        return str(value)
    if value is None:
        return "–"
    return str(value)


def numeric(value) -> bool:
    return (
        isinstance(value, (int, float)) and not isinstance(value, bool) or hasattr(value, "dtype")
    )


def status_counts(table: pd.DataFrame) -> str:
    """'12 ok, 3 operator_unstable': the runs by status, in the order of docs/run-spec.md."""
    counts = table["status"].astype(str).value_counts()
    order = [s for s in STATUS_ORDER if s in counts] + sorted(
        s for s in counts.index if s not in STATUS_ORDER
    )
    return ", ".join(f"{int(counts[s])} {s}" for s in order)


# -- problems as text -----------------------------------------------------------------------

SIDES = ("x-", "x+", "y-", "y+", "z-", "z+")


def condition_text(condition: Mapping | None) -> str:
    """A boundary condition as an equation: 'u = 0', '-k du/dn = 0 (insulated)' (each
    condition class describes itself, ``sph.problem.conditions``)."""
    try:
        return parse_condition("boundary", condition, 3).describe()
    except SpecError:
        return str(condition)


def boundary_text(boundary: Mapping | None, dim: int | None, domain=None) -> str:
    """'x-, x+: u = 0; y-, y+: -k du/dn = 0 (insulated)'; 'every side: u = 0'. On a shape
    (``domain`` a mapping), the parts its boundary names, then 'every other part'."""
    if not isinstance(boundary, Mapping):
        return str(boundary)
    if isinstance(domain, Mapping) and "box" not in domain:
        named = [(part, condition_text(c)) for part, c in boundary.items() if part != "default"]
        if "default" in boundary:
            named.append(
                ("every other part" if named else "every part", condition_text(boundary["default"]))
            )
        return "; ".join(f"{part}: {text}" for part, text in named) or "–"
    sides = SIDES[: 2 * int(dim)] if dim else tuple(s for s in SIDES if s in boundary)
    default = boundary.get("default")
    groups: dict[str, list[str]] = {}
    for side in sides:
        condition = boundary.get(side, default)
        groups.setdefault(
            condition_text(condition) if condition is not None else "no condition", []
        ).append(side)
    if len(groups) == 1:
        return f"every side: {next(iter(groups))}"
    return "; ".join(f"{', '.join(s)}: {text}" for text, s in groups.items())


def _point_text(point) -> str:
    return "(" + ", ".join(f"{float(v):g}" for v in point) + ")"


def domain_text(domain) -> str:
    """'[0, 1] x [0, 2]'; a shape in words: 'disk, centre (0, 0), radius 1', 'union of
    ([0, 1] x [0, 1]) and (...)' (docs/run-spec.md, Domains)."""
    if isinstance(domain, Mapping) and len(domain) == 1:
        ((kind, spec),) = domain.items()
        try:
            if kind == "box":
                return domain_text(spec)
            if kind in ("disk", "sphere"):
                return f"{kind}, centre {_point_text(spec['center'])}, radius {float(spec['radius']):g}"
            if kind == "annulus":
                return (
                    f"annulus, centre {_point_text(spec['center'])}, radii "
                    f"{float(spec['inner']):g} to {float(spec['outer']):g}"
                )
            if kind == "cylinder":
                return (
                    f"cylinder along {spec.get('axis', 'z')}, centre {_point_text(spec['center'])}, "
                    f"radius {float(spec['radius']):g}, length {float(spec['length']):g}"
                )
            if kind == "polygon":
                holes = len(spec.get("holes") or [])
                return (
                    f"polygon of {len(spec['vertices'])} vertices "
                    + " ".join(map(_point_text, spec["vertices"]))
                    + (f", {holes} hole{'s' if holes > 1 else ''}" if holes else "")
                )
            if kind == "union":
                return "union of " + " and ".join(f"({domain_text(d)})" for d in spec)
            if kind == "difference":
                return f"({domain_text(spec[0])}) minus ({domain_text(spec[1])})"
        except (KeyError, TypeError, ValueError, IndexError):
            pass
        return str(domain)
    try:
        return " × ".join(f"[{lo:g}, {hi:g}]" for lo, hi in domain)
    except (TypeError, ValueError):
        return str(domain)


def material_text(problem: Mapping) -> str:
    if "diffusivity" in problem:
        return f"λ = {problem['diffusivity']}"
    names = {"conductivity": "k", "density": "ρ", "heat_capacity": "C"}
    if isinstance(problem.get("materials"), (list, tuple)):  # regions: name (where): values
        regions = []
        for index, region in enumerate(problem["materials"]):
            if not isinstance(region, Mapping):
                return str(problem["materials"])
            values = ", ".join(f"{n} = {region[k]}" for k, n in names.items() if k in region)
            where = f" ({region['where']})" if "where" in region else ""
            regions.append(f"{region.get('name', f'region{index}')}{where}: {values or 'k = 1'}")
        return "; ".join(regions)
    parts = []
    for key, name in names.items():
        value = problem.get(key)
        if isinstance(value, Mapping) and "principal" in value:  # a tensor (sph.problem.anisotropy)
            value = (
                f"R({value.get('angle', 0)}°) diag({', '.join(map(str, value['principal']))}) Rᵀ"
            )
            name = "K"
        elif isinstance(value, (list, tuple)):
            name = "K"
        if value is not None:
            parts.append(f"{name} = {value}")
    return ", ".join(parts) or "–"


def times_text(times) -> str:
    return ", ".join(f"{t:g}" for t in times) if times else "t_end only"


def settings_text(mapping: Mapping | None) -> str:
    """'nx = 10, 20, 40; operator = laplace, gradient'."""
    if not mapping:
        return "none"

    def value(v):
        if isinstance(v, (list, tuple)):
            return ", ".join(value(x) for x in v)
        if isinstance(v, Mapping):
            return json.dumps(v, sort_keys=True)
        return f"{v:g}" if isinstance(v, float) else str(v)

    return "; ".join(f"{k} = {value(v)}" for k, v in mapping.items())


# -- the paper's sections ---------------------------------------------------------------------


def assumptions(problems: Mapping[str, Mapping]) -> list[str]:
    """The assumptions of docs/paper-notes.md, with the values of the problems actually
    used filled in."""
    items = [
        "Eq. (24), u^{n+1} = u^{n-1} + dt/2 (D^n + D^{n+1}), spans two steps with the "
        "increment of one: as printed it integrates with half the diffusivity (and, as a "
        "three-level scheme, has a parasitic root of modulus > 1). The runs use 'heun' "
        "(predictor u* = u^n + dt D^n, corrector u^{n+1} = u^n + dt/2 (D^n + D(u*))) as the "
        "consistent reading of the paper's 'velocity Verlet'; 'as_printed' keeps the printed "
        "form for the time-integrator study.",
        "Eq. (30) multiplies a scalar by the vector grad W. The 'gradient' operator is the form "
        "it stands for (Brookshaw 1985; Cleary & Monaghan 1999): du_i/dt = sum_j 4 m_j / "
        "(rho_i rho_j) k_i k_j / (k_i + k_j) (u_i - u_j) x_ij . grad_i W_ij / (r_ij^2 + eta^2), "
        "eta = 0.1 h.",
        "Eq. (9), the viscosity kernel of Mueller et al. (2003), is garbled in print; the "
        "'muller' kernel is defined by what it is for: a Laplacian proportional to (1 - q) on its "
        "support q = r/h < 1 with W(h) = W'(h) = 0, per dimension (Mueller's own form in 3D); "
        "its Laplacian is positive on the whole support. Its support is h, not 2h: at "
        "h = 1.2 dx a particle sees only its nearest lattice neighbours. Every kernel's "
        "normalisation is derived per dimension (the integral of W is 1), not the printed "
        "constants.",
        "Phantom particles (the paper's boundary) are lattice layers beyond each wall holding "
        "the wall value; 'mirror' ghosts (antisymmetric images for Dirichlet, symmetric for "
        "Neumann) are the boundary done right. The paper's small case, '100 real particles and "
        "40 phantoms', is nx = 10 with one phantom layer (ghost_layers: 1); the corner "
        "phantoms make it 44.",
        "Liu's figure 5 is not available: the analytic Fourier series stands in for it.",
    ]
    p1 = problems.get("paper_1d")
    if p1:
        items.insert(
            0,
            f"The paper gives neither lambda nor v(x) for the 1D case: the runs use "
            f"lambda = {p1.get('diffusivity')}, v(x) = {p1.get('initial')} on "
            f"{domain_text(p1.get('domain'))}, t_end = {p1.get('t_end')} (1000 steps of "
            f"dt = 0.001 with nx = 50).",
        )
    p2 = problems.get("paper_2d")
    if p2:
        items.insert(
            1,
            f"The 2D case: square {domain_text(p2.get('domain'))}, u = {p2.get('initial')} "
            f"at t = 0, boundary {boundary_text(p2.get('boundary'), p2.get('dim'))}, "
            f"lambda = {p2.get('diffusivity')}, t_end = {p2.get('t_end')} (1000 steps "
            f"of dt = 5e-5 at nx = ny = 40 in the paper's runs).",
        )
    return items


# -- convergence tables -------------------------------------------------------------------------


def is_value_column(column: str) -> bool:
    return "@" in column or column.startswith("order") or column in ("n_fitted", "note")


def split_note(note, variable: str = "nx") -> list[str]:
    """The items of a convergence note, runs with the same text merged:
    'nx=10, 20, 40: failed (...), not fitted'."""
    if not isinstance(note, str) or not note.strip():
        return []
    items = re.split(rf"; (?={re.escape(variable)}=|fewer than |error not )", note)
    grouped: dict[str, list[str]] = {}
    plain = []
    for item in items:
        m = re.match(rf"{re.escape(variable)}=([^:]+): (.*)$", item, re.S)
        if m:
            grouped.setdefault(m.group(2), []).append(m.group(1))
        else:
            plain.append(item)
    out = [f"{variable}={', '.join(values)}: {text}" for text, values in grouped.items()]
    return out + plain


# -- what a plot measures ---------------------------------------------------------------------


def analytic_text(problem: Mapping | None) -> str:
    """What ``reference.analytic`` computes for ``problem``: a Fourier series on a box, a
    Bessel series (J0) on a disk, a spherical Bessel series (sin(mu r) / (mu r)) on a ball,
    a closed form for a steady state (a polynomial on a box, A + B ln r on an annulus)."""
    if not problem:
        return REFERENCES["analytic"]
    if problem.get("t_end") == "steady":
        return "the exact steady state in closed form"
    domain = problem.get("domain")
    shape = next(iter(domain), None) if isinstance(domain, Mapping) else "box"
    return {
        "disk": "the exact (Bessel-series) solution",
        "sphere": "the exact (spherical Bessel-series) solution",
    }.get(shape, REFERENCES["analytic"])


def reference_text(
    method: str, options: Mapping | None = None, problem: Mapping | None = None
) -> str:
    """The reference a study's errors are against, by name: 'the exact (Bessel-series)
    solution [analytic]' (``problem`` names the series the analytic reference sums)."""
    text = analytic_text(problem) if method == "analytic" else REFERENCES.get(method, method)
    if options:
        text += f" ({settings_text(options)})"
    return f"{text} [{method}]" if method in REFERENCES else text


def is_steady(table: pd.DataFrame | None, problem: Mapping | None) -> bool:
    """Whether the study solves for the steady state (its problem's or every run's t_end)."""
    return bool(
        (problem or {}).get("t_end") == "steady"
        or (
            table is not None
            and "t_end" in table
            and len(table)
            and (table["t_end"].astype(str) == "steady").all()
        )
    )


def t_end_text(table: pd.DataFrame | None, problem: Mapping | None) -> str:
    if is_steady(table, problem):
        return "the steady state"
    values = []
    if table is not None and "t_end" in table:
        values = sorted(pd.to_numeric(table["t_end"], errors="coerce").dropna().unique())
    if not values and problem and problem.get("t_end") is not None:
        values = [float(problem["t_end"])]
    if not values:
        return "t_end"
    return (
        f"t_end = {values[0]:g}"
        if len(values) == 1
        else "t_end = " + ", ".join(f"{v:g}" for v in values) + " (per run)"
    )


def measured_text(
    column: str, study: Mapping, table: pd.DataFrame | None = None, problem: Mapping | None = None
) -> str:
    """What a column of a study table measures, against what and when: 'l2_rel, the
    relative l2 error against the exact (Fourier-series) solution [analytic] at t_end = 0.05'."""
    when = t_end_text(table, problem)
    if column.startswith("heat_drift"):
        return (
            f"|{column}|, the relative change of the heat content sum V rho C u from t = 0 "
            f"to {when}"
        )
    if column.startswith("heat_error"):
        return f"{column}, the heat content against the reference's at {when}"
    base = column
    against = reference_text(
        study.get("reference", "analytic"), study.get("reference_options"), problem
    )
    m = re.search(r"_vs_(\w+)$", base)
    if m:
        method = m.group(1)
        against = reference_text(method, (study.get("also_options") or {}).get(method))
        base = base[: m.start()]
    elif base.endswith("_semi"):
        against = (
            "the exact solution of the run's own semi-discrete system du/dt = A u + b "
            "(the time-integration error alone)"
        )
        base = base[: -len("_semi")]
    at = f"at {when}"
    if base.endswith("_tmax"):
        base = base[: -len("_tmax")]
        at = f"its largest value over the stored times up to {when}"
    names = {
        "l2_rel": "the relative l2 error",
        "l2": "the l2 error",
        "l1": "the l1 error",
        "linf": "the largest pointwise error",
    }
    return f"{column}, {names.get(base, base)} against {against}, {at}"


def plot_caption(
    name: str, study: Mapping, table: pd.DataFrame | None, problem: Mapping | None
) -> str:
    plot = study.get("plot") or {}
    kind = plot.get("kind", "convergence")
    y = plot.get("y") or {"time": "l2_rel_semi", "heat": "heat_drift"}.get(kind, "l2_rel")
    x = plot.get("x") or {"time": "dt_used"}.get(kind, "nx")
    desc = (study.get("description") or "").strip()
    parts = [desc + ("" if not desc or desc.endswith(".") else ".")] if desc else []
    parts.append(f"Vertical axis: {measured_text(y, study, table, problem)}; horizontal axis: {x}.")
    if kind in ("convergence", "time") and plot.get("slopes", [1, 2]):
        parts.append(
            "Dotted grey: reference slopes of order "
            + ", ".join(f"{s:g}" for s in plot.get("slopes", [1, 2]))
            + ", drawn below the data."
        )
    parts.append(
        "A series that coincides with another is drawn dashed with open markers and "
        "named so in the legend; runs that are not ok are not drawn (listed under the plot)."
    )
    return " ".join(parts)
