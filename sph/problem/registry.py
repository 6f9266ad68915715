"""Registries of named methods, all kept the same way: kernels, operators, ghost treatments,
integrators and boundary conditions here, the reference methods (``reference.METHODS``) and
the standard cases (``analysis.studies.standard.CASES``) above.

An entry is a frozen dataclass with ``name``, ``description``, the implementation and the
facts a user or a caller needs before choosing it (its constraints: support, constant
conductivity only, implicit, order, ...), listed by ``constraints()``. Every registry is
filled the same way, by decorating the implementation::

    @OPERATORS.register("gradient", conservative=True)
    def gradient(pairs): ...

which records ``Operator(name="gradient", description=<first docstring line>,
weights=gradient, conservative=True)``. ``python -m sph list`` prints every registry from
its entries, the spec checks names against them (``choose``: "unknown operator 'x' (did
you mean ...); valid: ...") and the tests parametrise over them, so registering a new
entry is the only edit a new method needs.

Plugins: a registry with an entry-point ``group`` (``sph.kernels``, ``sph.operators``, ...;
docs/extending.md) imports the object each installed entry point of that group names,
once, before its first lookup or listing; that import registers the plugin's entries with
the same decorator. A plugin that fails (an import error, a name already taken) is
skipped with one warning line naming its distribution and entry point, and what it
registered before failing is removed: runs that do not name its entries go on, and a run
that does is refused with the reason.
"""

from __future__ import annotations

import functools
import logging
import sys
from dataclasses import Field, dataclass, field, fields
from importlib import metadata
from types import FrameType
from typing import Any, Callable, ClassVar, Generic, Iterable, Iterator, Protocol, TypeVar

from sph.problem.errors import SpecError
from sph.problem.validate import did_you_mean, listing, shown

T = TypeVar("T", bound="Entry")
F = TypeVar("F")  # the object a ``register`` decorator registers and gives back

log = logging.getLogger("sph.plugins")


class RegistryError(ValueError):
    """An entry that cannot be registered: no name, no description, a name taken."""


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
    __dataclass_fields__: ClassVar[dict[str, Field[Any]]]  # every entry is a dataclass

    def constraints(self) -> dict[str, Any]:
        out = {}
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in ("name", "description") or callable(value):
                continue
            out[f.name] = value
        return out


class EntryPointGroups(Protocol):
    """What ``metadata.entry_points()`` gives: SelectableGroups up to Python 3.11,
    EntryPoints from 3.12; both select a group."""

    def select(self, *, group: str) -> metadata.EntryPoints: ...


@functools.cache
def installed_entry_points() -> EntryPointGroups:
    """Every entry point of the installed distributions, read once a process."""
    return metadata.entry_points()


def plugin_label(point: metadata.EntryPoint) -> str:
    """``distribution 'x' 1.0, entry point sph.kernels: name = module``."""
    dist = getattr(point, "dist", None)
    where = f"distribution {dist.name!r} {dist.version}" if dist is not None else "a distribution"
    return f"{where}, entry point {point.group}: {point.name} = {point.value}"


@dataclass(eq=False)
class _Plugin:
    """A plugin being imported: its distribution, its top-level package and the
    (registry, name) it has added."""

    origin: str
    package: str
    added: list[tuple[Registry[Any], str]] = field(default_factory=list)

    def owns(self, module: str) -> bool:
        """Whether code of ``module`` is the plugin's (not a module it imports, such as the
        registries' own, whose built-in entries register on their first import)."""
        return module.partition(".")[0] == self.package


_LOADING: list[_Plugin] = []  # the plugins being imported, innermost last


def _registering_module() -> str:
    """The module of the code that registers: the first caller outside this module."""
    frame: FrameType | None = sys._getframe(1)
    while frame is not None and frame.f_globals is globals():
        frame = frame.f_back
    return frame.f_globals.get("__name__", "") if frame is not None else ""


