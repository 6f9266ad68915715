"""A whole run spec, problem and method keys: ``parse_spec(spec) -> RunSpec``.

The problem keys are the problem layer's (``sph.problem.spec``). The method keys, each
declared once in ``sph.problem.method_keys``, are checked here: each against its type and
range, a name against the solver's registry (kernels, operators, ghost treatments,
integrators), then with the constraints each entry declares (an operator for constant
conductivity only, a ghost treatment that holds wall values only), before any work is
done. ``python -m sph.method`` prints the method keys table of docs/run-spec.md;
``--write`` writes it there.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping

import numpy as np

from sph.discretise.ghosts import GHOSTS
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.integrate.integrators import INTEGRATORS
from sph.problem.errors import SpecError
from sph.problem.method_keys import KEYS, Method, markdown, with_table
from sph.problem.resolution import check_resolution
from sph.problem.spec import METHOD_DEFAULTS, PROBLEM_KEYS, Problem, Regions, shared_problem
from sph.problem.validate import mapping, plain, plain_data, unknown_key

REGISTRIES = {r.kind: r for r in (KERNELS, OPERATORS, INTEGRATORS, GHOSTS)}  # by spec key
DOCS = Path(__file__).resolve().parents[1] / "docs" / "run-spec.md"


@dataclass(frozen=True)
class RunSpec:
    """A validated run: the problem, the method, and the spec as a plain mapping."""

    problem: Problem
    method: Method
    mapping: dict[str, Any] = field(repr=False)

    @property
    def t_end(self) -> float:
        """Final time: the problem's t_end, or steps * dt."""
        if self.problem.t_end is not None:
            return self.problem.t_end
        steps, dt = self.method.steps, self.method.dt
        assert steps is not None and dt is not None  # without t_end (parse_spec)
        return steps * dt


def _method(values: Mapping[str, Any]) -> Method:
    return Method(
        **{name: key.parse(name, values[name], REGISTRIES.get(name)) for name, key in KEYS.items()}
    )


def _check_consistency(problem: Problem, method: Method) -> None:
    problem.lattice(method.nx)
    if problem.t_end is not None and method.steps is not None:
        raise SpecError("steps", "give either t_end or steps (with dt), not both")
    if problem.t_end is None:
        if method.steps is None:
            raise SpecError("t_end", "missing: give t_end, or steps with a numeric dt")
        if method.dt is None:
            raise SpecError("dt", "steps needs a numeric dt, not auto")
        if problem.output_times and problem.output_times[-1] > method.steps * method.dt * (
            1 + 1e-12
        ):
            raise SpecError("output_times", "a time is after steps * dt")
    if problem.steady and not any(c.anchors for c in problem.boundary.values()):
        raise SpecError(
            "t_end",
            "steady: with no fixed or convective side the steady state is "
            "not unique (any constant is one); give a dirichlet or robin side",
        )
    GHOSTS[method.ghosts].check(problem)
    if problem.velocity is not None:
        _check_moving(problem, method)
    elif method.shifting != "none":
        raise SpecError("shifting", "shifts particles carried by a flow: give a velocity")
    if method.resolution is not None:
        _check_resolution(problem, method)
    operator = OPERATORS[method.operator]
    if problem.tensor is not None and not operator.tensor:
        able = [o.name for o in OPERATORS.entries() if o.tensor]
        raise SpecError(
            "operator",
            f"{method.operator} discretises a scalar conductivity; for "
            f"the conductivity tensor use {' or '.join(able)}",
        )
    if operator.periodic_only and not all(c.periodic for _n, _s, c in problem.parts()):
        raise SpecError(
            "operator",
            f"{method.operator} needs the gradient at its ghosts, known "
            "only for the copies of periodic sides: make every side "
            "periodic, or use another operator",
        )
    _check_pair_conductivity(problem, method)
    if problem.nonlinear or problem.radiates:
        _check_nonlinear(problem, method)
    if problem.phase is not None:
        _check_phase(problem, method)
    if operator.constant_conductivity and problem.conductivity.constant is None:
        general = [o.name for o in OPERATORS.entries() if not o.constant_conductivity]
        raise SpecError(
            "operator",
            f"{method.operator} discretises k Laplacian(u) and needs a "
            f"constant conductivity; use {' or '.join(general)} for "
            "div(k grad u) with variable k",
        )


def _check_pair_conductivity(problem: Problem, method: Method) -> None:
    """Refuse a pair rule that the material cannot take: kirchhoff integrates k over T
    (a conductivity of T alone), material regions take the harmonic mean and their series
    conductance."""
    rule = method.pair_conductivity
    if rule == "kirchhoff" and not (
        problem.conductivity.uses_temperature and not problem.conductivity.uses_space
    ):
        raise SpecError(
            "pair_conductivity",
            "kirchhoff integrates the conductivity over the temperatures of a pair: it needs "
            "a conductivity of T alone (e.g. '1 + 0.5*T'); use harmonic or arithmetic",
        )
    if rule != "harmonic" and isinstance(problem.conductivity, Regions):
        raise SpecError(
            "pair_conductivity",
            f"{rule}: with materials a pair takes the harmonic mean, or its series "
            "conductance across an interface; use harmonic",
        )


