"""The method keys of a run spec and the whole run: ``parse_spec(spec) -> RunSpec``.

The problem keys are the problem layer's (``sph.problem.spec``); the method keys are checked here
against the solver's registries (kernels, operators, ghost treatments, integrators), with
the constraints each entry declares (an operator for constant conductivity only, a ghost
treatment that holds wall values only), before any work is done.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

from sph.discretise.ghosts import GHOSTS
from sph.discretise.kernels import KERNELS
from sph.discretise.operators import OPERATORS
from sph.integrate.integrators import INTEGRATORS
from sph.problem.errors import SpecError
from sph.problem.spec import METHOD_DEFAULTS, PROBLEM_KEYS, Problem, shared_problem
from sph.problem.validate import choice, integer, mapping, number, plain, unknown_key

STEADY_SOLVERS = ("auto", "direct", "amg")
PARTICLES = ("lattice", "relaxed")


@dataclass(frozen=True)
class Method:
    """The SPH method keys of a run (docs/run-spec.md), defaults filled in."""

    nx: int
    kernel: str
    h_factor: float
    operator: str
    ghosts: str
    ghost_layers: int | None  # None = as many as the kernel support needs
    integrator: str
    dt: float | None  # None = auto
    dt_safety: float
    steps: int | None
    jitter: float
    seed: int
    max_steps: int  # a run needing more steps is refused before any work
    steady_solver: str = "auto"  # t_end: steady: direct (SuperLU), amg (pyamg), auto by size
    particles: str = "lattice"  # lattice (clipped to a shape) or relaxed (body-fitted)


@dataclass(frozen=True)
class RunSpec:
    """A validated run: the problem, the method, and the spec as a plain mapping."""

    problem: Problem
    method: Method
    mapping: dict = field(repr=False)

    @property
    def t_end(self) -> float:
        """Final time: the problem's t_end, or steps * dt."""
        if self.problem.t_end is not None:
            return self.problem.t_end
        return self.method.steps * self.method.dt


def _method(values: Mapping) -> Method:
    layers = values["ghost_layers"]
    if layers != "auto":
        layers = integer("ghost_layers", layers, minimum=1)
    dt = values["dt"]
    if dt != "auto":
        dt = number("dt", dt, positive=True)
    steps = values["steps"]
    if steps is not None:
        steps = integer("steps", steps, minimum=1)
    return Method(
        nx=integer("nx", values["nx"], minimum=2),
        kernel=KERNELS.choose("kernel", values["kernel"]),
        h_factor=number("h_factor", values["h_factor"], positive=True),
        operator=OPERATORS.choose("operator", values["operator"]),
        ghosts=GHOSTS.choose("ghosts", values["ghosts"]),
        ghost_layers=None if layers == "auto" else layers,
        integrator=INTEGRATORS.choose("integrator", values["integrator"]),
        dt=None if dt == "auto" else dt,
        dt_safety=number("dt_safety", values["dt_safety"], positive=True),
        steps=steps,
        jitter=number("jitter", values["jitter"], nonnegative=True),
        particles=choice("particles", values["particles"], PARTICLES),
        seed=integer("seed", values["seed"], minimum=0),
        max_steps=integer("max_steps", values["max_steps"], minimum=1),
        steady_solver=choice("steady_solver", values["steady_solver"], STEADY_SOLVERS),
    )


def _check_consistency(problem: Problem, method: Method) -> None:
    problem.lattice(method.nx)
    if method.jitter >= 0.5:
        raise SpecError("jitter", f"must be < 0.5 (a fraction of dx), got {method.jitter:g}")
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
    if operator.constant_conductivity and problem.conductivity.constant is None:
        general = [o.name for o in OPERATORS.entries() if not o.constant_conductivity]
        raise SpecError(
            "operator",
            f"{method.operator} discretises k Laplacian(u) and needs a "
            f"constant conductivity; use {' or '.join(general)} for "
            "div(k grad u) with variable k",
        )


def time_step(method: Method, dt_limit: float, t_end: float) -> float:
    """The step a run takes: ``dt``, or dt_safety x the stability limit; with ``dt: auto``
    and no limit (an implicit scheme), 100 steps over t_end."""
    if method.dt is not None:
        return method.dt
    dt = method.dt_safety * dt_limit
    return dt if math.isfinite(dt) else t_end / 100


def parse_spec(spec: Mapping | RunSpec) -> RunSpec:
    """Validate a run spec (problem and method keys side by side) into a RunSpec."""
    if isinstance(spec, RunSpec):
        return spec
    spec = mapping("spec", spec)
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
