"""Bad input, faults and late failures: one ``error:`` line, exit 2, nothing left behind.

The cases of :data:`CLI_CASES` and :data:`API_CASES` are the table of ``docs/errors.md``:
the tests run them, and :func:`test_docs_errors_table_is_current` checks that the table
in the document is the one they produce. After adding a case, regenerate it with
``.venv/bin/python tests/test_reliability.py``.
"""

from __future__ import annotations

import contextlib
import errno
import io
import os
import re
import signal
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import creepgroan
from creepgroan.analysis.limit_cycle import CycleSettings
from creepgroan.analysis.maps import Checkpoints, MapGrid, MapOptions, creep_groan_map
from creepgroan.cli._common import Outputs
from creepgroan.cli.main import main
from creepgroan.errors import DataWarning, ParameterError, Terminated

DOC = Path(__file__).resolve().parents[1] / "docs" / "errors.md"
BEGIN, END = "<!-- cases:begin -->", "<!-- cases:end -->"


@dataclass(frozen=True)
class Case:
    """One bad input: what it is, the command line, and where the error must point."""

    kind: str
    argv: tuple[str, ...]
    where: str


def _c(kind: str, argv: str, where: str) -> Case:
    return Case(kind, tuple(argv.split()), where)


SIM = "simulate idealized-brake --duration 0.01"
MAP = "map idealized-brake --speed 0.1:0.5:3 --pressure 1:9:3"
RAMP = "ramp idealized-brake --pressure 1:8"
BIF = "bifurcation idealized-brake --speed 0.2"
ROB = "robustness idealized-brake --speed 0.1:0.5:3 --pressure 1:9:3 --scatter shaft.damping"

