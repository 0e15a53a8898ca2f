"""Fuzzing the command line in-process (``creepgroan.cli.main.main(argv)``) with hypothesis.

Generated model files, ``--set`` values, grid ranges, operating levels and truncated or
garbled lab files (CSV, UFF, TDMS, HDF5, NetCDF). The only outcomes allowed: success,
or exit code 2 with exactly one ``error:`` line; never a traceback, and never a file
left behind by a failed command. Example counts are modest to keep the suite fast.
"""

from __future__ import annotations

import contextlib
import gc
import io
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import creepgroan
from creepgroan.cli.main import main
from creepgroan.io.presets import preset_text

FUZZ = settings(
    max_examples=15,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    derandomize=True,
)


@pytest.fixture(scope="module", autouse=True)
def _collect_only_what_the_commands_made():
    """Each ``run_cli``'s ``gc.collect()`` walks only the objects made after this module began.

    What the collection is there to find, the garbage a command leaves (a file that only a
    reference cycle held), is all made after the freeze; a collection of the test process's
    whole heap (numba, xarray, pandas, hypothesis) cost many times what most commands do.
    """
    gc.collect()
    gc.freeze()
    yield
    gc.unfreeze()


def _listing(d: Path) -> list[str]:
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def run_cli(argv: list[str], directory: Path, files: dict[str, bytes] | None = None) -> int:
    """Run ``argv`` in ``directory``; check the allowed outcomes; return the exit code."""
    for name, data in (files or {}).items():
        (directory / name).write_bytes(data)
    before = _listing(directory)
    err = io.StringIO()
    cwd = os.getcwd()
    os.chdir(directory)
    try:
        # as in a real run: third-party warnings are shown (folded into an error line),
        # not raised as pytest's "error" filter would
        with (
            warnings.catch_warnings(),
            contextlib.redirect_stderr(err),
            contextlib.redirect_stdout(io.StringIO()),
        ):
            warnings.simplefilter("default")
            warnings.simplefilter("error", ResourceWarning)
            rc = main(argv)
            gc.collect()  # an unclosed file shows up here, as an error
    finally:
        os.chdir(cwd)
    text = err.getvalue()
    assert "Traceback" not in text, text
    assert rc in (0, 2), (rc, argv, text)
    if rc == 2:
        errors = [ln for ln in text.splitlines() if ln.startswith("error: ")]
        assert len(errors) == 1, (argv, text)
        assert _listing(directory) == before, ("files left behind", argv)
    return rc


@contextlib.contextmanager
def scratch():
    with tempfile.TemporaryDirectory() as tmp:
        yield Path(tmp)


# ----------------------------------------------------------------------------------------
# Values
# ----------------------------------------------------------------------------------------

number_text = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["0", "-0", "1e308", "1e-320", "nan", "inf", "-1", "0.2", "9", "1e400"]),
)
junk_text = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)
value_text = st.one_of(
    number_text, junk_text, st.sampled_from(['"3 kg"', '"2 bar"', "[1, 2]", "true"])
)

SET_KEYS = (
    "shaft.inertia",
    "shaft.stiffness",
    "shaft.damping",
    "shaft.radius",
    "pad.mass",
    "pad.stiffness",
    "pad.damping",
    "friction.mu_static",
    "friction.mu_dynamic",
    "friction.stribeck_velocity",
    "friction.sigma0",
    "brake.pressure_area",
    "operating.speed",
    "operating.pressure",
    "model.type",
    "friction.law",
    "no.such",
)


@FUZZ
@given(key=st.sampled_from(SET_KEYS), value=value_text)
def test_set_values(key, value):
    with scratch() as d:
        run_cli(["stability", "idealized-brake", "--set", f"{key}={value}"], d)


_PRESET = preset_text("idealized-brake")
_LINES = _PRESET.splitlines(keepends=True)
_VALUE_LINES = [i for i, ln in enumerate(_LINES) if "=" in ln and not ln.lstrip().startswith("#")]


@st.composite
def model_files(draw) -> bytes:
    lines = list(_LINES)
    for _ in range(draw(st.integers(1, 3))):
        how = draw(st.sampled_from(["value", "delete", "truncate", "junk-line"]))
        i = draw(st.sampled_from(_VALUE_LINES))
        if i >= len(lines):
            continue
        if how == "value":
            key = lines[i].split("=", 1)[0]
            lines[i] = f"{key}= {draw(value_text)}\n"
        elif how == "delete":
            del lines[i]
        elif how == "truncate":
            text = "".join(lines)
            cut = draw(st.integers(0, len(text)))
            lines = [text[:cut]]
        else:
            lines.insert(i, draw(junk_text) + "\n")
    return "".join(lines).encode("utf-8", "surrogatepass")


