"""A package's public face, imported on first use.

Each stage package lists the names it gives and the module of its own that
holds each one. A name's module is imported when the name is first asked
for, so that ``import swarmplan_cli.scenario`` does not pull in numba or
matplotlib through a sibling module that the caller never uses (the same idea
as Scientific Python's SPEC 1, "lazy loading of submodules and functions").
"""

from __future__ import annotations

import importlib

__all__ = ["face"]


def face(package: str, modules: dict[str, list[str]]):
    """``__getattr__``, ``__dir__`` and ``__all__`` for a package whose names live in its modules.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    modules : dict
        Module name (relative to the package) to the public names it holds.

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)``, to be bound at the package's top level.
    """
    home = {name: mod for mod, names in modules.items() for name in names}
    names = sorted(home)

    def __getattr__(name: str):
        if name not in home:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{home[name]}"), name)

    def __dir__():
        return names

    return __getattr__, __dir__, names
