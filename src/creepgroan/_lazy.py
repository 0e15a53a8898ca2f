"""Lazy re-exports for the package namespaces (scientific Python's SPEC 1).

Each package ``__init__.py`` that re-exports names of its modules does so with
:func:`attach`: the names come from the ``__init__.pyi`` stub beside it (which
editors and type checkers read), and a module is imported only when one of its
names is first used, so that ``import creepgroan`` stays light.

A name that is both a re-exported function and a module of the same package
(``creepgroan.analysis.stability``) stays the function: the import system binds a
submodule onto its package when the submodule is first imported, which would
otherwise replace the function by the module.
"""

from __future__ import annotations

import ast
import sys
import types
from pathlib import Path

import lazy_loader


class _LazyPackage(types.ModuleType):
    """A package module that keeps re-exported names bound to the re-exported objects."""

    _creepgroan_shadowed: frozenset = frozenset()

    def __setattr__(self, name, value):
        if name in self._creepgroan_shadowed and isinstance(value, types.ModuleType):
            value = getattr(value, name)
        super().__setattr__(name, value)


def attach(package_name: str, filename: str, *, eager: tuple[str, ...] = ()):
    """``(__getattr__, __dir__, __all__)`` for package ``package_name`` from its stub.

    Parameters
    ----------
    package_name : str
        The package's ``__name__``.
    filename : str
        The package's ``__file__``; the stub is the ``.pyi`` beside it.
    eager : tuple of str
        Names the package defines itself, added to ``__all__``.
    """
    getattr_, dir_, all_ = lazy_loader.attach_stub(package_name, filename)
    module = sys.modules[package_name]
    names = set(all_)
    here = Path(filename).parent
    modules = {p.stem for p in here.glob("*.py")} | {
        p.parent.name for p in here.glob("*/__init__.py")
    }
    shadowed = frozenset((names & modules) - _stub_submodules(filename))
    if shadowed:
        module.__class__ = _LazyPackage
        module._creepgroan_shadowed = shadowed
    return getattr_, dir_, sorted(names | set(eager))


def _stub_submodules(filename: str) -> set[str]:
    """Names the stub imports as modules (``from . import x``)."""
    stub = Path(filename).with_suffix(".pyi")
    tree = ast.parse(stub.read_text(encoding="utf-8"))
    return {
        alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module is None
        for alias in node.names
    }