def _check_nonlinear(problem: Problem, method: Method) -> None:
    """Refuse, naming the key, what the nonlinear run (a material of T, a radiation wall)
    does not support."""
    operator = OPERATORS[method.operator]
    if not operator.pairwise or operator.constant_conductivity:
        able = [o.name for o in OPERATORS.entries() if o.pairwise and not o.constant_conductivity]
        raise SpecError(
            "operator",
            f"{method.operator}: a material of T or a radiation wall takes an operator whose "
            "weights are pair "
            f"terms k_ij x geometry (one of {', '.join(able)})",
        )
    integrator = INTEGRATORS[method.integrator]
    if integrator.tableau is None and integrator.name != "crank_nicolson":
        able = [i.name for i in INTEGRATORS.entries() if i.tableau is not None]
        raise SpecError(
            "integrator",
            f"{method.integrator}: a material of T or a radiation wall is stepped by "
            f"{', '.join(able)} or "
            "crank_nicolson (Newton's method at each step)",
        )
    if problem.probes:
        raise SpecError(
            "probes",
            "probes are not read from a nonlinear run (a material of T, a radiation wall); "
            "read the field at "
            "the particles (result.x, result.u)",
        )
    solved = [side for _name, side, c in problem.parts() if c.solved(problem.nonlinear)]
    if solved:
        walls = "a radiation wall" if problem.radiates else "a heat flux or convective wall"
        if isinstance(problem.conductivity, Regions):
            raise SpecError(
                "materials",
                f"{walls} of a nonlinear run is modelled for one material here (the nonlinear "
                "run takes the harmonic mean of a pair, not the series conductance across an "
                "interface)",
            )
        if problem.shape is not None or method.ghosts != "mirror":
            raise SpecError(
                "ghosts",
                f"{walls} of a nonlinear run has mirror ghosts on a box (each solves its "
                f"wall's flux, side {solved[0]}); use ghosts: mirror on a box domain",
            )
    for name, side, condition in problem.parts():
        if condition.periodic or condition.fixes_value or condition.solved(problem.nonlinear):
            continue
        insulated = (
            condition.type == "neumann"
            and condition.datum is not None
            and condition.datum.constant == 0.0
        )
        if problem.nonlinear and not insulated:
            raise SpecError(
                f"boundary.{side}",
                f"{name} is {condition.describe()}: with a conductivity of T a wall is "
                "dirichlet, neumann, robin, radiation or periodic (its ghost rule needs k at "
                "the unknown wall temperature)",
            )


def _check_phase(problem: Problem, method: Method) -> None:
    """Refuse, naming the key, what the enthalpy method's run (``latent_heat``) does not
    support: implicit steps (T(H) has corners) and probes."""
    integrator = INTEGRATORS[method.integrator]
    if integrator.tableau is None:
        able = [i.name for i in INTEGRATORS.entries() if i.tableau is not None]
        raise SpecError(
            "integrator",
            f"{method.integrator}: a material that changes phase is stepped by "
            f"{', '.join(able)} (explicit steps of its enthalpy); an implicit step would solve "
            "T(H), which has corners at the solidus and liquidus, by Newton's method",
        )
    if problem.probes:
        raise SpecError(
            "probes",
            "probes are not read from a run with a phase change; read the field at the "
            "particles (result.x, result.u, result.liquid_fraction)",
        )


def _check_moving(problem: Problem, method: Method) -> None:
    """Refuse, naming the key, what particles carried by a flow do not support."""
    if INTEGRATORS[method.integrator].tableau is None:
        able = [i.name for i in INTEGRATORS.entries() if i.tableau is not None]
        raise SpecError(
            "integrator",
            f"{method.integrator}: moving particles are advanced with their temperatures by "
            f"an explicit Runge-Kutta tableau, one of {', '.join(able)}",
        )
    if method.ghosts != "mirror":
        raise SpecError(
            "ghosts",
            f"{method.ghosts}: a fixed layer does not follow moving particles; use ghosts: "
            "mirror (images of the particles, rebuilt at every stage)",
        )
    if method.resolution is not None and not method.resolution.uniform:
        raise SpecError("resolution", "a graded lattice is not carried by a flow here")
    if isinstance(problem.conductivity, Regions):
        raise SpecError(
            "materials", "material regions are fixed in space; a moving material has none here"
        )


GRADED_OPERATORS = ("laplace_naive", "laplace", "gradient", "corrected", "brookshaw_tensor")


