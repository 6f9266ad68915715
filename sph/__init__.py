"""SPH heat conduction: ``sph.run(spec) -> sph.Result`` (SPEC section 2)."""

from .errors import SpecError
from .result import Result
from .solver import run
from .spec import parse_problem, parse_spec

__all__ = ["run", "Result", "SpecError", "parse_spec", "parse_problem"]
