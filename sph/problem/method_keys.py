"""The method keys of a run spec, each declared once: a field of :class:`Method`.

A field's ``metadata["key"]`` is its :class:`Key`: the default, the type and range or the
names it takes (or the registry that holds them), and what it means. From these come
``METHOD_DEFAULTS`` (``sph.problem.spec``), the per-key checks of ``sph.method.parse_spec``
and the method keys table of docs/run-spec.md (``python -m sph.method --write``).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any, Callable, Iterable, Mapping

from sph.problem.errors import SpecError
from sph.problem.registry import Registry
from sph.problem.resolution import Resolution, parse_resolution
from sph.problem.validate import choice, integer, number, shown

TABLE_START = (
    "<!-- method keys: from sph/problem/method_keys.py by python -m sph.method --write -->"
)
TABLE_END = "<!-- end of method keys -->"


@dataclass(frozen=True)
class Key:
    """What a method key takes and means."""

    type: str  # "integer", "number", "name" or "mapping"
    default: Any  # as written in a spec
    meaning: str  # one line
    details: str = ""  # the rest of its row in docs/run-spec.md (markdown)
    minimum: int | float | None = None  # value >= minimum
    positive: bool = False  # value > 0
    below: float | None = None  # value < below
    note: str = ""  # what a value beyond ``below`` is told it is measured in
    names: tuple[str, ...] = ()  # the values of a name key without a registry
    registry: str = ""  # the registry of a name key's values, checked by sph.method
    auto: bool = False  # ``auto`` is allowed: None in the Method
    null: bool = False  # null is allowed: None in the Method
    parser: Callable[[str, Any], Any] | None = None  # a mapping key's parser (its own checks)

    def parse(self, key: str, value: Any, registry: Registry[Any] | None = None) -> Any:
        """The typed value of ``key`` (a name of ``registry``, for a key that names one), or a
        SpecError naming it."""
        if (self.auto and isinstance(value, str) and value == "auto") or (
            self.null and value is None
        ):
            return None
        if self.type == "name":
            return (
                choice(key, value, self.names) if registry is None else registry.choose(key, value)
            )
        if self.type == "mapping":
            assert self.parser is not None  # a mapping key declares its parser
            return self.parser(key, value)
        if self.type == "integer":
            value = integer(key, value, minimum=self.minimum)
        else:
            value = number(key, value, positive=self.positive)
            if self.minimum is not None and value < self.minimum:
                raise SpecError(key, f"must be >= {self.minimum:g}, got {shown(value)}")
        if self.below is not None and not value < self.below:
            note = f" ({self.note})" if self.note else ""
            raise SpecError(key, f"must be < {self.below:g}{note}, got {value:g}")
        return value

    def written(self, key: str, names: Iterable[str] = ()) -> str:
        """What a spec may give, as the type column of docs/run-spec.md says it."""
        if self.type == "name":
            return _either([f"`{n}`" for n in self.names or names])
        if self.type == "mapping":
            return "mapping" + (" or null" if self.null else "")
        if self.minimum is not None and self.below is not None:
            text = f"{self.type}, {self.minimum:g} <= {key} < {self.below:g}"
        elif self.minimum is not None:
            text = f"{self.type} >= {self.minimum:g}"
        elif self.positive:
            text = f"{self.type} > 0"
        else:
            text = self.type
        return text + (" or `auto`" if self.auto else "") + (" or null" if self.null else "")

    @property
    def described(self) -> str:
        """Its meaning and details, as one cell of docs/run-spec.md."""
        return f"{self.meaning}. {self.details}" if self.details else self.meaning


def _key(type: str, default: Any, meaning: str, details: str = "", **limits: Any) -> Any:
    return field(metadata={"key": Key(type, default, meaning, details, **limits)})


@dataclass(frozen=True)
class Method:
    """The method keys of a run, typed (None for ``auto`` and for no ``steps``)."""

    nx: int = _key(
        "integer",
        40,
        "particles along axis 0",
        "The spacing dx = (hi - lo of axis 0) / nx is the same on every axis, so every side "
        "length must be a multiple of dx (else an error on `nx`). Particles sit at the cell "
        "centres lo + (i + 1/2) dx, each with volume dx^dim",
        minimum=2,
    )
    kernel: str = _key(
        "name",
        "cubic_spline",
        "the smoothing kernel",
        "See [Kernels](#kernels)",
        registry="sph.discretise.kernels.KERNELS",
    )
    h_factor: float = _key(
        "number",
        1.2,
        "smoothing length h = h_factor dx",
        "A particle's neighbours are the particles (real or ghost) closer than support x h",
        positive=True,
    )
    operator: str = _key(
        "name",
        "gradient",
        "the discrete conduction term",
        "See [Operators](#operators)",
        registry="sph.discretise.operators.OPERATORS",
    )
    pair_conductivity: str = _key(
        "name",
        "harmonic",
        "the conductivity k_ij of a pair of particles from the k_i, k_j at its ends",
        "`harmonic`: 2 k_i k_j / (k_i + k_j); `arithmetic`: (k_i + k_j) / 2; `kirchhoff` "
        "(a conductivity that depends on T only): the mean of k(T) between the pair's "
        "temperatures, (1 / (T_j - T_i)) times the integral of k from T_i to T_j, by "
        "Gauss-Legendre quadrature, k(T_i) where T_i = T_j. With `materials:`, harmonic "
        "only (a pair across an interface takes its series conductance). See "
        "[Nonlinear conduction](nonlinear-conduction.md)",
        names=("harmonic", "arithmetic", "kirchhoff"),
    )
    ghosts: str = _key(
        "name",
        "mirror",
        "the wall treatment",
        "See [Boundary conditions](#boundary-conditions) and, for shapes, [Domains](#domains). "
        "`phantom` needs a dirichlet condition on every side (a neumann or robin side is "
        "refused) and a box. `wall` (any domain, no periodic side) puts one layer of particles "
        "on the wall about dx apart, each holding the wall value its condition implies, and "
        "moves a real particle nearer the wall than dx / 4 to dx / 4 from it",
        registry="sph.discretise.ghosts.GHOSTS",
    )
    ghost_layers: int | None = _key(
        "integer",
        "auto",
        "how many layers of ghosts beyond each wall",
        "`auto` is ceil(support x h / dx), enough to cover the kernel support. The paper's "
        'small case, "100 real particles and 40 phantoms", is `nx: 10, ghost_layers: 1` with '
        "phantoms (44 phantoms with the four corners)",
        minimum=1,
        auto=True,
    )
    integrator: str = _key(
        "name",
        "heun",
        "the time scheme",
        "See [Integrators](#integrators)",
        registry="sph.integrate.integrators.INTEGRATORS",
    )
    dt: float | None = _key(
        "number",
        "auto",
        "the time step",
        "See [Time step and stability](#time-step-and-stability)",
        positive=True,
        auto=True,
    )
    dt_safety: float = _key(
        "number",
        0.9,
        "with `dt: auto`, the step is dt_safety times the stability limit",
        "Above 1 it asks for a step beyond the limit, and the run normally ends as "
        "`dt_above_limit`",
        positive=True,
    )
    steps: int | None = _key(
        "integer",
        None,
        "a number of steps, with a numeric `dt`, instead of `t_end`",
        "The final time is then steps x dt",
        minimum=1,
        null=True,
    )
    particles: str = _key(
        "name",
        "lattice",
        "how the particles of a shape are placed",
        "See [Domains](#domains): the lattice clipped to it, or relaxed from there to a "
        "uniform, wall-conforming distribution. A box's lattice is already that distribution: "
        "`relaxed` leaves it as it is",
        names=("lattice", "relaxed"),
    )
    jitter: float = _key(
        "number",
        0.0,
        "moves each coordinate of each real particle by a uniform random amount in "
        "[-jitter, jitter) dx",
        "A particle stays in its cell, and volumes stay dx^dim. On graded particles "
        "(`resolution`) the fraction is of the cell's width along each axis",
        minimum=0,
        below=0.5,
        note="a fraction of dx",
    )
    seed: int = _key(
        "integer",
        0,
        "the seed of the jitter",
        "The same spec gives bitwise the same result",
        minimum=0,
    )
    max_steps: int = _key(
        "integer",
        1_000_000,
        "the most time steps a run may take",
        "A run that needs more is refused before stepping, with an error on `max_steps` that "
        "gives the count and the step: by `sph.estimate`'s count before anything is built "
        "(with `dt: auto`, half of it, as that estimate's limit is a lower bound), then by the "
        "solver's own count once it has the stability limit. Raise it to allow a longer run",
        minimum=1,
    )
    resolution: Resolution | None = _key(
        "mapping",
        None,
        "the particle spacing as a field, finer near named sides and points (null: uniform)",
        "`{near: [sides], points: [[x, ...]], planes: {x: [...], ...}, finest, band, grading}`: "
        "the spacing along each axis falls from dx to `finest` x dx (default 0.5) towards the "
        "named features, held finest within `band` (a length, default 0) of them, growing by "
        "at most the ratio `grading` (default 1.2, at most 2) between neighbouring particles; "
        "`planes` puts cell faces at the given coordinates of each axis (planar material "
        "interfaces: no cell cut by them); `nx` stays the coarsest spacing. A box, or a union "
        "or difference of boxes (the bounding box's lattice with a cell face on every wall, "
        "clipped to the shape), with mirror ghosts only. See "
        "[Graded resolution](graded-resolution.md)",
        null=True,
        parser=parse_resolution,
    )
    pair_kernel: str = _key(
        "name",
        "mean_h",
        "how a pair of particles with different smoothing lengths shares a kernel",
        "`mean_h`: W(r, (h_i + h_j) / 2); `mean_kernel`: (W(r, h_i) + W(r, h_j)) / 2. Both are "
        "symmetric in i and j; they differ only where `resolution` grades the spacing. See "
        "[Graded resolution](graded-resolution.md)",
        names=("mean_h", "mean_kernel"),
    )
    shifting: str = _key(
        "name",
        "none",
        "particle shifting on particles carried by a flow (`velocity`)",
        "`none`: the particles follow the flow; `lind`: after each step each particle is "
        "moved down the gradient of its kernel sum (Fickian shifting, Lind et al. 2012) "
        "and its temperature corrected by its gradient. See "
        "[Moving particles](moving-particles.md)",
        names=("none", "lind"),
    )
    max_wall_s: float | None = _key(
        "number",
        None,
        "the most wall-clock seconds a run may take, or null for no limit",
        "A run that `sph.estimate` expects to take longer (`Estimate.seconds`) is refused "
        "before any work, with an error on `max_wall_s`; one that runs over all the same "
        "stops between two time steps with status `failed`, its message on `max_wall_s` "
        "(the step it reached and the time). A steady solve is not interrupted. The command "
        "line's `--max-wall SECONDS` sets it. Example: `max_wall_s: 600`",
        positive=True,
        null=True,
    )
    steady_solver: str = _key(
        "name",
        "auto",
        "how `t_end: steady` solves A u + b = 0",
        "`direct` is SuperLU; `amg` is BiCGStab preconditioned with classical (Ruge-Stuben) "
        "algebraic multigrid from pyamg, to a relative 2-norm residual of 1e-12; `auto` takes "
        "`direct` up to 50000 particles in 1D and 2D and 2000 in 3D (where SuperLU's fill "
        "grows fast: 16.7 s against the multigrid's 0.42 s for ISO 10211 case 4 at 12928 "
        "particles), `amg` beyond, and `direct` after all where the multigrid's answer leaves "
        "a residual above 1e-10. Either way the status is `ok` only when the relative residual "
        '(see `t_end`) is below 1e-10. `meta["steady_solver"]` says which ran, '
        '`meta["iterations"]` the multigrid iterations. Ignored for a transient run',
        names=("auto", "direct", "amg"),
    )


KEYS: dict[str, Key] = {f.name: f.metadata["key"] for f in fields(Method)}


def _either(words: list[str]) -> str:
    return words[0] if len(words) == 1 else f"{', '.join(words[:-1])} or {words[-1]}"


def _shown(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, str):
        return f"`{value}`"
    return f"{value:g}" if isinstance(value, float) else str(value)


def markdown(names: Mapping[str, Iterable[str]]) -> str:
    """The method keys table of docs/run-spec.md; ``names`` holds each registry key's names."""
    rows = ["| key | type | default | meaning and constraints |", "|---|---|---|---|"]
    for name, key in KEYS.items():
        written = key.written(name, names[name] if key.registry else ())
        rows.append(f"| `{name}` | {written} | {_shown(key.default)} | {key.described} |")
    return "\n".join(rows) + "\n"


def with_table(text: str, table: str) -> str:
    """``text`` (docs/run-spec.md) with ``table`` between its method keys markers."""
    start, end = text.find(TABLE_START), text.find(TABLE_END)
    if start < 0 or end < start:
        raise ValueError(f"no method keys table: put it between {TABLE_START} and {TABLE_END}")
    return f"{text[: start + len(TABLE_START)]}\n\n{table}\n{text[end:]}"
