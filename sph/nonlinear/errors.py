"""What ends a nonlinear run at a state it reached (``sph.solver`` makes it a ``failed``
result; a steady solve's line search tries a shorter step instead)."""

from sph.problem.errors import SpecError


class NotPositive(SpecError):
    """A material value is not finite and positive at a temperature reached."""


class NegativeTemperature(NotPositive):
    """A radiation wall met a negative absolute temperature."""
