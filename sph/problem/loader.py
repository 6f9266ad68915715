"""Reading a spec's YAML (or JSON) text: plain data of a bounded size, or one refusal.

``load(text, name)`` is yaml.safe_load with what a spec file needs and nothing else:

* the size is bounded while the text is composed, before anything walks the result: at
  most ``MAX_DEPTH`` nested lists and mappings and ``MAX_NODES`` values in all, a value
  that a YAML alias repeats counted each time it appears (so a few lines of nested
  anchors cannot expand to billions of values); ``read`` also refuses a file above
  ``MAX_BYTES``;
* only plain data: strings, numbers, booleans, null, lists and mappings. An unquoted date
  stays the string it is written as (YAML 1.1 would read ``2020-01-01`` as a date), and a
  tag for anything else (``!!binary``, ``!!set``, ``!!timestamp``, ``!!python/...``, a
  local ``!tag``) is refused;
* every failure is a :class:`SpecError` of one line, with the line and column in the text
  where YAML says it is, and no excerpt of the structure.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from sph.problem.errors import SpecError, excerpt
from sph.problem.validate import MAX_DEPTH, MAX_NODES

MAX_BYTES = 10_000_000  # the largest spec file read (a polygon of 1e5 vertices is ~2 MB)
TAG = "tag:yaml.org,2002:"
PLAIN_TAGS = {TAG + t for t in ("str", "int", "float", "bool", "null", "seq", "map", "merge")}


class _Refusal(Exception):
    """A refusal found while composing, raised through PyYAML with its position."""

    def __init__(self, mark, message: str) -> None:
        super().__init__(message)
        self.mark, self.message = mark, message


class _Loader(yaml.SafeLoader):
    """SafeLoader that counts as it composes and knows no dates (module docstring)."""

    yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers if tag != TAG + "timestamp"]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.depth = 0
        self.sizes: dict[int, int] = {}  # id(node) -> its values, aliases expanded

    def compose_node(self, parent, index):  # type: ignore[no-untyped-def]
        if self.check_event(yaml.AliasEvent):
            mark = self.peek_event().start_mark
            node = super().compose_node(parent, index)
            if id(node) not in self.sizes:  # an alias inside what its anchor names
                raise _Refusal(mark, "an alias repeats the list or mapping that holds it")
            return node
        mark = self.peek_event().start_mark
        nested = self.check_event(yaml.SequenceStartEvent, yaml.MappingStartEvent)
        self.depth += nested
        if self.depth > MAX_DEPTH:
            raise _Refusal(mark, f"lists and mappings nest deeper than {MAX_DEPTH} levels")
        node = super().compose_node(parent, index)
        self.depth -= nested
        if node.tag not in PLAIN_TAGS:
            tag = node.tag.replace(TAG, "!!")
            raise _Refusal(
                mark,
                f"the tag {excerpt(tag, 40)} is not allowed (a spec is plain YAML: strings, "
                "numbers, lists, mappings)",
            )
        size = 1
        if isinstance(node, yaml.SequenceNode):
            size += sum(self.sizes[id(v)] for v in node.value)
        elif isinstance(node, yaml.MappingNode):
            size += sum(self.sizes[id(k)] + self.sizes[id(v)] for k, v in node.value)
        if size > MAX_NODES:
            raise _Refusal(
                mark,
                f"holds more than {MAX_NODES} values (each repeat of a YAML alias counted); "
                "a spec is far smaller",
            )
        self.sizes[id(node)] = size
        return node


def _at(mark) -> str:
    return f"line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""


def load(text: str, name: str = "spec", key: str = "spec") -> object:
    """The plain data of the YAML ``text`` (``name`` says where it comes from in a refusal,
    which names ``key``)."""
    loader = _Loader(text)
    try:
        return loader.get_single_data()
    except _Refusal as err:
        raise SpecError(key, f"{name}: {_at(err.mark)}: {err.message}") from None
    except yaml.MarkedYAMLError as err:
        mark = err.problem_mark or err.context_mark
        problem = " ".join(str(err.problem or err.context or "").split())
        where = f"{_at(mark)}: " if mark is not None else ""
        raise SpecError(key, f"{name} is not valid YAML: {where}{excerpt(problem, 100)}") from None
    except yaml.YAMLError as err:
        raise SpecError(key, f"{name} is not valid YAML: {excerpt(str(err), 100)}") from None
    except (ValueError, TypeError, OverflowError) as err:  # a value its tag cannot construct
        raise SpecError(
            key, f"{name} has a value YAML cannot read: {excerpt(str(err), 80)}"
        ) from None
    finally:
        loader.dispose()


def read(path: str) -> object:
    """The plain data of the spec file ``path``: at most MAX_BYTES of UTF-8 YAML or JSON."""
    shown_path = excerpt(path, 80)
    try:
        with Path(path).open("rb") as file:
            data = file.read(MAX_BYTES + 1)
    except OSError as err:
        raise SpecError("spec", f"cannot read {shown_path}: {err.strerror or err}") from None
    if len(data) > MAX_BYTES:
        raise SpecError(
            "spec", f"{shown_path} is larger than {MAX_BYTES / 1e6:g} MB; a spec is far smaller"
        )
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise SpecError(
            "spec", f"{shown_path} is not UTF-8 text (byte {err.start + 1} cannot be read)"
        ) from None
    return load(text, excerpt(Path(path).name, 40))  # a refusal gives the line and column
