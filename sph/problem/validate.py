"""Validators of user input shared by the run spec, the references and the workflow config.

Each takes the dotted ``key`` that the value came from and returns the value in its typed
form, or raises :class:`SpecError` naming that key; a wrong name gets a "did you mean".
"""

from __future__ import annotations

import difflib
import math
import reprlib
from collections.abc import Iterable, Mapping  # faster isinstance than typing's aliases

import numpy as np

from sph.problem.errors import SpecError, excerpt, one_line

SHOWN = 60  # characters of a value that a message quotes at most (``shown``)
LISTED = 80  # characters of a list of valid names that a message gives (``listing``)
MATCHED = 100  # a word longer than this gets no "did you mean" (difflib is quadratic)
INTEGER_LIMIT = 2**63  # integers of a spec are below this in magnitude (numpy's int64)

_REPR = reprlib.Repr()
_REPR.maxlevel, _REPR.maxstring, _REPR.maxother = 3, SHOWN, SHOWN
_REPR.maxlist = _REPR.maxtuple = _REPR.maxdict = _REPR.maxset = 6


def shown(value) -> str:
    """A value as a message quotes it: its repr on one line, an excerpt of at most SHOWN
    characters, with the length of a string or list that was cut (the repr is bounded:
    a huge nested value is never written out in full)."""
    if isinstance(value, str):
        text = repr(value[: SHOWN + 1])
    elif isinstance(value, int) and not isinstance(value, bool) and value.bit_length() > 190:
        return f"an integer of about {int(value.bit_length() * math.log10(2)) + 1} digits"
    else:
        try:
            text = _REPR.repr(value)
        except ValueError:  # an integer of more digits than Python writes out
            text = f"a {type(value).__name__} holding a huge integer"
    text = one_line(text)
    size = len(value) if isinstance(value, (str, list, tuple, dict, set)) else None
    cut = len(text) > SHOWN or (isinstance(value, str) and len(value) > SHOWN)
    if not cut:
        return text
    what = "characters" if isinstance(value, str) else "items"
    return text[:SHOWN] + "..." + (f" ({size} {what})" if size is not None else "")


def listing(names: Iterable[object], limit: int = LISTED) -> str:
    """``a, b, c``: the names, as many as fit in ``limit`` characters, then how many more."""
    names = [excerpt(str(n), SHOWN) for n in names]
    out: list[str] = []
    used = 0
    for index, name in enumerate(names):
        if out and used + len(name) > limit:
            return ", ".join(out) + f", ... ({len(names) - index} more)"
        out.append(name)
        used += len(name) + 2
    return ", ".join(out)


