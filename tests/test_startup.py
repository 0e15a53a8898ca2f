"""Start-up: what the light commands import, the lazy namespaces, the compile notice.

Each check runs a fresh interpreter (``sys.modules`` of this test process holds
everything the other tests imported). Nothing here is timed: the start-up times
are measured by ``benchmarks/bench_startup.py``.
"""

from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import creepgroan
from creepgroan.cli import main as cli_main

HEAVY = ("numba", "scipy.signal", "xarray", "dask", "matplotlib")
PACKAGES = ("", ".analysis", ".identify", ".countermeasures", ".signals", ".io", ".plot")


def _python(code: str, **env) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env={**os.environ, **env},
        timeout=600,
        check=False,
    )


def _imported_after(code: str, modules=HEAVY) -> list[str]:
    report = f"print(json.dumps([m for m in {list(modules)!r} if m in sys.modules]))"
    probe = f"{code}\nimport json, sys\n{report}"
    res = _python(probe)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(
    "argv", [["presets"], ["presets", "show", "idealized-brake"], ["--help"], ["simulate", "-h"]]
)
def test_light_commands_do_not_import_the_numerical_stack(argv):
    code = (
        "import contextlib, io\n"
        "from creepgroan.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        "    try:\n"
        f"        rc = main({argv!r})\n"
        "    except SystemExit as exc:\n"
        "        rc = exc.code\n"
        "assert rc == 0, rc"
    )
    heavy = HEAVY if argv[0] != "simulate" else ("numba", "xarray", "dask", "matplotlib")
    assert _imported_after(code, heavy) == []


def test_simulate_path_builds_and_writes_a_dataset_without_probing_libraries(tmp_path):
    """What a warm `simulate --out` imports beyond its kernels: no scipy.signal (the summary's
    spectrum is numpy), no scipy.io (MATLAB files only), and xarray does not import dask,
    distributed or pint to ask whether an array is theirs, nor to find a dask scheduler when
    writing (none of them is loaded)."""
    out = tmp_path / "x.nc"
    code = (
        "import numpy as np\n"
        "import xarray as xr\n"
        "import creepgroan.simulation, creepgroan.signals.stickslip\n"
        "from creepgroan.io.netcdf import read_netcdf, write_netcdf\n"
        "from creepgroan.signals.spectrum import dominant_frequency\n"
        "t = np.arange(4000) / 2000.0\n"
        "x = np.sin(2 * np.pi * 36.25 * t)\n"
        "assert abs(dominant_frequency(x, 2000.0) - 36.25) < 0.02\n"
        "ds = xr.Dataset({'a': ('time', x, {'units': 'rad'})},"
        " coords={'time': t})\n"
        f"write_netcdf(ds, {str(out)!r})\n"
        f"assert read_netcdf({str(out)!r}).equals(ds)"
    )
    probed = ("scipy.signal", "scipy.io", "dask", "distributed", "pint")
    assert _imported_after(code, probed) == []


def test_simulate_writes_netcdf_without_xarray_or_pandas(tmp_path):
    """`simulate --out x.nc` builds its result as plain parts and writes them through
    h5netcdf: xarray and pandas (most of its start-up otherwise) stay unloaded. The file is
    one xarray reads, with the simulation's variables."""
    out = tmp_path / "x.nc"
    argv = ["simulate", "idealized-brake", "--duration", "0.05", "--out", str(out)]
    code = (
        "import contextlib, io\n"
        "from creepgroan.cli.main import main\n"
        "with contextlib.redirect_stdout(io.StringIO()):\n"
        f"    assert main({argv!r}) == 0"
    )
    assert _imported_after(code, ("xarray", "pandas", "scipy.io", "matplotlib")) == []
    ds = creepgroan.read_netcdf(out)
    assert ds.sizes["time"] == 1001 and ds["torsion_angle"].attrs["units"] == "rad"
    assert ds["stick"].dtype == bool and "[friction]" in ds.attrs["model_toml"]


def test_import_creepgroan_is_light():
    assert _imported_after("import creepgroan", (*HEAVY, "scipy", "pyuff", "nptdms")) == []


