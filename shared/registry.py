"""Registries by name with settings dataclasses (LeRobot's pattern), for strategies and coordinators alike.

A registered class names itself (``name``) and its settings (``Settings``, a frozen dataclass whose fields
carry units in their names). ``Registry.settings(name, overrides)`` builds the settings from their defaults
and ``key=value`` overrides, refusing unknown keys, and ``Registry.make`` instantiates the class with them.
Every module of the registry's package is imported on first use, so that adding a class is adding a file.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import pkgutil
import types
import typing
from collections.abc import Mapping
from typing import Any, Generic, TypeVar

T = TypeVar("T")

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


class SettingsKeyError(KeyError):
    """A settings override names a key the settings do not have, or gives it a bad value."""

    def __init__(self, message: str) -> None:
        super().__init__(message)
        self.message = message

    def __str__(self) -> str:
        return self.message


@dataclasses.dataclass(frozen=True)
class NoSettings:
    """The settings of a class that has none."""


class Registry(Generic[T]):
    """Classes of one role (strategy, coordinator) by name, loaded lazily from the modules of ``package``."""

    def __init__(self, role: str, package: str) -> None:
        self.role = role
        self.package = package
        self._classes: dict[str, type[T]] = {}
        self._loaded = False

    def register(self, cls: type[T]) -> type[T]:
        """Class decorator: make ``cls`` available as ``cls.name``; a second class of one name is an error."""
        name = cls.name  # type: ignore[attr-defined]
        if name in self._classes and self._classes[name] is not cls:
            raise ValueError(f"{self.role} name {name!r} registered twice")
        settings = getattr(cls, "Settings", NoSettings)
        if not (dataclasses.is_dataclass(settings) and isinstance(settings, type)):
            raise TypeError(f"{self.role} {name!r}: Settings must be a dataclass")
        self._classes[name] = cls
        return cls

    def _load(self) -> None:
        if self._loaded:
            return
        root = importlib.import_module(self.package)
        for info in sorted(pkgutil.iter_modules(root.__path__), key=lambda m: m.name):
            importlib.import_module(f"{self.package}.{info.name}")
        self._loaded = True

    def names(self) -> list[str]:
        """Return the registered names, sorted."""
        self._load()
        return sorted(self._classes)

    def get(self, name: str) -> type[T]:
        """Return the class registered as ``name``; raise KeyError naming the known ones."""
        self._load()
        if name not in self._classes:
            raise KeyError(f"unknown {self.role} {name!r}; known: {', '.join(sorted(self._classes))}")
        return self._classes[name]

    def settings(self, name: str, overrides: Mapping[str, Any] | None = None) -> Any:
        """Return the settings of ``name`` with ``overrides``; raise SettingsKeyError for a bad key."""
        return with_overrides(getattr(self.get(name), "Settings", NoSettings)(), overrides or {}, name)

    def make(self, name: str, settings: Any = None, **runtime: Any) -> T:
        """Instantiate ``name`` with its settings (defaults when None) and runtime collaborators."""
        cls = self.get(name)
        return cls(settings if settings is not None else self.settings(name), **runtime)


def with_overrides(settings: Any, overrides: Mapping[str, Any], owner: str) -> Any:
    """Return ``settings`` (a dataclass) with ``overrides``; strings are parsed by the field's type."""
    fields = {f.name: f for f in dataclasses.fields(settings)}
    hints = typing.get_type_hints(type(settings))
    changes = {}
    for key, raw in overrides.items():
        if key not in fields:
            known = ", ".join(sorted(fields)) or "none"
            raise SettingsKeyError(f"{owner}: unknown setting {key!r}; known: {known}")
        try:
            changes[key] = parse_value(raw, hints[key])
        except (TypeError, ValueError) as exc:
            raise SettingsKeyError(f"{owner}: setting {key!r}: {exc}") from None
    try:
        return dataclasses.replace(settings, **changes)
    except (TypeError, ValueError) as exc:
        raise SettingsKeyError(f"{owner}: {exc}") from None


def parse_value(raw: Any, hint: Any) -> Any:
    """Return ``raw`` (a string from a command line, or a value from a file) as a value of type ``hint``."""
    origin = typing.get_origin(hint)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(hint) if a is not type(None)]
        if raw is None or (isinstance(raw, str) and raw.lower() in ("none", "null")):
            return None
        return parse_value(raw, args[0])
    if origin is tuple:
        items = raw.split(",") if isinstance(raw, str) else list(raw)
        kinds = typing.get_args(hint)
        kinds = [kinds[0]] * len(items) if len(kinds) == 2 and kinds[1] is Ellipsis else list(kinds)
        if len(items) != len(kinds):
            raise ValueError(f"expected {len(kinds)} comma-separated values, got {len(items)}")
        return tuple(parse_value(v, k) for v, k in zip(items, kinds, strict=True))
    if hint is bool:
        return _parse_bool(raw)
    if hint is int:
        if isinstance(raw, bool) or (isinstance(raw, float) and not raw.is_integer()):
            raise ValueError(f"not an integer: {raw!r}")
        return int(raw)
    if hint is float:
        if isinstance(raw, bool):
            raise ValueError(f"not a number: {raw!r}")
        value = float(raw)
        if not math.isfinite(value):
            raise ValueError(f"not a finite number: {raw!r}")
        return value
    if hint is str:
        return str(raw)
    raise TypeError(f"cannot set a field of type {hint!r} from {raw!r}")


def _parse_bool(raw: Any) -> bool:
    """Return a bool from a bool or one of the usual words."""
    if isinstance(raw, bool):
        return raw
    low = str(raw).strip().lower()
    if low in _TRUE:
        return True
    if low in _FALSE:
        return False
    raise ValueError(f"not a boolean: {raw!r}")


def settings_dict(settings: Any) -> dict[str, Any]:
    """Return the settings as a JSON-able dict (tuples as lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(settings).items()}
