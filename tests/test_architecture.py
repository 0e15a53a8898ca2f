"""The architecture of docs/architecture.md, checked on the source (the layer order itself is
import-linter's contract in pyproject.toml, run by ``make test``).

* no module imports another package's private names (``_x`` modules or names);
* matplotlib only in ``plot/``, dask/distributed only in ``analysis/_dask.py``, the lab-file
  readers (pyuff, npTDMS, h5py) only in ``io/``;
* imports at module level, except the optional heavy dependencies and the plotting functions
  that result objects' ``plot()`` methods load at call time;
* ``import creepgroan`` and the ``presets`` command load none of the heavy dependencies.
"""

from __future__ import annotations

import ast
import functools
import subprocess
import sys
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PACKAGE = SRC / "creepgroan"

#: Third-party modules only their one home may import: (prefix, allowed path prefixes).
CONFINED = {
    "matplotlib": ("creepgroan/plot/",),
    "dask": ("creepgroan/analysis/_dask.py",),
    "distributed": ("creepgroan/analysis/_dask.py",),
    "pyuff": ("creepgroan/io/",),
    "nptdms": ("creepgroan/io/",),
    "h5py": ("creepgroan/io/",),
}

#: Imports that may stay inside functions: heavy or optional, needed on one path only.
CALL_TIME = (
    "creepgroan.plot",
    "matplotlib",
    "dask",
    "distributed",
    "pyuff",
    "nptdms",
    "h5py",
    "pint",
    "cma",
    "tqdm",
    # only for a spectrum window other than Hann or boxcar (seconds of import otherwise)
    "scipy.signal",
    # only for MATLAB files (it loads scipy.sparse; every command writing NetCDF would pay)
    "scipy.io",
    # xarray (and pandas) only where a Dataset is made or read: `simulate --out x.nc` builds
    # and writes its result without them (creepgroan._dataset, io/netcdf.py)
    "xarray",
    "h5netcdf",
)

#: Modules whose function-level imports are deliberate (start-up, cycle breaking), with why.
CALL_TIME_MODULES = {
    # the command line loads each command's module on demand (start-up time)
    "creepgroan/cli/",
    # the lazy top-level namespace
    "creepgroan/__init__.py",
    # numba's configuration, read only when the kernel cache is refreshed
    "creepgroan/solvers/__init__.py",
    # the warm-up problems run the kernels whose faces call ensure_compiled (an import cycle)
    "creepgroan/solvers/kernels.py",
    # listing and printing presets builds no model (start-up of `creepgroan presets`)
    "creepgroan/io/presets.py",
    # the switch method and the smooth integrator's face import each other
    "creepgroan/solvers/switch.py",
    # scipy.integrate only for the Prandtl-Tomlinson friction curve (every command loads friction)
    "creepgroan/friction/tomlinson.py",
    # the process pool and the dask cluster of maps and studies, loaded when work runs in
    # parallel (the module moved out of analysis/maps.py)
    "creepgroan/analysis/tasks.py",
    # numba's cache loader is patched once the kernels' package has chosen the cache directory
    # (which has to happen before numba is imported)
    "creepgroan/_numba.py",
}

HEAVY = ("matplotlib", "dask", "distributed", "pyuff", "nptdms", "h5py")


@functools.cache
def _modules() -> tuple[tuple[str, ast.Module], ...]:
    """Every module of the package, parsed once for all the checks of this file."""
    return tuple(
        (rel, ast.parse(path.read_text(encoding="utf-8"), filename=rel))
        for path in sorted(PACKAGE.rglob("*.py"))
        for rel in [path.relative_to(SRC).as_posix()]
    )


def _package_of(rel: str) -> tuple[str, ...]:
    """The package a module belongs to (``creepgroan/io/x.py`` -> creepgroan.io; a package's
    ``__init__.py`` belongs to the package itself)."""
    return tuple(rel.removesuffix(".py").split("/")[:-1])


def _imports(tree):
    """(node, module, imported names, inside a function) for every import."""
    return _IMPORTS[tree] if tree in _IMPORTS else _IMPORTS.setdefault(tree, _find_imports(tree))


#: The imports of each parsed module (the trees of :func:`_modules` live as long as the file).
_IMPORTS: dict = {}