def _check_resolution(problem: Problem, method: Method) -> None:
    """Refuse what graded particles do not support yet, with the reason (docs/graded-resolution.md)."""
    assert method.resolution is not None
    if problem.shape is not None and method.particles != "lattice":
        raise SpecError(
            "resolution",
            f"graded particles are a lattice clipped to the shape (particles: "
            f"{method.particles} is laid at one spacing): use particles: lattice",
        )
    if method.ghosts != "mirror":
        raise SpecError(
            "resolution",
            f"graded particles take mirror ghosts only ({method.ghosts} ghosts are laid at one "
            "spacing): use ghosts: mirror",
        )
    if method.operator not in GRADED_OPERATORS:
        raise SpecError(
            "resolution",
            f"{method.operator} is not built for a smoothing length per particle; use one of "
            f"{', '.join(GRADED_OPERATORS)}",
        )
    if method.ghost_layers is not None:
        raise SpecError(
            "resolution",
            "ghost_layers counts layers of one spacing; with graded particles the ghosts "
            "cover the support: leave ghost_layers auto",
        )
    periodic = {side: c.periodic for side, c in problem.boundary.items()}
    check_resolution(method.resolution, problem.dim, problem.domain, periodic, problem.shape)


def time_step(method: Method, dt_limit: float, t_end: float) -> float:
    """The step a run takes: ``dt``, or dt_safety x the stability limit; with ``dt: auto``
    and no limit (an implicit scheme), 100 steps over t_end."""
    if method.dt is not None:
        return method.dt
    dt = method.dt_safety * dt_limit
    return dt if math.isfinite(dt) else t_end / 100


@dataclass(frozen=True)
class Schedule:
    """The steps of a run. Its stored times ``times`` (the output times and t_end, in
    order) cut [0, t_end] into intervals; interval k, from the time before to times[k],
    is cut into ``counts[k]`` equal steps ``dts[k]`` = length / counts[k] (at most dt),
    counts[k] = ceil(length / dt), landing on times[k] (a stored t = 0 has no steps).
    Without output times: ceil(t_end / dt) steps of t_end / ceil(t_end / dt)."""

    times: np.ndarray
    counts: np.ndarray
    dts: np.ndarray

    @property
    def steps(self) -> int:
        return int(self.counts.sum())

    @property
    def dt(self) -> float:
        """The largest step (the one the stability limit bounds)."""
        return float(self.dts.max())

    @property
    def dt_min(self) -> float:
        return float(self.dts[self.counts > 0].min())


def steps_to(t_end: float, dt: float, output_times: Iterable[float]) -> Schedule:
    """The steps that land exactly on each output time and on t_end (``Schedule``)."""
    near_end = lambda t: abs(t - t_end) <= 1e-12 * t_end  # steps x dt: the final time
    times = np.array(sorted({t for t in output_times if not near_end(t)} | {t_end}), dtype=float)
    lengths = np.diff(times, prepend=0.0)
    counts = np.ceil(lengths / dt * (1 - 1e-12)).astype(np.int64)
    counts[lengths > 0] = np.maximum(counts[lengths > 0], 1)
    dts = np.where(counts > 0, np.minimum(lengths / np.maximum(counts, 1), dt), 0.0)
    return Schedule(times, counts, dts)


def parse_spec(spec: Mapping | RunSpec) -> RunSpec:
    """Validate a run spec (problem and method keys side by side) into a RunSpec."""
    if isinstance(spec, RunSpec):
        return spec
    spec = mapping("spec", spec)
    plain_data("spec", spec)  # bounded plain data before anything walks it
    for key in spec:
        if key not in PROBLEM_KEYS and key not in METHOD_DEFAULTS:
            raise unknown_key(key, PROBLEM_KEYS + tuple(METHOD_DEFAULTS))
    problem = shared_problem(spec)
    values = {key: spec.get(key, default) for key, default in METHOD_DEFAULTS.items()}
    method = _method(values)
    _check_consistency(problem, method)
    filled = {key: spec[key] for key in PROBLEM_KEYS if key in spec}
    filled.update(values)
    return RunSpec(problem=problem, method=method, mapping=plain(filled))


def key_table() -> str:
    """The method keys table of docs/run-spec.md, with the names of each registry."""
    return markdown({kind: list(registry) for kind, registry in REGISTRIES.items()})


def main(argv: list[str]) -> int:
    """``python -m sph.method`` prints the method keys table; ``--write`` puts it in the docs."""
    if argv == ["--write"]:
        try:
            DOCS.write_text(with_table(DOCS.read_text(), key_table()))
        except (OSError, ValueError) as err:
            print(f"error: {DOCS}: {err}", file=sys.stderr)
            return 1
        print(f"wrote the method keys table of {DOCS}")
    elif argv:
        print("usage: python -m sph.method [--write]", file=sys.stderr)
        return 2
    else:
        print(key_table(), end="")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