def test_help_lists_every_command_with_a_line():
    res = subprocess.run(
        [sys.executable, "-m", "creepgroan.cli.main", "--help"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert res.returncode == 0, res.stderr
    for name in cli_main.COMMANDS:
        lines = [ln for ln in res.stdout.splitlines() if ln.strip().startswith(name)]
        assert lines, name
        assert cli_main.summary(name), name  # a description, from the module docstring


def test_summaries_read_without_import_match_the_docstrings():
    import importlib

    for name, module in cli_main.COMMANDS.items():
        text = cli_main.summary(name)
        doc = importlib.import_module(module).__doc__.strip().splitlines()[0]
        assert text in doc, (name, text, doc)


@pytest.mark.parametrize("package", PACKAGES)
def test_lazy_names_resolve_and_match_the_stub(package):
    mod = __import__(f"creepgroan{package}", fromlist=["_"])
    stub = Path(mod.__file__).with_suffix(".pyi")
    tree = ast.parse(stub.read_text())
    names = {
        alias.asname or alias.name
        for node in ast.walk(tree)
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert names <= set(mod.__all__)
    for name in names:
        assert getattr(mod, name) is not None, name
    assert set(dir(mod)) >= names


def test_a_name_that_is_also_a_module_stays_the_function():
    res = _python(
        "import creepgroan.analysis.stability, creepgroan.analysis.bifurcation\n"
        "from creepgroan import analysis\n"
        "assert callable(analysis.stability) and callable(analysis.bifurcation)\n"
        "assert analysis.stability.__module__ == 'creepgroan.analysis.stability'\n"
    )
    assert res.returncode == 0, res.stderr


def test_top_level_names_of_every_layer():
    for name in (
        "simulate",
        "creep_groan_map",
        "stability",
        "identify_bristle",
        "observe",
        "fit_frf",
        "dither_maps",
        "parameter_sweep",
        "run_manoeuvre",
        "load_preset",
        "Bristle",
        "TwoDof",
        "Rodas4",
        "summarize",
    ):
        assert name in creepgroan.__all__, name
    assert creepgroan.__version__
    with pytest.raises(AttributeError):
        creepgroan.no_such_name  # noqa: B018


def test_compile_notice_on_a_cold_cache_only(tmp_path):
    """A command whose kernels are not in the cache says it compiles; the same command then
    does not.

    The cache is a copy of this checkout's with the machine code of the smallest group
    (``stability``, the Jacobians) removed: the Coulomb preset runs the switch method, which
    needs that group, so the first run finds it cold and compiles it (about a second; an
    empty cache would compile every group the command needs, the same check at ten times the
    cost). A group the copy lacks as well is compiled too and named in the same notice.
    """
    from creepgroan.solvers.kernels import GROUPS, cache_dir

    cache = tmp_path / "cache"
    if cache_dir().is_dir():
        # Not the temporaries of numba (``NAME.tmp.UID``) and of the compile times
        # (``.NAME.PID``), renamed onto NAME once written: another test process saving to
        # the shared cache may rename one while it is copied.
        temporaries = shutil.ignore_patterns("*.tmp.*", ".creepgroan-compile-seconds.json.*")
        shutil.copytree(cache_dir(), cache, ignore=temporaries)
    removed = []
    for spec in GROUPS["stability"]:
        module, name = spec.split(":")
        for path in cache.glob(f"**/{module.rsplit('.', 1)[1]}.{name}-*"):
            path.unlink()
            removed.append(path)
    env = {"NUMBA_CACHE_DIR": str(cache)}
    argv = ["simulate", "idealized-brake-coulomb", "--duration", "0.01"]
    code = f"import sys\nfrom creepgroan.cli.main import main\nsys.exit(main({argv!r}))"
    first = _python(code, **env)
    assert first.returncode == 0, first.stderr
    assert "compiling solver kernels (first run only, about" in first.stderr
    assert "stability:" in first.stderr
    assert "stick-slip" in first.stdout or first.stdout.strip()
    assert all(p.is_file() for p in removed), "the compiled group is cached again"
    second = _python(code, **env)
    assert second.returncode == 0, second.stderr
    assert "compiling" not in second.stderr
    assert second.stdout == first.stdout


def test_compile_notice_on_an_empty_cache_directory(tmp_path):
    """An empty cache directory: `creepgroan stability` (one operating point's Jacobian, the
    smallest group) says it compiles, and names only that group; run again, it does not."""
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "empty")}
    argv = ["stability", "idealized-brake", "--speed", "0.2", "--pressure", "9"]
    code = f"import sys\nfrom creepgroan.cli.main import main\nsys.exit(main({argv!r}))"
    first = _python(code, **env)
    assert first.returncode == 0, first.stderr
    assert "compiling solver kernels (first run only, about" in first.stderr
    named = [ln.split(":")[0].strip() for ln in first.stderr.splitlines()[1:] if ":" in ln]
    assert named == ["stability"], first.stderr
    assert "eigenvalues" in first.stdout
    second = _python(code, **env)
    assert second.returncode == 0, second.stderr
    assert "compiling" not in second.stderr
    assert second.stdout == first.stdout


@pytest.mark.parametrize("part", ["helper", "main", "outputs"])
def test_radau_compile_helper_signatures_fit_their_functions(part):
    """Regression guard: the signatures the two-core compile of the ``radau`` group
    precompiles have one type per parameter of their function (a kernel change that adds
    an argument must update them, or the helper silently stops saving time)."""
    import inspect

    from creepgroan.solvers import kernels

    for dispatcher, sig in kernels._radau_signatures(part):
        params = inspect.signature(dispatcher.py_func).parameters
        assert len(sig) == len(params), dispatcher.py_func.__name__


def test_cache_goes_to_the_user_cache_directory_unless_set():
    code = (
        "import os\nos.environ.pop('NUMBA_CACHE_DIR', None)\n"
        "import creepgroan.solvers, numba.core.config as c\n"
        "print(c.CACHE_DIR)\nprint(creepgroan.solvers.default_cache_dir())"
    )
    res = _python(code)
    assert res.returncode == 0, res.stderr
    used, default = res.stdout.split()
    assert used == default
    src = Path(creepgroan.__file__).resolve().parent
    assert not Path(used).resolve().is_relative_to(src)
    set_dir = _python("import creepgroan.solvers, numba.core.config as c; print(c.CACHE_DIR)")
    assert set_dir.stdout.strip() == os.environ.get("NUMBA_CACHE_DIR", default)
