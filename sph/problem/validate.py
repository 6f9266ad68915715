"""Validators of user input shared by the run spec, the references and the workflow config.

Each takes the dotted ``key`` that the value came from and returns the value in its typed
form, or raises :class:`SpecError` naming that key; a wrong name gets a "did you mean".
"""

from __future__ import annotations

import difflib
import math
from typing import Iterable, Mapping

import numpy as np

from sph.problem.errors import SpecError


def did_you_mean(word, options: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``options``, or ``""``."""
    close = difflib.get_close_matches(str(word), [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(key: str, allowed: Iterable[str], what: str = "key") -> SpecError:
    """The error for a key that is not one of ``allowed`` (the last part of ``key`` is matched)."""
    allowed = list(allowed)
    hint = did_you_mean(key.rpartition(".")[2], allowed)
    return SpecError(key, f"unknown {what}{hint}; valid: {', '.join(allowed)}")


def number(key: str, value, *, positive=False, nonnegative=False) -> float:
    """A finite real number (YAML 1.1 strings such as ``"5e-5"`` accepted)."""
    if isinstance(value, bool):
        raise SpecError(key, f"must be a number, got {value!r}")
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise SpecError(key, f"must be a number, got {value!r}") from None
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise SpecError(key, f"must be a number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SpecError(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise SpecError(key, f"must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise SpecError(key, f"must be >= 0, got {value!r}")
    return value


def integer(key: str, value, *, minimum: float | None = None) -> int:
    """An integer (not a bool), at least ``minimum`` if given."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SpecError(key, f"must be an integer, got {value!r}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise SpecError(key, f"must be >= {minimum}, got {value}")
    return value


def choice(key: str, value, allowed: Iterable[str]) -> str:
    """One of the names ``allowed``."""
    allowed = list(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise SpecError(
            key,
            f"unknown value {value!r}{did_you_mean(value, allowed)}; valid: {', '.join(allowed)}",
        )
    return value


def mapping(key: str, value) -> Mapping:
    """A mapping."""
    if not isinstance(value, Mapping):
        raise SpecError(key, f"must be a mapping, got {type(value).__name__} {value!r}")
    return value


def plain(value):
    """A JSON-able copy: numpy scalars to Python, tuples to lists, mapping keys to str."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    return value