#: Bad command lines (run in a scratch directory holding the files of :func:`scratch`).
CLI_CASES: tuple[Case, ...] = (
    _c("no command", "", "creepgroan"),
    _c("unknown command", "groan", "creepgroan"),
    _c("unknown preset", "stability no-such-brake", "no-such-brake"),
    _c("model file with a TOML syntax error", "stability bad.toml", "bad.toml"),
    _c("model file that is not UTF-8", "stability binary.toml", "binary.toml"),
    _c("model file with a negative speed", "stability negative-speed.toml", "operating.speed"),
    _c("--set without '='", "stability idealized-brake --set shaft.damping", "--set"),
    _c("--set of an unknown key", "stability idealized-brake --set shaft.dumping=1", "dumping"),
    _c("--set of a non-number", "stability idealized-brake --set shaft.damping=abc", "damping"),
    _c("--set of a negative speed", "stability idealized-brake --set operating.speed=-1", "speed"),
    _c("--set of NaN", "stability idealized-brake --set shaft.stiffness=nan", "stiffness"),
    _c(
        "--set of a friction coefficient > 2",
        "stability idealized-brake --set friction.mu_static=3",
        "mu_static",
    ),
    _c("stability at a negative pressure", "stability idealized-brake --pressure -1", "--pressure"),
    _c("stability at a non-number speed", "stability idealized-brake --speed fast", "--speed"),
    _c("simulate: zero duration", "simulate idealized-brake --duration 0", "--duration"),
    _c("simulate: duration not a number", "simulate idealized-brake --duration 1s", "--duration"),
    _c("simulate: infinite duration", "simulate idealized-brake --duration inf", "--duration"),
    _c("simulate: negative speed", f"{SIM} --speed -1", "--speed"),
    _c("simulate: ramp with three parts", f"{SIM} --pressure 1:2:3", "--pressure"),
    _c("simulate: negative tolerance", f"{SIM} --rtol -1", "--rtol"),
    _c("simulate: unknown initial state", f"{SIM} --initial flying", "--initial"),
    _c("simulate: unknown solver", f"{SIM} --solver euler", "--solver"),
    _c("simulate: aliasing sample rate (10 Hz)", f"{SIM} --sample-rate 10", "sample_rate"),
    _c(
        "simulate: 1e9 samples (memory)",
        "simulate idealized-brake --sample-rate 1e9",
        "--sample-rate",
    ),
    _c(
        "simulate: 2e7 samples (size limit)",
        "simulate idealized-brake --duration 1000",
        "--sample-rate",
    ),
    _c("simulate: --out with a wrong suffix", f"{SIM} --out o.txt", "--out"),
    _c("simulate: a pressure in kg", f"{SIM} --pressure 0.9kg", "--pressure"),
    _c("simulate: a speed in Hz (ambiguous)", f"{SIM} --speed 2Hz", "--speed"),
    _c("simulate: km/h without a wheel radius", f"{SIM} --speed 1.5km/h", "--speed"),
    _c("simulate: --units psi", f"{SIM} --units psi", "--units"),
    _c(
        "simulate: picture time range B < A", f"{SIM} --plots pics --time-range 5:1", "--time-range"
    ),
    _c(
        "map: a range with a unit on one end",
        "map idealized-brake --speed 0.1:0.5:3 --pressure 0.1:1.2MPa:3",
        "--pressure",
    ),
    _c("simulate: --out in a missing directory", f"{SIM} --out missing/o.nc", "--out"),
    _c("simulate: --out is a directory", f"{SIM} --out adir.nc", "--out"),
    _c("simulate: --out under a plain file", f"{SIM} --out file.txt/o.nc", "--out"),
    _c("simulate: --out in /proc", f"{SIM} --out /proc/o.nc", "--out"),
    _c("simulate: --plots under a plain file", f"{SIM} --out o.nc --plots file.txt/sub", "--plots"),
    _c("simulate: --plots is a plain file", f"{SIM} --plots file.txt", "--plots"),
    _c("simulate: --plots in /proc", f"{SIM} --out o.nc --plots /proc/plots", "--plots"),
    _c("simulate: same file twice", f"{SIM} --out o.nc --plots o.nc", "--plots"),
    _c("map: speed 0", "map idealized-brake --speed 0:1:3 --pressure 1:9:3", "--speed"),
    _c("map: range not A:B:N", "map idealized-brake --speed 0.1:1 --pressure 1:9:3", "--speed"),
    _c("map: N not an integer", "map idealized-brake --speed 0.1:1:x --pressure 1:9:3", "--speed"),
    _c("map: N = 0", "map idealized-brake --speed 0.1:1:3 --pressure 1:9:0", "--pressure"),
    _c("map: B < A", "map idealized-brake --speed 1:0.1:3 --pressure 1:9:3", "--speed"),
    _c("map: N = 1 with A != B", "map idealized-brake --speed 0.1:1:1 --pressure 1:9:3", "--speed"),
    _c("map: neither pressure nor force", "map idealized-brake --speed 0.1:1:3", "map"),
    _c(
        "map: 1e6 cells (size limit)",
        "map idealized-brake --speed 0.1:1:1000 --pressure 1:9:1000",
        "grid",
    ),
    _c(
        "map: exhaustive 4e4 cells (size limit)",
        "map idealized-brake --speed 0.1:1:200 --pressure 1:9:200 --exhaustive",
        "grid",
    ),
    _c("map: zero workers", f"{MAP} --workers 0", "--workers"),
    _c("map: negative workers", f"{MAP} --workers -3", "--workers"),
    _c("map: fractional workers", f"{MAP} --workers 1.5", "--workers"),
    _c("map: --resume without --out", f"{MAP} --resume", "--resume"),
    _c("map: --out with a wrong suffix", f"{MAP} --out m.txt", "--out"),
    _c("map: --plot with an unknown suffix", f"{MAP} --out m.nc --plot p.xyz", "--plot"),
    _c("map: --out in /proc", f"{MAP} --out /proc/m.nc", "--out"),
    _c("map: checkpoint path is a plain file", f"{MAP} --out q.nc", "--out"),
    _c(
        "map: scheduler address without scheme",
        f"{MAP} --out s.nc --scheduler nowhere",
        "--scheduler",
    ),
    _c("map: zero cluster timeout", f"{MAP} --cluster-timeout 0", "--cluster-timeout"),
    _c("map: tolerance not a number", f"{MAP} --rtol tight", "--rtol"),
    _c("robustness: unknown distribution", f"{ROB}=gauss:2:0.1 --out r.nc", "--scatter"),
    _c("robustness: uniform with LO > HI", f"{ROB}=uniform:2.5:2 --out r.nc", "--scatter"),
    _c("robustness: a value in a wrong unit", f"{ROB}=uniform:2m:3m --out r.nc", "--scatter"),
    _c("robustness: samples < 2", f"{ROB}=uniform:2:2.5 --samples 1", "--samples"),
    _c(
        "robustness: a sample outside the key's range",
        f"{ROB}=normal:2:1 --out r.nc --plot r.png",
        "shaft.damping",
    ),
    _c("bifurcation: nothing swept", BIF, "bifurcation"),
    _c(
        "bifurcation: two quantities swept",
        "bifurcation idealized-brake --speed 0.1:1:3 --pressure 1:9:3",
        "bifurcation",
    ),
    _c(
        "bifurcation: logarithmic sweep from 0",
        "bifurcation idealized-brake --pressure 0:9:3 --log",
        "--pressure",
    ),
    _c(
        "bifurcation: 5000 points", "bifurcation idealized-brake --pressure 1:9:5000", "bifurcation"
    ),
    _c(
        "bifurcation: --plot with an unknown suffix",
        "bifurcation idealized-brake --pressure 1:9:3 --plot b.gif",
        "--plot",
    ),
    _c("basin: speed 0", "basin idealized-brake --speed 0", "--speed"),
    _c("basin: --out with a wrong suffix", "basin idealized-brake --out b.txt", "--out"),
    _c("ramp: A >= B", "ramp idealized-brake --pressure 5:1", "--pressure"),
    _c("ramp: speed ramp from 0", "ramp idealized-brake --speed 0:1", "--speed"),
    _c("ramp: disturbance >= 0.1", f"{RAMP} --disturbance 0.5", "--disturbance"),
    _c("ramp: threshold > 1", f"{RAMP} --threshold 2", "--threshold"),
    _c("ramp: seed not an integer", f"{RAMP} --seed one", "--seed"),
    _c("ramp: 1.2e9 samples (memory)", f"{RAMP} --sample-rate 1e7", "--sample-rate"),
    _c("ramp: --plot with an unknown suffix", f"{RAMP} --plot r.gif", "--plot"),
    _c("detect: missing file", "detect none.csv", "none.csv"),
    _c("detect: a text file that is no recording", "detect file.txt", "file.txt"),
    _c("detect: empty CSV", "detect empty.csv", "empty.csv"),
    _c("detect: CSV with text in a number column", "detect garbled.csv", "garbled.csv"),
    _c("detect: cut-off above the sample rate", "detect rec.csv --cutoff 600", "--cutoff"),
    _c("detect: negative k", "detect rec.csv --k -1", "--k"),
    _c(
        "detect: --radius and --model",
        "detect rec.csv --radius 0.15 --model idealized-brake",
        "--radius",
    ),
    _c("detect: --plot as JPEG", "detect rec.csv --plot pic.jpg", "--plot"),
    _c("detect: --out in /proc", "detect rec.csv --out /proc/d.nc", "--out"),
    _c("detect: truncated UFF time series", "detect truncated.uff", "truncated.uff"),
    _c("fit-frf: --out not TOML", "fit-frf frf.uff --out modes.txt", "--out"),
    _c(
        "fit-frf: --plot with an unknown suffix",
        "fit-frf frf.uff --out modes.toml --plot p.xyz",
        "--plot",
    ),
    _c("fit-frf: --out in /proc", "fit-frf frf.uff --out /proc/modes.toml", "--out"),
    _c("fit-frf: unknown method", "fit-frf frf.uff --out modes.toml --method guess", "--method"),
    _c("fit-frf: zero modes", "fit-frf frf.uff --out modes.toml --modes 0", "--modes"),
    _c("fit-frf: band F2 <= F1", "fit-frf frf.uff --out modes.toml --band 50:10", "--band"),
    _c("fit-frf: reduce by 150 %", "fit-frf frf.uff --out modes.toml --reduce 150%", "--reduce"),
    _c("fit-frf: missing file", "fit-frf none.uff --out modes.toml", "none.uff"),
    _c(
        "fit-frf: UFF cut off inside a dataset",
        "fit-frf truncated-frf.uff --out modes.toml",
        "truncated-frf.uff",
    ),
    _c(
        "fit-frf: UFF with missing value lines",
        "fit-frf short-frf.uff --out modes.toml",
        "short-frf.uff",
    ),
    _c("map-experimental: degree 11", "map-experimental points.csv --degree 11", "--degree"),
    _c(
        "map-experimental: confidence >= 1",
        "map-experimental points.csv --confidence 1.5",
        "--confidence",
    ),
    _c("map-experimental: missing points file", "map-experimental none.csv", "none.csv"),
    _c(
        "observe: unknown outputs",
        "observe rec.csv --model idealized-brake --outputs speed",
        "--outputs",
    ),
    _c(
        "observe: stick tolerance >= 1",
        "observe rec.csv --model idealized-brake --stick-tolerance 2",
        "--stick-tolerance",
    ),
    _c("manoeuvre: missing file", "manoeuvre none.toml", "none.toml"),
    _c("manoeuvre: zero workers", "manoeuvre none.toml --workers 0", "--workers"),
    _c("presets: unknown preset", "presets show no-such-brake", "no-such-brake"),
)


