"""Registry of the benchmark systems: ``make(name, **params)`` and ``list_systems()``."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from symid.systems._base import System

_SYSTEMS: dict[str, type[System]] = {}


def register(cls):
    """Class decorator: make ``cls`` available as ``make(cls.name)``."""
    if not cls.name:
        raise ValueError(f"{cls.__name__} needs a non-empty 'name' to be registered")
    _SYSTEMS[cls.name] = cls
    return cls


def list_systems() -> list[str]:
    """Names of every registered system, sorted."""
    return sorted(_SYSTEMS)


def system_class(name: str) -> type[System]:
    """The class registered as ``name``; an error lists the known names."""
    try:
        return _SYSTEMS[name]
    except KeyError:
        raise ValueError(f"unknown system {name!r}; known: {list_systems()}") from None


def make(name: str, **params):
    """An instance of the system ``name`` with some constants overridden.

    Examples
    --------
    >>> from symid.systems import make
    >>> make("mobile-robot").Ts
    0.05
    """
    return system_class(name)(**params)