@FUZZ
@given(text=model_files())
def test_model_files(text):
    with scratch() as d:
        run_cli(["stability", "m.toml"], d, {"m.toml": text})


range_text = st.lists(st.one_of(number_text, junk_text), min_size=1, max_size=4).map(":".join)


@FUZZ
@given(speed=range_text, load=range_text, kind=st.sampled_from(["--pressure", "--normal-force"]))
def test_map_ranges(speed, load, kind):
    """A valid grid is refused at the output (a missing directory): no map is computed."""
    with scratch() as d:
        rc = run_cli(
            ["map", "idealized-brake", f"--speed={speed}", f"{kind}={load}", "--out", "no/m.nc"],
            d,
        )
        assert rc == 2


level_text = st.one_of(
    number_text,
    st.tuples(number_text, number_text).map(":".join),
    junk_text,
)


@FUZZ
@given(speed=level_text, pressure=level_text)
def test_simulate_levels(speed, pressure):
    """Two milliseconds of simulation at whatever operating point is accepted."""
    with scratch() as d:
        run_cli(
            [
                "simulate",
                "idealized-brake",
                "--duration",
                "0.002",
                f"--speed={speed}",
                f"--pressure={pressure}",
                "--out",
                "o.nc",
            ],
            d,
        )


# ----------------------------------------------------------------------------------------
# Lab files
# ----------------------------------------------------------------------------------------

FORMATS = {"csv": ".csv", "uff": ".uff", "tdms": ".tdms", "hdf5": ".h5", "netcdf": ".nc"}


@pytest.fixture(scope="module")
def lab_files() -> dict[str, bytes]:
    from creepgroan.io.synthetic import write_recording

    sim = creepgroan.simulate(creepgroan.load_preset("idealized-brake"), 0.1, sample_rate=2000)
    out = {}
    with scratch() as d:
        for fmt, suffix in FORMATS.items():
            path = d / f"rec{suffix}"
            write_recording(sim, path, format=fmt, noise=0.0)
            out[fmt] = path.read_bytes()
    return out


DAMAGES = ("truncate", "flip", "zero-tail", "junk-insert")


def _damage(rng: np.random.Generator, how: str, size: int) -> tuple[int, bytes]:
    """Where the damage starts and the bytes it writes (none for a cut or zeroed tail)."""
    if how == "junk-insert":
        return int(rng.integers(0, size + 1)), rng.bytes(int(rng.integers(1, 65)))
    at = int(rng.integers(0, max(size, 1)))
    return at, rng.bytes(int(rng.integers(1, 17))) if how == "flip" else b""


def _damaged(data: bytes, how: str, at: int, junk: bytes) -> bytes:
    if how == "truncate":
        return data[:at]
    if how == "flip":
        return data[:at] + junk + data[at + len(junk) :]
    if how == "zero-tail":
        return data[:at] + bytes(len(data) - at)
    return data[:at] + junk + data[at:]


# Damaged files are drawn from a seeded generator rather than by hypothesis: hypothesis'
# replay of a drawn damage proved unreliable here (FlakyStrategyDefinition in full runs),
# and a named case (format, kind, seed) reproduces alone with its bytes printed below.
@pytest.mark.parametrize("how", DAMAGES)
@pytest.mark.parametrize("fmt", sorted(FORMATS))
@pytest.mark.parametrize("seed", [0, 1])
def test_damaged_lab_files(lab_files, fmt, how, seed):
    original = lab_files[fmt]
    rng = np.random.default_rng([seed, sorted(FORMATS).index(fmt), DAMAGES.index(how)])
    at, junk = _damage(rng, how, len(original))
    with scratch() as d:
        name = f"rec{FORMATS[fmt]}"
        damaged = _damaged(original, how, at, junk)
        try:
            run_cli(["detect", name], d, {name: damaged})
        except AssertionError as exc:
            raise AssertionError(f"{fmt} {how} at byte {at} of {len(original)}: {exc}") from None


def test_the_undamaged_lab_files_are_read(lab_files):
    with scratch() as d:
        for fmt, data in lab_files.items():
            name = f"rec{FORMATS[fmt]}"
            assert run_cli(["detect", name], d, {name: data}) == 0, fmt