def did_you_mean(word, options: Iterable[str]) -> str:
    """``" (did you mean 'x'?)"`` for the closest of ``options``, or ``""``."""
    if not isinstance(word, str) or len(word) > MATCHED:
        return ""
    close = difflib.get_close_matches(word, [str(o) for o in options], n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def unknown_key(key: str, allowed: Iterable[str], what: str = "key") -> SpecError:
    """The error for a key that is not one of ``allowed`` (the last part of ``key`` is matched)."""
    allowed = list(allowed)
    hint = did_you_mean(str(key).rpartition(".")[2], allowed)
    return SpecError(str(key), f"unknown {what}{hint}; valid: {listing(allowed)}")


def number(key: str, value, *, positive=False, nonnegative=False) -> float:
    """A finite real number (YAML 1.1 strings such as ``"5e-5"`` accepted)."""
    if isinstance(value, bool):
        raise SpecError(key, f"must be a number, got {value!r}")
    if isinstance(value, str):
        try:
            value = float(value)
        except ValueError:
            raise SpecError(key, f"must be a number, got {shown(value)}") from None
    if not isinstance(value, (int, float, np.integer, np.floating)):
        raise SpecError(key, f"must be a number, got {type(value).__name__} {shown(value)}")
    try:
        value = float(value)
    except OverflowError:  # an integer beyond floating point
        raise SpecError(key, f"must be finite, got {shown(value)}") from None
    if not math.isfinite(value):
        raise SpecError(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise SpecError(key, f"must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise SpecError(key, f"must be >= 0, got {value!r}")
    return value


def integer(key: str, value, *, minimum: float | None = None) -> int:
    """An integer (not a bool) of magnitude below INTEGER_LIMIT, at least ``minimum`` if
    given."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise SpecError(key, f"must be an integer, got {shown(value)}")
    value = int(value)
    if minimum is not None and value < minimum:
        raise SpecError(key, f"must be >= {minimum}, got {shown(value)}")
    if abs(value) >= INTEGER_LIMIT:
        raise SpecError(key, f"must be below 2**63, got {shown(value)}")
    return value


def choice(key: str, value, allowed: Iterable[str]) -> str:
    """One of the names ``allowed``."""
    allowed = list(allowed)
    if not isinstance(value, str) or value not in allowed:
        raise SpecError(
            key,
            f"unknown value {shown(value)}{did_you_mean(value, allowed)}; "
            f"valid: {listing(allowed)}",
        )
    return value


def mapping(key: str, value) -> Mapping:
    """A mapping."""
    if not isinstance(value, Mapping):
        raise SpecError(key, f"must be a mapping, got {type(value).__name__} {shown(value)}")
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


MAX_DEPTH = 32  # lists and mappings nested in a spec at most (the spec itself is level 1)
MAX_NODES = 1_000_000  # values (lists, mappings and leaves) in a spec at most
PLAIN = (str, bool, int, float, np.bool_, np.integer, np.floating)
LEAVES = {str, bool, int, float}


def plain_data(key: str, value, root: str = "") -> None:
    """Refuse, before anything walks it, a spec that is not plain data of a bounded size:
    mappings with string keys, lists, and strings, numbers, booleans and null at the
    leaves, at most MAX_DEPTH levels deep and MAX_NODES values in all (a value repeated
    by YAML aliases counts each time). The walk is iterative and stops at the first
    excess, so a deep or repeated structure is never expanded; the message names where
    the excess is and quotes none of it. ``key`` names the whole value in a refusal of its
    size, ``root`` is the start of the dotted keys within it ("" for a spec: ``nx``)."""
    # entries (value, depth, parent entry, part of the key): the key is built on refusal only
    stack: list[tuple] = [(value, 1, None, root)]
    nodes = 0
    while stack:
        entry = stack.pop()
        inner, depth = entry[0], entry[1]
        nodes += 1
        if nodes > MAX_NODES:
            raise SpecError(
                key,
                f"holds more than {MAX_NODES} values (lists, mappings and their items, "
                "each repeat of a YAML alias counted); a spec is far smaller",
            )
        kind = type(inner)
        if kind in LEAVES or inner is None:
            continue
        if kind is dict or kind is list or isinstance(inner, (Mapping, list, tuple)):
            if depth > MAX_DEPTH:
                raise SpecError(
                    _dotted(entry) or key,
                    f"nests lists and mappings deeper than {MAX_DEPTH} levels",
                )
            if isinstance(inner, Mapping):
                for k, v in inner.items():
                    if not isinstance(k, str):
                        raise SpecError(
                            _dotted((None, 0, entry, shown(k))),
                            f"a key must be a string, got the {_kind(k)} {shown(k)} "
                            "(in YAML, quote it)",
                        )
                    stack.append((v, depth + 1, entry, k))
            else:
                stack.extend((v, depth + 1, entry, i) for i, v in enumerate(inner))
        elif inner is not None and not isinstance(inner, PLAIN):
            date = type(inner).__name__ in ("date", "datetime")
            raise SpecError(
                _dotted(entry) or key,
                f"must be a string, number, boolean, null, list or mapping, got a "
                f"{type(inner).__name__}" + (" (quote a date in YAML)" if date else ""),
            )


def _kind(value) -> str:
    """What a value is, in words: ``integer``, ``number``, ``boolean``, ``null``, ..."""
    if value is None:
        return "null"
    kinds = {bool: "boolean", int: "integer", float: "number", tuple: "list"}
    return kinds.get(type(value), type(value).__name__)


def _dotted(entry) -> str:
    """The dotted key of a ``plain_data`` entry: ``domain.union[1].disk``."""
    parts = []
    while entry is not None:
        parts.append(entry[3])
        entry = entry[2]
    out = ""
    for part in reversed(parts):
        if isinstance(part, int):
            out += f"[{part}]"
        elif part:
            out = f"{out}.{part}" if out else str(part)
    return out
