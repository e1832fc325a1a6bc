"""Lazy re-exports for a package's ``__init__`` (PEP 562).

A package that re-exports its main names (``from fmi_adapter import
FMIAdapter``) would import its heavy modules (rospy, fmpy, the plant's C)
for any import of any of its modules, a command's ``--help`` included.
With :func:`lazy_exports` the name's module is imported on first use.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, homes: Mapping[str, str]) -> tuple[Callable[[str], Any],
                                                                   Callable[[], list[str]]]:
    """The ``__getattr__`` and ``__dir__`` of `package`, which re-exports each
    name of `homes` from its module.

    Args:
        package: the package's ``__name__``.
        homes: exported name -> the module of the package that defines it
            (``{"FMIAdapter": "adapter"}``).

    Returns:
        the two functions, to assign in the package:
        ``__getattr__, __dir__ = lazy_exports(__name__, {...})``.
    """
    def __getattr__(name: str) -> Any:
        home = homes.get(name)
        if home is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{home}"), name)
        setattr(sys.modules[package], name, value)  # found directly from now on
        return value

    def __dir__() -> list[str]:
        return sorted(set(homes) | set(vars(sys.modules[package])))
    return __getattr__, __dir__
