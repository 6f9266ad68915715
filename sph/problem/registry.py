"""Registries of named methods: kernels, operators, integrators, ghost treatments and
boundary conditions, all kept the same way.

An entry is a frozen dataclass with ``name``, ``description``, the implementation and the
facts a user or a caller needs before choosing it (its constraints: support, constant
conductivity only, implicit, order, ...), listed by ``constraints()``. Every registry is
filled the same way, by decorating the implementation::

    @OPERATORS.register("gradient", conservative=True)
    def gradient(pairs): ...

which records ``Operator(name="gradient", description=<first docstring line>,
weights=gradient, conservative=True)``. ``python -m sph list`` prints every registry from
its entries, the spec checks names against them and the tests parametrise over them, so
registering a new entry is the only edit a new method needs.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Generic, Iterator, TypeVar

from sph.problem.errors import SpecError
from sph.problem.validate import did_you_mean

T = TypeVar("T")


def first_line(doc: str | None) -> str:
    """The first sentence-line of a docstring, the default description of an entry."""
    for line in (doc or "").strip().splitlines():
        if line.strip():
            return line.strip()
    return ""


class Entry:
    """Mixin of registry entries: ``constraints()`` lists every field but the callables."""

    name: str
    description: str

    def constraints(self) -> dict:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("name", "description") or callable(value):
                continue
            out[f.name] = value
        return out


class Registry(Generic[T]):
    """Entries of type ``entry`` by name, in registration order; ``kind`` names the spec key
    they answer and ``implementation`` the entry field that holds the decorated object."""

    def __init__(self, kind: str, entry: type, implementation: str):
        self.kind, self.entry, self.implementation = kind, entry, implementation
        self._entries: dict[str, T] = {}

    def register(self, name: str, **constraints):
        """Decorator: register the decorated object as entry ``name`` with ``constraints``;
        its docstring's first line is the description."""

        def add(obj):
            self.add(
                self.entry(
                    name=name,
                    description=first_line(obj.__doc__),
                    **{self.implementation: obj},
                    **constraints,
                )
            )
            return obj

        return add

    def add(self, entry: T) -> T:
        name = entry.name
        if not name or name in self._entries:
            raise ValueError(f"{self.kind} {name!r}: empty or already registered")
        if not entry.description:
            raise ValueError(f"{self.kind} {name!r}: an entry needs a description")
        self._entries[name] = entry
        return entry

    def remove(self, name: str) -> None:
        """Unregister ``name`` (examples and tests that register a toy entry clean up)."""
        del self._entries[name]

    def __getitem__(self, name: str) -> T:
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise SpecError(
                self.kind,
                f"unknown {self.kind} {name!r}{did_you_mean(name, self)}; valid: {', '.join(self)}",
            ) from None

    def __contains__(self, name) -> bool:
        return isinstance(name, str) and name in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._entries))

    def __len__(self) -> int:
        return len(self._entries)

    def entries(self) -> list[T]:
        return list(self._entries.values())