def _find_imports(tree) -> list:
    nested = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            for sub in ast.walk(node):
                if isinstance(sub, ast.Import | ast.ImportFrom):
                    nested.add(id(sub))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.append((node, node.module, [a.name for a in node.names], id(node) in nested))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                found.append((node, alias.name, [], id(node) in nested))
    return found


def _private_owner(module: str, names: list[str]) -> list[tuple[str, tuple[str, ...]]]:
    """Private things a ``from module import names`` reaches, each with the package that owns
    it: a ``_x`` module is private to the package holding it, a ``_x`` name to the package of
    the module defining it."""
    parts = module.split(".")
    for i, part in enumerate(parts):
        if part.startswith("_") and not part.startswith("__"):
            return [(module, tuple(parts[:i]))]
    is_package = (SRC / Path(*parts)).is_dir()
    owner = tuple(parts) if is_package else tuple(parts[:-1])
    return [
        (f"{module}.{name}", owner)
        for name in names
        if name.startswith("_") and not name.startswith("__")
    ]


def test_no_module_imports_another_packages_private_names():
    bad = []
    for rel, tree in _modules():
        here = _package_of(rel)
        for node, module, names, _ in _imports(tree):
            if not module.startswith("creepgroan"):
                continue
            for thing, owner in _private_owner(module, names):
                if here[: len(owner)] != owner:
                    bad.append(f"{rel}:{node.lineno}: {thing} (private to {'.'.join(owner)})")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("dependency", sorted(CONFINED))
def test_heavy_dependencies_are_imported_only_where_they_are_used(dependency):
    homes = CONFINED[dependency]
    bad = []
    for rel, tree in _modules():
        for node, module, _, _ in _imports(tree):
            if module.split(".")[0] == dependency and not rel.startswith(homes):
                bad.append(f"{rel}:{node.lineno}: imports {module}")
    assert not bad, "\n".join(bad)


def test_imports_are_at_module_level_unless_heavy_or_optional():
    bad = []
    for rel, tree in _modules():
        if rel.startswith(tuple(CALL_TIME_MODULES)):
            continue
        for node, module, _, nested in _imports(tree):
            if nested and not any(module == m or module.startswith(m + ".") for m in CALL_TIME):
                bad.append(f"{rel}:{node.lineno}: imports {module} inside a function")
    assert not bad, "\n".join(bad)


def test_import_and_the_presets_command_load_no_heavy_dependency():
    code = (
        "import sys, creepgroan, creepgroan.io.presets, creepgroan.cli.presets; "
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    assert out.stdout.strip() == "", f"loaded at import: {out.stdout.strip()}"


def test_private_name_check_catches_a_violation():
    """The checker itself: a reach into another package's private module is found."""
    tree = ast.parse("from creepgroan.solvers import _system\nfrom creepgroan.io._readers import x")
    found = [
        owner
        for _, module, names, _ in _imports(tree)
        for _, owner in _private_owner(module, names)
    ]
    assert found == [("creepgroan", "solvers"), ("creepgroan", "io")]
    assert _package_of("creepgroan/analysis/ramps.py") == ("creepgroan", "analysis")
    assert _package_of("creepgroan/identify/bristle/__init__.py") == (
        "creepgroan",
        "identify",
        "bristle",
    )
    inside = ast.parse("from creepgroan.identify.bristle.objective import _Evaluator")
    ((_, module, names, _),) = _imports(inside)
    assert _private_owner(module, names) == [
        ("creepgroan.identify.bristle.objective._Evaluator", ("creepgroan", "identify", "bristle"))
    ]


def test_below_the_pictures_plot_is_imported_only_when_a_picture_is_asked_for():
    """The import-linter contract lets result objects' plot() import from plot/ (the one
    upward edge); this keeps that edge inside functions, so matplotlib never loads with them."""
    bad = []
    for rel, tree in _modules():
        if rel.startswith(("creepgroan/plot/", "creepgroan/cli/")):
            continue
        for node, module, _, nested in _imports(tree):
            if module.startswith("creepgroan.plot") and not nested:
                bad.append(f"{rel}:{node.lineno}: imports {module} at module level")
    assert not bad, "\n".join(bad)