def _model():
    return creepgroan.load_preset("idealized-brake")


def _grid():
    return MapGrid((0.2,), (1.0,))


#: Bad arguments of the Python API: (kind, call, where).
API_CASES = (
    (
        "simulate: a preset name as the model",
        lambda: creepgroan.simulate("idealized-brake"),
        "model",
    ),
    ("simulate: duration as text", lambda: creepgroan.simulate(_model(), "1"), "duration"),
    ("simulate: negative duration", lambda: creepgroan.simulate(_model(), -1.0), "duration"),
    ("simulate: negative speed", lambda: creepgroan.simulate(_model(), speed=-0.2), "speed"),
    (
        "simulate: pressure as a list",
        lambda: creepgroan.simulate(_model(), pressure=[1, 2]),
        "pressure",
    ),
    ("simulate: negative atol", lambda: creepgroan.simulate(_model(), atol=-1), "atol"),
    ("simulate: rtol as text", lambda: creepgroan.simulate(_model(), rtol="1e-6"), "rtol"),
    (
        "simulate: aliasing sample rate",
        lambda: creepgroan.simulate(_model(), sample_rate=10),
        "sample_rate",
    ),
    ("simulate: too many samples", lambda: creepgroan.simulate(_model(), 1000.0), "sample_rate"),
    ("load_model: a number as the path", lambda: creepgroan.load_model(123), "source"),
    (
        "load_model: overrides as one text",
        lambda: creepgroan.load_model("x.toml", overrides="shaft.damping=1"),
        "overrides",
    ),
    ("BrakeModel.at: negative speed", lambda: _model().at(speed=-1.0), "speed"),
    ("BrakeModel.at: pressure as text", lambda: _model().at(pressure="9"), "pressure"),
    (
        "creep_groan_map: negative workers",
        lambda: creep_groan_map(_model(), _grid(), workers=-3),
        "workers",
    ),
    (
        "creep_groan_map: workers as float",
        lambda: creep_groan_map(_model(), _grid(), workers=2.0),
        "workers",
    ),
    ("creep_groan_map: a tuple as the grid", lambda: creep_groan_map(_model(), (0.2, 1.0)), "grid"),
    (
        "creep_groan_map: 1e6 cells",
        lambda: creep_groan_map(
            _model(), MapGrid(tuple(np.linspace(0.1, 1, 1000)), tuple(np.linspace(1, 9, 1000)))
        ),
        "grid",
    ),
)


