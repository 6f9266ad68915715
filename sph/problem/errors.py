"""Errors a user can cause: a bad run spec, problem or config.

A refusal is one line that names its key: the key and the message have their line breaks
and other control characters escaped, a long key is cut to an excerpt, and the whole text
is at most ``MESSAGE_LIMIT`` characters: the values a message quotes are excerpts already
(``sph.problem.validate.shown``), so that a refusal of a spec is a line of at most 200
characters; the limit is the last guard (a plugin that did not load adds its reason).
"""

KEY_LIMIT = 40  # characters of a key kept in a message (a key may come from the spec)
MESSAGE_LIMIT = 1000  # characters of ``str(error)`` at most


def one_line(text: str) -> str:
    """``text`` with each character that is not printable escaped as Python writes it in
    a string (a line break as ``\\n``, an escape as ``\\x1b``), so that it stays one line."""
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else repr(c)[1:-1] for c in text)


def excerpt(text: str, limit: int) -> str:
    """``text`` on one line, cut to its first ``limit`` characters and its length when
    longer (``aaaa... (1000000 characters)``)."""
    line = one_line(text[: limit + 1])
    if len(text) <= limit and len(line) <= limit:
        return line
    return f"{line[:limit]}... ({len(text)} characters)"


class SpecError(ValueError):
    """A run spec, problem or config value is invalid.

    ``key`` names the offending key (dotted for nested keys, e.g. ``boundary.x-.type``)
    so that the message can point the user at the exact place to fix.
    """

    def __init__(self, key: str, message: str):
        self.key = excerpt(str(key), KEY_LIMIT)
        text = f"{self.key}: {one_line(str(message))}" if key else one_line(str(message))
        if len(text) > MESSAGE_LIMIT:
            text = text[: MESSAGE_LIMIT - 4] + " ..."
        super().__init__(text)