def load_plugin(point: metadata.EntryPoint, registers: bool = True) -> tuple[object, str | None]:
    """The object ``point`` names, imported, and None; or, if that fails, None and the
    failure, said in one warning line. With ``registers`` (a plugin of a registry's
    group) the entries its package registers are marked with its distribution, and removed
    again if it fails."""
    dist = getattr(point, "dist", None)
    plugin = _Plugin(
        f"{dist.name} {dist.version}" if dist is not None else point.value,
        point.module.partition(".")[0],
    )
    if registers:
        _LOADING.append(plugin)
    try:
        return point.load(), None
    except Exception as err:  # any failure of a plugin's import: skipped, said in a line
        for registry, name in plugin.added:
            registry.remove(name)
        reason = str(err) if isinstance(err, RegistryError) else f"{type(err).__name__}: {err}"
        failure = f"{plugin_label(point)} ({' '.join(reason.split())})"
        log.warning("plugin not loaded, skipped: %s", failure)
        return None, failure
    finally:
        if registers:
            _LOADING.pop()


class Registry(Generic[T]):
    """Entries of type ``entry`` by name, in registration order; ``kind`` names the spec key
    they answer, ``implementation`` the entry field that holds the decorated object and
    ``group`` the entry-point group whose plugins add entries (None: no plugins)."""

    def __init__(
        self, kind: str, entry: Callable[..., T], implementation: str, group: str | None = None
    ) -> None:
        self.kind, self.entry, self.implementation, self.group = kind, entry, implementation, group
        self._entries: dict[str, T] = {}
        self._origins: dict[str, str] = {}  # name -> the plugin that registered it
        self._failed: list[str] = []  # plugins that did not load, with the reason
        self._loaded = group is None

    def register(self, name: str, **constraints: Any) -> Callable[[F], F]:
        """Decorator: register the decorated object as entry ``name`` with ``constraints``;
        its docstring's first line is the description."""

        def add(obj: F) -> F:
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
        if not name:
            raise RegistryError(f"a {self.kind} needs a name")
        if name in self._entries:
            by = self._origins.get(name)
            raise RegistryError(
                f"{self.kind} {name!r} is already registered ({f'by {by}' if by else 'built in'})"
            )
        if not entry.description:
            raise RegistryError(f"{self.kind} {name!r}: an entry needs a description")
        self._entries[name] = entry
        if _LOADING and _LOADING[-1].owns(_registering_module()):
            _LOADING[-1].added.append((self, name))
            self._origins[name] = _LOADING[-1].origin
        return entry

    def remove(self, name: str) -> None:
        """Unregister ``name`` (examples and tests that register a toy entry clean up)."""
        del self._entries[name]
        self._origins.pop(name, None)

    def load(self) -> None:
        """Import the plugins of ``group`` (once; every lookup and listing calls this)."""
        if self._loaded or self.group is None:  # no group: _loaded from the start
            return
        self._loaded = True  # first: a plugin that looks an entry up while it loads
        for point in installed_entry_points().select(group=self.group):
            _obj, failure = load_plugin(point)
            if failure:
                self._failed.append(failure)

    def origin(self, name: str) -> str | None:
        """The plugin (distribution and version) that registered ``name``; None if built in."""
        self.load()
        return self._origins.get(name)

    def unknown(self, name: object, also: Iterable[str] = ()) -> str:
        """The refusal of ``name``: the nearest valid name, every valid one (``also`` after
        the entries) and any plugin of the group that did not load."""
        valid = [*self, *also]
        text = (
            f"unknown {self.kind} {shown(name)}{did_you_mean(name, valid)}; valid: {listing(valid)}"
        )
        if self._failed:
            text += "; not loaded: " + "; ".join(self._failed)
        return text

    def choose(self, key: str, name: object) -> str:
        """``name`` if it is an entry, else a SpecError naming ``key`` (the spec key it came
        from, e.g. ``boundary.x-.type``)."""
        if not isinstance(name, str) or name not in self:  # a name is a str (__contains__)
            raise SpecError(key, self.unknown(name))
        return name

    def __getitem__(self, name: str) -> T:
        self.load()
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            raise SpecError(self.kind, self.unknown(name)) from None

    def get(self, name: str, default: T | None = None) -> T | None:
        """The entry ``name``, or ``default``."""
        return self._entries.get(name, default) if name in self else default

    def __contains__(self, name: object) -> bool:
        self.load()
        return isinstance(name, str) and name in self._entries

    def __iter__(self) -> Iterator[str]:
        self.load()
        return iter(list(self._entries))

    def __len__(self) -> int:
        self.load()
        return len(self._entries)

    def entries(self) -> list[T]:
        self.load()
        return list(self._entries.values())