# ----------------------------------------------------------------------------------------
# The scratch directory every CLI case runs in
# ----------------------------------------------------------------------------------------

_FILES: dict[str, bytes] = {}


def _recording_csv() -> bytes:
    t = np.arange(2000) / 1000.0
    angle = 1e-3 * np.sin(2 * np.pi * 30 * t)
    rows = ["time [s],torsion_angle [rad],speed [rad/s]"]
    rows += [f"{a:.6f},{b:.9e},0.2" for a, b in zip(t, angle, strict=True)]
    return ("\n".join(rows) + "\n").encode()


def _short_simulation():
    return creepgroan.simulate(_model(), 0.1, sample_rate=2000)


def _uff_files() -> dict[str, bytes]:
    import tempfile

    from creepgroan.identify.frf import frf_dataset
    from creepgroan.io.frf_files import write_uff58
    from creepgroan.io.synthetic import write_recording

    f = np.linspace(1.0, 500.0, 200)
    w = 2 * np.pi * f
    ds = frf_dataset(f, 1.0 / (4e5 - w**2 + 20j * w), response="displacement")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "frf.uff"
        write_uff58(path, ds)
        frf = path.read_bytes()
    lines = frf.decode().splitlines(keepends=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rec.uff"
        write_recording(_short_simulation(), path, noise=0.0)
        series = path.read_text().splitlines(keepends=True)
    return {
        "frf.uff": frf,
        "truncated-frf.uff": frf[: len(frf) // 2],
        "short-frf.uff": "".join(lines[:20] + lines[40:]).encode(),
        "truncated.uff": "".join(series[:30] + series[60:]).encode(),
    }


def scratch(directory: Path) -> None:
    """The files the cases refer to."""
    if not _FILES:
        from creepgroan.io.presets import preset_text

        preset = preset_text("idealized-brake")
        _FILES.update(
            {
                "file.txt": b"not a measurement\n",
                "bad.toml": b"[shaft\ninertia = 1\n",
                "binary.toml": b"\xff\xfe\x00binary",
                "negative-speed.toml": preset.replace("speed = 0.2", "speed = -1", 1).encode(),
                "empty.csv": b"",
                "garbled.csv": b"time [s],torsion_angle [rad]\n0,1e-3\n0.001,abc\n",
                "rec.csv": _recording_csv(),
                "points.csv": b"speed [rad/s],p_c12 [bar],p_c23 [bar]\n0.2,2.3,2.9\n",
                **_uff_files(),
            }
        )
        assert "speed = -1" in _FILES["negative-speed.toml"].decode()
    for name, data in _FILES.items():
        (directory / name).write_bytes(data)
    (directory / "adir.nc").mkdir(exist_ok=True)
    (directory / "q.nc.tiles").write_text("a plain file where the checkpoints would go\n")


def _listing(directory: Path) -> list[tuple[str, int]]:
    return sorted(
        (str(p.relative_to(directory)), p.stat().st_size if p.is_file() else -1)
        for p in directory.rglob("*")
    )


def run_case(case: Case, directory: Path) -> tuple[int, str, list, list]:
    """Run one case in ``directory``: exit code, stderr, listing before and after."""
    scratch(directory)
    before = _listing(directory)
    err, out = io.StringIO(), io.StringIO()
    cwd = os.getcwd()
    os.chdir(directory)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            rc = main(list(case.argv))
    finally:
        os.chdir(cwd)
    return rc, err.getvalue(), before, _listing(directory)


def run_api_case(call) -> str:
    with pytest.raises(ParameterError) as info:
        call()
    return str(info.value)


# ----------------------------------------------------------------------------------------
# The table
# ----------------------------------------------------------------------------------------


def _cell(text: str) -> str:
    # the lists of commands and presets grow; the table shows where they go
    text = re.sub(r"\(choose from [^)]*\)", "(choose from <the commands>)", text)
    text = re.sub(r"\(available: [^;)]*", "(available: <the presets>", text)
    return text.replace("|", "\\|").replace("\n", " ")


def table(cli_lines: list[str], api_lines: list[str]) -> str:
    rows = [
        f"Every row is a test of `tests/test_reliability.py`: {len(CLI_CASES)} command "
        f"lines and {len(API_CASES)} API calls.",
        "",
        "| # | bad input | command | the one line on stderr (exit code 2) |",
        "|---|---|---|---|",
    ]
    for i, (case, line) in enumerate(zip(CLI_CASES, cli_lines, strict=True), 1):
        cmd = " ".join(["creepgroan", *case.argv])
        rows.append(f"| {i} | {_cell(case.kind)} | `{_cell(cmd)}` | `{_cell(line)}` |")
    rows += [
        "",
        "| # | bad argument | the `ParameterError` message |",
        "|---|---|---|",
    ]
    for i, ((kind, _, _), msg) in enumerate(zip(API_CASES, api_lines, strict=True), 1):
        rows.append(f"| A{i} | {_cell(kind)} | `{_cell(msg)}` |")
    return "\n".join(rows)


def current_table(base: Path) -> str:
    cli_lines = []
    for i, case in enumerate(CLI_CASES):
        d = base / f"case{i:03d}"
        d.mkdir()
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            _, err, _, _ = run_case(case, d)
        cli_lines.append(err.strip())
    api_lines = []
    for _, call, _ in API_CASES:
        try:
            call()
        except ParameterError as exc:
            api_lines.append(str(exc))
        else:  # pragma: no cover - a case that stopped failing
            api_lines.append("(no error)")
    return table(cli_lines, api_lines)


def _doc_table() -> str:
    text = DOC.read_text()
    return text[text.index(BEGIN) + len(BEGIN) : text.index(END)].strip()


# ----------------------------------------------------------------------------------------
# Tests
# ----------------------------------------------------------------------------------------


@pytest.mark.parametrize("case", CLI_CASES, ids=[c.kind for c in CLI_CASES])
def test_bad_command_line_gives_one_error_line_and_leaves_nothing(case, tmp_path):
    rc, err, before, after = run_case(case, tmp_path)
    lines = err.strip().splitlines()
    assert rc == 2, err
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    assert case.where in lines[0], lines[0]
    assert "Traceback" not in err
    assert after == before, "a file was created or changed"


@pytest.mark.parametrize("kind, call, where", API_CASES, ids=[c[0] for c in API_CASES])
def test_bad_api_argument_raises_parameter_error_naming_it(kind, call, where):
    msg = run_api_case(call)
    assert where in msg.split(": ")[0], msg


def test_at_least_sixty_kinds_of_bad_input():
    assert len(CLI_CASES) + len(API_CASES) >= 60
    assert len({c.kind for c in CLI_CASES}) == len(CLI_CASES)


def test_docs_errors_table_is_current(tmp_path):
    assert current_table(tmp_path) == _doc_table(), (
        "docs/errors.md is stale: run .venv/bin/python tests/test_reliability.py"
    )


# -- late failures and write errors -----------------------------------------------------


def test_a_late_write_error_removes_every_output(tmp_path, monkeypatch, capsys):
    """The NetCDF is written, then the pictures fail (disk full): nothing stays."""
    import creepgroan.plot.simulation as plots

    def disk_full(ds, directory, **kwargs):
        Path(directory, "time_histories.png").write_bytes(b"half")
        raise OSError(errno.ENOSPC, "No space left on device", str(directory))

    monkeypatch.setattr(plots, "save_simulation_plots", disk_full)
    monkeypatch.chdir(tmp_path)
    rc = main([*SIM.split(), "--out", "o.nc", "--plots", "pics"])
    text = capsys.readouterr().err
    err = [ln for ln in text.splitlines() if ln.startswith("error:")]  # (a compile notice)
    assert rc == 2 and "Traceback" not in text
    assert len(err) == 1 and err[0].startswith("error: --plots: cannot write 'pics'"), err
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_late_model_error_removes_the_reserved_outputs(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    rc = main([*SIM.split(), "--out", "o.nc", "--plots", "pics", "--set", "shaft.inertia=-1"])
    assert rc == 2
    assert "shaft.inertia" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_outputs_commit_into_an_existing_directory_and_keep_other_files(tmp_path):
    pics = tmp_path / "pics"
    pics.mkdir()
    (pics / "mine.txt").write_text("keep")
    (pics / "a.png").write_text("old")
    with Outputs() as outs:
        d = outs.directory("--plots", pics)
        f = outs.file("--out", tmp_path / "o.nc", (".nc",))
        Path(d, "a.png").write_text("new")
        Path(f).write_text("data")
        assert not (tmp_path / "o.nc").exists()
    assert (pics / "a.png").read_text() == "new" and (pics / "mine.txt").read_text() == "keep"
    assert (tmp_path / "o.nc").read_text() == "data"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o.nc", "pics"]


def test_sigterm_inside_outputs_is_an_interrupt_and_cleans_up(tmp_path):
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Terminated), Outputs() as outs:
        outs.file("--out", tmp_path / "o.nc", (".nc",))
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(1000):  # the handler runs at the next bytecode
            pass
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) == before


def test_check_writable_tries_instead_of_asking_os_access(tmp_path):
    from creepgroan.io.netcdf import check_writable

    with pytest.raises(ParameterError, match=r"cannot write '/proc/x\.nc'"):
        check_writable("/proc/x.nc", "--out")
    assert check_writable(tmp_path / "x.nc") == tmp_path / "x.nc"
    assert list(tmp_path.iterdir()) == []


# -- checkpoints --------------------------------------------------------------------------

SMALL = MapGrid((0.15, 0.3), (2.0, 6.0), "pressure")
ONE_LINE_TILES = MapOptions(exhaustive=True, cycle=CycleSettings(rtol=1e-6), tile_lines=1)


@pytest.fixture(scope="module")
def small_map():
    return creep_groan_map(_model(), SMALL, ONE_LINE_TILES, workers=1)


def test_a_damaged_tile_is_recomputed_with_a_warning(tmp_path, small_map):
    ckpt = tmp_path / "m.nc.tiles"
    first = creep_groan_map(_model(), SMALL, ONE_LINE_TILES, workers=1, checkpoint_dir=ckpt)
    tile = ckpt / "tile-00001.npz"
    tile.write_bytes(tile.read_bytes()[:200])  # truncated: a BadZipFile before
    (ckpt / "tile-00000.4242.tmp.npz").write_bytes(b"an interrupted save")
    with pytest.warns(DataWarning, match="damaged"):
        again = creep_groan_map(
            _model(), SMALL, ONE_LINE_TILES, workers=1, checkpoint_dir=ckpt, resume=True
        )
    assert not (ckpt / "tile-00000.4242.tmp.npz").exists()
    for ds in (first, again):
        for name in small_map.data_vars:
            assert np.array_equal(
                ds[name].values, small_map[name].values, equal_nan=ds[name].dtype.kind == "f"
            ), name


def test_a_tile_with_a_wrong_checksum_is_not_trusted(tmp_path):
    ckpt = tmp_path / "c"
    c = Checkpoints(ckpt, "digest", resume=False)
    result = {
        "region": np.array([[1, 2]], dtype=np.int8),
        "amplitude": np.array([[0.1, np.nan]]),
        "failure": np.array([["", ""]], dtype=object),
        "tile": 3,
    }
    c.save(result)
    assert c.load(3)["region"].tolist() == [[1, 2]]
    with np.load(c.path(3)) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["amplitude"] = np.array([[0.2, np.nan]])  # changed, checksum kept
    np.savez(c.path(3), **arrays)
    with pytest.warns(DataWarning, match="checksum"):
        assert c.load(3) is None
    assert not c.path(3).exists()


def test_a_failed_start_leaves_no_checkpoint_directory(tmp_path):
    ckpt = tmp_path / "m.nc.tiles"
    with pytest.raises(ParameterError, match="--scheduler"):
        creep_groan_map(_model(), SMALL, ONE_LINE_TILES, scheduler="nowhere", checkpoint_dir=ckpt)
    assert not ckpt.exists()


def test_failed_cells_say_why():
    from creepgroan.analysis.maps import _failure_reason

    why = _failure_reason(3, 4.5, "pressure")
    assert "4.5 bar" in why and "too many steps" in why and "status" not in why


# -- silent wrong answers -----------------------------------------------------------------


def test_force_runs_the_aliased_simulation_and_shows_why_it_is_refused():
    """At 10 Hz the record of a groaning brake shows no stick-slip (aliased)."""
    from creepgroan.signals.stickslip import summarize

    model = _model()
    fine = summarize(creepgroan.simulate(model, 1.0, sample_rate=2000))
    coarse = summarize(creepgroan.simulate(model, 1.0, sample_rate=10, force=True))
    assert fine.line().startswith("stick-slip: yes")
    assert not coarse.line().startswith("stick-slip: yes")


def test_truncated_universal_files_are_refused(tmp_path):
    from creepgroan.io.frf_files import read_uff58
    from creepgroan.io.measurements import read_measurement

    scratch(tmp_path)
    assert read_uff58(tmp_path / "frf.uff").sizes["frequency"] == 200
    with pytest.raises(ParameterError, match="truncated"):
        read_uff58(tmp_path / "truncated-frf.uff")
    with pytest.raises(ParameterError, match=r"holds \d+ of the 200 values"):
        read_uff58(tmp_path / "short-frf.uff")
    with pytest.raises(ParameterError, match=r"holds \d+ of the 201 values"):
        read_measurement(tmp_path / "truncated.uff")


def test_operating_speed_is_checked_the_same_everywhere(tmp_path):
    msgs = [
        run_api_case(lambda: _model().at(speed=-1.0)),
        run_api_case(lambda: creepgroan.load_preset("idealized-brake", ["operating.speed=-1"])),
    ]
    assert all("speed" in m and "must be >= 0" in m for m in msgs), msgs


def test_third_party_warnings_fold_into_the_error_line(monkeypatch, capsys):
    import creepgroan.cli.stability as stability

    def noisy(args):
        warnings.warn("invalid value encountered in divide", RuntimeWarning, stacklevel=1)
        raise ParameterError("--speed", "bad")

    monkeypatch.setattr(stability, "run", noisy)
    with warnings.catch_warnings():
        warnings.simplefilter("always", RuntimeWarning)
        rc = main(["stability", "idealized-brake"])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1
    assert (
        err[0] == "error: --speed: bad (while: RuntimeWarning: invalid value encountered in divide)"
    )


# -- issue: detect on the tool's own ramp output ------------------------------------------


@pytest.fixture(scope="module")
def ramp_record(tmp_path_factory):
    d = tmp_path_factory.mktemp("ramp")
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        rc = main([
            "ramp", "idealized-brake", "--pressure", "1:8", "--at", "0.2", "--ramp-time", "8",
            "--out", str(d / "r.nc"),
        ])  # fmt: skip
    assert rc == 0
    return d / "r.nc", out.getvalue()


def test_ramp_stores_the_sample_rate_of_its_samples(ramp_record):
    from creepgroan.io.netcdf import read_netcdf

    ds = read_netcdf(ramp_record[0])
    dt = float(ds.time[1] - ds.time[0])
    assert ds.attrs["sample_rate"] == pytest.approx(1.0 / dt)
    assert ds.attrs["simulation_sample_rate"] == 2000.0


@pytest.mark.parametrize("extra", [[], ["--model", "idealized-brake"]], ids=["disk", "model"])
def test_detect_finds_the_groan_of_a_ramp_record(ramp_record, extra, capsys):
    """The default cut-off fits the 1 kHz record, and the model's radius does not hide it."""
    capsys.readouterr()
    assert main(["detect", str(ramp_record[0]), *extra]) == 0
    printed = capsys.readouterr().out
    assert "creep groan: 1 event(s)" in printed, printed
    start = float(printed.split("event 1: ")[1].split("-")[0])
    # the ramp's own detection: groan starts on the up leg at p_c23
    p_c23 = float(ramp_record[1].split("p_c23: ")[1].split()[0])
    assert 1 + 7 * start / 8 == pytest.approx(p_c23, abs=0.3)


def _write_doc() -> None:  # pragma: no cover - the regeneration script
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        new = current_table(Path(tmp))
    text = DOC.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(f"{head}{BEGIN}\n{new}\n{END}{tail}")
    print(f"wrote {DOC}")


if __name__ == "__main__":  # pragma: no cover
    sys.exit(_write_doc())
